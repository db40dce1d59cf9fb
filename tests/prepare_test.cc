// The stages of PrepareProblem (prepare.h) one by one on the shipped
// datasets/sim_chessboard: detection that fails fast and explains itself,
// Zhang's method with its covariance and weaknesses, a known camera checked
// against the views, and the per-view records and JSON of calibrate.
#include "rwhe/prepare.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>

#include "rwhe/pipeline.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;

namespace {

const fs::path kShippedDir = fs::path(RWHE_SOURCE_DIR) / "datasets/sim_chessboard";

// A copy of the shipped dataset whose manifest has `edit` applied.
fs::path CopyShipped(const std::string& tag, const std::function<std::string(std::string)>& edit) {
  const fs::path dir = rwhe_test::TempDir(tag);
  for (const auto& e : fs::directory_iterator(kShippedDir)) {
    fs::copy_file(e.path(), dir / e.path().filename());
  }
  const std::string manifest = (dir / "dataset.yaml").string();
  const std::string text = edit(rwhe_test::ReadFile(manifest));
  std::ofstream(manifest, std::ios::trunc) << text;
  return dir;
}

std::string Same(std::string s) { return s; }

// The shipped dataset's detections, once for the file.
const DetectionResult& ShippedDetections() {
  static const DetectionResult det =
      DetectBoards(LoadDataset((kShippedDir / "dataset.yaml").string()), DetectOptions());
  return det;
}

}  // namespace

TEST_CASE("DetectBoards: a wrong chessboard size stops after three images, naming the size seen",
          "[pipeline][detector]") {
  const fs::path dir = CopyShipped("wrongsize", [](std::string s) {
    return std::regex_replace(s, std::regex("inner_corners: \\[9, 6\\]"), "inner_corners: [8, 6]");
  });
  const Dataset d = LoadDataset((dir / "dataset.yaml").string());
  REQUIRE(d.board->cols == 8);
  CHECK_INPUT_ERROR(DetectBoards(d, DetectOptions()), "no board in the first 3 images", "9 x 6",
                    "board.inner_corners", "dataset.yaml");
  fs::remove_all(dir);
}

TEST_CASE("DetectBoards: too few boards found gives the detector's reasons per image",
          "[pipeline][detector]") {
  const fs::path dir = CopyShipped("fewboards", Same);
  Dataset d = LoadDataset((dir / "dataset.yaml").string());
  const cv::Mat blank(d.image_height, d.image_width, CV_8UC1, cv::Scalar(90));
  for (size_t i = 0; i + 2 < d.NumViews(); ++i) cv::imwrite(d.image_files[i], blank);
  DetectOptions o;
  o.fail_fast_after = 0;  // the summary at the end, not the early stop
  CHECK_INPUT_ERROR(DetectBoards(d, o), "found in only 2 of 12 images",
                    "The detector said: 10 images", "not found");
  fs::remove_all(dir);
}

TEST_CASE("CalibrateFromViews: covariance, standard deviations and weaknesses",
          "[pipeline][camera]") {
  const DetectionResult& det = ShippedDetections();
  REQUIRE(det.views.size() == 12);
  const CameraCalibration cal = CalibrateFromViews(det.views, 1024, 768, "test");
  CHECK(cal.estimated);
  CHECK(cal.views == 12);
  REQUIRE(cal.stddev.size() == 9);
  REQUIRE(cal.covariance.size() == 81);
  // stddev is the root of the covariance's diagonal, and cv::calibrateCamera's
  // own sigmas (which rwhe no longer asks for: they cost 3-4x the fit) are
  // the same up to its residual variance, which divides by the number of
  // points (648) less the parameters (81) where the residuals are twice as
  // many (1296).
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (const BoardView& v : det.views) {
    object.emplace_back();
    image.emplace_back();
    for (size_t k = 0; k < v.target_points.size(); ++k) {
      const Vec3& p = v.target_points[k];
      object.back().emplace_back(p.x(), p.y(), p.z());
      image.back().emplace_back(v.raw_pixels[k].x(), v.raw_pixels[k].y());
    }
  }
  cv::Mat K, dist, opencv_stddev, extrinsics_stddev, per_view;
  std::vector<cv::Mat> rvecs, tvecs;
  cv::calibrateCamera(object, image, cv::Size(1024, 768), K, dist, rvecs, tvecs, opencv_stddev,
                      extrinsics_stddev, per_view, cv::CALIB_USE_LU);
  // rwhe's fit (FitZhang: the same LM, its steps through the Schur
  // complement of the views' poses) ends where calibrateCamera does, to
  // rounding of the other linear algebra (1.4e-12 relative here).
  CHECK(K.at<double>(0, 0) == Approx(cal.camera.fx()).epsilon(1e-10));
  const double opencv_scale = std::sqrt((648.0 - 81) / (1296.0 - 81));
  for (int k = 0; k < 9; ++k) {
    INFO(IntrinsicNames()[k]);
    CHECK(std::sqrt(cal.covariance[k * 9 + k]) == Approx(cal.stddev[k]).epsilon(1e-9));
    CHECK(cal.stddev[k] == Approx(opencv_scale * opencv_stddev.at<double>(k)).epsilon(0.01));
  }
  // 12 good views of the render's camera (f 900, centre (512, 384)): nothing weak.
  CHECK(cal.camera.fx() == Approx(900).margin(0.2));
  CHECK(cal.weaknesses.empty());

  // Four of them: too few, and the uncertainty shows.
  const std::vector<BoardView> four(det.views.begin(), det.views.begin() + 4);
  const CameraCalibration weak = CalibrateFromViews(four, 1024, 768, "test");
  REQUIRE_FALSE(weak.weaknesses.empty());
  CHECK_THAT(weak.weaknesses[0], Catch::Contains("only 4 views"));
  for (int k = 0; k < 4; ++k) CHECK(weak.stddev[k] > cal.stddev[k]);
}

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

