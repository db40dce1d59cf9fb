// The Ceres plugin's uncertainty (plugins/solvers/ceres/ceres_uncertainty.cc):
// Ceres' quaternion manifold's step, rp1's Jacobian covariance about the
// estimates' own axes, its predicted sigma against the Monte-Carlo spread,
// and which methods report one.
// Ceres (through glog) defines CHECK, as Catch does: Ceres first, its CHECK
// dropped, then Catch, so that every CHECK below is Catch's.
#include <ceres/ceres.h>
#undef CHECK

#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "ceres_costs.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/solver.h"
#include "test_util.h"

using namespace rwhe;
namespace cc = rwhe::ceres_costs;

namespace {

using Point = rwhe_test::CeresPoint;
using rwhe_test::kAllCeres;
using rwhe_test::PerturbedStart;
using rwhe_test::Run;
using rwhe_test::WithPixelNoise;
using rwhe_test::WithStart;
using Vec6 = Eigen::Matrix<double, 6, 1>;

// problem.h's perturbation from an estimate to the truth: truth = est *
// (Exp(dtheta), dt) in rotation, t_truth = t_est + dt.
Vec6 OwnAxesError(const Rigid& estimate, const Rigid& truth) {
  Vec6 e;
  e << AxisAngleFromRotation(estimate.linear().transpose() * truth.linear()),
      truth.translation() - estimate.translation();
  return e;
}

// A copy with each camera pose B_i moved by a random rotation and
// translation of about deg and mm (per axis, Gaussian), for the pose costs.
Problem WithPoseNoise(const Problem& exact, double deg, double mm, std::mt19937_64* rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  const auto draw = [&] { return Vec3(gauss(*rng), gauss(*rng), gauss(*rng)); };
  Problem noisy = exact;
  for (View& v : noisy.views) {
    v.cam_from_target =
        MakeRigid(RotationFromAxisAngle(Rad(deg) * draw()), 1e-3 * mm * draw()) * v.cam_from_target;
  }
  return noisy;
}

}  // namespace

TEST_CASE("Ceres 2.1's EigenQuaternionManifold::Plus rotates by 2|d| in the parent frame",
          "[solver][ceres][uncertainty]") {
  // The solvers turn the tangent covariance into problem.h's right
  // perturbation with dtheta = 2 R^T d on this ground.
  const Rigid x = DefaultToolFromCam();
  Point p(x, x);
  const double d[3] = {1e-3, -2e-3, 0.5e-3};
  double moved[4];
  ceres::EigenQuaternionManifold manifold;
  REQUIRE(manifold.Plus(p.q_x, d, moved));
  const Mat3 r_moved =
      Eigen::Quaterniond(moved[3], moved[0], moved[1], moved[2]).toRotationMatrix();
  const Vec3 delta(d[0], d[1], d[2]);
  const Mat3 left = RotationFromAxisAngle(2.0 * delta) * x.linear();
  const Mat3 right = x.linear() * RotationFromAxisAngle(2.0 * x.linear().transpose() * delta);
  CHECK((r_moved - left).cwiseAbs().maxCoeff() < 1e-14);
  CHECK((r_moved - right).cwiseAbs().maxCoeff() < 1e-14);
  CHECK(GeodesicAngle(r_moved, RotationFromAxisAngle(delta) * x.linear()) > 1e-3);
}

TEST_CASE("rp1's Jacobian covariance is s^2 (J^T J)^-1 about the estimates' own axes",
          "[solver][ceres][uncertainty]") {
  // An independent Jacobian: central differences of rp1's residuals in
  // problem.h's parameters, R = R_est Exp(dtheta), t = t_est + dt, for X
  // and Z, at the solver's optimum of a small noisy problem.
  SceneSpec spec;
  spec.num_views = 5;
  std::mt19937_64 rng(5);
  const Problem problem = WithPixelNoise(MakeSyntheticProblem(spec), 0.5, &rng);
  Estimate estimate;
  const SolverSummary summary =
      Run("ceres.rp1", WithStart(PerturbedStart(spec)), problem, &estimate);
  INFO(summary.message);
  REQUIRE(summary.success);
  REQUIRE(estimate.uncertainty);
  CHECK(estimate.uncertainty->source == UncertaintySource::kJacobian);
  REQUIRE(estimate.uncertainty->base_from_target);

  auto residuals = [&](const Eigen::Matrix<double, 12, 1>& delta) {
    const auto perturb = [](const Rigid& a, const Vec3& dtheta, const Vec3& dt) {
      return MakeRigid(Mat3(a.linear() * RotationFromAxisAngle(dtheta)),
                       Vec3(a.translation() + dt));
    };
    const Point at(perturb(estimate.tool_from_cam, delta.segment<3>(0), delta.segment<3>(3)),
                   perturb(*estimate.base_from_target, delta.segment<3>(6), delta.segment<3>(9)));
    std::vector<double> all;
    for (const View& v : problem.views) {
      const cc::ViewReprojectionCost cost(problem.camera->K, v.base_from_tool,
                                          {v.target_points, v.pixels}, false);
      std::vector<double> r(2 * v.target_points.size());
      REQUIRE(cost(at.q_x, at.t_x, at.q_z, at.t_z, r.data()));
      all.insert(all.end(), r.begin(), r.end());
    }
    return Eigen::VectorXd(Eigen::Map<Eigen::VectorXd>(all.data(), all.size()));
  };
  const Eigen::VectorXd r0 = residuals(Eigen::Matrix<double, 12, 1>::Zero());
  Eigen::MatrixXd jacobian(r0.size(), 12);
  for (int k = 0; k < 12; ++k) {
    Eigen::Matrix<double, 12, 1> step = Eigen::Matrix<double, 12, 1>::Zero();
    step(k) = 1e-6;
    jacobian.col(k) = (residuals(step) - residuals(-step)) / 2e-6;
  }
  const double variance = r0.squaredNorm() / (r0.size() - 12);
  const Eigen::MatrixXd expected = variance * (jacobian.transpose() * jacobian).inverse();
  const Mat6 x_expected = expected.topLeftCorner<6, 6>();
  const Mat6 z_expected = expected.bottomRightCorner<6, 6>();
  INFO("expected X\n" << x_expected << "\nsolver X\n" << estimate.uncertainty->tool_from_cam);
  CHECK((estimate.uncertainty->tool_from_cam - x_expected).norm() < 1e-5 * x_expected.norm());
  CHECK((*estimate.uncertainty->base_from_target - z_expected).norm() < 1e-5 * z_expected.norm());
}

