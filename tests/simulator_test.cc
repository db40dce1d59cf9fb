// The dataset generator (rwhe/sim/simulator.h and the make_dataset
// tool): poses that close the loop of either setup exactly, option checks,
// datasets that load back with their ground truth and calibrate to it, and
// byte-for-byte reproducibility from the seed.
#include "rwhe/sim/simulator.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "rwhe/pipeline.h"
#include "rwhe/sim/generated_files.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;

namespace {

// A small, quick camera (VGA) for generated datasets.
GeneratorOptions SmallOptions() {
  GeneratorOptions o;
  o.camera = Camera::Make(640, 480, 560, 560, 321.5, 238.2, {-0.12, 0.04, 0.0008, -0.0004, 0});
  return o;
}

// Every file of a folder, by name.
std::map<std::string, std::string> Files(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    files[e.path().filename().string()] = rwhe_test::ReadFile(e.path().string());
  }
  return files;
}

double LoopError(const Rigid& a, const Rigid& b) { return (a.matrix() - b.matrix()).norm(); }

}  // namespace

TEST_CASE("sampled robot poses close the loop of either setup exactly", "[simulator]") {
  for (const Setup setup : {Setup::kEyeInHand, Setup::kEyeToHand}) {
    for (const BoardSpec& board : {GeneratorOptions().board, rwhe_test::TestBoard("charuco"),
                                   rwhe_test::TestBoard("apriltag")}) {
      GeneratorOptions o = SmallOptions();
      o.board = board;
      o.setup = setup;
      o.SetDefaultTruth();
      INFO(SetupName(setup) << " " << BoardTypeName(board.type));
      const std::vector<PoseSample> poses = SamplePoses(o, 40);
      REQUIRE(poses.size() == 40u);
      double worst = 0.0;
      for (const PoseSample& p : poses) {
        if (setup == Setup::kEyeInHand) {
          // A_i X B_i = Z: base_from_tool * tool_from_cam * cam_from_target = base_from_target.
          worst = std::max(worst, LoopError(p.base_from_tool * o.x * p.cam_from_target, o.z));
        } else {
          // inv(A_i) X' B_i = Z':
          // tool_from_base * base_from_cam * cam_from_target = tool_from_target.
          worst =
              std::max(worst, LoopError(p.base_from_tool.inverse() * o.x * p.cam_from_target, o.z));
        }
        // The camera sees the board from its front (target z points away).
        CHECK(p.cam_from_target.translation().z() > 0.2);
      }
      CAPTURE(worst);
      CHECK(worst < 1e-12);
    }
  }
  // The setups' defaults differ, and eye-to-hand has the camera off the robot.
  GeneratorOptions e2h;
  e2h.setup = Setup::kEyeToHand;
  e2h.SetDefaultTruth();
  CHECK(LoopError(e2h.x, DefaultBaseFromCam()) == 0.0);
  CHECK(LoopError(e2h.z, DefaultToolFromTarget()) == 0.0);
  CHECK(e2h.x.translation().norm() > 1.0);
  // The first poses do not depend on how many are asked for.
  const std::vector<PoseSample> few = SamplePoses(SmallOptions(), 5);
  const std::vector<PoseSample> many = SamplePoses(SmallOptions(), 50);
  for (size_t i = 0; i < few.size(); ++i) {
    CHECK(few[i].cam_from_target.matrix() == many[i].cam_from_target.matrix());
  }
}

