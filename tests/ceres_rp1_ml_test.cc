// Tests of ceres.rp1_ml, rp1 with the robot pose noise modelled: its cost
// functors (the noise transform, rp1's residual at N = I, Jacobians against
// ceres::GradientChecker), the truth on exact data in both noise directions,
// and a lower hand-eye translation error than rp1's under robot pose noise
// with a long lever arm, eye-in-hand and eye-to-hand.
// Ceres (through glog) defines CHECK, as Catch does: Ceres first, its CHECK
// dropped, then Catch.
#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#undef CHECK
#include <algorithm>
#include <catch2/catch.hpp>
#include <memory>
#include <string>
#include <vector>

#include "ceres_costs.h"
#include "rwhe/noise.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/solver.h"
#include "test_util.h"

using namespace rwhe;
namespace cc = rwhe::ceres_costs;

namespace {

using rwhe_test::PerturbedStart;
using rwhe_test::Run;
using rwhe_test::TranslationError;

using Vec6 = Eigen::Matrix<double, 6, 1>;

void WriteBlocks(const Rigid& r, double* q, double* t) {
  const Eigen::Quaterniond quaternion(r.linear());
  std::copy(quaternion.coeffs().data(), quaternion.coeffs().data() + 4, q);
  for (int k = 0; k < 3; ++k) t[k] = r.translation()(k);
}

// A board 3.5 m from the robot base: the tool works metres from the base
// origin, about which the study's robot noise rotates.
SceneSpec FarBoardScene(uint64_t seed) {
  SceneSpec spec;
  spec.seed = seed;
  spec.num_views = 20;
  spec.base_from_target =
      MakeRigid(RotationFromAxisAngle(Vec3(2.9, 0.3, -0.2)), Vec3(3.0, 1.5, 1.0));
  spec.pixel_noise = 0.25;
  return spec;
}

}  // namespace

TEST_CASE("rp1_ml's noise transform is the noise model's ZYX rotation", "[ceres]") {
  const double n[6] = {0.3, -0.2, 0.1, 0.01, -0.02, 0.03};
  const cc::RigidT<double> t = cc::NoiseTransform(n);
  CHECK((t.R - RotationFromYawPitchRoll(Vec3(0.3, -0.2, 0.1))).norm() < 1e-15);
  CHECK((t.t - Vec3(0.01, -0.02, 0.03)).norm() == 0);
}

TEST_CASE("rp1_ml's cost is rp1's at N = I and has exact Jacobians", "[ceres]") {
  SceneSpec spec;
  spec.pixel_noise = 0.5;
  const Problem problem = MakeSyntheticProblem(spec);
  const View& v = problem.views[3];
  const Rigid x = spec.tool_from_cam * MakeRigid(RotationFromAxisAngle(Vec3(0.02, -0.01, 0.03)),
                                                 Vec3(0.004, 0.002, -0.003));
  const Rigid z = spec.base_from_target;
  double q_x[4], t_x[3], q_z[4], t_z[3];
  WriteBlocks(x, q_x, t_x);
  WriteBlocks(z, q_z, t_z);
  const cc::Corners corners{v.target_points, v.pixels};

  const double identity[6] = {0, 0, 0, 0, 0, 0};
  const cc::ViewReprojectionCost rp1(problem.camera->K, v.base_from_tool, corners, false);
  std::vector<double> expected(corners.NumResiduals()), got(corners.NumResiduals());
  REQUIRE(rp1(q_x, t_x, q_z, t_z, expected.data()));
  for (bool inverse : {false, true}) {
    const cc::NoisyRobotReprojectionCost ml(problem.camera->K, v.base_from_tool, corners, inverse,
                                            0.5);
    REQUIRE(ml(q_x, t_x, q_z, t_z, identity, got.data()));
    for (size_t k = 0; k < got.size(); ++k) CHECK(got[k] == Approx(expected[k] / 0.5).margin(1e-9));
  }

  // Through the noise: the true pose inv(N) A (eye-in-hand) or A N (inverse).
  const double n[6] = {Rad(0.02), Rad(-0.01), Rad(0.015), 4e-4, -2e-4, 3e-4};
  const Rigid noise =
      MakeRigid(RotationFromYawPitchRoll(Vec3(n[0], n[1], n[2])), Vec3(n[3], n[4], n[5]));
  for (bool inverse : {false, true}) {
    const Rigid true_pose = inverse ? v.base_from_tool * noise : noise.inverse() * v.base_from_tool;
    const cc::ViewReprojectionCost rp1_true(problem.camera->K, true_pose, corners, false);
    REQUIRE(rp1_true(q_x, t_x, q_z, t_z, expected.data()));
    const cc::NoisyRobotReprojectionCost ml(problem.camera->K, v.base_from_tool, corners, inverse,
                                            1.0);
    REQUIRE(ml(q_x, t_x, q_z, t_z, n, got.data()));
    for (size_t k = 0; k < got.size(); ++k) CHECK(got[k] == Approx(expected[k]).margin(1e-9));

    // Jacobians in the tangent spaces against Ridders' differences.
    std::unique_ptr<ceres::CostFunction> cost(cc::NewNoisyRobotReprojectionCost(
        problem.camera->K, v.base_from_tool, corners, inverse, 0.5));
    ceres::EigenQuaternionManifold quaternion;
    const std::vector<const ceres::Manifold*> manifolds = {&quaternion, nullptr, &quaternion,
                                                           nullptr, nullptr};
    ceres::NumericDiffOptions numeric;
    ceres::GradientChecker checker(cost.get(), &manifolds, numeric);
    ceres::GradientChecker::ProbeResults results;
    const double* parameters[] = {q_x, t_x, q_z, t_z, n};
    checker.Probe(parameters, 1e-6, &results);
    REQUIRE(results.return_value);
    for (size_t b = 0; b < 5; ++b) {
      const ceres::Matrix& j = results.local_jacobians[b];
      const ceres::Matrix& d = results.local_numeric_jacobians[b];
      INFO("inverse " << inverse << ", block " << b);
      CHECK((j - d).cwiseAbs().maxCoeff() / j.cwiseAbs().maxCoeff() < 1e-6);
    }
  }

  // The prior: (n - mean) / sigma per parameter.
  Vec6 mean, inv_sigma;
  mean << 1, 2, 3, 4, 5, 6;
  inv_sigma << 10, 20, 30, 40, 50, 0;
  const cc::RobotNoisePrior prior(mean, inv_sigma);
  double r[6];
  REQUIRE(prior(n, r));
  for (int k = 0; k < 6; ++k) CHECK(r[k] == Approx((n[k] - mean(k)) * inv_sigma(k)));
}

