// The held-out folds of ceres.rp1, rp1k and rp1_ml by the full data's
// per-view normal equations (plugins/solvers/ceres/ceres_fold_steps.cc, a
// FoldReplica): each fold's estimate against the step it stands for, one
// capped Levenberg-Marquardt iteration of the method from the full
// estimate on the fold's views (SolveMethod with max_iterations 1, as the
// fold plan solved them before); on a generated scene with pixel and robot
// pose noise and on kuka_1 (skipped with a message where ../shared is
// absent).
#include <catch2/catch.hpp>
#include <memory>

#include "fold_check.h"
#include "rwhe/fold_replica.h"
#include "rwhe/holdout.h"
#include "rwhe/noise.h"
#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/study.h"
#include "test_util.h"

namespace {

using rwhe::Problem;
using rwhe::SolverOptions;

const char* const kMethods[] = {"ceres.rp1", "ceres.rp1k", "ceres.rp1_ml"};

// 12 generated views, 0.4 px of pixel noise and the study's robot pose
// noise, the board poses by PnP on the noisy pixels.
Problem NoisyScene() {
  rwhe::SceneSpec spec;
  spec.num_views = 12;
  spec.seed = 21;
  const Problem clean = rwhe::MakeSyntheticProblem(spec);
  rwhe::StudyOptions o;
  o.robot_noise = rwhe::RobotPoseNoise::Study();
  rwhe::NoiseRng rng(7, 0, 1);
  return rwhe::NoisyProblem(clean, 0.4, o, &rng);
}

// The folds' options as the fold plan gives them (holdout.cc, MethodFolds).
SolverOptions FoldOptions(const rwhe::Estimate& full) {
  SolverOptions o;
  o.uncertainty = false;
  o.initial = full;
  o.initial->uncertainty.reset();
  o.pixel_sigma = full.pixel_sigma;
  o.max_iterations = 1;
  o.accept_iteration_limit = true;
  return o;
}

// The method on all views, started by its chain (no folds).
rwhe::MethodResult Full(const std::string& method, const Problem& p) {
  const std::vector<rwhe::MethodResult> r = rwhe::RunMethods({method}, p, std::nullopt);
  REQUIRE(r.size() == 1);
  return r[0];
}

// Every fold of `folds` by the replica against the capped LM step.
void CheckFolds(const std::string& method, const Problem& p, size_t folds) {
  INFO(method);
  const rwhe::MethodResult full = Full(method, p);
  INFO(full.message);
  REQUIRE(full.status == rwhe::MethodStatus::kOk);
  const SolverOptions options = FoldOptions(*full.estimate);
  const std::unique_ptr<rwhe::FoldReplica> replica = rwhe::FoldReplicaRegistry().Create(method);
  std::string note;
  REQUIRE(replica->Prepare(p, *full.estimate, options, &note));
  CHECK(note ==
        "each fold 1 Gauss-Newton step from the full estimate, from the full data's per-view "
        "normal equations");
  for (size_t f = 0; f < folds; ++f) {
    INFO("fold " << f);
    // rp1_ml's fold starts from the full solve's N_i of the views it keeps.
    std::vector<char> keep(p.views.size());
    rwhe::Estimate start = *full.estimate;
    start.robot_pose_corrections.clear();
    for (size_t k = 0; k < keep.size(); ++k) {
      keep[k] = k % folds != f;
      if (keep[k] && !full.estimate->robot_pose_corrections.empty()) {
        start.robot_pose_corrections.push_back(full.estimate->robot_pose_corrections[k]);
      }
    }
    const rwhe::MethodResult lm =
        rwhe::SolveMethod(method, rwhe::WithoutFold(p, f, folds), FoldOptions(start));
    INFO(lm.message);
    REQUIRE(lm.status == rwhe::MethodStatus::kOk);
    rwhe::Estimate gn;
    std::string why;
    REQUIRE(replica->Solve(keep, &gn, &why));
    // The fold moved X from the full estimate (by more than 1e-7 m); the two
    // steps agree to 1e-9 (measured: at most 3e-10 rad and 1.2e-9 m, rp1_ml
    // on kuka_1, whose common robot pose correction is weakly determined).
    CHECK(rwhe_test::TranslationError(gn.tool_from_cam, full.estimate->tool_from_cam) > 1e-7);
    CHECK(rwhe_test::RotationError(gn.tool_from_cam, lm.estimate->tool_from_cam) < 1e-9);
    CHECK(rwhe_test::TranslationError(gn.tool_from_cam, lm.estimate->tool_from_cam) < 1e-8);
    REQUIRE(gn.base_from_target);
    CHECK(rwhe_test::RotationError(*gn.base_from_target, *lm.estimate->base_from_target) < 1e-9);
    CHECK(rwhe_test::TranslationError(*gn.base_from_target, *lm.estimate->base_from_target) < 1e-8);
    CHECK(gn.refined_camera.has_value() == lm.estimate->refined_camera.has_value());
    if (gn.refined_camera) {
      CHECK((gn.refined_camera->K - lm.estimate->refined_camera->K).cwiseAbs().maxCoeff() < 1e-6);
    }
  }
}

}  // namespace

TEST_CASE("ceres folds: the per-view normal equations give the capped LM step",
          "[holdout][ceres]") {
  const Problem p = NoisyScene();
  for (const char* method : kMethods) CheckFolds(method, p, 4);
}

TEST_CASE("ceres folds: the per-view normal equations give the capped LM step on kuka_1",
          "[holdout][ceres][shared][kuka_1]") {
  if (!rwhe_test::RequireShared("kuka_1")) return;
  const Problem& p = rwhe_test::UncheckedProblem(rwhe_test::SharedDataset("kuka_1"));
  for (const char* method : kMethods) CheckFolds(method, p, 10);
}

TEST_CASE("ceres folds: the replica stands in for one capped step only", "[holdout][ceres]") {
  const Problem p = NoisyScene();
  const rwhe::MethodResult full = Full("ceres.rp1", p);
  REQUIRE(full.status == rwhe::MethodStatus::kOk);
  SolverOptions options = FoldOptions(*full.estimate);
  options.max_iterations = 3;
  std::string note;
  CHECK_FALSE(
      rwhe::FoldReplicaRegistry().Create("ceres.rp1")->Prepare(p, *full.estimate, options, &note));
  CHECK(note == "not one capped step from the full estimate: the method's own folds");
  // The planned folds name the replica; their held-out error and jackknife
  // are the exact folds' within the plan's tolerance.
  const rwhe::HoldoutResult planned = rwhe::LeaveOneViewOut("ceres.rp1", p, *full.estimate);
  CHECK(planned.note ==
        "each fold 1 Gauss-Newton step from the full estimate, from the full data's per-view "
        "normal equations");
  const rwhe::HoldoutResult exact = rwhe::LeaveOneViewOut(
      "ceres.rp1", p, *full.estimate, SolverOptions(), 1, 0, rwhe::FoldSolve::kExact);
  CHECK(planned.folds_solved == exact.folds_solved);
  rwhe_test::CheckSameHeldOut(planned, exact, 0.05);
}
