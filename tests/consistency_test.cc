// Motion-consistency check: a flipped detection or swapped robot poses break
// angle(A_ij) == angle(B_ij); the pipeline names such views, fixes flips and
// drops the rest together with their poses.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <set>

#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;

namespace {

// The board frame turned 180 degrees about its normal through the centre of
// the corner grid: what reversing the corner order does to cam_from_target.
Rigid FlipOfBoard(const BoardSpec& b) {
  const Vec3 centre(0.5 * (b.cols - 1) * b.square_size, 0.5 * (b.rows - 1) * b.square_size, 0);
  const Mat3 rz = RotationFromAxisAngle(Vec3(0, 0, kPi));
  return MakeRigid(rz, centre - rz * centre);  // target_from_flipped_target
}

}  // namespace

TEST_CASE("consistency check passes a clean problem", "[core][consistency]") {
  SceneSpec spec;
  spec.num_views = 15;
  const Problem p = MakeSyntheticProblem(spec);
  CHECK(CheckMotionConsistency(p, 0.5).bad_views.empty());
}

TEST_CASE("consistency check catches a flipped view", "[core][consistency]") {
  SceneSpec spec;
  spec.num_views = 15;
  Problem p = MakeSyntheticProblem(spec);
  p.views[6].cam_from_target = p.views[6].cam_from_target * FlipOfBoard(spec.board);
  const ConsistencyReport r = CheckMotionConsistency(p, 0.5);
  REQUIRE(r.bad_views.size() == 1);
  CHECK(r.bad_views[0] == 6);
}

TEST_CASE("consistency check catches swapped robot poses", "[core][consistency]") {
  SceneSpec spec;
  spec.num_views = 15;
  Problem p = MakeSyntheticProblem(spec);
  std::swap(p.views[3].base_from_tool, p.views[10].base_from_tool);
  const ConsistencyReport r = CheckMotionConsistency(p, 0.5);
  REQUIRE(r.bad_views.size() == 2);
  CHECK(r.bad_views[0] == 3);
  CHECK(r.bad_views[1] == 10);
}

TEST_CASE(
    "pipeline refuses swapped views by name, or accepted drops them and keeps the rest aligned",
    "[core][consistency]") {
  const fs::path dir = rwhe_test::TempDir("swapped");
  SceneSpec spec;
  spec.num_views = 12;
  Problem p = MakeSyntheticProblem(spec);
  std::swap(p.views[2].base_from_tool, p.views[8].base_from_tool);
  const Dataset d = LoadDataset(rwhe_test::WritePoseOnlyDataset(dir.string(), p));
  // A swap is a mistake in the lists: refused, naming both views.
  CHECK_INPUT_ERROR(PrepareProblem(d, PrepareOptions()), "pose 3 and pose 9 look swapped",
                    "the 3rd and 9th poses of");
  // Accepted, the two views are dropped and the rest kept.
  PrepareOptions accept;
  accept.accept_inconsistent = true;
  const PreparedData prep = PrepareProblem(d, accept);
  REQUIRE(prep.dropped.size() == 2);
  std::set<std::string> names{prep.dropped[0].image, prep.dropped[1].image};
  CHECK(names == std::set<std::string>{"pose 3", "pose 9"});
  REQUIRE(prep.warnings.size() == 1);
  CHECK_THAT(prep.warnings[0].message, Catch::Contains("look swapped"));
  CHECK_THAT(prep.dropped[0].reason, Catch::Contains("motion consistency"));
  REQUIRE(prep.problem.views.size() == 10);
  // Every kept view still closes the loop with the truth: poses stayed paired.
  for (const View& v : prep.problem.views) {
    const Rigid z = v.base_from_tool * spec.tool_from_cam * v.cam_from_target;
    CHECK((z.matrix() - spec.base_from_target.matrix()).norm() < 1e-9);
  }
  fs::remove_all(dir);
}

TEST_CASE("degenerate-motion check: one axis refused, two axes passed, 1000 views in one sweep",
          "[core][consistency]") {
  // Tool poses turning about the base z axis only (plus translations).
  Problem one_axis;
  for (int i = 0; i < 12; ++i) {
    View v;
    v.name = "pose " + std::to_string(i + 1);
    v.base_from_tool = MakeRigid(RotationFromAxisAngle(Vec3(0, 0, Rad(10.0 * i))),
                                 Vec3(0.5 + 0.01 * i, 0.02 * i, 0.4));
    v.cam_from_target = Rigid::Identity();
    one_axis.views.push_back(v);
  }
  CHECK_INPUT_ERROR(CheckMotionNotDegenerate(one_axis, "robot.txt"), "robot.txt",
                    "degenerate robot motion");
  // One view tilted 8 deg about x: two axes 90 deg apart.
  Problem two_axes = one_axis;
  two_axes.views[5].base_from_tool.rotate(Eigen::AngleAxisd(Rad(8.0), Vec3::UnitX()));
  CHECK_NOTHROW(CheckMotionNotDegenerate(two_axes, "robot.txt"));
  // A generated 1000-view set: ~500k motion axes, swept twice.
  SceneSpec spec;
  spec.num_views = 1000;
  CHECK_NOTHROW(CheckMotionNotDegenerate(MakeSyntheticProblem(spec), "robot.txt"));
}

TEST_CASE("consistency screening at 1000 views: swapped robot poses named, or accepted dropped",
          "[core][consistency][scaling]") {
  // Beyond 65 views each view is compared with 64 others spread around it
  // (linear in the views); the swapped pair must still be found.
  const fs::path dir = rwhe_test::TempDir("swapped_1000");
  SceneSpec spec;
  spec.num_views = 1000;
  Problem p = MakeSyntheticProblem(spec);
  std::swap(p.views[123].base_from_tool, p.views[877].base_from_tool);
  const Dataset d = LoadDataset(rwhe_test::WritePoseOnlyDataset(dir.string(), p));
  CHECK_INPUT_ERROR(PrepareProblem(d, PrepareOptions()), "pose 124 and pose 878 look swapped");
  PrepareOptions accept;
  accept.accept_inconsistent = true;
  const PreparedData prep = PrepareProblem(d, accept);
  REQUIRE(prep.dropped.size() == 2);
  std::set<std::string> names{prep.dropped[0].image, prep.dropped[1].image};
  CHECK(names == std::set<std::string>{"pose 124", "pose 878"});
  REQUIRE(prep.problem.views.size() == 998);
  for (const View& v : prep.problem.views) {
    const Rigid z = v.base_from_tool * spec.tool_from_cam * v.cam_from_target;
    CHECK((z.matrix() - spec.base_from_target.matrix()).norm() < 1e-9);
  }
  fs::remove_all(dir);
}
