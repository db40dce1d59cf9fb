// visp.handeye's held-out folds (rwhe/holdout.h, PlanFolds): Gauss-Newton
// steps on ViSP's VVS cost from ViSP's full estimate
// (plugins/solvers/visp/visp_vvs.h) against exact folds, each ViSP's own
// vpHandEyeCalibration::calibrate of the fold's views; on a generated scene
// with a known answer and on kuka_1 (skipped with a message where
// ../shared is absent). The full solve stays ViSP's own result.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>

#include "fold_check.h"
#include "rwhe/holdout.h"
#include "rwhe/noise.h"
#include "rwhe/pipeline.h"
#include "rwhe/recommend.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/study.h"
#include "test_util.h"

namespace {

using rwhe::Problem;
using rwhe::Rigid;

const char kVisp[] = "visp.handeye";

// 12 generated views with 0.5 px of pixel noise, the board poses by PnP on
// the noisy pixels as a detection gives them.
rwhe::SceneSpec Spec() {
  rwhe::SceneSpec spec;
  spec.num_views = 12;
  spec.seed = 8;
  return spec;
}

Problem NoisyScene() {
  const Problem clean = rwhe::MakeSyntheticProblem(Spec());
  rwhe::StudyOptions o;
  rwhe::NoiseRng rng(99, 0, 3);
  return rwhe::NoisyProblem(clean, 0.5, o, &rng);
}

rwhe::Estimate Full(const Problem& p) {
  const rwhe::MethodResult r = rwhe::SolveMethod(kVisp, p, rwhe::SolverOptions());
  INFO(r.message);
  REQUIRE(r.status == rwhe::MethodStatus::kOk);
  REQUIRE_THAT(r.message, Catch::Contains("closed form + VVS"));  // ViSP's calibrate
  return *r.estimate;
}

// The capped folds' options, as LeaveOneViewOut sets them for visp.handeye.
rwhe::SolverOptions Capped(const rwhe::Estimate& full, int steps) {
  rwhe::SolverOptions o;
  o.uncertainty = false;
  o.initial = full;
  o.max_iterations = steps;
  o.accept_iteration_limit = true;
  return o;
}

double AngleDeg(const Rigid& a, const Rigid& b) {
  return rwhe::Deg(rwhe::GeodesicAngle(a.linear(), b.linear()));
}
double DistanceMm(const Rigid& a, const Rigid& b) {
  return 1e3 * (a.translation() - b.translation()).norm();
}

// Planned (capped) against exact folds of visp.handeye on p: the held-out
// error and the jackknife sigmas of X within `tol`, and each fold's X
// within `deg` and `mm` of ViSP's own fold X.
void CheckFolds(const Problem& p, int folds, double tol, double deg, double mm) {
  const rwhe::Estimate full = Full(p);
  const rwhe::HoldoutResult exact =
      rwhe::LeaveOneViewOut(kVisp, p, full, {}, 1, folds, rwhe::FoldSolve::kExact);
  const rwhe::HoldoutResult planned = rwhe::LeaveOneViewOut(kVisp, p, full, {}, 1, folds);
  INFO(folds << " folds asked");
  CHECK(exact.max_steps == 0);
  CHECK(exact.note.empty());
  CHECK(planned.max_steps > 0);
  CHECK_THAT(planned.note, Catch::Contains("Gauss-Newton steps on ViSP's VVS cost"));
  REQUIRE(planned.folds == exact.folds);
  CHECK(planned.folds_solved == exact.folds);
  CHECK(exact.folds_solved == exact.folds);
  rwhe_test::CheckSameHeldOut(planned, exact, tol);
  // Fold by fold, the X itself.
  for (int f = 0; f < exact.folds; ++f) {
    const Problem part = rwhe::WithoutFold(p, f, exact.folds);
    const rwhe::MethodResult e = rwhe::SolveMethod(kVisp, part, rwhe::SolverOptions());
    const rwhe::MethodResult c = rwhe::SolveMethod(kVisp, part, Capped(full, planned.max_steps));
    INFO("fold " << f << ": " << e.message << " / " << c.message);
    REQUIRE(e.status == rwhe::MethodStatus::kOk);
    REQUIRE(c.status == rwhe::MethodStatus::kOk);
    CHECK_THAT(c.message, Catch::Contains("ViSP's calibrate not called"));
    CHECK(AngleDeg(c.estimate->tool_from_cam, e.estimate->tool_from_cam) < deg);
    CHECK(DistanceMm(c.estimate->tool_from_cam, e.estimate->tool_from_cam) < mm);
  }
}

}  // namespace

