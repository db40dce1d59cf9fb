// A known camera checked like the poses: impossible cameras refused at load
// (a principal point outside the image, a K of another resolution, a
// distortion that folds over inside the image, focal lengths no lens has),
// and a camera that the views contradict named with the views' own estimate
// (CheckKnownCamera), on datasets/sim_franka (true fx 605.1, fy 604.8); the
// refit of a known camera (UseKnownCamera, CheckKnownCamera) against
// cv::calibrateCamera from the given camera; and a given camera checked
// against the shipped datasets/sim_chessboard's detections.
#include "rwhe/known_camera.h"

#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "rwhe/camera_file.h"
#include "rwhe/dataset.h"
#include "rwhe/detect_views.h"
#include "rwhe/pipeline.h"
#include "test_util.h"

namespace fs = std::filesystem;
using rwhe_test::WriteText;
using namespace rwhe;

namespace {

const fs::path kFrankaDir = fs::path(RWHE_SOURCE_DIR) / "datasets" / "sim_franka";
constexpr double kTrueFx = 605.1, kTrueFy = 604.8;

// The refit's camera and views (test_util: shared with intrinsics_test.cc).
using rwhe_test::CameraDifference;
using rwhe_test::CompareCameras;
using rwhe_test::CvFit;
using rwhe_test::DistortedViews;
using rwhe_test::OpenCvFit;
const Camera kCamera = rwhe_test::DistortedCamera();

// An OpenCV camera file.
std::string OpenCvCamera(int width, int height, double fx, double fy, double cx, double cy,
                         const std::string& dist = "-0.05, 0, 0, 0, 0") {
  std::ostringstream s;
  s.precision(17);
  s << "%YAML:1.0\n---\nimage_width: " << width << "\nimage_height: " << height
    << "\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [" << fx
    << ", 0, " << cx << ", 0, " << fy << ", " << cy
    << ", 0, 0, 1]\ndistortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: "
       "d\n   data: ["
    << dist << "]\n";
  return s.str();
}

// A copy of sim_franka's first `views` views whose manifest's camera block
// is `camera_yaml` (a whole block). Returns the manifest's path.
std::string FrankaCopy(const fs::path& dir, const std::string& camera_yaml, int views = 8) {
  std::string images, poses, line;
  std::ifstream pose_file(kFrankaDir / "RobotPosesVec.txt");
  for (int i = 1; i <= views && std::getline(pose_file, line); ++i) {
    const std::string name = "im_0" + std::to_string(i) + ".png";
    fs::copy_file(kFrankaDir / name, dir / name, fs::copy_options::overwrite_existing);
    images += (i > 1 ? ", " : "") + name;
    poses += line + "\n";
  }
  WriteText(dir / "RobotPosesVec.txt", poses);
  fs::copy_file(kFrankaDir / "camera.yaml", dir / "camera.yaml",
                fs::copy_options::overwrite_existing);
  WriteText(dir / "dataset.yaml",
            "setup: eye_in_hand\nimages: [" + images +
                "]\nimage_size: [640, 480]\n"
                "robot_poses: {file: RobotPosesVec.txt, format: xyz_quat_xyzw, frame: "
                "base_from_tool, units: m}\n"
                "board: {type: chessboard, inner_corners: [9, 6], square_size: 0.025}\n" +
                camera_yaml);
  return (dir / "dataset.yaml").string();
}

// sim_franka's camera with its focal lengths scaled by `scale`, inline.
std::string ScaledCamera(double scale) {
  std::ostringstream s;
  s.precision(17);
  s << "camera:\n  K: [[" << kTrueFx * scale << ", 0, 325.5], [0, " << kTrueFy * scale
    << ", 244.9], [0, 0, 1]]\n  dist: [-0.05, 0, 0, 0, 0]\n";
  return s.str();
}

PrepareOptions Quiet(bool accept = false) {
  PrepareOptions o;
  o.intrinsics_sensitivity = false;
  o.accept_inconsistent = accept;
  return o;
}

// The number after `key` in `text` ("fx 605.3 +- 1.1": key "fx ").
double NumberAfter(const std::string& text, const std::string& key, size_t from = 0) {
  const size_t at = text.find(key, from);
  REQUIRE(at != std::string::npos);
  return std::stod(text.substr(at + key.size()));
}

}  // namespace

