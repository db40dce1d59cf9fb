// Known intrinsics: the manifest's `camera:` block (inline K and dist), the
// checks on it, SetKnownCamera (calibrate --intrinsics) and WriteDataset's
// camera block.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "rwhe/camera_file.h"
#include "rwhe/dataset.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;

namespace {

void WriteText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

const char* kK = "  K: [[600, 0, 319.5], [0, 601, 239.5], [0, 0, 1]]\n";

}  // namespace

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
    CHECK((d.base_from_tool[i].matrix() - w.base_from_tool[i].matrix()).norm() < 1e-12);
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
  CHECK((q.ground_truth->tool_from_cam.matrix() - w.base_from_tool[1].matrix()).norm() < 1e-11);
  CHECK(rwhe_test::ReadFile((dir / "dataset.yaml").string())
            .find("# the i-th image pairs with the i-th line of the pose file") !=
        std::string::npos);
}