TEST_CASE("generator options name what is wrong", "[simulator]") {
  auto why = [](const GeneratorOptions& o) { return o.Check(); };
  GeneratorOptions o = SmallOptions();
  CHECK(why(o).empty());
  o.occlusion = 0.3;
  CHECK_THAT(why(o), Catch::Contains("--occlusion needs a coded board"));
  o.board = rwhe_test::TestBoard("charuco");
  CHECK(why(o).empty());
  o.occlusion = 1.5;
  CHECK_THAT(why(o), Catch::Contains("--occlusion"));
  o.occlusion = 0;
  o.board.rows = 6;
  CHECK_THAT(why(o), Catch::Contains("an even number of rows is refused"));
  o.board = rwhe_test::TestBoard("charuco");
  o.board.marker_size = 0.05;
  CHECK_THAT(why(o), Catch::Contains("--marker"));
  o.board = rwhe_test::TestBoard("charuco");
  o.board.dictionary = "DICT_4X4_50";
  o.board.cols = 11;
  o.board.rows = 11;  // 60 markers
  CHECK_THAT(why(o), Catch::Contains("holds 50 markers"));
  o.board = rwhe_test::TestBoard("apriltag");
  CHECK(why(o).empty());
  o.board.tag_spacing = 0.01;  // 1.6 bits: the tags' white rims would overlap
  CHECK_THAT(why(o), Catch::Contains("--tag-spacing must be at least 0.0125"));
  o.board = rwhe_test::TestBoard("apriltag");
  o.board.family = "tag99h1";
  CHECK_THAT(why(o), Catch::Contains("--family"));
  o.board = rwhe_test::TestBoard("apriltag");
  o.board.first_id = 580;
  CHECK_THAT(why(o), Catch::Contains("587 tags of tag36h11"));
  o.board = GeneratorOptions().board;
  o.board.rows = o.board.cols;
  CHECK_THAT(why(o), Catch::Contains("must differ"));
  GeneratorOptions lens = SmallOptions();
  lens.camera.dist = {-0.9, 0, 0, 0, 0};
  CHECK_THAT(why(lens), Catch::Contains("camera:"));
  CHECK_THROWS_AS(GenerateDataset(lens, nullptr), std::invalid_argument);
}

TEST_CASE("an eye-to-hand dataset loads with its setup and truth, and calibrates to it",
          "[simulator][eye_to_hand]") {
  const fs::path dir = rwhe_test::TempDir("sim_e2h");
  GeneratorOptions o = SmallOptions();
  o.views = 6;
  o.seed = 4;
  o.setup = Setup::kEyeToHand;
  o.SetDefaultTruth();
  std::ostringstream log;
  const GeneratedDataset g = GenerateDataset(o, &log);
  INFO(log.str());
  REQUIRE(g.ok());
  REQUIRE(g.views.size() == 6u);
  WriteGeneratedDataset(dir.string(), "e2h", o, g, "make_dataset --setup eye_to_hand");
  const std::string text = rwhe_test::ReadFile((dir / "dataset.yaml").string());
  CHECK_THAT(text, Catch::StartsWith("# Generated by rwhe tools/make_dataset"));
  CHECK_THAT(text, Catch::Contains("#   make_dataset --setup eye_to_hand\n"));
  CHECK_THAT(text, Catch::Contains("setup: eye_to_hand"));
  CHECK_THAT(text,
             Catch::Contains("  base_from_cam:\n") && Catch::Contains("  tool_from_target:\n"));

  const Dataset d = LoadDataset((dir / "dataset.yaml").string());
  CHECK(d.setup == Setup::kEyeToHand);
  REQUIRE(d.ground_truth);
  CHECK(LoopError(d.ground_truth->tool_from_cam, DefaultBaseFromCam()) < 1e-9);        // X
  CHECK(LoopError(d.ground_truth->base_from_target, DefaultToolFromTarget()) < 1e-9);  // Z
  REQUIRE(d.NumViews() == 6u);
  for (size_t i = 0; i < d.NumViews(); ++i) {
    // The pose file holds the robot's own base_from_tool.
    CHECK(LoopError(d.base_from_tool[i], g.views[i].base_from_tool) < 1e-9);
    CHECK(LoopError(d.base_from_tool[i].inverse() * o.x * g.views[i].cam_from_target, o.z) < 1e-8);
  }

  // Through the calibration pipeline (detection, intrinsics, PnP): the
  // solver-form loop holds to PnP accuracy and a closed-form method finds X.
  const PreparedData prep = PrepareProblem(d, PrepareOptions());
  REQUIRE(prep.problem.views.size() == 6u);
  for (const View& v : prep.problem.views) {
    const Rigid loop = v.base_from_tool * o.x * v.cam_from_target;
    CHECK((loop.translation() - o.z.translation()).norm() < 2e-3);
    CHECK(GeodesicAngle(loop.linear(), o.z.linear()) < Rad(0.2));
  }
  const MethodResult r = RunMethod("opencv.shah", prep.problem, d.ground_truth);
  INFO(r.message);
  REQUIRE(r.status == rwhe::MethodStatus::kOk);
  CHECK(r.OwnMetrics().e_aR_deg < 0.1);
  CHECK(r.OwnMetrics().e_at_mm < 1.0);
  fs::remove_all(dir);
}