TEST_CASE("camera check: impossible cameras refused at load", "[camera_check][dataset]") {
  const fs::path dir = rwhe_test::TempDir("camcheck_load");
  auto load = [&](const std::string& camera) {
    return LoadDataset(rwhe_test::WritePlaceholderImageDataset(dir, camera));
  };
  const std::string manifest = (dir / "dataset.yaml").string();
  const char* m = manifest.c_str();

  // A principal point outside the image.
  CHECK_INPUT_ERROR(load("camera:\n  K: [[600, 0, 700], [0, 600, 240], [0, 0, 1]]\n"), m,
                    "field 'camera.K'", "principal point (cx, cy) = (700.0, 240.0)",
                    "outside the 640x480 image", "check cx and cy");
  // A K of 1280x960 on 640x480 images (no size in the block): named, with the factor.
  CHECK_INPUT_ERROR(load("camera:\n  K: [[1210, 0, 651], [0, 1209, 489.5], [0, 0, 1]]\n"), m,
                    "field 'camera.K'", "lies outside the 640x480 image",
                    "this K is that of 1280x960 images", "the camera was calibrated at 1280x960",
                    "calibrate at 640x480", "scale K by 0.500");
  // A camera file of 1280x960: its own size named, and the scaled K fits.
  WriteText(dir / "camera.yaml", OpenCvCamera(1280, 960, 1210.2, 1209.6, 651.5, 490.3));
  CHECK_INPUT_ERROR(load("camera:\n  file: camera.yaml\n"), m, "field 'camera.file'", "camera.yaml",
                    "describes a 1280x960 camera but image_size is 640x480",
                    "the camera was calibrated at 1280x960: calibrate at 640x480",
                    "scale K by 0.5");
  // ... and one of another aspect ratio: no factor offered.
  WriteText(dir / "camera.yaml", OpenCvCamera(1280, 720, 1000, 1000, 640, 360));
  CHECK_INPUT_ERROR(load("camera:\n  file: camera.yaml\n"), "describes a 1280x720 camera",
                    "another resolution");
  // A file that states its size is checked at it when read.
  WriteText(dir / "camera.yaml", OpenCvCamera(640, 480, 600, 600, 319.5, 520));
  CHECK_INPUT_ERROR(ReadCameraFile((dir / "camera.yaml").string()), "camera.yaml",
                    "field 'camera_matrix'", "principal point", "outside the 640x480 image");
  // A distortion that folds over inside the image: k1 = -0.6 at f = 600
  // peaks at r_d = 0.497, short of the corner's 0.667.
  CHECK_INPUT_ERROR(load("camera:\n  K: [[600, 0, 319.5], [0, 600, 239.5], [0, 0, 1]]\n"
                         "  dist: [-0.6, 0, 0, 0, 0]\n"),
                    m, "field 'camera.dist'", "folds over inside the 640x480 image",
                    "stops increasing at r_d = 0.497", "farthest corner's 0.667",
                    "calibrate again with the board near the corners");
  WriteText(dir / "ros.yaml",
            "image_width: 640\nimage_height: 480\ncamera_name: cam\n"
            "camera_matrix: {rows: 3, cols: 3, data: [600, 0, 319.5, 0, 600, 239.5, 0, 0, 1]}\n"
            "distortion_model: plumb_bob\n"
            "distortion_coefficients: {rows: 1, cols: 5, data: [0.1, -0.9, 0, 0, 0]}\n");
  CHECK_INPUT_ERROR(ReadCameraFile((dir / "ros.yaml").string()), "ros.yaml",
                    "field 'distortion_coefficients'", "folds over");
  // Focal lengths no lens has: millimetres for pixels, fx and fy far apart.
  CHECK_INPUT_ERROR(load("camera:\n  K: [[4, 0, 319.5], [0, 4, 239.5], [0, 0, 1]]\n"),
                    "field 'camera.K'", "field of view of 178.6", "focal lengths are in pixels");
  CHECK_INPUT_ERROR(load("camera:\n  K: [[600, 0, 319.5], [0, 1800, 239.5], [0, 0, 1]]\n"),
                    "field 'camera.K'", "differ by a factor of 3.00");
  // --intrinsics FILE without a size: checked at image_size.
  Dataset d = load("");
  KnownCamera kc;
  kc.camera = Camera::Make(0, 0, 600, 600, -40, 239.5);
  kc.source = "calib/cam.yaml";
  CHECK_INPUT_ERROR(SetKnownCamera(&d, kc), "calib/cam.yaml", "principal point", "outside");

  // Real cameras pass: sim_franka's, a mild barrel and pincushion lens, a
  // strong barrel lens whose map keeps increasing (k2 > 0), the rational model.
  for (const char* dist :
       {"[-0.05, 0, 0, 0, 0]", "[-0.3, 0.1, 0.001, -0.001, 0]", "[0.2, 0.1, 0, 0, 0]",
        "[-0.45, 0.25, 0, 0, -0.05]", "[0.1, 0.2, 0, 0, 0.3, 0.01, 0.02, 0.03]"}) {
    INFO(dist);
    CHECK_NOTHROW(
        load(std::string("camera:\n  K: [[605, 0, 325], [0, 605, 245], [0, 0, 1]]\n  dist: ") +
             dist + "\n"));
  }
  CHECK_NOTHROW(ReadCameraFile((kFrankaDir / "camera.yaml").string()));
}