TEST_CASE("rp1_ml recovers exact data in both noise directions", "[ceres]") {
  SceneSpec spec;
  const Problem problem = MakeSyntheticProblem(spec);
  const RobotPoseNoise zero_mean = [] {
    RobotPoseNoise n = RobotPoseNoise::Study();
    n.rot_mean_deg.setZero();
    n.trans_mean_m.setZero();
    return n;
  }();
  for (bool inverse : {false, true}) {
    for (bool given : {false, true}) {
      SolverOptions options;
      options.initial = PerturbedStart(spec);
      options.robot_noise_inverse = inverse;
      if (given) options.robot_noise = zero_mean;
      Estimate estimate;
      const SolverSummary s = Run("ceres.rp1_ml", options, problem, &estimate);
      INFO("inverse " << inverse << ", model given " << given << ": " << s.message);
      REQUIRE(s.success);
      CHECK(s.termination == rwhe::Termination::kConvergence);
      CHECK(s.message.find("sigma_px") != std::string::npos);
      CHECK(s.message.find("(settled)") != std::string::npos);
      CHECK((s.message.find("study's sigmas") != std::string::npos) == !given);
      CHECK(GeodesicAngle(estimate.tool_from_cam.linear(), spec.tool_from_cam.linear()) < 1e-6);
      CHECK(TranslationError(estimate.tool_from_cam, spec.tool_from_cam) < 1e-6);
      REQUIRE(estimate.base_from_target.has_value());
      CHECK(TranslationError(*estimate.base_from_target, spec.base_from_target) < 1e-6);
    }
  }
}

TEST_CASE("rp1_ml holds an axis of sigma 0 at its mean, and all at zero it is rp1", "[ceres]") {
  SceneSpec spec;
  spec.pixel_noise = 0.3;
  const Problem problem = MakeSyntheticProblem(spec);
  SolverOptions options;
  options.initial = PerturbedStart(spec);
  Estimate rp1, ml;
  REQUIRE(Run("ceres.rp1", options, problem, &rp1).success);
  options.robot_noise = RobotPoseNoise();  // every mean and sigma 0
  const SolverSummary s = Run("ceres.rp1_ml", options, problem, &ml);
  INFO(s.message);
  REQUIRE(s.success);
  CHECK(TranslationError(ml.tool_from_cam, rp1.tool_from_cam) < 1e-9);
  CHECK(GeodesicAngle(ml.tool_from_cam.linear(), rp1.tool_from_cam.linear()) < 1e-9);

  options.robot_noise = RobotPoseNoise::Study();
  options.robot_noise->rot_sigma_deg.x() = 0;
  CHECK(Run("ceres.rp1_ml", options, problem, &ml).success);
  options.robot_noise->trans_sigma_m.y() = -1;
  const SolverSummary bad = Run("ceres.rp1_ml", options, problem, &ml);
  CHECK_FALSE(bad.success);
  CHECK(bad.message.rfind("ceres.rp1_ml: invalid robot_noise: ", 0) == 0);
}

