// The Ceres plugin's cost functors (plugins/solvers/ceres/ceres_costs.h,
// ceres_costs.cc): the paper's n(E) as released, log cosh and rz's per-pixel
// cost with their exact derivatives, and every functor's Jacobians against
// ceres::GradientChecker.
// Ceres (through glog) defines CHECK, as Catch does: Ceres first, its CHECK
// dropped, then Catch, so that every CHECK below is Catch's.
#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#undef CHECK

#include <algorithm>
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

// Probes a cost function whose quaternion blocks are those at the listed
// positions with ceres::GradientChecker and returns, over the parameter
// blocks, the largest normwise relative error of the tangent-space Jacobian,
// max |J - J_numeric| / max |J|. (GradientChecker's own verdict is entrywise
// relative, which flags the entries that are exactly zero, e.g. dD/dt,
// where its 1e-16 rounding meets autodiff's 1e-17.) A block listed in
// `unused` must have a zero Jacobian, numerically too (zc1's q_z under the
// released n(E)).
// GradientChecker differentiates by Ridders' method from a first step of
// ridders_step times the parameter; n(E)'s |e| is probed with a smaller one
// than its default 1e-2, which is not small beside |e| at a generic point.
double Probe(const ceres::CostFunction& cost, const std::vector<const double*>& parameters,
             const std::vector<bool>& is_quaternion, double ridders_step = 1e-2,
             const std::vector<bool>& unused = {}) {
  ceres::EigenQuaternionManifold quaternion;
  std::vector<const ceres::Manifold*> manifolds;
  for (bool q : is_quaternion) manifolds.push_back(q ? &quaternion : nullptr);
  ceres::NumericDiffOptions numeric;
  numeric.ridders_relative_initial_step_size = ridders_step;
  ceres::GradientChecker checker(&cost, &manifolds, numeric);
  ceres::GradientChecker::ProbeResults results;
  checker.Probe(parameters.data(), 1e-6, &results);
  REQUIRE(results.return_value);
  REQUIRE(results.local_jacobians.size() == parameters.size());
  double worst = 0;
  for (size_t b = 0; b < parameters.size(); ++b) {
    const ceres::Matrix& j = results.local_jacobians[b];
    const ceres::Matrix& n = results.local_numeric_jacobians[b];
    CHECK(j.allFinite());
    if (b < unused.size() && unused[b]) {
      CHECK(j.cwiseAbs().maxCoeff() == 0.0);
      CHECK(n.cwiseAbs().maxCoeff() < 1e-9);
      continue;
    }
    REQUIRE(j.maxCoeff() - j.minCoeff() > 0);  // a block that matters
    worst = std::max(worst, (j - n).cwiseAbs().maxCoeff() / j.cwiseAbs().maxCoeff());
  }
  INFO(results.error_log);
  CHECK(worst < 1e-6);
  return worst;
}

// A generic (non-truth) point: 3 deg and 20 mm off on X and Z.
Point GenericPoint(const SceneSpec& spec) {
  return Point(
      spec.tool_from_cam * MakeRigid(RotationFromAxisAngle(Rad(3) * Vec3(1, -2, 1).normalized()),
                                     Vec3(0.02, -0.01, 0.005)),
      spec.base_from_target * MakeRigid(RotationFromAxisAngle(Rad(3) * Vec3(2, 1, -1).normalized()),
                                        Vec3(-0.01, 0.02, 0.01)));
}

}  // namespace