TEST_CASE("camera check: the true camera passes, on any number of views",
          "[camera_check][pipeline]") {
  const PreparedData p =
      PrepareProblem(LoadDataset((kFrankaDir / "dataset.yaml").string()), Quiet());
  REQUIRE(p.intrinsics);
  CHECK(p.warnings.empty());
  REQUIRE(p.intrinsics->refit);
  CHECK(p.intrinsics->refit->fx() == Approx(kTrueFx).epsilon(0.01));
  CHECK(p.intrinsics->refit->fy() == Approx(kTrueFy).epsilon(0.01));
  REQUIRE(p.intrinsics->refit_stddev.size() == 9);
  // Few views give a weak refit, never a refusal of the right camera.
  for (int views : {3, 4, 5, 6}) {
    INFO(views << " views");
    const fs::path dir = rwhe_test::TempDir("camcheck_few");
    const std::string manifest = FrankaCopy(dir, "camera:\n  file: camera.yaml\n", views);
    PreparedData q;
    CHECK_NOTHROW(q = PrepareProblem(LoadDataset(manifest), Quiet()));
    CHECK(q.warnings.empty());
    fs::remove_all(dir);
  }
}

TEST_CASE("camera check: focal lengths 10% too large refused with the views' estimate",
          "[camera_check][pipeline]") {
  const fs::path dir = rwhe_test::TempDir("camcheck_f10");
  const std::string manifest = FrankaCopy(dir, ScaledCamera(1.10));
  const Dataset d = LoadDataset(manifest);
  std::string message;
  try {
    PrepareProblem(d, Quiet());
  } catch (const InputError& e) {
    message = e.what();
  }
  INFO(message);
  REQUIRE_FALSE(message.empty());
  CHECK_THAT(message,
             Catch::Contains(manifest + ": camera: the views contradict the known camera"));
  CHECK_THAT(message, Catch::Contains("its focal lengths fx 665.6 fy 665.3 px"));
  CHECK_THAT(message, Catch::Contains("where the 8 views give fx "));
  CHECK_THAT(message, Catch::Contains("remove camera:"));
  const double fx = NumberAfter(message, "views give fx ");
  const double fy = NumberAfter(message, " fy ", message.find("views give fx "));
  CHECK(std::abs(fx / kTrueFx - 1) < 0.02);
  CHECK(std::abs(fy / kTrueFy - 1) < 0.02);

  // accept_inconsistent: the same words as a warning, and a result.
  // The wrong focal length also scales the camera's depths, which the motion
  // diagnosis sees as a board scale: its warning points at the camera.
  const PreparedData p = PrepareProblem(d, Quiet(true));
  REQUIRE(p.warnings.size() == 2);
  CHECK(p.warnings[0].code == "inconsistent_accepted");
  CHECK_THAT(p.warnings[0].message, Catch::Contains("board.square_size is probably") &&
                                        Catch::Contains("fix the camera first"));
  CHECK(p.warnings[1].code == "camera_mismatch");
  CHECK_THAT(p.warnings[1].message, Catch::Contains("the views contradict the known camera"));
  CHECK_THAT(p.warnings[1].message, Catch::Contains("going on with the given camera"));
  REQUIRE(p.intrinsics->refit);
  CHECK(p.intrinsics->refit->fx() == Approx(kTrueFx).epsilon(0.02));
  CHECK(p.intrinsics->camera.fx() == Approx(kTrueFx * 1.1));  // the given camera is used
  CHECK(p.problem.views.size() >= 6);  // the wrong camera breaks a pair or two
  const MethodResult r = RunMethod("opencv.park", p.problem, d.ground_truth);
  CHECK(r.status == MethodStatus::kOk);
  fs::remove_all(dir);
}

