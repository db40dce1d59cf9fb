// The manifest loader (rwhe/dataset.h) and every bad-input case: one clear
// error naming the file and the field, never a crash; the manifest's
// `camera:` block (inline K and dist) and its checks, SetKnownCamera
// (calibrate --intrinsics), images by pattern, and WriteDataset.
#include "rwhe/dataset.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <opencv2/imgcodecs.hpp>

#include "rwhe/camera_file.h"
#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

using namespace rwhe;
using rwhe_test::RigidNear;
using rwhe_test::WritePoseOnlyDataset;
using rwhe_test::WriteText;
namespace fs = std::filesystem;

namespace {

// An image dataset with n blank images and n identity poses.
std::string WriteImageDataset(const fs::path& dir, int n, const std::string& board_block,
                              const std::string& pose_text = "") {
  std::string images, poses;
  const cv::Mat blank(60, 80, CV_8UC1, cv::Scalar(128));
  for (int i = 0; i < n; ++i) {
    const std::string name = "im" + std::to_string(i) + ".png";
    cv::imwrite((dir / name).string(), blank);
    images += (i ? ", " : "") + name;
    poses += rwhe_test::PoseLine(Rigid::Identity());
  }
  WriteText(dir / "poses.txt", pose_text.empty() ? poses : pose_text);
  WriteText(dir / "dataset.yaml", "name: imgs\nimages: [" + images +
                                      "]\nimage_size: [80, 60]\n"
                                      "robot_poses: {file: poses.txt, format: matrix4x4_rowmajor, "
                                      "frame: base_from_tool, units: m}\n" +
                                      board_block);
  return (dir / "dataset.yaml").string();
}

const char* kBoard = "board: {type: chessboard, inner_corners: [9, 6], square_size: 0.03}\n";
const char* kK = "  K: [[600, 0, 319.5], [0, 601, 239.5], [0, 0, 1]]\n";

}  // namespace

TEST_CASE("pose-only dataset loads, in m and mm, either frame direction", "[dataset]") {
  const fs::path dir = rwhe_test::TempDir("poseonly");
  SceneSpec spec;
  spec.num_views = 6;
  const Problem p = MakeSyntheticProblem(spec);
  const Dataset d = LoadDataset(WritePoseOnlyDataset(dir.string(), p));
  REQUIRE(d.NumViews() == 6);
  CHECK_FALSE(d.HasImages());
  CHECK_THAT(d.cam_from_target[2], RigidNear(p.views[2].cam_from_target, 1e-9, 1e-9));

  // Same robot poses written in mm and as tool_from_base.
  std::string robot_mm;
  for (const View& v : p.views) {
    Rigid inv = v.base_from_tool.inverse();
    inv.translation() *= 1000.0;
    robot_mm += rwhe_test::PoseLine(inv);
  }
  WriteText(dir / "robot.txt", robot_mm);
  std::string manifest;
  {
    std::ifstream in(dir / "dataset.yaml");
    manifest.assign(std::istreambuf_iterator<char>(in), {});
  }
  manifest.replace(manifest.find("frame: base_from_tool, units: m"), 31,
                   "frame: tool_from_base, units: mm");
  WriteText(dir / "dataset.yaml", manifest);
  const Dataset d2 = LoadDataset((dir / "dataset.yaml").string());
  CHECK_THAT(d2.base_from_tool[4], RigidNear(p.views[4].base_from_tool, 1e-8, 1e-8));

  const PreparedData prep = PrepareProblem(d, PrepareOptions());
  CHECK(prep.problem.views.size() == 6);
  CHECK_FALSE(prep.problem.HasPixels());
  CHECK_FALSE(prep.intrinsics.has_value());
  fs::remove_all(dir);
}