TEST_CASE("n(E) as released: 1 + |e|, as the residual e with a loss, blind to the rotation block",
          "[solver][ceres]") {
  CHECK(cc::ReleasedNorm<double>(Vec3::Zero()) == 1.0);
  CHECK(cc::ReleasedNorm<double>(Vec3(0.003, -0.004, 0.0)) == Approx(1.005).epsilon(1e-15));
  // The translation norm has a finite (zero) derivative at 0 under autodiff.
  using Jet = ceres::Jet<double, 3>;
  const Eigen::Matrix<Jet, 3, 1> zero(Jet(0.0, 0), Jet(0.0, 1), Jet(0.0, 2));
  const Jet norm = cc::SafeNorm(zero);
  CHECK(norm.a == 0.0);
  CHECK(norm.v.allFinite());

  // The loss makes Ceres' cost 1/2 rho(|e|^2) the released 1/2 n(E)^2, with
  // rho' and rho'' its derivatives in s = |e|^2 (finite at e = 0).
  const cc::ReleasedNormLoss loss;
  for (const double n : {0.0, 1e-6, 0.004, 0.3}) {
    const double s = n * n;
    double rho[3], above[3], below[3];
    loss.Evaluate(s, rho);
    CHECK(rho[0] == Approx(std::pow(cc::ReleasedNorm<double>(Vec3(n, 0, 0)), 2)).epsilon(1e-15));
    CHECK(std::isfinite(rho[1]));
    CHECK(std::isfinite(rho[2]));
    if (n < 1e-5) continue;
    const double h = 1e-4 * s;
    loss.Evaluate(s + h, above);
    loss.Evaluate(s - h, below);
    CHECK(rho[1] == Approx((above[0] - below[0]) / (2 * h)).epsilon(1e-6));
    CHECK(rho[2] == Approx((above[1] - below[1]) / (2 * h)).epsilon(1e-6));
  }

  // At the truth of exact data every e vanishes: every n(E) is 1.
  SceneSpec spec;
  const Problem problem = MakeSyntheticProblem(spec);
  const View& v = problem.views[2];
  const Point truth(spec.tool_from_cam, spec.base_from_target);
  double e[3];
  const cc::ViewCost<cc::Residual::kZc2, cc::Aggregation::kTranslation> zc2(v.base_from_tool,
                                                                            v.cam_from_target);
  REQUIRE(zc2(truth.q_x, truth.t_x, truth.q_z, truth.t_z, e));
  CHECK(Vec3(e[0], e[1], e[2]).norm() < 1e-12);
  const Motion m = ConsecutiveMotions(problem)[4];
  const cc::MotionCost<cc::Residual::kXc1, cc::Aggregation::kTranslation> xc1(m.tool_j_from_tool_i,
                                                                              m.cam_j_from_cam_i);
  REQUIRE(xc1(truth.q_x, truth.t_x, e));
  CHECK(Vec3(e[0], e[1], e[2]).norm() < 1e-12);

  // zc1: inv(A_i) Z - X B_i has the translation R_Ai^T (t_Z - t_Ai) - R_X t_Bi
  // - t_X, without Z's rotation: any R_Z gives the same residual.
  const cc::ViewCost<cc::Residual::kZc1, cc::Aggregation::kTranslation> zc1(v.base_from_tool,
                                                                            v.cam_from_target);
  const Point off = GenericPoint(spec);
  Point spun = off;
  Point::Write(MakeRigid(RotationFromAxisAngle(Vec3(1.0, -0.5, 2.0)), Vec3::Zero()), spun.q_z,
               spun.t_z);
  std::copy(off.t_z, off.t_z + 3, spun.t_z);
  double e_off[3], e_spun[3];
  REQUIRE(zc1(off.q_x, off.t_x, off.q_z, off.t_z, e_off));
  REQUIRE(zc1(spun.q_x, spun.t_x, spun.q_z, spun.t_z, e_spun));
  CHECK(Vec3(e_off[0], e_off[1], e_off[2]).norm() > 1e-3);
  for (int k = 0; k < 3; ++k) CHECK(e_spun[k] == Approx(e_off[k]).epsilon(1e-14));
  // zc2: inv(A_i) - X B_i inv(Z) has the translation ... + R_X R_Bi R_Z^T t_Z:
  // Z enters only through R_Z^T t_Z, so a Z turned about the origin with
  // R_Z^T t_Z kept gives the same residual.
  const cc::ViewCost<cc::Residual::kZc2, cc::Aggregation::kTranslation> zc2_off(v.base_from_tool,
                                                                                v.cam_from_target);
  const Rigid z_off = MakeRigid(Eigen::Quaterniond(off.q_z[3], off.q_z[0], off.q_z[1], off.q_z[2]),
                                Vec3(off.t_z[0], off.t_z[1], off.t_z[2]));
  const Mat3 turn = RotationFromAxisAngle(Vec3(0.4, 0.1, -0.3));
  Point::Write(MakeRigid(Mat3(turn * z_off.linear()), Vec3(turn * z_off.translation())), spun.q_z,
               spun.t_z);
  REQUIRE(zc2_off(off.q_x, off.t_x, off.q_z, off.t_z, e_off));
  REQUIRE(zc2_off(spun.q_x, spun.t_x, spun.q_z, spun.t_z, e_spun));
  for (int k = 0; k < 3; ++k) CHECK(e_spun[k] == Approx(e_off[k]).margin(1e-14));
  // So ceres.zc2 solves on that 3-vector, the base origin in the target
  // frame p = -R_Z^T t_Z: the same residual, also with a board scale.
  const Vec3 origin = -(z_off.linear().transpose() * z_off.translation());
  const cc::Zc2OriginCost zc2_origin(v.base_from_tool, v.cam_from_target);
  double e_origin[3];
  REQUIRE(zc2_origin(off.q_x, off.t_x, origin.data(), e_origin));
  for (int k = 0; k < 3; ++k) CHECK(e_origin[k] == Approx(e_off[k]).margin(1e-14));
  const double s = 1.03;
  REQUIRE(zc2_off.Scaled(s, off.q_x, off.t_x, off.q_z, off.t_z, e_off));
  REQUIRE(zc2_origin.Scaled(s, off.q_x, off.t_x, origin.data(), e_origin));
  for (int k = 0; k < 3; ++k) CHECK(e_origin[k] == Approx(e_off[k]).margin(1e-14));
  // The translation-only n(E) residuals equal the full 3x4 difference's
  // translation column (the _block residual's last 3 entries times L).
  double block[12];
  const cc::ViewCost<cc::Residual::kZc2, cc::Aggregation::kBlock> zc2_block(v.base_from_tool,
                                                                            v.cam_from_target);
  REQUIRE(zc2_block(off.q_x, off.t_x, off.q_z, off.t_z, block));
  REQUIRE(zc2_off(off.q_x, off.t_x, off.q_z, off.t_z, e_off));
  for (int k = 0; k < 3; ++k) CHECK(e_off[k] == Approx(block[9 + k]).margin(1e-14));
  const cc::MotionCost<cc::Residual::kXc2, cc::Aggregation::kTranslation> xc2(m.tool_j_from_tool_i,
                                                                              m.cam_j_from_cam_i);
  const cc::MotionCost<cc::Residual::kXc2, cc::Aggregation::kBlock> xc2_block(m.tool_j_from_tool_i,
                                                                              m.cam_j_from_cam_i);
  REQUIRE(xc2(off.q_x, off.t_x, e_off));
  REQUIRE(xc2_block(off.q_x, off.t_x, block));
  CHECK(Vec3(e_off[0], e_off[1], e_off[2]).norm() > 1e-3);
  for (int k = 0; k < 3; ++k) CHECK(e_off[k] == Approx(block[9 + k]).margin(1e-14));
}