TEST_CASE("rp1's predicted sigma of X agrees with the Monte-Carlo spread under pixel noise",
          "[solver][ceres][uncertainty]") {
  // 12 views, 0.5 px noise, 80 trials of the same scene; the error about the
  // estimate's own axes (rad, m) per component.
  SceneSpec spec;
  const Problem exact = MakeSyntheticProblem(spec);
  Estimate truth;
  truth.tool_from_cam = spec.tool_from_cam;
  truth.base_from_target = spec.base_from_target;
  std::mt19937_64 rng(11);
  constexpr int kTrials = 80;
  Vec6 sum_squares_x = Vec6::Zero(), sum_variance_x = Vec6::Zero();
  Vec6 sum_squares_z = Vec6::Zero(), sum_variance_z = Vec6::Zero();
  int inside_x = 0, inside_z = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const Problem noisy = WithPixelNoise(exact, 0.5, &rng);
    Estimate estimate;
    const SolverSummary summary = Run("ceres.rp1", WithStart(truth), noisy, &estimate);
    INFO("trial " << trial << ": " << summary.message);
    REQUIRE(summary.success);
    REQUIRE(estimate.uncertainty);
    REQUIRE(estimate.uncertainty->base_from_target);
    const Vec6 ex = OwnAxesError(estimate.tool_from_cam, spec.tool_from_cam);
    const Vec6 ez = OwnAxesError(*estimate.base_from_target, spec.base_from_target);
    const Vec6 vx = estimate.uncertainty->tool_from_cam.diagonal();
    const Vec6 vz = estimate.uncertainty->base_from_target->diagonal();
    sum_squares_x += ex.cwiseAbs2();
    sum_squares_z += ez.cwiseAbs2();
    sum_variance_x += vx;
    sum_variance_z += vz;
    for (int k = 0; k < 6; ++k) {
      inside_x += std::abs(ex(k)) < 1.96 * std::sqrt(vx(k));
      inside_z += std::abs(ez(k)) < 1.96 * std::sqrt(vz(k));
    }
  }
  const Vec6 ratio_x = (sum_variance_x.array() / sum_squares_x.array()).sqrt();
  const Vec6 ratio_z = (sum_variance_z.array() / sum_squares_z.array()).sqrt();
  const double coverage_x = inside_x / (6.0 * kTrials);
  const double coverage_z = inside_z / (6.0 * kTrials);
  INFO("predicted / Monte-Carlo sigma, X: " << ratio_x.transpose()
                                            << "; Z: " << ratio_z.transpose());
  INFO("95% coverage X " << coverage_x << ", Z " << coverage_z);
  for (int k = 0; k < 6; ++k) {
    CHECK(std::abs(ratio_x(k) - 1.0) < 0.3);
    CHECK(std::abs(ratio_z(k) - 1.0) < 0.3);
  }
  CHECK(coverage_x >= 0.90);
  CHECK(coverage_x <= 0.99);
  CHECK(coverage_z >= 0.90);
  CHECK(coverage_z <= 0.99);
}

TEST_CASE("least-squares methods report a Jacobian covariance, n(E) methods none",
          "[solver][ceres][uncertainty]") {
  SceneSpec spec;
  std::mt19937_64 rng(3);
  const Problem problem =
      WithPoseNoise(WithPixelNoise(MakeSyntheticProblem(spec), 0.5, &rng), 0.1, 0.5, &rng);
  for (const std::string& name : kAllCeres) {
    Estimate estimate;
    const SolverSummary summary = Run(name, WithStart(PerturbedStart(spec)), problem, &estimate);
    INFO(summary.message);
    REQUIRE(summary.success);
    const bool n_of_e =
        name == "ceres.xc1" || name == "ceres.xc2" || name == "ceres.zc1" || name == "ceres.zc2";
    REQUIRE(estimate.uncertainty.has_value() == !n_of_e);
    if (n_of_e) continue;
    const Uncertainty& u = *estimate.uncertainty;
    CHECK(u.source == UncertaintySource::kJacobian);
    CHECK(u.base_from_target.has_value() == estimate.base_from_target.has_value());
    std::vector<Mat6> covariances = {u.tool_from_cam};
    if (u.base_from_target) covariances.push_back(*u.base_from_target);
    for (const Mat6& c : covariances) {
      CHECK(c.allFinite());
      CHECK((c - c.transpose()).norm() <= 1e-9 * c.norm());
      CHECK(Eigen::SelfAdjointEigenSolver<Mat6>(c).eigenvalues().minCoeff() > 0);
      // Under 0.5 px: sub-degree and sub-centimetre 1-sigmas.
      for (int k = 0; k < 3; ++k) CHECK(std::sqrt(c(k, k)) < Rad(1));
      for (int k = 3; k < 6; ++k) CHECK(std::sqrt(c(k, k)) < 0.01);
    }
  }
}
