// Held-out error, jackknife error bars, outlier views and the recommendation
// (rwhe/holdout.h, outliers.h, recommend.h) on generated scenes with a known
// answer.
#include "rwhe/holdout.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>

#include "fold_check.h"
#include "rwhe/noise.h"
#include "rwhe/outliers.h"
#include "rwhe/pipeline.h"
#include "rwhe/recommend.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/study.h"
#include "test_util.h"

namespace {

using rwhe::Problem;
using rwhe::Rigid;
using rwhe::Vec3;

Problem Scene(int views, uint64_t seed) {
  rwhe::SceneSpec spec;
  spec.num_views = views;
  spec.seed = seed;
  return rwhe::MakeSyntheticProblem(spec);
}

// The scene with pixel noise and every board pose from PnP on the noisy
// pixels, as a real detection gives them.
Problem Noisy(const Problem& clean, double sigma_px, uint64_t trial) {
  rwhe::StudyOptions o;
  rwhe::NoiseRng rng(99, 0, trial);
  return rwhe::NoisyProblem(clean, sigma_px, o, &rng);
}

rwhe::Estimate Solve(const std::string& method, const Problem& p) {
  const rwhe::MethodResult r = rwhe::RunMethod(method, p, std::nullopt);
  INFO(method << ": " << r.message);
  REQUIRE(r.status == rwhe::MethodStatus::kOk);
  return *r.estimate;
}

}  // namespace