TEST_CASE("the same options write the same bytes, and occluded views keep consistent corners",
          "[simulator]") {
  const fs::path dir = rwhe_test::TempDir("sim_repro");
  GeneratorOptions o = SmallOptions();
  o.board = rwhe_test::TestBoard("charuco");
  o.views = 3;
  o.seed = 11;
  o.occlusion = 0.67;  // views 1 and 2: floor((i + 1) f) > floor(i f) for i = 1, 2
  const GeneratedDataset a = GenerateDataset(o, nullptr);
  const GeneratedDataset b = GenerateDataset(o, nullptr);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  WriteGeneratedDataset((dir / "a").string(), "x", o, a, "cmd");
  WriteGeneratedDataset((dir / "b").string(), "x", o, b, "cmd");
  const auto files_a = Files(dir / "a"), files_b = Files(dir / "b");
  CHECK(files_a.size() == 5u);  // dataset.yaml, RobotPosesVec.txt, 3 images
  CHECK(files_a == files_b);
  for (const auto& [name, bytes] : files_a) CHECK(IsGeneratedFile(name));
  CHECK_FALSE(IsGeneratedFile("notes.txt"));

  // Occluded views: the first of three is clear, the others carry a card;
  // the check let through only corners at their projections, fewer of them.
  REQUIRE(a.views.size() == 3u);
  CHECK(a.views[0].occluder.empty());
  CHECK(a.views[0].corners_detected == o.board.NumCorners());
  for (size_t i : {1u, 2u}) {
    CHECK(a.views[i].occluder.size() == 4u);
    CHECK(a.views[i].corners_detected >= 4);
    CHECK(a.views[i].corners_detected < o.board.NumCorners());
  }
  for (const GeneratedView& v : a.views) CHECK(v.detection_error < o.check_tolerance_px);
  CHECK_THAT(files_a.at("dataset.yaml"), Catch::Contains("occluded_views:\n    im_02.png: [["));

  // Another seed: other poses and pixels.
  GeneratorOptions other = o;
  other.seed = 12;
  const GeneratedDataset c = GenerateDataset(other, nullptr);
  REQUIRE(c.ok());
  CHECK(cv::countNonZero(c.views[0].image != a.views[0].image) > 0);
  CHECK(LoopError(c.views[0].base_from_tool, a.views[0].base_from_tool) > 1e-3);
  fs::remove_all(dir);
}

TEST_CASE("make_dataset's requests: board and camera defaults, the output folder, the command",
          "[simulator]") {
  BoardRequest board;
  CHECK(board.Make().Describe() == "chessboard 9 x 6 inner corners, 30 mm squares");
  board.type = BoardType::kCharuco;
  board.square = 0.05;
  CHECK(board.Make().Describe() == "ChArUco 7 x 5 squares of 50 mm, 37.5 mm DICT_5X5_100 markers");
  board.type = BoardType::kAprilTag;
  CHECK(board.Make().tag_spacing == 0.3 * 0.05);
  board.family = "tagStandard41h12";  // 4 outer bits of 5: 40 mm for 50 mm tags
  CHECK(board.Make().tag_spacing == Approx(0.04 + 0.005));
  CHECK(board.Make().Check().empty());

  CameraRequest camera;
  CHECK(camera.Check().empty());
  const Camera cam = camera.Make();
  CHECK(cam.K(0, 0) == 900);
  CHECK(cam.K(1, 1) == 900);
  CHECK(cam.K(0, 2) == 512);
  CHECK(cam.K(1, 2) == 384);
  camera.dist = {0.1, 0, 0, 0};
  CHECK(camera.Make().dist == std::vector<double>{0.1, 0, 0, 0, 0});
  camera.fx = 0;
  CHECK_THAT(camera.Check(), Catch::Contains("--fx"));

  const fs::path dir = rwhe_test::TempDir("sim_requests");
  DatasetFileOptions files;
  files.camera_file = "camera.yaml";
  const std::string out = (dir / "out").string();
  CHECK(CheckOutputFolder(out, files, false).empty());  // does not exist
  fs::create_directories(dir / "out");
  CHECK(CheckOutputFolder(out, files, false).empty());  // empty
  for (const char* f : {"dataset.yaml", "im_01.png", "camera.yaml"}) {
    std::ofstream(dir / "out" / f) << "x";
  }
  CHECK_THAT(CheckOutputFolder(out, files, false), Catch::Contains("pass --force"));
  CHECK(CheckOutputFolder(out, files, true).empty());
  std::ofstream(dir / "out" / "notes.txt") << "x";
  CHECK_THAT(CheckOutputFolder(out, files, true), Catch::Contains("(e.g. notes.txt)"));
  RemoveGeneratedFiles(out, files);
  CHECK(Files(dir / "out").size() == 1u);  // notes.txt stays
  CHECK_THAT(CheckOutputFolder((dir / "out" / "notes.txt").string(), files, true),
             Catch::Contains("is not a folder"));
  CHECK(DatasetNameOfFolder(out) == "out");
  CHECK(DatasetNameOfFolder(out + "/") == "out");
  fs::remove_all(dir);

  CHECK(CommandText({"make_dataset", "--out", "a b", "--name", "it's", "--views", "3"}) ==
        "make_dataset --out 'a b' --name 'it's' --views 3");
}

