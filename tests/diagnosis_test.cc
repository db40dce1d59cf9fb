// Motion diagnosis (rwhe/diagnosis.h) on the shipped sim_chessboard and
// sim_eye_to_hand: data read wrongly (frame, units, setup, quaternion order,
// pose-file angles) is named with the fix; on kuka_1 the wrong frame named
// and one robot pose off by 2 cm dropped by the few-views rules
// (consistency_test.cc has them on sim_chessboard).
// Detection runs once per dataset; the pure functions get in-memory problems
// and the pipeline runs end to end for a few cases only.
#include "rwhe/diagnosis.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <functional>

#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;

namespace {

using rwhe_test::CopyDataset;
using rwhe_test::FewViewsDropped;
using rwhe_test::PrepareError;
using rwhe_test::Shipped;

// A manifest's robot_poses block edits are on indented lines: edit the text.
std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

Problem Transformed(const Problem& p, bool invert_robot, double robot_scale) {
  Problem q = p;
  for (View& v : q.views) {
    if (invert_robot) v.base_from_tool = v.base_from_tool.inverse();
    v.base_from_tool.translation() *= robot_scale;
  }
  return q;
}

}  // namespace

TEST_CASE("diagnosis: robot poses given in the wrong frame name robot_poses.frame",
          "[consistency]") {
  const fs::path dir = rwhe_test::TempDir("diag_frame");
  const std::string manifest = CopyDataset("sim_chessboard", dir.string(), {});
  const std::string text =
      Replace(rwhe_test::ReadFile(manifest), "frame: base_from_tool", "frame: tool_from_base");
  std::ofstream(manifest) << text;
  const Dataset d = LoadDataset(manifest);
  // The loader inverted the poses: the problem PrepareProblem would see.
  const Problem p = Transformed(rwhe_test::UncheckedProblem(Shipped("sim_chessboard")), true, 1.0);
  const Diagnosis diag = DiagnoseMotions(d, p, ConsistencyOptions());
  INFO(diag.message);
  CHECK(diag.inconsistent);
  CHECK(diag.fix == "robot_frame");
  CHECK(diag.fixed_agree == Approx(1.0));
  CHECK_THAT(diag.message,
             Catch::Contains("set robot_poses.frame: base_from_tool in " + manifest) &&
                 Catch::Contains("setup: eye_to_hand"));
  // End to end: PrepareProblem refuses the data with the fix.
  CHECK_INPUT_ERROR(PrepareProblem(d, PrepareOptions()), "robot_poses.frame: base_from_tool");
  fs::remove_all(dir);
}

TEST_CASE("diagnosis: units: mm on metre data names robot_poses.units", "[consistency]") {
  const fs::path dir = rwhe_test::TempDir("diag_units");
  const std::string manifest = CopyDataset("sim_chessboard", dir.string(), {});
  const std::string text = Replace(rwhe_test::ReadFile(manifest), "units: m", "units: mm");
  std::ofstream(manifest) << text;
  const Dataset d = LoadDataset(manifest);
  const Problem p =
      Transformed(rwhe_test::UncheckedProblem(Shipped("sim_chessboard")), false, 1e-3);
  const Diagnosis diag = DiagnoseMotions(d, p, ConsistencyOptions());
  INFO(diag.message);
  CHECK(diag.inconsistent);
  CHECK(diag.fix == "robot_units");
  CHECK_THAT(diag.message, Catch::Contains("set robot_poses.units: m in " + manifest));
  // And with the frame wrong too.
  const Diagnosis both = DiagnoseMotions(d, Transformed(p, true, 1.0), ConsistencyOptions());
  INFO(both.message);
  CHECK(both.fix == "robot_frame+units");
  CHECK_THAT(both.message, Catch::Contains("robot_poses.frame: tool_from_base and "
                                           "robot_poses.units: m"));
  // The CLI exits 2 with the diagnosis.
  const rwhe_test::ToolRun r = rwhe_test::RunTool(
      RWHE_CALIBRATE, "--dataset " + manifest + " --methods opencv.park --quiet");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("robot_poses.units: m"));
  fs::remove_all(dir);
}