TEST_CASE("holdout: exact data predict every left-out view exactly", "[holdout]") {
  const Problem p = Scene(8, 3);
  for (const std::string method : {"opencv.park", "rwhe.li"}) {
    const rwhe::Estimate full = Solve(method, p);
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
  const Problem p = Noisy(Scene(8, 4), 0.3, 1);
  const rwhe::Estimate start = Solve("opencv.park", p);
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
  const rwhe::Estimate park = Solve("opencv.park", p);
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
  const Problem p = Noisy(Scene(8, 5), 0.3, 2);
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
  // ViSP: capped Gauss-Newton steps on its VVS cost (tests/visp_folds_test.cc).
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
  const Problem p = Noisy(Scene(10, 6), 0.5, 4);
  rwhe::SolverOptions o;
  o.initial = Solve("opencv.park", p);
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
  const Problem p = Noisy(Scene(12, 8), 0.5, 3);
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
  const Problem clean = Scene(12, 9);
  const Rigid truth = rwhe::DefaultToolFromCam();
  const int trials = 40;
  Eigen::Matrix<double, 6, Eigen::Dynamic> errors(6, trials), planned(6, trials), exact(6, trials);
  int covered = 0;
  for (int t = 0; t < trials; ++t) {
    const Problem p = Noisy(clean, 0.5, 100 + t);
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
  const Problem clean = Scene(12, 7);
  const Rigid truth = rwhe::DefaultToolFromCam();
  const int trials = 60;
  Eigen::Matrix<double, 6, Eigen::Dynamic> errors(6, trials), sigmas(6, trials);
  int covered = 0;
  for (int t = 0; t < trials; ++t) {
    const Problem p = Noisy(clean, 0.5, t);
    const rwhe::Estimate e = Solve("opencv.park", p);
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

TEST_CASE("outliers: a shifted and a turned robot pose are named and dropped", "[outliers]") {
  const Problem clean = Noisy(Scene(12, 11), 0.3, 5);
  const Rigid truth = rwhe::DefaultToolFromCam();
  const auto x_error_mm = [&](const Problem& p) {
    return 1e3 * rwhe_test::TranslationError(Solve("rwhe.li", p).tool_from_cam, truth);
  };
  const double clean_mm = x_error_mm(clean);

  SECTION("a clean set keeps every view") {
    const rwhe::ScreenResult s = rwhe::ScreenViews(clean);
    CHECK(s.method == "rwhe.li");
    CHECK(s.outliers.empty());
    CHECK(s.kept.views.size() == 12);
    CHECK(s.scores.size() == 12);
  }
  SECTION("1.5 cm shift of view 4 and 0.8 deg turn of view 9") {
    Problem bad = clean;
    bad.views[4].base_from_tool.pretranslate(Vec3(0.015, 0.0, 0.0));
    bad.views[9].base_from_tool.rotate(
        Eigen::AngleAxisd(rwhe::Rad(0.8), Vec3(0.3, 1.0, 0.2).normalized()));
    const double bad_mm = x_error_mm(bad);
    const rwhe::ScreenResult s = rwhe::ScreenViews(bad);
    REQUIRE(s.outliers.size() == 2);
    std::vector<std::string> names = {s.outliers[0].name, s.outliers[1].name};
    std::sort(names.begin(), names.end());
    std::vector<std::string> expected = {clean.views[4].name, clean.views[9].name};
    std::sort(expected.begin(), expected.end());
    CHECK(names == expected);
    CHECK_THAT(s.outliers[0].reason, Catch::Contains("check its robot pose"));
    const double screened_mm = x_error_mm(s.kept);
    INFO("X error: clean " << clean_mm << " mm, with the outliers " << bad_mm << " mm, screened "
                           << screened_mm << " mm");
    CHECK(bad_mm > 2 * clean_mm);
    CHECK(screened_mm < 2 * clean_mm);
  }
  SECTION("exact data lose no view to rounding") {
    const rwhe::ScreenResult s = rwhe::ScreenViews(Scene(12, 11));
    CHECK(s.outliers.empty());
  }
}

TEST_CASE("outliers: pose-only data are screened in mm", "[outliers]") {
  Problem p = Noisy(Scene(12, 12), 0.3, 2);
  p.views[6].base_from_tool.pretranslate(Vec3(0.0, 0.02, 0.0));
  p.camera.reset();
  for (rwhe::View& v : p.views) {
    v.corner_ids.clear();
    v.target_points.clear();
    v.pixels.clear();
    v.raw_pixels.clear();
  }
  const rwhe::ScreenResult s = rwhe::ScreenViews(p);
  CHECK(s.unit == "mm");
  REQUIRE(s.outliers.size() == 1);
  CHECK(s.outliers[0].name == p.views[6].name);
}

TEST_CASE("recommend: the lowest held-out AXZB error among the methods that succeeded",
          "[recommend]") {
  const Problem p = Noisy(Scene(10, 21), 0.5, 3);
  rwhe::RunOptions o;
  o.holdout = rwhe::RunOptions::Holdout::kAll;
  const std::vector<rwhe::MethodResult> results =
      rwhe::RunMethods({"opencv.tsai", "opencv.park", "rwhe.li", "ceres.rp1"}, p, std::nullopt, o);
  const rwhe::Recommendation rec = rwhe::Recommend(results, true);
  REQUIRE(rec.index >= 0);
  double lowest = 1e300;
  for (const rwhe::MethodResult& r : results) {
    REQUIRE(r.holdout);
    REQUIRE(r.uncertainty);
    lowest = std::min(lowest, r.holdout->axzb.rrmse_px);
  }
  CHECK(rec.value == lowest);
  CHECK(results[rec.index].method == rec.method);
  CHECK_THAT(rec.rule, Catch::Contains("held-out"));
  // The closed forms' error bars are the jackknife's; rp1's its Jacobian's.
  CHECK(results[1].uncertainty->source == rwhe::UncertaintySource::kJackknife);

  // Without folds the in-sample error decides, and the rule says so.
  const std::vector<rwhe::MethodResult> plain =
      rwhe::RunMethods({"opencv.tsai", "opencv.park"}, p, std::nullopt);
  const rwhe::Recommendation in_sample = rwhe::Recommend(plain, true);
  CHECK(in_sample.index >= 0);
  CHECK_THAT(in_sample.rule, Catch::Contains("in-sample"));

  std::vector<rwhe::MethodResult> failed = plain;
  for (rwhe::MethodResult& r : failed) r.status = rwhe::MethodStatus::kFailed;
  const rwhe::Recommendation none = rwhe::Recommend(failed, true);
  CHECK(none.index == -1);
  CHECK_FALSE(none.note.empty());
}

TEST_CASE("recommend: pose report in the conventions people paste", "[recommend]") {
  // roll 10, pitch -20, yaw 30 degrees: R = Rz(yaw) Ry(pitch) Rx(roll).
  const rwhe::Mat3 R =
      rwhe::RotationFromYawPitchRoll(Vec3(rwhe::Rad(30), rwhe::Rad(-20), rwhe::Rad(10)));
  const Rigid t = rwhe::MakeRigid(R, Vec3(0.1, -0.2, 0.3));
  rwhe::Mat6 c = rwhe::Mat6::Zero();
  c.diagonal() << 1e-6, 1e-6, 1e-6, 4e-6, 9e-6, 16e-6;
  const rwhe::PoseReport r = rwhe::MakePoseReport(t, c);
  CHECK(r.rpy_deg.isApprox(Vec3(10, -20, 30), 1e-9));
  CHECK(r.translation_mm.isApprox(Vec3(100, -200, 300), 1e-12));
  CHECK(r.quaternion.w() >= 0);
  CHECK(r.quaternion.toRotationMatrix().isApprox(R, 1e-12));
  REQUIRE(r.sigma_translation_mm);
  CHECK(r.sigma_translation_mm->isApprox(Vec3(2, 3, 4), 1e-9));
  REQUIRE(r.sigma_rotation_deg);
  CHECK((*r.sigma_rotation_deg)[0] == Approx(rwhe::Deg(1e-3)));
  // An isotropic rotation covariance stays isotropic-ish in rpy near this
  // attitude: each rpy sigma is within a factor 2 of the axis sigma.
  REQUIRE(r.sigma_rpy_deg);
  for (int k = 0; k < 3; ++k) {
    CHECK((*r.sigma_rpy_deg)[k] > 0.5 * rwhe::Deg(1e-3));
    CHECK((*r.sigma_rpy_deg)[k] < 2.0 * rwhe::Deg(1e-3));
  }
}