TEST_CASE("make_dataset: a camera file name that YAML must quote reads back", "[simulator][cli]") {
  // The manifest's camera: block is written by yaml-cpp's emitter: "cam #1:
  // a.yaml" unquoted would read as "cam" (a comment after it) or not at all.
  const std::string tool = std::string(RWHE_BINARY_DIR) + "/bin/make_dataset";
  const fs::path dir = rwhe_test::TempDir("sim_cli_quote");
  const rwhe_test::ToolRun r = rwhe_test::RunTool(
      tool, "--out " + (dir / "d").string() +
                " --views 3 --width 320 --height 240 --fx 300 --camera-file 'cam #1: a.yaml'");
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(rwhe_test::ReadFile((dir / "d" / "dataset.yaml").string()),
             Catch::Contains("file: \"cam #1: a.yaml\""));
  const Dataset d = LoadDataset((dir / "d" / "dataset.yaml").string());
  REQUIRE(d.camera);
  CHECK_THAT(d.camera->source, Catch::Contains("cam #1: a.yaml"));
  CHECK(d.camera->camera.fx() == 300.0);
  fs::remove_all(dir);
}

TEST_CASE("make_dataset: same command, same bytes, and bad options exit 2 with one line",
          "[simulator][cli]") {
  const std::string tool = std::string(RWHE_BINARY_DIR) + "/bin/make_dataset";
  if (!fs::exists(tool)) FAIL("build the make_dataset target first: " + tool);
  const fs::path dir = rwhe_test::TempDir("sim_cli");
  const std::string args =
      " --board apriltag --cols 3 --rows 2 --tag-size 0.06 --width 480 --height 360 --fx 420"
      " --views 3 --seed 5 --occlusion 0.5 --setup eye_to_hand";
  for (const char* sub : {"a", "b"}) {
    const rwhe_test::ToolRun r = rwhe_test::RunTool(tool, "--out " + (dir / sub).string() + args);
    INFO(r.err);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.out, Catch::Contains("wrote 3 views"));
  }
  auto files_a = Files(dir / "a"), files_b = Files(dir / "b");
  // Only the command in the header names the folder.
  const std::string yaml_a = files_a["dataset.yaml"], yaml_b = files_b["dataset.yaml"];
  files_a.erase("dataset.yaml");
  files_b.erase("dataset.yaml");
  CHECK(files_a.size() == 4u);
  CHECK(files_a == files_b);
  CHECK(yaml_a.substr(yaml_a.find("\nsetup:")) == yaml_b.substr(yaml_b.find("\nsetup:")));
  CHECK_THAT(yaml_a, Catch::Contains("--out " + (dir / "a").string() + args));
  const Dataset d = LoadDataset((dir / "a" / "dataset.yaml").string());
  CHECK(d.setup == Setup::kEyeToHand);
  REQUIRE(d.board);
  CHECK(d.board->Describe() ==
        "AprilTag tag36h11 grid of 3 x 2 tags of 60 mm (gap 18 mm), ids 0..5");

  // An existing dataset is kept unless --force.
  rwhe_test::ToolRun r = rwhe_test::RunTool(tool, "--out " + (dir / "a").string() + args);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("--force"));
  for (const std::string& bad :
       {std::string("--board hexagons"), std::string("--board charuco --rows 4"),
        std::string("--board chessboard --occlusion 0.2"), std::string("--setup upside_down"),
        std::string("--views 0"), std::string("--robot-noise loud"), std::string("--bogus")}) {
    INFO(bad);
    r = rwhe_test::RunTool(tool, "--out " + (dir / "c").string() + " " + bad);
    CHECK(r.code == 2);
    CHECK(rwhe_test::CountLines(r.err) == 1);
    CHECK_FALSE(fs::exists(dir / "c" / "dataset.yaml"));
  }
  fs::remove_all(dir);
}