TEST_CASE("PrepareProblem: a record per view, and calibrate's views.list and progress",
          "[pipeline][cli]") {
  const fs::path dir = CopyShipped("records", Same);
  Dataset d = LoadDataset((dir / "dataset.yaml").string());
  cv::imwrite(d.image_files[2], cv::Mat(d.image_height, d.image_width, CV_8UC1, cv::Scalar(90)));
  const PreparedData prep = PrepareProblem(d, PrepareOptions());
  REQUIRE(prep.views.size() == 12);
  for (size_t i = 0; i < 12; ++i) {
    INFO(i);
    const ViewRecord& r = prep.views[i];
    CHECK(r.image == d.ViewName(i));
    CHECK(r.base_from_tool.isApprox(d.base_from_tool[i]));
    CHECK(r.used == (i != 2));
    CHECK(r.cam_from_target.has_value() == (i != 2));
    CHECK(r.corners == (i != 2 ? 54 : 0));
  }
  CHECK_THAT(prep.views[2].reason, Catch::Contains("not found"));

  const fs::path json_path = dir / "out.json";
  const rwhe_test::ToolRun run = rwhe_test::RunTool(
      RWHE_CALIBRATE, "--dataset " + (dir / "dataset.yaml").string() +
                          " --methods opencv.park,opencv.shah --json " + json_path.string());
  REQUIRE(run.code == 0);
  // Not a terminal: one line as each stage starts.
  CHECK_THAT(run.err, Catch::Contains("calibrate: detecting boards (12)") &&
                          Catch::Contains("calibrate: solving (2)"));
  const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile(json_path.string()));
  const auto& list = j["views"]["list"];
  REQUIRE(list.size() == 12);
  CHECK(list[2]["used"] == false);
  CHECK_THAT(list[2]["reason"].get<std::string>(), Catch::Contains("not found"));
  CHECK(list[2]["cam_from_target"].is_null());
  for (size_t i : {0, 5, 11}) {
    INFO(i);
    CHECK(list[i]["used"] == true);
    CHECK(list[i]["base_from_tool"].size() == 4);
    CHECK(list[i]["cam_from_target"][3][3] == 1.0);
    // Each method's reprojection rms on the view: sub-pixel on clean renders.
    CHECK(list[i]["rrmse_px"]["opencv.shah"].get<double>() < 0.1);
  }
  CHECK(list[0]["rrmse_px"]["opencv.park"].is_null());  // AXXB: the first view has no motion
  CHECK(list[1]["rrmse_px"]["opencv.park"].get<double>() < 0.1);
  CHECK(j["intrinsics"]["source"] == "estimated");
  CHECK(j["intrinsics"]["stddev"]["fx"].get<double>() > 0);
  CHECK(j["warnings"].is_array());

  const rwhe_test::ToolRun quiet =
      rwhe_test::RunTool(RWHE_CALIBRATE, "--dataset " + (dir / "dataset.yaml").string() +
                                             " --methods opencv.park --quiet");
  REQUIRE(quiet.code == 0);
  CHECK(quiet.err.empty());
  fs::remove_all(dir);
}

TEST_CASE("DetectBoards: the same views in the same order on 1 and 2 threads",
          "[prepare][detect]") {
  for (const std::string name : {"sim_chessboard", "sim_charuco", "sim_apriltag"}) {
    INFO(name);
    const Dataset d =
        LoadDataset((fs::path(RWHE_SOURCE_DIR) / "datasets" / name / "dataset.yaml").string());
    DetectOptions one, two;
    one.threads = 1;
    two.threads = 2;
    const DetectionResult a = DetectBoards(d, one);
    const DetectionResult b = DetectBoards(d, two);
    REQUIRE(a.views.size() == b.views.size());
    REQUIRE(a.dropped.size() == b.dropped.size());
    for (size_t k = 0; k < a.views.size(); ++k) {
      CHECK(a.views[k].index == b.views[k].index);
      CHECK(a.views[k].ids == b.views[k].ids);
      REQUIRE(a.views[k].raw_pixels.size() == b.views[k].raw_pixels.size());
      for (size_t c = 0; c < a.views[k].raw_pixels.size(); ++c) {
        CHECK(a.views[k].raw_pixels[c] == b.views[k].raw_pixels[c]);  // bit for bit
      }
    }
  }
}

TEST_CASE("DetectBoards: on 2 threads an unreadable image is reported in input order",
          "[prepare][detect][errors]") {
  const fs::path dir = CopyShipped("detect_order", Same);
  const Dataset d = LoadDataset((dir / "dataset.yaml").string());
  REQUIRE(d.image_files.size() >= 6);
  std::ofstream(d.image_files[5], std::ios::trunc) << "not a png";
  std::ofstream(d.image_files[4], std::ios::trunc) << "not a png either";
  DetectOptions o;
  o.threads = 2;
  const std::string fifth = fs::path(d.image_files[4]).filename().string();
  CHECK_INPUT_ERROR(DetectBoards(d, o), fifth, std::string("cannot read the image"));
  fs::remove_all(dir);
}