TEST_CASE("camera check: a principal point and a distortion the views contradict",
          "[camera_check][pipeline]") {
  const fs::path dir = rwhe_test::TempDir("camcheck_pp");
  // The principal point 40 px off (inside the image, so not refused at load).
  std::string message;
  try {
    PrepareProblem(LoadDataset(FrankaCopy(dir,
                                          "camera:\n  K: [[605.1, 0, 365.5], [0, 604.8, "
                                          "244.9], [0, 0, 1]]\n  dist: [-0.05, 0, 0, 0, 0]\n")),
                   Quiet());
  } catch (const InputError& e) {
    message = e.what();
  }
  INFO(message);
  CHECK_THAT(message, Catch::Contains("its principal point (365.5, 244.9) px"));
  CHECK_THAT(message, Catch::Contains("where the 8 views give ("));
  // A lens given without its distortion (k1 = -0.05 dropped).
  message.clear();
  try {
    PrepareProblem(LoadDataset(FrankaCopy(dir,
                                          "camera:\n  K: [[605.1, 0, 325.5], [0, 604.8, "
                                          "244.9], [0, 0, 1]]\n  dist: [0.05, 0, 0, 0, 0]\n")),
                   Quiet());
  } catch (const InputError& e) {
    message = e.what();
  }
  INFO(message);
  CHECK_THAT(message, Catch::Contains("its distortion shifts the outermost corners seen"));
  fs::remove_all(dir);
}

// Measurements (hidden: run with "[camera_check_measure]"): what the check
// gives on sim_franka with the focal lengths scaled, and its cost there and
// on kuka_1 with a camera calibrated on its odd views.
TEST_CASE("camera check: measurements", "[.][camera_check_measure]") {
  const Dataset franka = LoadDataset((kFrankaDir / "dataset.yaml").string());
  const Rigid truth = franka.ground_truth->tool_from_cam;
  for (double scale : {1.0, 1.02, 1.05, 1.10, 0.98, 0.95}) {
    const fs::path dir = rwhe_test::TempDir("camcheck_measure");
    const Dataset d = LoadDataset(FrankaCopy(dir, ScaledCamera(scale)));
    const PreparedData p = PrepareProblem(d, Quiet(true));
    const MethodResult r = RunMethod("opencv.park", p.problem, d.ground_truth);
    const CameraCalibration& c = *p.intrinsics;
    WARN("scale " << scale << ": given fx " << c.camera.fx() << ", refit fx "
                  << (c.refit ? c.refit->fx() : 0) << " +- "
                  << (c.refit_stddev.empty() ? 0 : c.refit_stddev[0]) << " fy "
                  << (c.refit ? c.refit->fy() : 0) << " +- "
                  << (c.refit_stddev.empty() ? 0 : c.refit_stddev[1])
                  << (p.warnings.empty() ? ", accepted" : ", refused") << "; park X "
                  << rwhe_test::TranslationError(r.estimate->tool_from_cam, truth) * 1e3 << " mm "
                  << rwhe_test::RotationError(r.estimate->tool_from_cam, truth) << " deg");
    fs::remove_all(dir);
  }
  std::vector<std::pair<std::string, Dataset>> sets{{"sim_franka", franka}};
  for (const char* name : {"kuka_1", "kuka_3", "CS_synthetic_1", "CS_synthetic_3"}) {
    if (rwhe_test::RequireShared(name)) {
      sets.emplace_back(name, LoadDataset(rwhe_test::SharedDataset(name)));
    }
  }
  for (auto& [name, d] : sets) {
    DetectOptions o;
    std::vector<BoardView> views = DetectBoards(d, o).views;
    KnownCamera known;
    if (d.camera) {
      known = *d.camera;
    } else {  // a camera calibrated apart: Zhang on the odd views
      std::vector<BoardView> odd;
      for (size_t i = 0; i < views.size(); i += 2) odd.push_back(views[i]);
      known.camera = CalibrateFromViews(odd, d.image_width, d.image_height, "odd").camera;
      known.source = name + " odd views";
    }
    auto since = [](std::chrono::steady_clock::time_point t0) {
      return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
          .count();
    };
    auto t0 = std::chrono::steady_clock::now();
    CalibrateFromViews(views, d.image_width, d.image_height, "all");
    const double zhang_ms = since(t0);
    if (!d.camera) {  // checked on the other half alone: independent views
      std::vector<BoardView> even;
      for (size_t i = 1; i < views.size(); i += 2) even.push_back(views[i]);
      CameraCalibration half = UseKnownCamera(known, even);
      CheckKnownCamera(even, true, &half);
      WARN(name << " even views: given fx " << half.camera.fx() << " fy " << half.camera.fy()
                << " cx " << half.camera.cx() << " cy " << half.camera.cy() << ", refit fx "
                << half.refit->fx() << " +- " << half.refit_stddev[0] << " fy " << half.refit->fy()
                << " cx " << half.refit->cx() << " +- " << half.refit_stddev[2] << " cy "
                << half.refit->cy() << " +- " << half.refit_stddev[3] << "; warnings "
                << half.warnings.size() << (half.warnings.empty() ? "" : ": " + half.warnings[0]));
    }
    CameraCalibration cal = UseKnownCamera(known, views);
    t0 = std::chrono::steady_clock::now();
    CheckKnownCamera(views, true, &cal);
    const double ms = since(t0);
    WARN(name << ": " << views.size() << " views, check " << ms << " ms (CalibrateFromViews "
              << zhang_ms << " ms); given fx " << cal.camera.fx() << " cx " << cal.camera.cx()
              << ", refit fx " << cal.refit->fx() << " +- " << cal.refit_stddev[0] << " cx "
              << cal.refit->cx() << " +- " << cal.refit_stddev[2] << "; warnings "
              << cal.warnings.size() << (cal.warnings.empty() ? "" : ": " + cal.warnings[0]));
  }
}