TEST_CASE("given robot poses render the sampler's views again, in either setup", "[simulator]") {
  for (const Setup setup : {Setup::kEyeInHand, Setup::kEyeToHand}) {
    INFO(SetupName(setup));
    GeneratorOptions o = SmallOptions();
    o.setup = setup;
    o.SetDefaultTruth();
    o.views = 4;
    o.render.noise_sigma = 0;  // the noise seed follows the candidate's index
    const GeneratedDataset sampled = GenerateDataset(o, nullptr);
    REQUIRE(sampled.ok());
    GeneratorOptions given = o;
    given.views = 1;  // not used with robot poses
    for (const GeneratedView& v : sampled.views) given.robot_poses.push_back(v.base_from_tool);
    const GeneratedDataset again = GenerateDataset(given, nullptr);
    INFO(again.error);
    REQUIRE(again.ok());
    REQUIRE(again.views.size() == sampled.views.size());
    for (size_t i = 0; i < again.views.size(); ++i) {
      CHECK(LoopError(again.views[i].cam_from_target, sampled.views[i].cam_from_target) < 1e-12);
      CHECK(again.views[i].base_from_tool.matrix() == sampled.views[i].base_from_tool.matrix());
      CHECK(CamFromTarget(setup, o.x, o.z, sampled.views[i].base_from_tool)
                .isApprox(sampled.views[i].cam_from_target, 1e-12));
      // The same pixels: the same camera pose, board and rendering.
      CHECK(cv::norm(again.views[i].image, sampled.views[i].image, cv::NORM_INF) <= 1);
      CHECK(again.views[i].image_name == sampled.views[i].image_name);
    }
  }
}

TEST_CASE("robot noise: the pose file holds N * the true pose, the images and truth stay",
          "[simulator]") {
  GeneratorOptions o = SmallOptions();
  o.SetDefaultTruth();
  o.views = 3;
  const GeneratedDataset exact = GenerateDataset(o, nullptr);
  o.robot_noise = RobotPoseNoise::Study();
  const GeneratedDataset noisy = GenerateDataset(o, nullptr);
  const GeneratedDataset again = GenerateDataset(o, nullptr);
  REQUIRE(exact.ok());
  REQUIRE(noisy.ok());
  REQUIRE(noisy.views.size() == exact.views.size());
  const fs::path dir = rwhe_test::TempDir("sim_robot_noise");
  WriteGeneratedDataset(dir.string(), "noisy", o, noisy, "make_dataset --robot-noise study");
  const Dataset d = LoadDataset((dir / "dataset.yaml").string());
  REQUIRE(d.base_from_tool.size() == 3u);
  for (size_t i = 0; i < noisy.views.size(); ++i) {
    INFO("view " << i + 1);
    const GeneratedView& v = noisy.views[i];
    CHECK(v.base_from_tool.matrix() == exact.views[i].base_from_tool.matrix());
    CHECK(exact.views[i].reported_base_from_tool.matrix() ==
          exact.views[i].base_from_tool.matrix());
    CHECK(cv::norm(v.image, exact.views[i].image, cv::NORM_INF) == 0);
    // N = reported * inv(true): the study's size (sigmas 0.011-0.018 deg,
    // 0.17-0.22 mm), the same draw for the same options.
    const Rigid n = v.reported_base_from_tool * v.base_from_tool.inverse();
    const double angle = Deg(Eigen::AngleAxisd(n.rotation()).angle());
    CHECK(angle > 1e-4);
    CHECK(angle < 0.12);
    CHECK(n.translation().norm() > 1e-6);
    CHECK(n.translation().norm() < 1.5e-3);
    CHECK(again.views[i].reported_base_from_tool.matrix() == v.reported_base_from_tool.matrix());
    // The file holds the reported pose.
    CHECK(LoopError(d.base_from_tool[i], v.reported_base_from_tool) < 1e-12);
  }
  REQUIRE(d.ground_truth);
  CHECK(LoopError(d.ground_truth->tool_from_cam, o.x) < 1e-12);
  CHECK_THAT(rwhe_test::ReadFile((dir / "dataset.yaml").string()),
             Catch::Contains("robot_noise:   # the pose file's poses are N * the true ones") &&
                 Catch::Contains("trans_sigma_mm: [0.22, 0.18, 0.17]"));
  o.robot_noise.rot_sigma_deg.x() = std::nan("");
  CHECK_THAT(o.Check(), Catch::StartsWith("robot noise: "));
  fs::remove_all(dir);
}