TEST_CASE("visp.handeye: the Eigen VVS cost has its minimum at ViSP's own result", "[visp]") {
  const Problem p = NoisyScene();
  const rwhe::Estimate full = Full(p);
  // The known answer, to the noise.
  const Rigid truth = Spec().tool_from_cam;
  CHECK(AngleDeg(full.tool_from_cam, truth) < 0.5);
  CHECK(DistanceMm(full.tool_from_cam, truth) < 5.0);
  // From ViSP's result, Gauss-Newton to convergence stays there ...
  const rwhe::MethodResult stay = rwhe::SolveMethod(kVisp, p, Capped(full, 30));
  INFO(stay.message);
  REQUIRE(stay.status == rwhe::MethodStatus::kOk);
  CHECK(stay.summary.termination == rwhe::Termination::kConvergence);
  CHECK(stay.summary.final_cost <= stay.summary.initial_cost * (1 + 1e-9));
  CHECK(AngleDeg(stay.estimate->tool_from_cam, full.tool_from_cam) < 1e-5);
  CHECK(DistanceMm(stay.estimate->tool_from_cam, full.tool_from_cam) < 1e-4);
  // ... and from 2 degrees and 20 mm away it comes back to it.
  rwhe::Estimate off = full;
  off.tool_from_cam = full.tool_from_cam *
                      rwhe::MakeRigid(rwhe::RotationFromAxisAngle(rwhe::Vec3(0.02, -0.02, 0.01)),
                                      rwhe::Vec3(0.01, 0.015, -0.008));
  const rwhe::MethodResult back = rwhe::SolveMethod(kVisp, p, Capped(off, 30));
  INFO(back.message);
  REQUIRE(back.status == rwhe::MethodStatus::kOk);
  CHECK(back.summary.termination == rwhe::Termination::kConvergence);
  CHECK(back.summary.final_cost < back.summary.initial_cost);
  CHECK(AngleDeg(back.estimate->tool_from_cam, full.tool_from_cam) < 1e-5);
  CHECK(DistanceMm(back.estimate->tool_from_cam, full.tool_from_cam) < 1e-4);
  // Capped at one step from there, it stops short, kept as asked.
  const rwhe::MethodResult one = rwhe::SolveMethod(kVisp, p, Capped(off, 1));
  REQUIRE(one.status == rwhe::MethodStatus::kOk);
  CHECK(one.summary.iterations == 1);
  CHECK(one.summary.termination == rwhe::Termination::kNoConvergence);
  CHECK_THAT(one.message, Catch::Contains("iteration limit, as asked"));
  // Without accept_iteration_limit the initial estimate is ignored: ViSP's
  // calibrate, its result unchanged.
  rwhe::SolverOptions ignored;
  ignored.initial = off;
  const rwhe::MethodResult visp = rwhe::SolveMethod(kVisp, p, ignored);
  REQUIRE(visp.status == rwhe::MethodStatus::kOk);
  CHECK_THAT(visp.message, Catch::Contains("closed form + VVS"));
  CHECK(visp.estimate->tool_from_cam.isApprox(full.tool_from_cam, 1e-15));
}

TEST_CASE("visp.handeye: capped folds agree with ViSP's exact folds on a generated scene",
          "[visp][holdout]") {
  const Problem p = NoisyScene();
  for (const int folds : {0, 4}) CheckFolds(p, folds, 1e-3, 1e-4, 1e-3);
}

TEST_CASE("visp.handeye: capped folds agree with ViSP's exact folds on kuka_1",
          "[visp][holdout][shared][kuka_1]") {
  if (!rwhe_test::RequireShared("kuka_1")) return;
  const Problem& p = rwhe_test::UncheckedProblem(rwhe_test::SharedDataset("kuka_1"));
  REQUIRE(p.views.size() >= 20);
  CheckFolds(p, 10, 0.05, 1e-3, 1e-2);
}

TEST_CASE("calibrate: the table says how visp.handeye's folds were solved", "[visp][cli]") {
  const std::filesystem::path dir = rwhe_test::TempDir("visp_folds_note");
  rwhe::SceneSpec spec;
  spec.num_views = 8;
  const std::string manifest =
      rwhe_test::WritePoseOnlyDataset(dir.string(), rwhe::MakeSyntheticProblem(spec));
  const rwhe_test::ToolRun r =
      rwhe_test::RunTool(RWHE_CALIBRATE, "--dataset " + manifest + " --methods visp.handeye");
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("cv of visp.handeye: each fold at most"));
  CHECK_THAT(r.out, Catch::Contains("Gauss-Newton steps on ViSP's VVS cost from ViSP's full "
                                    "estimate"));
  std::filesystem::remove_all(dir);
}