TEST_CASE("diagnosis: eye-to-hand data given as eye_in_hand name the setup", "[consistency]") {
  const fs::path dir = rwhe_test::TempDir("diag_setup");
  const std::string manifest =
      CopyDataset("sim_eye_to_hand", dir.string(), {{"setup", "eye_in_hand"}});
  std::string text = rwhe_test::ReadFile(manifest);
  text = Replace(Replace(text, "base_from_cam:", "tool_from_cam:"),
                 "tool_from_target:", "base_from_target:");
  std::ofstream(manifest) << text;
  const Dataset d = LoadDataset(manifest);
  REQUIRE(d.setup == Setup::kEyeInHand);
  // The shipped problem has A_i = tool_from_base_i; as eye_in_hand it would not.
  const Problem p = Transformed(rwhe_test::UncheckedProblem(Shipped("sim_eye_to_hand")), true, 1.0);
  const Diagnosis diag = DiagnoseMotions(d, p, ConsistencyOptions());
  INFO(diag.message);
  CHECK(diag.fix == "setup");
  CHECK_THAT(diag.message, Catch::Contains("set setup: eye_to_hand in " + manifest) &&
                               Catch::Contains("robot_poses.frame: tool_from_base"));
  // The eye-in-hand sim_chessboard given as eye_to_hand: the setup again.
  const fs::path dir2 = rwhe_test::TempDir("diag_setup2");
  const std::string manifest2 =
      CopyDataset("sim_chessboard", dir2.string(), {{"setup", "eye_to_hand"}});
  text = rwhe_test::ReadFile(manifest2);
  text = Replace(Replace(text, "tool_from_cam:", "base_from_cam:"),
                 "base_from_target:", "tool_from_target:");
  std::ofstream(manifest2) << text;
  const Dataset d2 = LoadDataset(manifest2);
  const Diagnosis diag2 = DiagnoseMotions(
      d2, Transformed(rwhe_test::UncheckedProblem(Shipped("sim_chessboard")), true, 1.0),
      ConsistencyOptions());
  INFO(diag2.message);
  CHECK(diag2.fix == "setup");
  CHECK_THAT(diag2.message, Catch::Contains("set setup: eye_in_hand"));
  fs::remove_all(dir);
  fs::remove_all(dir2);
}

TEST_CASE("diagnosis: misaligned poses are not explained by any usual mistake", "[consistency]") {
  const Dataset d = LoadDataset(Shipped("sim_chessboard"));
  Problem p = rwhe_test::UncheckedProblem(Shipped("sim_chessboard"));
  CHECK_FALSE(DiagnoseMotions(d, p, ConsistencyOptions()).inconsistent);
  // Images shifted by 5 against the poses.
  std::vector<Rigid> a;
  for (const View& v : p.views) a.push_back(v.base_from_tool);
  for (size_t i = 0; i < p.views.size(); ++i) p.views[i].base_from_tool = a[(i + 5) % a.size()];
  const Diagnosis diag = DiagnoseMotions(d, p, ConsistencyOptions());
  INFO(diag.message);
  CHECK(diag.inconsistent);
  CHECK(diag.fix.empty());
  CHECK_THAT(diag.message, Catch::Contains("none of the usual mistakes") &&
                               Catch::Contains("pairs with the i-th line"));
}

TEST_CASE("kuka_1: wrong frame diagnosed, a 2 cm pose error dropped, clean data kept",
          "[consistency][shared][kuka_1]") {
  if (!rwhe_test::RequireShared("kuka_1")) return;
  const std::string manifest = rwhe_test::SharedDataset("kuka_1");
  const Dataset d = LoadDataset(manifest);
  const Problem& clean = rwhe_test::UncheckedProblem(manifest);
  REQUIRE(clean.views.size() == 30);
  CHECK_FALSE(DiagnoseMotions(d, clean, ConsistencyOptions()).inconsistent);
  CHECK(FewViewsDropped(clean).empty());
  const Diagnosis diag = DiagnoseMotions(d, Transformed(clean, true, 1.0), ConsistencyOptions());
  INFO(diag.message);
  CHECK(diag.fix == "robot_frame");
  CHECK_THAT(diag.message, Catch::Contains("robot_poses.frame: tool_from_base"));
  rwhe_test::CheckShiftedViewDropped(clean, {0, 13, 29});
}

