// Held-out error and jackknife error bars (rwhe/holdout.h) on generated
// scenes with a known answer.
#include "rwhe/holdout.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>

#include "fold_check.h"
#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

namespace {

using rwhe::Problem;
using rwhe::Rigid;
using rwhe::Vec3;

using rwhe_test::NoisyPnpScene;
using rwhe_test::SeededScene;
using rwhe_test::SolveOk;

}  // namespace

TEST_CASE("holdout: exact data predict every left-out view exactly", "[holdout]") {
  const Problem p = SeededScene(8, 3);
  for (const std::string method : {"opencv.park", "rwhe.li"}) {
    const rwhe::Estimate full = SolveOk(method, p);
    const rwhe::HoldoutResult h = rwhe::LeaveOneViewOut(method, p, full);
    INFO(method);
    REQUIRE(h.views.size() == 8);
    CHECK(h.folds_solved == 8);
    CHECK(h.axzb.rrmse_px < 1e-6);
    CHECK(h.axzb.mm < 1e-6);
    CHECK(h.axxb.rrmse_px < 1e-6);
    CHECK(h.axzb.corners == 8 * 54);
    // Views 0 and 7 have one motion each, the others two.
    CHECK(h.axxb.predictions == 2 * 7);
    REQUIRE(h.jackknife);
    CHECK(h.jackknife->tool_from_cam.norm() < 1e-12);
  }
  const Problem without = rwhe::WithoutView(p, 2);
  REQUIRE(without.views.size() == 7);
  CHECK(without.views[2].dataset_index == p.views[3].dataset_index);
}

TEST_CASE("holdout: an iterative method's folds start from its full estimate", "[holdout]") {
  const Problem p = NoisyPnpScene(SeededScene(8, 4), 0.3, 1);
  const rwhe::Estimate start = SolveOk("opencv.park", p);
  rwhe::SolverOptions o;
  o.initial = start;
  o.initial->base_from_target = rwhe::AverageBaseFromTarget(p, start.tool_from_cam);
  const rwhe::MethodResult rp1 = rwhe::RunMethod("ceres.rp1", p, std::nullopt, o);
  REQUIRE(rp1.status == rwhe::MethodStatus::kOk);
  const rwhe::HoldoutResult h = rwhe::LeaveOneViewOut("ceres.rp1", p, *rp1.estimate, {}, 2);
  CHECK(h.folds_solved == 8);
  // Held out, a view is predicted worse than when it is fitted, but not much.
  CHECK(h.axzb.rrmse_px > rp1.metrics_axzb.rrmse_px);
  CHECK(h.axzb.rrmse_px < 3 * rp1.metrics_axzb.rrmse_px);
  // Threads do not change the folds.
  const rwhe::HoldoutResult h1 = rwhe::LeaveOneViewOut("ceres.rp1", p, *rp1.estimate, {}, 1);
  CHECK(h1.axzb.rrmse_px == h.axzb.rrmse_px);

  // Several methods' folds in one loop: each as alone, in the jobs' order.
  const rwhe::Estimate park = SolveOk("opencv.park", p);
  const std::vector<rwhe::HoldoutResult> both = rwhe::LeaveViewsOut(
      {{"opencv.park", park, 1.0}, {"ceres.rp1", *rp1.estimate, 5.0}}, p, {}, 2, 4);
  REQUIRE(both.size() == 2);
  const rwhe::HoldoutResult park4 = rwhe::LeaveOneViewOut("opencv.park", p, park, {}, 1, 4);
  const rwhe::HoldoutResult rp14 = rwhe::LeaveOneViewOut("ceres.rp1", p, *rp1.estimate, {}, 1, 4);
  CHECK(both[0].folds == 4);
  CHECK(both[0].axzb.rrmse_px == park4.axzb.rrmse_px);
  CHECK(both[1].axzb.rrmse_px == rp14.axzb.rrmse_px);
  REQUIRE(both[1].jackknife);
  REQUIRE(rp14.jackknife);
  CHECK(both[1].jackknife->tool_from_cam == rp14.jackknife->tool_from_cam);
}