TEST_CASE("a given robot pose that does not show the board is named", "[simulator]") {
  GeneratorOptions o = SmallOptions();
  o.SetDefaultTruth();
  o.views = 2;
  const GeneratedDataset sampled = GenerateDataset(o, nullptr);
  REQUIRE(sampled.ok());
  GeneratorOptions given = o;
  given.robot_poses = {sampled.views[0].base_from_tool, sampled.views[1].base_from_tool};
  // The second pose 0.5 m sideways along the tool's x axis: the board leaves the image.
  given.robot_poses[1].translation() += given.robot_poses[1].linear().col(0) * 0.5;
  const GeneratedDataset d = GenerateDataset(given, nullptr);
  CHECK_FALSE(d.ok());
  CHECK_THAT(d.error, Catch::StartsWith("robot pose 2 of 2: the camera does not see the whole "
                                        "board at least 20 px inside the image"));
  given.robot_poses[1].linear() *= 2.0;
  CHECK_THAT(given.Check(), Catch::Contains("pose 2 is not a finite rigid transform"));
}

TEST_CASE("make_dataset --robot-poses renders a pose file, and names a bad one",
          "[simulator][cli]") {
  const std::string tool = std::string(RWHE_BINARY_DIR) + "/bin/make_dataset";
  if (!fs::exists(tool)) FAIL("build the make_dataset target first: " + tool);
  const fs::path dir = rwhe_test::TempDir("sim_robot_poses");
  const std::string scene =
      " --width 480 --height 360 --fx 420 --seed 3 --pose-format xyz_quat_xyzw";
  rwhe_test::ToolRun r =
      rwhe_test::RunTool(tool, "--out " + (dir / "a").string() + scene + " --views 3");
  INFO(r.err);
  REQUIRE(r.code == 0);
  const std::string poses = (dir / "a" / "RobotPosesVec.txt").string();
  r = rwhe_test::RunTool(tool, "--out " + (dir / "b").string() + scene + " --robot-poses " + poses);
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("wrote 3 views"));
  const Dataset a = LoadDataset((dir / "a" / "dataset.yaml").string());
  const Dataset b = LoadDataset((dir / "b" / "dataset.yaml").string());
  REQUIRE(b.base_from_tool.size() == 3u);
  REQUIRE(b.ground_truth);
  for (size_t i = 0; i < 3; ++i) {
    CHECK(LoopError(b.base_from_tool[i], a.base_from_tool[i]) < 1e-12);
  }
  CHECK(LoopError(b.ground_truth->tool_from_cam, a.ground_truth->tool_from_cam) == 0.0);
  CHECK(LoopError(b.ground_truth->base_from_target, a.ground_truth->base_from_target) == 0.0);
  CHECK_THAT(rwhe_test::ReadFile((dir / "b" / "dataset.yaml").string()),
             Catch::Contains("--robot-poses " + poses));

  // Bad input: one line each, exit 2, nothing written.
  {
    std::ofstream(dir / "short.txt") << "0.1 0.2 0.3 0 0 0\n";  // 6 numbers, xyz_quat_xyzw has 7
  }
  for (const std::string& bad :
       {" --robot-poses " + (dir / "missing.txt").string(),
        " --robot-poses " + (dir / "short.txt").string(), " --robot-poses " + poses + " --views 3",
        " --robot-poses " + poses + " --robot-pose-units mm"}) {
    INFO(bad);
    r = rwhe_test::RunTool(tool, "--out " + (dir / "c").string() + scene + bad);
    INFO(r.err);
    CHECK(r.code == 2);
    CHECK(rwhe_test::CountLines(r.err) == 1);
    CHECK_FALSE(fs::exists(dir / "c" / "dataset.yaml"));
  }
  // In mm, the poses are a thousandth as far: the camera is inside the board.
  r = rwhe_test::RunTool(tool, "--out " + (dir / "c").string() + scene + " --robot-poses " + poses +
                                   " --robot-pose-units mm");
  CHECK_THAT(r.err, Catch::Contains("--robot-poses " + poses +
                                    ": robot pose 1 of 3: the camera "
                                    "does not see the whole board"));
  fs::remove_all(dir);
}