TEST_CASE("diagnosis: quaternions in the other order name robot_poses.format", "[consistency]") {
  const fs::path dir = rwhe_test::TempDir("diag_quat");
  const std::string manifest = CopyDataset("sim_chessboard", dir.string(), {});
  // The poses written as x y z qw qx qy qz, the manifest saying xyzw.
  const Dataset truth = LoadDataset(Shipped("sim_chessboard"));
  {
    std::ofstream f(dir / "RobotPosesVec.txt", std::ios::trunc);
    for (const Rigid& a : truth.base_from_tool) {
      for (double x : PoseToRow(a, PoseFormat::kXyzQuatWxyz)) f << rwhe_test::Num17(x) << " ";
      f << "\n";
    }
  }
  const std::string text =
      Replace(rwhe_test::ReadFile(manifest), "format: matrix4x4_rowmajor", "format: xyz_quat_xyzw");
  std::ofstream(manifest, std::ios::trunc) << text;
  const Dataset d = LoadDataset(manifest);
  REQUIRE(d.robot_pose_format == PoseFormat::kXyzQuatXyzw);
  // The same images as the shipped set, so its detections serve; the robot
  // poses are the misread ones.
  Problem p = rwhe_test::UncheckedProblem(Shipped("sim_chessboard"));
  for (View& v : p.views) v.base_from_tool = d.base_from_tool[v.dataset_index];
  const Diagnosis diag = DiagnoseMotions(d, p, ConsistencyOptions());
  INFO(diag.message);
  CHECK(diag.inconsistent);
  CHECK(diag.fix == "robot_quaternion_order");
  CHECK_THAT(diag.message, Catch::Contains("set robot_poses.format: xyz_quat_wxyz"));
  fs::remove_all(dir);
}

TEST_CASE("angles: rotation vectors in degrees, KUKA angles in radians or C B A name the fix",
          "[consistency][diagnosis][angles]") {
  SceneSpec spec;
  spec.num_views = 10;
  const Problem scene = MakeSyntheticProblem(spec);
  // The robot file written in `format` by `row`, declared as `declared`.
  const auto run = [&](PoseFormat declared, PoseFormat format,
                       const std::function<void(std::vector<double>*)>& row) {
    const fs::path dir = rwhe_test::TempDir("angles");
    const std::string manifest = rwhe_test::WritePoseOnlyDataset(dir.string(), scene);
    {
      std::ofstream f(dir / "robot.txt", std::ios::trunc);
      for (const View& v : scene.views) {
        std::vector<double> r = PoseToRow(v.base_from_tool, format);
        row(&r);
        for (double x : r) f << rwhe_test::Num17(x) << " ";
        f << "\n";
      }
    }
    std::string text = rwhe_test::ReadFile(manifest);
    const std::string from = "robot.txt, format: matrix4x4_rowmajor";
    text.replace(text.find(from), from.size(),
                 std::string("robot.txt, format: ") + PoseFormatName(declared));
    std::ofstream(manifest, std::ios::trunc) << text;
    const std::string e = PrepareError(LoadDataset(manifest));
    fs::remove_all(dir);
    return e;
  };
  const auto none = [](std::vector<double>*) {};
  const auto degrees = [](std::vector<double>* r) {
    for (int k = 3; k < 6; ++k) (*r)[k] = Deg((*r)[k]);
  };
  const auto radians = [](std::vector<double>* r) {
    for (int k = 3; k < 6; ++k) (*r)[k] = Rad((*r)[k]);
  };
  const auto cba = [](std::vector<double>* r) { std::swap((*r)[3], (*r)[5]); };
  std::string e = run(PoseFormat::kXyzRotvec, PoseFormat::kXyzRotvec, degrees);
  CHECK_THAT(e, Catch::Contains("rotation vectors look like degrees") &&
                    Catch::Contains("robot_poses.format xyz_rotvec takes radians"));
  e = run(PoseFormat::kXyzAbcKuka, PoseFormat::kXyzAbcKuka, radians);
  CHECK_THAT(e, Catch::Contains("A B C look like radians") &&
                    Catch::Contains("robot_poses.format xyz_abc_kuka takes degrees"));
  e = run(PoseFormat::kXyzAbcKuka, PoseFormat::kXyzAbcKuka, cba);
  CHECK_THAT(e, Catch::Contains("look like C B A") && Catch::Contains("swap the 4th and 6th"));
  e = run(PoseFormat::kXyzRotvec, PoseFormat::kXyzAbcKuka, none);
  CHECK_THAT(e, Catch::Contains("set robot_poses.format: xyz_abc_kuka"));
  e = run(PoseFormat::kXyzAbcKuka, PoseFormat::kXyzRotvec, none);
  CHECK_THAT(e, Catch::Contains("set robot_poses.format: xyz_rotvec"));
  // As written: no error.
  CHECK(run(PoseFormat::kXyzAbcKuka, PoseFormat::kXyzAbcKuka, none).empty());
}