TEST_CASE("holdout: rp1_ml's folds hold the pixel sigma its full solve settled at", "[holdout]") {
  const Problem p = NoisyPnpScene(SeededScene(8, 5), 0.3, 2);
  rwhe::RunOptions o;
  o.holdout = rwhe::RunOptions::Holdout::kAll;
  o.max_folds = 4;
  const std::vector<rwhe::MethodResult> r = rwhe::RunMethods({"ceres.rp1_ml"}, p, std::nullopt, o);
  REQUIRE(r[0].status == rwhe::MethodStatus::kOk);
  REQUIRE(r[0].estimate->pixel_sigma);
  // Pixel noise 0.3 px and exact robot poses: the sigma found is the noise.
  CHECK(*r[0].estimate->pixel_sigma == Approx(0.3).epsilon(0.25));
  REQUIRE(r[0].holdout);
  CHECK(r[0].holdout->folds_solved == 4);

  // A fold's solve with the sigma given runs one round and says so.
  rwhe::SolverOptions fold;
  fold.initial = *r[0].estimate;
  fold.pixel_sigma = r[0].estimate->pixel_sigma;
  fold.uncertainty = false;
  const rwhe::MethodResult one = rwhe::SolveMethod("ceres.rp1_ml", rwhe::WithoutView(p, 0), fold);
  INFO(one.message);
  REQUIRE(one.status == rwhe::MethodStatus::kOk);
  CHECK_THAT(one.message, Catch::Contains("over 1 round"));
  CHECK_THAT(one.message, Catch::Contains("sigma_px given, held"));
  CHECK_FALSE(one.estimate->uncertainty);  // none asked for
  CHECK(*one.estimate->pixel_sigma == *fold.pixel_sigma);

  fold.pixel_sigma = -1.0;
  const rwhe::MethodResult bad = rwhe::SolveMethod("ceres.rp1_ml", p, fold);
  CHECK(bad.status == rwhe::MethodStatus::kFailed);
  CHECK_THAT(bad.message, Catch::Contains("pixel_sigma must be positive"));
}

TEST_CASE("holdout: the fold plan", "[holdout]") {
  using rwhe::FoldSolve;
  using rwhe::PlanFolds;
  // Smooth Ceres costs: capped steps, the folds asked.
  for (const char* m : {"ceres.rp1", "ceres.rp1k", "ceres.rp1_ml", "ceres.rx", "ceres.zc2_block"}) {
    INFO(m);
    const rwhe::FoldPlan plan = PlanFolds(m, 30, 10);
    CHECK(plan.folds == 10);
    CHECK(plan.max_steps == 1);
    CHECK_THAT(plan.note, Catch::Contains("from the full estimate"));
    const rwhe::FoldPlan exact = PlanFolds(m, 30, 10, FoldSolve::kExact);
    CHECK(exact.folds == 10);
    CHECK(exact.max_steps == 0);
    CHECK(exact.note.empty());
  }
  // ViSP: capped Gauss-Newton steps on its VVS cost (tests/visp_vvs_test.cc).
  CHECK(PlanFolds("visp.handeye", 30, 10).folds == 10);
  CHECK(PlanFolds("visp.handeye", 30, 10).max_steps == 3);
  CHECK_THAT(PlanFolds("visp.handeye", 30, 10).note, Catch::Contains("ViSP's VVS cost"));
  CHECK(PlanFolds("visp.handeye", 30, 10, FoldSolve::kExact).note.empty());
  // n(E) methods, rz and closed forms re-solve; one fold per view when 0 or more than the
  // views are asked.
  CHECK(PlanFolds("ceres.zc1", 30, 10).max_steps == 0);
  CHECK(PlanFolds("ceres.rz", 30, 10).max_steps == 0);
  CHECK(PlanFolds("opencv.park", 30, 10).max_steps == 0);
  CHECK(PlanFolds("opencv.park", 30, 10).note.empty());
  CHECK(PlanFolds("rwhe.li", 12, 0).folds == 12);
  CHECK(PlanFolds("rwhe.li", 12, 40).folds == 12);
}

