// Motion-consistency check (rwhe/consistency.h): a flipped detection or
// swapped robot poses break angle(A_ij) == angle(B_ij), a slide along the
// screw axis its pitch; the pipeline names such views, fixes flips and drops
// the rest together with their poses (the few-views rules on the shipped
// sim_chessboard, one robot pose off by 2 cm). The camera's scale from the
// motions, and degenerate motion.
#include "rwhe/consistency.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <random>
#include <set>

#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;

namespace {

using rwhe_test::CopyDataset;
using rwhe_test::FewViewsDropped;
using rwhe_test::Shipped;

// The board frame turned 180 degrees about its normal through the centre of
// the corner grid: what reversing the corner order does to cam_from_target.
Rigid FlipOfBoard(const BoardSpec& b) {
  const Vec3 centre(0.5 * (b.cols - 1) * b.square_size, 0.5 * (b.rows - 1) * b.square_size, 0);
  const Mat3 rz = RotationFromAxisAngle(Vec3(0, 0, kPi));
  return MakeRigid(rz, centre - rz * centre);  // target_from_flipped_target
}

// A pose-only scene with a robot that is not perfect (0.3 mm and 0.02 deg
// per pose, a camera 0.3 mm), as a real arm and board give it.
Problem NoisyScene(int views, uint64_t seed) {
  SceneSpec spec;
  spec.num_views = views;
  spec.seed = seed;
  Problem p = MakeSyntheticProblem(spec);
  std::mt19937 rng(static_cast<unsigned>(seed));
  std::normal_distribution<double> n(0.0, 1.0);
  for (View& v : p.views) {
    v.base_from_tool.translation() += 3e-4 * Vec3(n(rng), n(rng), n(rng));
    v.base_from_tool.linear() =
        v.base_from_tool.linear() * RotationFromAxisAngle(Rad(0.02) * Vec3(n(rng), n(rng), n(rng)));
    v.cam_from_target.translation() += 3e-4 * Vec3(n(rng), n(rng), n(rng));
  }
  return p;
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

TEST_CASE("pitch invariant: conjugated screws agree, a slide along the axis breaks",
          "[core][consistency]") {
  const Rigid x = MakeRigid(RotationFromAxisAngle(Vec3(0.3, -0.2, 0.5)), Vec3(0.05, -0.03, 0.1));
  const Rigid z = MakeRigid(RotationFromAxisAngle(Vec3(2.8, 0.1, 0.2)), Vec3(0.8, 0.1, 0.05));
  auto view = [&](const Rigid& a) {
    View v;
    v.base_from_tool = a;
    v.cam_from_target = x.inverse() * a.inverse() * z;  // A X B = Z
    return v;
  };
  const View v0 = view(MakeRigid(RotationFromAxisAngle(Vec3(0.1, 0.2, 0.3)), Vec3(0.5, 0, 0.4)));
  const View v1 = view(MakeRigid(RotationFromAxisAngle(Vec3(0.6, -0.3, 0.1)), Vec3(0.4, 0.2, 0.5)));
  const ConsistencyOptions options;
  PairCheck c = CheckPair(v0, v1, options);
  CHECK(c.pitch_compared);
  CHECK(c.pitch_a == Approx(c.pitch_b).margin(1e-12));
  CHECK_FALSE(c.Broken());
  // Slide the tool of view 1 by 3 cm along the motion's axis (in tool_1 frame):
  // the angle is untouched, the pitch moves by 3 cm.
  const Screw s = ScrewOf(v1.base_from_tool.inverse() * v0.base_from_tool);
  View moved = v1;
  moved.base_from_tool.translation() -= v1.base_from_tool.linear() * (0.03 * s.axis);
  c = CheckPair(v0, moved, options);
  CHECK_FALSE(c.angle_broken);
  CHECK(c.pitch_broken);
  CHECK(std::abs(c.pitch_a - c.pitch_b) == Approx(0.03).margin(1e-9));
}

TEST_CASE("board scale: the motions give the camera's scale and its sigma",
          "[consistency][diagnosis][board_scale]") {
  for (uint64_t seed : {1, 2, 3}) {
    const Problem p = NoisyScene(20, seed);
    const ScaleFit given = FitCameraScale(p, ConsistencyOptions());
    INFO("seed " << seed << ": factor " << given.factor << " +- " << given.sigma);
    REQUIRE(given.valid);
    CHECK(std::abs(given.factor - 1.0) < 4 * given.sigma + 1e-3);
    CHECK(given.sigma < 0.005);
    for (double f : {0.5, 0.88, 1.03, 1.8}) {
      Problem q = p;
      for (View& v : q.views) v.cam_from_target.translation() *= f;
      const ScaleFit fit = FitCameraScale(q, ConsistencyOptions());
      INFO("scaled by " << f << ": " << fit.factor << " +- " << fit.sigma);
      REQUIRE(fit.valid);
      CHECK(fit.factor == Approx(f).epsilon(0.003));
      CHECK(std::abs(fit.factor - f) < 4 * fit.sigma + 1e-3 * f);
      CHECK(fit.agree == fit.pairs);
    }
  }
}

TEST_CASE("few views broken: one robot pose off by 2 cm is dropped by name", "[consistency]") {
  const Problem& clean = rwhe_test::UncheckedProblem(Shipped("sim_chessboard"));
  REQUIRE(clean.views.size() == 12);
  CHECK(FewViewsDropped(clean).empty());
  rwhe_test::CheckShiftedViewDropped(clean, {0, 4, 11});
  // End to end: the shifted pose in the file.
  const fs::path dir = rwhe_test::TempDir("diag_shift");
  std::vector<Rigid> poses = LoadDataset(Shipped("sim_chessboard")).base_from_tool;
  poses[6].translation() += Vec3(0.0, 0.02, 0.0);
  const Dataset d = LoadDataset(CopyDataset("sim_chessboard", dir.string(), {}, &poses));
  const PreparedData prep = PrepareProblem(d, PrepareOptions());
  REQUIRE(prep.dropped.size() == 1);
  CHECK(prep.dropped[0].image == "im_07.png");
  CHECK_THAT(prep.dropped[0].reason,
             Catch::Contains("breaks motion consistency") && Catch::Contains("pitch"));
  CHECK(prep.problem.views.size() == 11);
  fs::remove_all(dir);
}