TEST_CASE("log(cosh(x)) is overflow-safe with the exact derivative at 0", "[solver][ceres]") {
  for (double x : {-20.0, -3.0, -0.5, -1e-4, 0.0, 1e-4, 0.5, 3.0, 20.0}) {
    CHECK(cc::LogCosh(x) == Approx(std::log(std::cosh(x))).margin(1e-15));
  }
  CHECK(cc::LogCosh(1e4) == Approx(1e4 - std::log(2.0)));
  CHECK(std::isfinite(cc::LogCosh(1e300)));
  using Jet = ceres::Jet<double, 1>;
  for (double x : {-5.0, -0.3, 0.0, 0.3, 5.0}) {
    const Jet y = cc::LogCosh(Jet(x, 0));
    CHECK(y.v[0] == Approx(std::tanh(x)).margin(1e-15));
  }
}

TEST_CASE("cost functor Jacobians pass ceres::GradientChecker", "[solver][ceres]") {
  SceneSpec spec;
  const Problem problem = MakeSyntheticProblem(spec);
  const std::vector<Motion> motions = ConsecutiveMotions(problem);
  Point p = GenericPoint(spec);
  const std::vector<const double*> x_only = {p.q_x, p.t_x};
  const std::vector<const double*> x_and_z = {p.q_x, p.t_x, p.q_z, p.t_z};
  const Motion& m = motions[2];
  const View& v = problem.views[3];

  SECTION("pose residuals, n(E) and block") {
    using namespace cc;
    const Rigid& a = m.tool_j_from_tool_i;
    const Rigid& b = m.cam_j_from_cam_i;
    std::vector<std::unique_ptr<ceres::CostFunction>> motion_costs, view_costs;
    motion_costs.emplace_back(NewMotionCost<Residual::kXc1, Aggregation::kTranslation>(a, b));
    motion_costs.emplace_back(NewMotionCost<Residual::kXc2, Aggregation::kTranslation>(a, b));
    motion_costs.emplace_back(NewMotionCost<Residual::kXc1, Aggregation::kBlock>(a, b, 0.3));
    motion_costs.emplace_back(NewMotionCost<Residual::kXc2, Aggregation::kBlock>(a, b, 0.3));
    const Rigid& base_from_tool = v.base_from_tool;
    const Rigid& cam_from_target = v.cam_from_target;
    view_costs.emplace_back(
        NewViewCost<Residual::kZc1, Aggregation::kTranslation>(base_from_tool, cam_from_target));
    view_costs.emplace_back(
        NewViewCost<Residual::kZc2, Aggregation::kTranslation>(base_from_tool, cam_from_target));
    view_costs.emplace_back(
        NewViewCost<Residual::kZc1, Aggregation::kBlock>(base_from_tool, cam_from_target, 0.5));
    view_costs.emplace_back(
        NewViewCost<Residual::kZc2, Aggregation::kBlock>(base_from_tool, cam_from_target, 0.5));
    for (size_t k = 0; k < motion_costs.size(); ++k) {
      const double step = k < 2 ? 1e-5 : 1e-2;  // n(E) first, then block
      CHECK(Probe(*motion_costs[k], x_only, {true, false}, step) < 1e-6);
    }
    for (size_t k = 0; k < view_costs.size(); ++k) {
      const double step = k < 2 ? 1e-5 : 1e-2;
      // zc1's n(E) does not depend on Z's rotation.
      const std::vector<bool> unused = {false, false, k == 0, false};
      CHECK(Probe(*view_costs[k], x_and_z, {true, false, true, false}, step, unused) < 1e-6);
    }
  }

  SECTION("RX, rp1 and RZ") {
    const View& vi = problem.views[m.i];
    const View& vj = problem.views[m.j];
    cc::Corners motion_corners;
    for (size_t k = 0; k < vi.target_points.size(); ++k) {
      motion_corners.points.push_back(vi.cam_from_target * vi.target_points[k]);
      motion_corners.pixels.push_back(vj.pixels[k]);  // same ids in synthetic views
    }
    const std::unique_ptr<ceres::CostFunction> rx(
        cc::NewMotionReprojectionCost(problem.camera->K, m.tool_j_from_tool_i, motion_corners));
    CHECK(Probe(*rx, x_only, {true, false}) < 1e-6);
    for (bool log_cosh : {false, true}) {
      const std::unique_ptr<ceres::CostFunction> rp(cc::NewViewReprojectionCost(
          problem.camera->K, v.base_from_tool, {v.target_points, v.pixels}, log_cosh));
      // log cosh turns within about a pixel of e = 0, where Ridders' default
      // first step (tens of pixels here) lands on the other side.
      const double step = log_cosh ? 1e-5 : 1e-2;
      CHECK(Probe(*rp, x_and_z, {true, false, true, false}, step) < 1e-6);
    }
  }

  SECTION("rp1k with intrinsics and distortion") {
    const cc::CameraModel model{1000.0, 0.5};
    const double intrinsics[4] = {1.002, 0.998, 0.641, 0.479};
    const double dist[5] = {-0.12, 0.08, 0.0015, -0.001, -0.02};
    const std::unique_ptr<ceres::CostFunction> rp1k(
        cc::NewViewCameraReprojectionCost(model, v.base_from_tool, {v.target_points, v.pixels}));
    CHECK(Probe(*rp1k, {p.q_x, p.t_x, p.q_z, p.t_z, intrinsics, dist},
                {true, false, true, false, false, false}) < 1e-6);
  }
}