TEST_CASE("camera stage: a known camera's refit is calibrateCamera's from the given camera",
          "[camera_scaling]") {
  for (const bool rational : {false, true}) {
    // The rational model's views come from a rational lens (a 5-term
    // lens leaves its k4 k5 k6 a flat valley, where any two fits part).
    Camera truth = kCamera;
    if (rational) truth.dist = {0.6, -0.1, 0.0012, -0.0007, 0.02, 0.8, 0.05, 0.0};
    Camera given = truth;
    given.K(0, 0) *= 1.01;
    given.K(0, 2) += 4;
    if (rational) given.dist = {0.5, 0.0, 0.0, 0.0, 0.0, 0.7, 0.0, 0.0};
    const std::vector<BoardView> views = DistortedViews(20, 7, truth, 0.2);
    rwhe::KnownCamera known;
    known.camera = given;
    known.source = "test camera";
    rwhe::CameraCalibration cal = rwhe::UseKnownCamera(known, views);
    rwhe::CheckKnownCamera(views, true, &cal);
    REQUIRE(cal.refit);
    const CvFit cv_fit = OpenCvFit(
        views, given.width, given.height,
        cv::CALIB_USE_INTRINSIC_GUESS | (rational ? cv::CALIB_RATIONAL_MODEL : 0), &given);
    const CameraDifference d = CompareCameras(*cal.refit, cv_fit.camera);
    INFO((rational ? "rational" : "5-term")
         << " model: K relative difference " << d.k_rel << ", distortion difference " << d.dist_abs
         << "; fx " << cal.refit->fx() << " (OpenCV " << cv_fit.camera.fx() << "), k4 "
         << cal.refit->dist.back() << " (OpenCV " << cv_fit.camera.dist.back() << "), OpenCV rms "
         << cv_fit.rms);
    if (!rational) {
      CHECK(d.k_rel < 1e-8);
      CHECK(d.dist_abs < 1e-6);
    } else {
      // The rational model's numerator and denominator trade along a flat
      // valley that neither fit leaves in its 30 iterations (OpenCV's own
      // fx moves 2e-4 by 1000), where rounding parts them: measured 1.1e-6
      // relative in K.
      CHECK(d.k_rel < 1e-5);
      CHECK(std::abs(cal.refit->fx() - cv_fit.camera.fx()) < 0.01);
    }
  }
}

using namespace rwhe;

namespace {

using rwhe_test::ShippedDetections;

}  // namespace

TEST_CASE("UseKnownCamera: the right camera fits, one of another lens warns",
          "[pipeline][camera]") {
  const DetectionResult& det = ShippedDetections();
  KnownCamera known;
  known.camera = Camera::Make(1024, 768, 900, 900, 512, 384, {-0.15, 0.05, 0.001, -0.0005, 0.0});
  known.source = "truth.yaml";
  const CameraCalibration good = UseKnownCamera(known, det.views);
  CHECK_FALSE(good.estimated);
  CHECK(good.rms_px < 0.05);
  CHECK(good.warnings.empty());
  // The same camera calibrated at half the resolution (K halved): a wrong file.
  known.camera = Camera::Make(1024, 768, 450, 450, 256, 192, {-0.15, 0.05, 0.001, -0.0005, 0.0});
  const CameraCalibration bad = UseKnownCamera(known, det.views);
  CHECK(bad.rms_px > 1.0);
  REQUIRE(bad.warnings.size() == 1);
  CHECK_THAT(bad.warnings[0],
             Catch::Contains("truth.yaml") && Catch::Contains("belong to this camera"));
}