TEST_CASE("bad manifests name the file and the field", "[dataset][errors]") {
  const fs::path dir = rwhe_test::TempDir("badmanifest");
  const std::string manifest = (dir / "dataset.yaml").string();

  CHECK_INPUT_ERROR(LoadDataset((dir / "nothing.yaml").string()), "nothing.yaml", "no such file");

  WriteText(dir / "dataset.yaml", "name: [unclosed\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "dataset.yaml", "not valid YAML");

  WriteText(dir / "dataset.yaml", "name: x\nimages: [a.png]\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "dataset.yaml", "'robot_poses'", "missing");

  WriteText(dir / "dataset.yaml",
            "robot_poses: {file: gone.txt, frame: base_from_tool, units: m}\ncamera_poses: {file: "
            "c.txt, frame: cam_from_target, units: m}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "gone.txt", "cannot open");

  WriteText(dir / "p.txt", rwhe_test::PoseLine(Rigid::Identity()));
  WriteText(dir / "dataset.yaml",
            "robot_poses: {file: p.txt, frame: base_from_tool, units: cm}\ncamera_poses: {file: "
            "p.txt, frame: cam_from_target, units: m}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "robot_poses.units", "'cm'");

  WriteText(dir / "dataset.yaml",
            "robot_poses: {file: p.txt, frame: tool_from_cam, units: m}\ncamera_poses: {file: "
            "p.txt, frame: cam_from_target, units: m}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "robot_poses.frame", "base_from_tool");

  WriteText(dir / "dataset.yaml", "robot_poses: {file: p.txt, frame: base_from_tool, units: m}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "'images'", "camera_poses");

  WriteText(
      dir / "dataset.yaml",
      "setup: eye_on_shoulder\nrobot_poses: {file: p.txt, frame: base_from_tool, units: m}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "'setup'", "eye_on_shoulder", "eye_to_hand");
  fs::remove_all(dir);
}

TEST_CASE("bad pose files name the file and the line", "[dataset][errors]") {
  const fs::path dir = rwhe_test::TempDir("badposes");
  SceneSpec spec;
  spec.num_views = 4;
  const Problem p = MakeSyntheticProblem(spec);
  const std::string manifest = WritePoseOnlyDataset(dir.string(), p);
  const std::string good = rwhe_test::PoseLine(Rigid::Identity());

  WriteText(dir / "robot.txt", good + good + "1 0 0 0 0 1 0 0 0 0 1 0\n" + good);
  CHECK_INPUT_ERROR(LoadDataset(manifest), "robot.txt:3", "expected 16 numbers", "found 12");

  WriteText(dir / "robot.txt", good + "1 0 0 nan 0 1 0 0 0 0 1 0 0 0 0 1\n" + good + good);
  CHECK_INPUT_ERROR(LoadDataset(manifest), "robot.txt:2", "NaN");

  WriteText(dir / "robot.txt", good + good + good + "1.05 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "robot.txt:4", "not a rigid transform", "orthonormal");

  WriteText(dir / "robot.txt", good + "1 0 0 0 0 1 0 0 0 0 -1 0 0 0 0 1\n" + good + good);
  CHECK_INPUT_ERROR(LoadDataset(manifest), "robot.txt:2", "reflection");

  WriteText(dir / "robot.txt", good + "1 0 0 abc 0 1 0 0 0 0 1 0 0 0 0 1\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "robot.txt:2", "'abc' is not a number");

  WriteText(dir / "robot.txt", good + good + good);  // 3 robot poses, 4 camera poses
  CHECK_INPUT_ERROR(LoadDataset(manifest), "camera_poses", "4 camera poses", "3 robot poses");

  WriteText(dir / "robot.txt", "# only a comment\n\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "robot.txt", "no poses");
  fs::remove_all(dir);
}

TEST_CASE("ground truth must be rigid", "[dataset][errors]") {
  const fs::path dir = rwhe_test::TempDir("badtruth");
  SceneSpec spec;
  spec.num_views = 4;
  const std::string manifest = WritePoseOnlyDataset(
      dir.string(), MakeSyntheticProblem(spec),
      "ground_truth:\n  tool_from_cam: [[1,0,0,0],[0,2,0,0],[0,0,1,0],[0,0,0,1]]\n"
      "  base_from_target: [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "ground_truth.tool_from_cam", "not a rigid transform");
  fs::remove_all(dir);
}

TEST_CASE("image datasets: counts, missing and unreadable files, board fields",
          "[dataset][errors]") {
  const fs::path dir = rwhe_test::TempDir("badimages");
  std::string good;
  for (int i = 0; i < 4; ++i) good += rwhe_test::PoseLine(Rigid::Identity());

  WriteImageDataset(dir, 3, kBoard, good);  // 3 images, 4 poses
  CHECK_INPUT_ERROR(LoadDataset((dir / "dataset.yaml").string()), "'images'",
                    "3 images but 4 robot poses");

  const std::string manifest = WriteImageDataset(dir, 3, kBoard);
  fs::remove(dir / "im1.png");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "images[1]", "im1.png", "not found");

  WriteImageDataset(dir, 3, kBoard);
  WriteText(dir / "im2.png", "this is not a png");
  const Dataset d = LoadDataset(manifest);
  CHECK_INPUT_ERROR(PrepareProblem(d, PrepareOptions()), "im2.png", "cannot read the image");

  WriteImageDataset(dir, 3, "board: {type: hexagons, inner_corners: [9, 6], square_size: 0.03}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "board.type", "hexagons");
  WriteImageDataset(dir, 3, "board: {type: chessboard, inner_corners: [9], square_size: 0.03}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "board.inner_corners", "two numbers");
  WriteImageDataset(dir, 3, "board: {type: chessboard, inner_corners: [9, 6], square_size: -1}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "board.square_size");
  WriteImageDataset(dir, 3, "board: {type: chessboard, inner_corners: [9, 6]}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "board.square_size", "missing");
  fs::remove_all(dir);
}

TEST_CASE("undetectable boards and wrong image sizes give one clear error", "[dataset][errors]") {
  const fs::path dir = rwhe_test::TempDir("nodetect");
  const std::string manifest = WriteImageDataset(dir, 4, kBoard);
  const Dataset d = LoadDataset(manifest);
  CHECK_INPUT_ERROR(PrepareProblem(d, PrepareOptions()), "board was found in only 0 of 4 images",
                    "inner_corners");
  cv::imwrite((dir / "im3.png").string(), cv::Mat(70, 80, CV_8UC1, cv::Scalar(0)));
  CHECK_INPUT_ERROR(PrepareProblem(d, PrepareOptions()), "im3.png", "80x70", "image_size");
  fs::remove_all(dir);
}

TEST_CASE("degenerate robot motion is refused", "[dataset][errors]") {
  const fs::path dir = rwhe_test::TempDir("degenerate");
  // Pure translations: no rotation at all.
  Problem p;
  for (int i = 0; i < 5; ++i) {
    View v;
    v.base_from_tool = MakeRigid(Mat3::Identity(), Vec3(0.1 * i, 0.05 * i * i, 0));
    v.cam_from_target = MakeRigid(Mat3::Identity(), Vec3(0, 0.01 * i, 0.5));
    p.views.push_back(v);
  }
  Dataset d = LoadDataset(WritePoseOnlyDataset(dir.string(), p));
  PrepareOptions opt;
  opt.check_consistency = false;
  CHECK_INPUT_ERROR(PrepareProblem(d, opt), "robot.txt", "degenerate robot motion");
  // Rotations about one axis only.
  for (int i = 0; i < 5; ++i) {
    p.views[i].base_from_tool =
        MakeRigid(RotationFromAxisAngle(Vec3(0, 0, 0.3 * i)), Vec3(0.1 * i, 0, 0));
  }
  d = LoadDataset(WritePoseOnlyDataset(dir.string(), p));
  CHECK_INPUT_ERROR(PrepareProblem(d, opt), "degenerate robot motion", "non-parallel");
  fs::remove_all(dir);
}

TEST_CASE("manifest camera block: inline K and dist", "[dataset]") {
  const fs::path dir = rwhe_test::TempDir("mcam");
  const Dataset none = LoadDataset(rwhe_test::WritePlaceholderImageDataset(dir, ""));
  CHECK_FALSE(none.camera.has_value());

  const std::string m = rwhe_test::WritePlaceholderImageDataset(
      dir, std::string("camera:\n") + kK + "  dist: [-0.1, 0.02, 0.001, -0.002, 0.003]\n");
  const Dataset d = LoadDataset(m);
  REQUIRE(d.camera.has_value());
  const Camera& c = d.camera->camera;
  CHECK(c.fx() == 600);
  CHECK(c.fy() == 601);
  CHECK(c.cx() == 319.5);
  CHECK(c.cy() == 239.5);
  CHECK(c.width == 640);
  CHECK(c.height == 480);
  CHECK(c.dist == std::vector<double>{-0.1, 0.02, 0.001, -0.002, 0.003});
  CHECK(d.camera->format == "inline");
  CHECK(d.camera->source.find(m) != std::string::npos);

  const std::vector<std::pair<std::string, size_t>> dists{
      {"", 0},
      {"  dist: []\n", 0},
      {"  dist: [0.1, 0.2, 0, 0]\n", 4},
      {"  dist: [0.1, 0.2, 0, 0, 0.3]\n", 5},
      {"  dist: [0.1, 0.2, 0, 0, 0.3, 0.01, 0.02, 0.03]\n", 8}};
  for (const auto& [dist, n] : dists) {
    INFO(dist);
    const Dataset e = LoadDataset(
        rwhe_test::WritePlaceholderImageDataset(dir, std::string("camera:\n") + kK + dist));
    REQUIRE(e.camera.has_value());
    CHECK(e.camera->camera.dist.size() == n);
  }
}

TEST_CASE("manifest camera block: bad blocks name the field", "[dataset][errors]") {
  const fs::path dir = rwhe_test::TempDir("mcamerr");
  auto load = [&](const std::string& camera) {
    return LoadDataset(rwhe_test::WritePlaceholderImageDataset(dir, camera));
  };
  const std::string manifest = (dir / "dataset.yaml").string();
  const char* m = manifest.c_str();  // CHECK_INPUT_ERROR's parts share one type
  CHECK_INPUT_ERROR(load(std::string("camera:\n") + kK + "  dist: [0.1, 0.2, 0.3]\n"), m,
                    "field 'camera.dist'", "expected 0, 4, 5 or 8 numbers", "got 3");
  CHECK_INPUT_ERROR(load("camera:\n  K: [[600, 0, 320], [0, .nan, 240], [0, 0, 1]]\n"), m,
                    "field 'camera.K[1]'", "finite number");
  CHECK_INPUT_ERROR(load("camera:\n  K: [[600, 0, 320], [0, nan, 240], [0, 0, 1]]\n"), m,
                    "field 'camera.K[1]'", "finite number");
  CHECK_INPUT_ERROR(load(std::string("camera:\n") + kK + "  dist: [0.1, inf, 0, 0]\n"),
                    "field 'camera.dist[1]'", "finite number");
  CHECK_INPUT_ERROR(load(std::string("camera:\n") + kK + "  file: camera.yaml\n"), m,
                    "field 'camera'", "either 'K' (with 'dist') or 'file', not both");
  CHECK_INPUT_ERROR(load("camera:\n  K: [[600, 0, 320], [0, 600, 240]]\n"), "field 'camera.K'",
                    "3 rows of 3 numbers");
  CHECK_INPUT_ERROR(load("camera:\n  K: [[600, 0, 320], [0, 600, 240], [0, 0]]\n"),
                    "field 'camera.K[2]'", "expected 3 numbers");
  CHECK_INPUT_ERROR(load("camera:\n  K: [[600, 0, 320], [0, 600, 240], [0.1, 0, 1]]\n"),
                    "field 'camera.K'", "[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]");
  CHECK_INPUT_ERROR(load("camera:\n  K: [[-600, 0, 320], [0, 600, 240], [0, 0, 1]]\n"),
                    "field 'camera.K'", "focal lengths must be positive");
  CHECK_INPUT_ERROR(load("camera:\n  dist: [0, 0, 0, 0]\n"), "field 'camera'",
                    "expected 'K' (with 'dist') or 'file'");
  CHECK_INPUT_ERROR(load(std::string("camera:\n") + kK + "  fx: 600\n"), "unknown key 'camera.fx'",
                    "'K', 'dist', 'file'");
  CHECK_INPUT_ERROR(load("camera:\n  file: camera.yaml\n  dist: [0, 0, 0, 0]\n"),
                    "field 'camera.dist'", "comes from the camera file");
  CHECK_INPUT_ERROR(load("camera: [600, 600, 320, 240]\n"), "field 'camera'", "expected a mapping");

  // Pose-only datasets have no use for intrinsics: refused.
  WriteText(dir / "cam.txt", rwhe_test::PoseLine(Rigid::Identity()));
  WriteText(dir / "dataset.yaml",
            "robot_poses: {file: poses.txt, frame: base_from_tool, units: m}\n"
            "camera_poses: {file: cam.txt, frame: cam_from_target, units: m}\ncamera:\n" +
                std::string(kK));
  CHECK_INPUT_ERROR(LoadDataset(m), m, "field 'camera'", "camera poses, not images");
}

TEST_CASE("SetKnownCamera (--intrinsics) checks the size against image_size", "[dataset]") {
  const fs::path dir = rwhe_test::TempDir("setcam");
  Dataset d =
      LoadDataset(rwhe_test::WritePlaceholderImageDataset(dir, std::string("camera:\n") + kK));
  KnownCamera kc;
  kc.camera = Camera::Make(1280, 720, 1000, 1000, 640, 360, {0.1, -0.05, 0, 0, 0});
  kc.source = "calib/camera.yaml";
  kc.format = "opencv";
  CHECK_INPUT_ERROR(SetKnownCamera(&d, kc), "calib/camera.yaml",
                    "describes a 1280x720 camera but image_size is 640x480", "another resolution");
  CHECK(d.camera->camera.fx() == 600);  // the manifest's block is left as it was

  // A file without a size takes image_size, and is checked at it: this K of
  // 1280x720 images puts the principal point outside 640x480 ones.
  kc.camera.width = kc.camera.height = 0;
  CHECK_INPUT_ERROR(SetKnownCamera(&d, kc), "calib/camera.yaml",
                    "unusable camera for 640x480 images", "principal point", "(640.0, 360.0)",
                    "outside the 640x480 image");
  kc.camera.K(0, 2) = 320;
  kc.camera.K(1, 2) = 240;
  SetKnownCamera(&d, kc);
  REQUIRE(d.camera.has_value());
  CHECK(d.camera->camera.fx() == 1000);
  CHECK(d.camera->camera.width == 640);
  CHECK(d.camera->camera.height == 480);
  CHECK(d.camera->source == "calib/camera.yaml");
  CHECK_FALSE(d.camera->notes.empty());

  kc.camera = Camera::Make(640, 480, 1000, 1000, 320, 240, {0.1, 0.2, 0.3});
  CHECK_INPUT_ERROR(SetKnownCamera(&d, kc), "calib/camera.yaml", "distortion coefficients");

  Dataset pose_only;
  pose_only.manifest_path = "x/dataset.yaml";
  pose_only.base_from_tool.push_back(Rigid::Identity());
  pose_only.cam_from_target.push_back(Rigid::Identity());
  CHECK_INPUT_ERROR(SetKnownCamera(&pose_only, kc), "calib/camera.yaml", "camera poses");
}

TEST_CASE("WriteDataset writes the camera block and the pose format", "[dataset]") {
  const fs::path dir = rwhe_test::TempDir("writecam");
  DatasetWriteSpec w;
  w.name = "known";
  for (int i = 0; i < 3; ++i) {
    w.image_names.push_back("v" + std::to_string(i) + ".png");
    WriteText(dir / w.image_names.back(), "x");
    w.base_from_tool.push_back(
        MakeRigid(RotationFromAxisAngle(Vec3(0.1 * i, 0.2, -0.3 * i)), Vec3(0.1, i, 0.5)));
  }
  w.image_width = 640;
  w.image_height = 480;
  w.board = rwhe_test::TestBoard("chessboard");
  w.camera = Camera::Make(640, 480, 612.25, 611.5, 320.125, 241.75, {-0.2, 0.05, 0.001, 0, 0.01});
  w.pose_format = PoseFormat::kXyzRotvec;
  WriteDataset(dir.string(), w);
  const Dataset d = LoadDataset((dir / "dataset.yaml").string());
  CHECK(d.robot_pose_format == PoseFormat::kXyzRotvec);
  REQUIRE(d.NumViews() == 3);
  for (size_t i = 0; i < 3; ++i) {
    CHECK_THAT(d.base_from_tool[i], RigidNear(w.base_from_tool[i], 1e-12, 1e-12));
  }
  REQUIRE(d.camera.has_value());
  CHECK(d.camera->camera.K == w.camera->K);
  CHECK(d.camera->camera.dist == w.camera->dist);
  CHECK(d.camera->camera.width == 640);

  // Names and files that YAML reads otherwise unquoted ('#' starts a
  // comment, ': ' a mapping): written by yaml-cpp's emitter, quoted where
  // needed. Before, a hand-written writer gave "name: lab #2: UR5", read
  // back as a parse error or as "lab".
  w.name = "lab #2: UR5";
  w.source = "[bench] 'A' & \"B\"";
  w.image_names = {"v 0.png", "#1.png", "- 2.png"};
  for (const std::string& n : w.image_names) WriteText(dir / n, "x");
  w.ground_truth = GroundTruth{w.base_from_tool[1], w.base_from_tool[2].inverse()};
  WriteDataset(dir.string(), w);
  const Dataset q = LoadDataset((dir / "dataset.yaml").string());
  CHECK(q.name == "lab #2: UR5");
  REQUIRE(q.image_files.size() == 3);
  CHECK(fs::path(q.image_files[1]).filename() == "#1.png");
  CHECK(fs::path(q.image_files[2]).filename() == "- 2.png");
  REQUIRE(q.ground_truth.has_value());
  CHECK_THAT(q.ground_truth->tool_from_cam, RigidNear(w.base_from_tool[1], 1e-11, 1e-11));
  CHECK(rwhe_test::ReadFile((dir / "dataset.yaml").string())
            .find("# the i-th image pairs with the i-th line of the pose file") !=
        std::string::npos);
}

TEST_CASE("images by pattern: natural order, folders, no match", "[dataset]") {
  const fs::path dir = rwhe_test::TempDir("glob");
  fs::create_directories(dir / "imgs" / "im_3.png");  // a folder that matches: skipped
  for (const char* n : {"im_10.png", "im_2.png", "im_1.png", "im_02b.png", "other.jpg"}) {
    WriteText(dir / "imgs" / n, "x");
  }
  WriteText(dir / "imgs" / ".im_4.png", "x");  // hidden: skipped
  for (const char* n : {"10.png", "2.png", "1.png"}) WriteText(dir / n, "x");
  std::string poses;
  for (int i = 0; i < 4; ++i) poses += rwhe_test::PoseLine(Rigid::Identity());
  WriteText(dir / "poses4.txt", poses);
  WriteText(dir / "poses3.txt", poses.substr(poses.find('\n') + 1));
  auto manifest = [&](const std::string& images, const std::string& pose_file) {
    WriteText(dir / "dataset.yaml",
              "images: " + images +
                  "\nimage_size: [80, 60]\n"
                  "robot_poses: {file: " +
                  pose_file +
                  ", frame: base_from_tool, units: m}\n"
                  "board: {type: chessboard, inner_corners: [9, 6], square_size: 0.03}\n");
    return (dir / "dataset.yaml").string();
  };
  auto names = [](const Dataset& d) {
    std::vector<std::string> n;
    for (const std::string& f : d.image_files) n.push_back(fs::path(f).filename().string());
    return n;
  };
  const Dataset a = LoadDataset(manifest("\"imgs/im_*.png\"", "poses4.txt"));
  CHECK(names(a) == std::vector<std::string>{"im_1.png", "im_2.png", "im_02b.png", "im_10.png"});
  CHECK(fs::path(a.image_files[0]).parent_path().filename() == "imgs");
  const Dataset b = LoadDataset(manifest("\"*.png\"", "poses3.txt"));
  CHECK(names(b) == std::vector<std::string>{"1.png", "2.png", "10.png"});
  WriteText(dir / "poses2.txt",
            rwhe_test::PoseLine(Rigid::Identity()) + rwhe_test::PoseLine(Rigid::Identity()));
  const Dataset c = LoadDataset(manifest("'?.png'", "poses2.txt"));
  CHECK(names(c) == std::vector<std::string>{"1.png", "2.png"});

  CHECK_INPUT_ERROR(LoadDataset(manifest("\"imgs/*.bmp\"", "poses3.txt")), "dataset.yaml",
                    "field 'images'", "no image file matches the pattern 'imgs/*.bmp'");
  CHECK_INPUT_ERROR(LoadDataset(manifest("\"nowhere/*.png\"", "poses3.txt")), "field 'images'",
                    "'nowhere/*.png'");
  CHECK_INPUT_ERROR(LoadDataset(manifest("\"im*/*.png\"", "poses3.txt")), "field 'images'",
                    "wildcards are allowed in the file name only");
  CHECK_INPUT_ERROR(LoadDataset(manifest("\"*.png\"", "poses4.txt")), "field 'images'",
                    "3 images but 4 robot poses");
}