TEST_CASE("holdout: accept_iteration_limit keeps the point LM reached", "[holdout]") {
  const Problem p = NoisyPnpScene(SeededScene(10, 6), 0.5, 4);
  rwhe::SolverOptions o;
  o.initial = SolveOk("opencv.park", p);
  o.max_iterations = 1;
  const rwhe::MethodResult failed = rwhe::SolveMethod("ceres.rp1", p, o);
  CHECK(failed.status == rwhe::MethodStatus::kFailed);
  CHECK_THAT(failed.message, Catch::Contains("did not converge"));
  o.accept_iteration_limit = true;
  const rwhe::MethodResult one = rwhe::SolveMethod("ceres.rp1", p, o);
  INFO(one.message);
  REQUIRE(one.status == rwhe::MethodStatus::kOk);
  CHECK(one.summary.termination == rwhe::Termination::kNoConvergence);
  CHECK(one.summary.iterations == 1);
  CHECK_THAT(one.message, Catch::Contains("iteration limit, as asked"));
  CHECK(one.summary.final_cost < one.summary.initial_cost);
}

TEST_CASE("holdout: capped folds give the exact folds' held-out error and jackknife", "[holdout]") {
  // 12 generated views, 0.5 px of pixel noise and the study's robot noise,
  // board poses by PnP; every smooth Ceres method, one view per fold and
  // 4 grouped folds.
  const Problem p = NoisyPnpScene(SeededScene(12, 8), 0.5, 3);
  const std::vector<std::string> methods = {"ceres.rp1", "ceres.rp1k", "ceres.rx",
                                            "ceres.zc2_block", "ceres.rp1_ml"};
  const std::vector<rwhe::MethodResult> results = rwhe::RunMethods(methods, p, std::nullopt);
  for (const rwhe::MethodResult& r : results) {
    REQUIRE(r.status == rwhe::MethodStatus::kOk);
    for (const int folds : {0, 4}) {
      const rwhe::HoldoutResult exact =
          rwhe::LeaveOneViewOut(r.method, p, *r.estimate, {}, 1, folds, rwhe::FoldSolve::kExact);
      const rwhe::HoldoutResult planned =
          rwhe::LeaveOneViewOut(r.method, p, *r.estimate, {}, 1, folds);
      INFO(r.method << ", " << folds << " folds");
      CHECK(planned.max_steps == 1);
      CHECK(planned.folds == exact.folds);
      CHECK(planned.folds_solved == exact.folds);
      rwhe_test::CheckSameHeldOut(planned, exact, 0.05);
    }
  }
}