TEST_CASE("rp1_ml beats rp1's hand-eye translation under robot pose noise with a long lever",
          "[ceres]") {
  // The study's robot noise (rotation about the base origin, the tool ~3.5 m
  // away: mm-scale pose errors) and 0.25 px on the pixels, 20 views.
  const RobotPoseNoise model = RobotPoseNoise::Study();
  double rp1_sum = 0, ml_sum = 0;
  const int kSeeds = 6;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const SceneSpec spec = FarBoardScene(seed);
    Problem problem = MakeSyntheticProblem(spec);
    NoiseRng rng(seed, 17);
    for (View& v : problem.views) v.base_from_tool = model.Draw(&rng) * v.base_from_tool;

    SolverOptions options;
    options.initial = PerturbedStart(spec);
    options.robot_noise = model;
    Estimate rp1, ml;
    const SolverSummary s1 = Run("ceres.rp1", options, problem, &rp1);
    REQUIRE(s1.success);
    options.initial = rp1;  // the chain's start
    const SolverSummary s2 = Run("ceres.rp1_ml", options, problem, &ml);
    INFO(s2.message);
    REQUIRE(s2.success);
    const double e_rp1 = TranslationError(rp1.tool_from_cam, spec.tool_from_cam);
    const double e_ml = TranslationError(ml.tool_from_cam, spec.tool_from_cam);
    UNSCOPED_INFO("seed " << seed << ": e_t rp1 " << 1e3 * e_rp1 << " mm, rp1_ml " << 1e3 * e_ml
                          << " mm; " << s2.message);
    rp1_sum += e_rp1;
    ml_sum += e_ml;
  }
  INFO("mean e_t rp1 " << 1e3 * rp1_sum / kSeeds << " mm, rp1_ml " << 1e3 * ml_sum / kSeeds
                       << " mm");
  CHECK(ml_sum < 0.8 * rp1_sum);
}

TEST_CASE("rp1_ml with robot_noise_inverse beats rp1 on eye-to-hand data", "[ceres][eye_to_hand]") {
  // Eye-to-hand in the solvers' form: X = base_from_cam (a camera 3.6 m from
  // the base), Z = tool_from_target, A_i = tool_from_base. The robot noise
  // is drawn on the robot's base_from_tool, so A_i = A_true_i inv(N_i).
  const RobotPoseNoise model = RobotPoseNoise::Study();
  double rp1_sum = 0, ml_sum = 0;
  const int kSeeds = 6;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    SceneSpec spec;
    spec.seed = seed;
    spec.num_views = 20;
    spec.tool_from_cam =
        MakeRigid(RotationFromAxisAngle(Vec3(0.2, 2.8, -0.3)), Vec3(3.2, 1.2, 1.0));
    spec.base_from_target =
        MakeRigid(RotationFromAxisAngle(Vec3(0.1, 0.3, 0.9)), Vec3(-0.05, 0.02, 0.15));
    spec.pixel_noise = 0.25;
    Problem problem = MakeSyntheticProblem(spec);
    NoiseRng rng(seed, 29);
    for (View& v : problem.views) {
      v.base_from_tool = (model.Draw(&rng) * v.base_from_tool.inverse()).inverse();
    }
    SolverOptions options;
    options.initial = PerturbedStart(spec);
    options.robot_noise = model;
    options.robot_noise_inverse = true;
    Estimate rp1, ml;
    REQUIRE(Run("ceres.rp1", options, problem, &rp1).success);
    options.initial = rp1;
    const SolverSummary s = Run("ceres.rp1_ml", options, problem, &ml);
    INFO(s.message);
    REQUIRE(s.success);
    const double e_rp1 = TranslationError(rp1.tool_from_cam, spec.tool_from_cam);
    const double e_ml = TranslationError(ml.tool_from_cam, spec.tool_from_cam);
    UNSCOPED_INFO("seed " << seed << ": e_t rp1 " << 1e3 * e_rp1 << " mm, rp1_ml " << 1e3 * e_ml
                          << " mm");
    rp1_sum += e_rp1;
    ml_sum += e_ml;
  }
  INFO("mean e_t rp1 " << 1e3 * rp1_sum / kSeeds << " mm, rp1_ml " << 1e3 * ml_sum / kSeeds
                       << " mm");
  CHECK(ml_sum < 0.8 * rp1_sum);
}