TEST_CASE("rz's cost of one pixel coordinate, 1/2 log cosh^2, with its exact derivatives",
          "[solver][ceres][rz]") {
  // psi(e) = 1/2 L^2, psi' = L tanh, psi'' = tanh^2 + L sech^2, L = log cosh e.
  for (double e : {-45.0, -20.0, -19.99, -3.0, -1.0, -0.2, -1e-3, 1e-3, 0.7, 0.999, 1.001, 5.0,
                   19.99, 20.0, 45.0}) {
    INFO("e = " << e);
    const cc::LogCoshSquared psi = cc::LogCoshSquaredOf(e);
    const double l = std::log(std::cosh(e)), t = std::tanh(e);
    // Against the direct formulas (log(cosh) itself loses digits below 1e-2).
    const double tolerance = std::abs(e) < 1e-2 ? 1e-9 : 1e-13;
    CHECK(psi.value == Approx(0.5 * l * l).epsilon(tolerance));
    CHECK(psi.first == Approx(l * t).epsilon(tolerance));
    CHECK(psi.second == Approx(t * t + l * (1.0 - t * t)).epsilon(tolerance));
    CHECK(psi.second > 0);
    // Each the derivative of the one before (central differences).
    const double h = 1e-5 * std::abs(e);
    const cc::LogCoshSquared up = cc::LogCoshSquaredOf(e + h), down = cc::LogCoshSquaredOf(e - h);
    CHECK((up.value - down.value) / (2 * h) == Approx(psi.first).epsilon(1e-7).margin(1e-12));
    CHECK((up.first - down.first) / (2 * h) == Approx(psi.second).epsilon(1e-7).margin(1e-12));
  }
  // Near 0: the series e^2 / 8 (value), e^3 / 2, 3 e^2 / 2, without cancellation.
  for (double e : {1e-8, -1e-5}) {
    const cc::LogCoshSquared psi = cc::LogCoshSquaredOf(e);
    CHECK(psi.value == Approx(e * e * e * e / 8).epsilon(1e-9));
    CHECK(psi.first == Approx(e * e * e / 2).epsilon(1e-9));
    CHECK(psi.second == Approx(1.5 * e * e).epsilon(1e-9));
  }
  const cc::LogCoshSquared zero = cc::LogCoshSquaredOf(0.0);
  CHECK(zero.value == 0.0);
  CHECK(zero.first == 0.0);
  CHECK(zero.second == 0.0);
  CHECK(cc::LogCoshSquaredOf(1e100).first == Approx(1e100));  // no overflow in L or tanh
  CHECK(std::isnan(cc::LogCoshSquaredOf(kNaN).value));
}