TEST_CASE("holdout: rp1's jackknife from capped folds agrees with the Monte-Carlo spread",
          "[holdout][mc]") {
  // As Park's below, for an iterative method: 12 views, 0.5 px pixel noise,
  // board poses by PnP; 40 trials. The capped folds' sigmas within 5% of
  // the exact folds', and both cover the truth as the spread says.
  const Problem clean = SeededScene(12, 9);
  const Rigid truth = rwhe::DefaultToolFromCam();
  const int trials = 40;
  Eigen::Matrix<double, 6, Eigen::Dynamic> errors(6, trials), planned(6, trials), exact(6, trials);
  int covered = 0;
  for (int t = 0; t < trials; ++t) {
    const Problem p = NoisyPnpScene(clean, 0.5, 100 + t);
    const std::vector<rwhe::MethodResult> r = rwhe::RunMethods({"ceres.rp1"}, p, std::nullopt);
    REQUIRE(r[0].status == rwhe::MethodStatus::kOk);
    const rwhe::Estimate& e = *r[0].estimate;
    const rwhe::HoldoutResult hp = rwhe::LeaveOneViewOut("ceres.rp1", p, e);
    const rwhe::HoldoutResult he =
        rwhe::LeaveOneViewOut("ceres.rp1", p, e, {}, 1, 0, rwhe::FoldSolve::kExact);
    REQUIRE(hp.jackknife);
    REQUIRE(he.jackknife);
    errors.col(t) = rwhe::PerturbationOf(e.tool_from_cam, truth);
    for (int k = 0; k < 6; ++k) {
      planned(k, t) = std::sqrt(hp.jackknife->tool_from_cam(k, k));
      exact(k, t) = std::sqrt(he.jackknife->tool_from_cam(k, k));
      if (std::abs(errors(k, t)) < 1.96 * planned(k, t)) ++covered;
    }
  }
  for (int k = 0; k < 6; ++k) {
    const double mean = errors.row(k).mean();
    const double empirical =
        std::sqrt((errors.row(k).array() - mean).square().sum() / (trials - 1));
    const double rms_planned = std::sqrt(planned.row(k).array().square().mean());
    const double rms_exact = std::sqrt(exact.row(k).array().square().mean());
    const double worst_trial =
        ((planned.row(k).array() / exact.row(k).array()) - 1).abs().maxCoeff();
    INFO("component " << k << ": planned " << rms_planned << ", exact " << rms_exact
                      << ", empirical " << empirical << "; worst trial's planned / exact - 1 "
                      << worst_trial);
    CHECK(rms_planned / rms_exact == Approx(1).margin(0.05));
    CHECK(worst_trial < 0.05);
    CHECK(rms_planned / empirical > 0.7);
    CHECK(rms_planned / empirical < 1.4);
  }
  const double coverage = covered / (6.0 * trials);
  INFO("coverage95 " << coverage);
  CHECK(coverage >= 0.90);
  CHECK(coverage <= 0.995);
}

TEST_CASE("holdout: Park's jackknife sigma agrees with the Monte-Carlo spread", "[holdout][mc]") {
  // 12 views, 0.5 px pixel noise, board poses by PnP; 60 trials.
  const Problem clean = SeededScene(12, 7);
  const Rigid truth = rwhe::DefaultToolFromCam();
  const int trials = 60;
  Eigen::Matrix<double, 6, Eigen::Dynamic> errors(6, trials), sigmas(6, trials);
  int covered = 0;
  for (int t = 0; t < trials; ++t) {
    const Problem p = NoisyPnpScene(clean, 0.5, t);
    const rwhe::Estimate e = SolveOk("opencv.park", p);
    const rwhe::HoldoutResult h = rwhe::LeaveOneViewOut("opencv.park", p, e);
    REQUIRE(h.jackknife);
    errors.col(t) = rwhe::PerturbationOf(e.tool_from_cam, truth);  // the truth about the estimate
    for (int k = 0; k < 6; ++k) {
      sigmas(k, t) = std::sqrt(h.jackknife->tool_from_cam(k, k));
      if (std::abs(errors(k, t)) < 1.96 * sigmas(k, t)) ++covered;
    }
  }
  for (int k = 0; k < 6; ++k) {
    const double mean = errors.row(k).mean();
    const double empirical =
        std::sqrt((errors.row(k).array() - mean).square().sum() / (trials - 1));
    const double predicted = std::sqrt(sigmas.row(k).array().square().mean());
    INFO("component " << k << ": predicted " << predicted << ", empirical " << empirical);
    CHECK(predicted / empirical > 0.7);
    CHECK(predicted / empirical < 1.3);
  }
  const double coverage = covered / (6.0 * trials);
  INFO("coverage95 " << coverage);
  CHECK(coverage >= 0.90);
  CHECK(coverage <= 0.99);
}
