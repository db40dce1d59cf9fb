// Tests of the Ceres plugin (ceres.*): traits and the study's initialisation
// chain, the truth from a perturbed start on noise-free data, what the
// paper's n(E) aggregation does at and near the truth, the cost functors'
// Jacobians against ceres::GradientChecker, and clean failures.
// Ceres (through glog) defines CHECK, as Catch does: Ceres first, its CHECK
// dropped, then Catch, so that every CHECK below is Catch's.
#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#undef CHECK
#include <Eigen/Eigenvalues>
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

using rwhe_test::RotationError;
using rwhe_test::TranslationError;
using Vec6 = Eigen::Matrix<double, 6, 1>;

const std::vector<std::string> kAllCeres = {
    "ceres.xc1",       "ceres.xc2",       "ceres.zc1",       "ceres.zc2", "ceres.xc1_block",
    "ceres.xc2_block", "ceres.zc1_block", "ceres.zc2_block", "ceres.rx",  "ceres.rp1",
    "ceres.rz",        "ceres.rp1k",      "ceres.rp1_ml"};

// The registry contract's start: the truth perturbed by 10 deg and 50 mm.
Estimate PerturbedStart(const SceneSpec& spec) {
  Estimate init;
  init.tool_from_cam =
      spec.tool_from_cam *
      MakeRigid(RotationFromAxisAngle(Rad(10) * Vec3(1, 1, 0).normalized()), Vec3(0.05, 0, 0));
  init.base_from_target =
      spec.base_from_target *
      MakeRigid(RotationFromAxisAngle(Rad(10) * Vec3(0, 1, 1).normalized()), Vec3(0, 0.05, 0));
  return init;
}

SolverSummary Run(const std::string& name, const SolverOptions& options, const Problem& problem,
                  Estimate* estimate) {
  SolverSummary summary;
  SolverRegistry().Create(name)->Solve(options, problem, estimate, &summary);
  return summary;
}

SolverOptions WithStart(const Estimate& start) {
  SolverOptions options;
  options.initial = start;
  return options;
}

// Parameter blocks of the solvers (Eigen quaternion order x, y, z, w).
struct Point {
  double q_x[4], t_x[3], q_z[4], t_z[3];
  explicit Point(const Rigid& x, const Rigid& z) {
    Write(x, q_x, t_x);
    Write(z, q_z, t_z);
  }
  static void Write(const Rigid& r, double* q, double* t) {
    const Eigen::Quaterniond quaternion(r.linear());
    std::copy(quaternion.coeffs().data(), quaternion.coeffs().data() + 4, q);
    for (int k = 0; k < 3; ++k) t[k] = r.translation()(k);
  }
};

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

TEST_CASE("ceres solvers are registered with the study's traits and chain", "[solver][ceres]") {
  struct Expected {
    const char* name;
    Formulation form;
    bool pixels;
    bool z;
    const char* init;
  };
  const Expected expected[] = {
      {"ceres.xc1", Formulation::kAXXB, false, false, "opencv.li"},
      {"ceres.xc2", Formulation::kAXXB, false, false, "opencv.li"},
      {"ceres.zc1", Formulation::kAXXB, false, false, "opencv.li"},
      {"ceres.zc2", Formulation::kAXZB, false, false, "opencv.li"},
      {"ceres.xc1_block", Formulation::kAXXB, false, false, "opencv.li"},
      {"ceres.xc2_block", Formulation::kAXXB, false, false, "opencv.li"},
      {"ceres.zc1_block", Formulation::kAXXB, false, true, "opencv.li"},
      {"ceres.zc2_block", Formulation::kAXZB, false, true, "opencv.li"},
      {"ceres.rx", Formulation::kAXXB, true, false, "ceres.zc2"},
      {"ceres.rp1", Formulation::kAXZB, true, true, "ceres.zc2"},
      {"ceres.rz", Formulation::kAXZB, true, true, "ceres.zc2"},
      {"ceres.rp1k", Formulation::kAXZB, true, true, "ceres.zc2"},
      {"ceres.rp1_ml", Formulation::kAXZB, true, true, "ceres.rp1"},
  };
  for (const Expected& e : expected) {
    INFO(e.name);
    REQUIRE(SolverRegistry().Has(e.name));
    const SolverTraits t = SolverRegistry().Create(e.name)->Traits();
    CHECK(t.formulation == e.form);
    CHECK(t.needs_pixels == e.pixels);
    CHECK(t.estimates_base_from_target == e.z);
    CHECK(t.needs_initial_guess);
    CHECK(t.default_init == e.init);
    CHECK(SolverRegistry().Has(t.default_init));
  }
}

TEST_CASE("ceres solvers recover the truth from a 10 deg / 50 mm start", "[solver][ceres]") {
  SceneSpec spec;
  const Problem problem = MakeSyntheticProblem(spec);
  const Estimate start = PerturbedStart(spec);
  for (const std::string& name : kAllCeres) {
    Estimate estimate;
    const SolverSummary summary = Run(name, WithStart(start), problem, &estimate);
    INFO(summary.message);
    REQUIRE(summary.success);
    CHECK(summary.termination == rwhe::Termination::kConvergence);
    CHECK(summary.iterations > 0);
    CHECK(summary.final_cost < summary.initial_cost);
    CHECK(summary.message.rfind(name + ": LM converged in ", 0) == 0);
    CHECK(summary.message.find('\n') == std::string::npos);
    CHECK(RotationError(estimate.tool_from_cam, spec.tool_from_cam) < 1e-6);
    CHECK(TranslationError(estimate.tool_from_cam, spec.tool_from_cam) < 1e-6);
    const bool estimates_z = SolverRegistry().Create(name)->Traits().estimates_base_from_target;
    CHECK(estimate.base_from_target.has_value() == estimates_z);
    if (estimates_z) {
      CHECK(RotationError(*estimate.base_from_target, spec.base_from_target) < 1e-6);
      CHECK(TranslationError(*estimate.base_from_target, spec.base_from_target) < 1e-6);
    }
    CHECK(estimate.refined_camera.has_value() == (name == "ceres.rp1k"));
  }
}

namespace {

// Exact scenes of seeds 1..20, each with a start 10 deg / 50 mm off the
// truth (X and Z) in random directions of one generator.
struct PerturbedScene {
  SceneSpec spec;
  Problem problem;
  Estimate start;
};
std::vector<PerturbedScene> PerturbedScenes() {
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss;
  auto direction = [&] { return Vec3(gauss(rng), gauss(rng), gauss(rng)).normalized(); };
  auto perturbation = [&] {
    return MakeRigid(RotationFromAxisAngle(Rad(10) * direction()), 0.05 * direction());
  };
  std::vector<PerturbedScene> scenes;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    PerturbedScene scene;
    scene.spec.seed = seed;
    scene.problem = MakeSyntheticProblem(scene.spec);
    scene.start.tool_from_cam = scene.spec.tool_from_cam * perturbation();
    scene.start.base_from_target = scene.spec.base_from_target * perturbation();
    scenes.push_back(std::move(scene));
  }
  return scenes;
}

}  // namespace

TEST_CASE("ceres solvers reach the truth over seeds and start directions", "[solver][ceres]") {
  // 20 scenes, random 10 deg / 50 mm start directions. Measured worst cases:
  // xc1 2e-8 rad (n(E)'s kinks), xc2 3e-10, rz 6e-11 (log cosh makes the cost
  // quartic at a zero residual, so LM converges linearly), the rest <= 1e-11.
  for (const PerturbedScene& scene : PerturbedScenes()) {
    const SceneSpec& spec = scene.spec;
    const Problem& problem = scene.problem;
    const Estimate& start = scene.start;
    const uint64_t seed = spec.seed;
    for (const std::string& name : kAllCeres) {
      Estimate estimate;
      const SolverSummary summary = Run(name, WithStart(start), problem, &estimate);
      INFO("seed " << seed << ": " << summary.message);
      REQUIRE(summary.success);
      CHECK(RotationError(estimate.tool_from_cam, spec.tool_from_cam) < 1e-6);
      CHECK(TranslationError(estimate.tool_from_cam, spec.tool_from_cam) < 1e-6);
    }
  }
}

TEST_CASE("reprojection methods pair corners by id, not by list position", "[solver][ceres]") {
  SceneSpec spec;
  Problem problem = MakeSyntheticProblem(spec);
  // Shuffle every other view's corners and drop a few from the others: the
  // i -> j pairing of RX must go through the ids.
  std::mt19937 rng(3);
  for (size_t i = 0; i < problem.views.size(); ++i) {
    View& v = problem.views[i];
    std::vector<size_t> order(v.corner_ids.size());
    for (size_t k = 0; k < order.size(); ++k) order[k] = k;
    if (i % 2 == 0) {
      std::shuffle(order.begin(), order.end(), rng);
    } else {
      order.erase(order.begin(), order.begin() + 5);
    }
    View w = v;
    w.corner_ids.clear();
    w.target_points.clear();
    w.pixels.clear();
    for (size_t k : order) {
      w.corner_ids.push_back(v.corner_ids[k]);
      w.target_points.push_back(v.target_points[k]);
      w.pixels.push_back(v.pixels[k]);
    }
    v = w;
  }
  for (const std::string name :
       {"ceres.rx", "ceres.rp1", "ceres.rz", "ceres.rp1k", "ceres.rp1_ml"}) {
    Estimate estimate;
    const SolverSummary summary = Run(name, WithStart(PerturbedStart(spec)), problem, &estimate);
    INFO(summary.message);
    REQUIRE(summary.success);
    CHECK(RotationError(estimate.tool_from_cam, spec.tool_from_cam) < 1e-6);
    CHECK(TranslationError(estimate.tool_from_cam, spec.tool_from_cam) < 1e-6);
  }
}

TEST_CASE("ceres.rp1k refines K, and the distortion when asked, on raw pixels", "[solver][ceres]") {
  SceneSpec spec;
  Problem problem = MakeSyntheticProblem(spec);
  // Distort the exact projections with OpenCV's model: those are the raw pixels.
  const std::vector<double> dist = {-0.12, 0.08, 0.0015, -0.001, -0.02};
  const cc::CameraModel model{spec.camera.K(0, 0), spec.camera.K(0, 1)};
  const double intrinsics[4] = {1.0, spec.camera.K(1, 1) / model.f0, spec.camera.K(0, 2) / model.f0,
                                spec.camera.K(1, 2) / model.f0};
  for (View& v : problem.views) {
    v.raw_pixels.clear();
    for (const Vec3& w : v.target_points) {
      double uv[2] = {0.0, 0.0};
      REQUIRE(model.Project(intrinsics, dist.data(), Vec3(v.cam_from_target * w), uv));
      v.raw_pixels.emplace_back(uv[0], uv[1]);
    }
  }
  // The problem's camera, the start, is off by 1% in f and 3 px in c.
  problem.camera->K << 1.01 * spec.camera.K(0, 0), 0, spec.camera.K(0, 2) + 3,  //
      0, 0.995 * spec.camera.K(1, 1), spec.camera.K(1, 2) - 2,                  //
      0, 0, 1;
  SECTION("distortion held at the problem's") {
    problem.camera->dist = dist;
    Estimate estimate;
    const SolverSummary summary =
        Run("ceres.rp1k", WithStart(PerturbedStart(spec)), problem, &estimate);
    INFO(summary.message);
    REQUIRE(summary.success);
    REQUIRE(estimate.refined_camera);
    CHECK((estimate.refined_camera->K - spec.camera.K).cwiseAbs().maxCoeff() < 1e-6);
    CHECK(estimate.refined_camera->dist == dist);
    CHECK(RotationError(estimate.tool_from_cam, spec.tool_from_cam) < 1e-9);
    CHECK(TranslationError(estimate.tool_from_cam, spec.tool_from_cam) < 1e-9);
  }
  SECTION("distortion refined from a wrong start") {
    problem.camera->dist = {-0.1, 0.05, 0, 0, 0};
    SolverOptions options = WithStart(PerturbedStart(spec));
    options.refine_distortion = true;
    Estimate estimate;
    const SolverSummary summary = Run("ceres.rp1k", options, problem, &estimate);
    INFO(summary.message);
    REQUIRE(summary.success);
    REQUIRE(estimate.refined_camera);
    CHECK((estimate.refined_camera->K - spec.camera.K).cwiseAbs().maxCoeff() < 1e-6);
    REQUIRE(estimate.refined_camera->dist.size() == 5);
    for (int k = 0; k < 5; ++k) CHECK(std::abs(estimate.refined_camera->dist[k] - dist[k]) < 1e-6);
    CHECK(RotationError(estimate.tool_from_cam, spec.tool_from_cam) < 1e-9);
    CHECK(TranslationError(estimate.tool_from_cam, spec.tool_from_cam) < 1e-9);
  }
  SECTION("distorted camera without raw pixels fails") {
    problem.camera->dist = dist;
    for (View& v : problem.views) v.raw_pixels.clear();
    Estimate estimate;
    const SolverSummary summary =
        Run("ceres.rp1k", WithStart(PerturbedStart(spec)), problem, &estimate);
    CHECK_FALSE(summary.success);
    CHECK(summary.message.find("raw (distorted) pixels") != std::string::npos);
  }
}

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

TEST_CASE("one LM run of the released n(E) reaches the truth of exact data", "[solver][ceres]") {
  // n(E) is kinked at the truth (|e| at e = 0). Given to LM as the single
  // residual 1 + |e|, Gauss-Newton does not see |e|'s curvature: measured
  // from these starts, zc1 and zc2 crawl for 1000 iterations without
  // converging in 19 and 20 of 20 scenes, xc1 and xc2 reach 4e-10 and 7e-10
  // rad in ~100 iterations. As e with ReleasedNormLoss (the same cost), one
  // run from the start reaches 1e-11 rad (measured worst of the 20: zc1 1e-11,
  // zc2 2e-12, xc1 and xc2 <= 1e-13) in 4-5 iterations.
  for (const PerturbedScene& scene : PerturbedScenes()) {
    const SceneSpec& spec = scene.spec;
    const Problem& problem = scene.problem;
    const Estimate& start = scene.start;
    const uint64_t seed = spec.seed;
    for (const std::string name : {"ceres.xc1", "ceres.xc2", "ceres.zc1", "ceres.zc2"}) {
      Estimate estimate;
      const SolverSummary summary = Run(name, WithStart(start), problem, &estimate);
      INFO("seed " << seed << ": " << summary.message);
      REQUIRE(summary.success);
      CHECK(summary.iterations < 20);
      CHECK(summary.message.find("n(E) is non-smooth") != std::string::npos);
      // Each view or motion costs 1/2 at the truth.
      const double truth_cost =
          0.5 * (name[6] == 'x' ? problem.views.size() - 1 : problem.views.size());
      CHECK(summary.final_cost == Approx(truth_cost).epsilon(1e-12));
      CHECK(RotationError(estimate.tool_from_cam, spec.tool_from_cam) < 1e-10);
      CHECK(TranslationError(estimate.tool_from_cam, spec.tool_from_cam) < 1e-10);
      CHECK_FALSE(estimate.base_from_target.has_value());  // core's chordal average
    }
  }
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

TEST_CASE("ceres solvers fail cleanly, with a one-line reason", "[solver][ceres]") {
  SceneSpec spec;
  const Problem problem = MakeSyntheticProblem(spec);
  auto check_failure = [](const std::string& name, const SolverSummary& s, const std::string& why) {
    INFO(s.message);
    CHECK_FALSE(s.success);
    CHECK_FALSE(s.IsSolutionUsable());
    CHECK(s.message.rfind(name + ": ", 0) == 0);
    CHECK(s.message.find(why) != std::string::npos);
    CHECK(s.message.find('\n') == std::string::npos);
  };

  SECTION("no initial guess") {
    for (const std::string& name : kAllCeres) {
      Estimate estimate;
      check_failure(name, Run(name, SolverOptions(), problem, &estimate), "needs an initial guess");
    }
  }
  SECTION("pixel methods without a camera") {
    Problem poses_only = problem;
    poses_only.camera.reset();
    for (View& v : poses_only.views) {
      v.corner_ids.clear();
      v.target_points.clear();
      v.pixels.clear();
    }
    for (const std::string name :
         {"ceres.rx", "ceres.rp1", "ceres.rz", "ceres.rp1k", "ceres.rp1_ml"}) {
      Estimate estimate;
      check_failure(name, Run(name, WithStart(PerturbedStart(spec)), poses_only, &estimate),
                    "needs board corners and intrinsics");
    }
    // The pose methods do not need a camera.
    Estimate estimate;
    CHECK(Run("ceres.zc2_block", WithStart(PerturbedStart(spec)), poses_only, &estimate).success);
  }
  SECTION("fewer than three views") {
    Problem two = problem;
    two.views.resize(2);
    for (const std::string& name : kAllCeres) {
      Estimate estimate;
      check_failure(name, Run(name, WithStart(PerturbedStart(spec)), two, &estimate),
                    "needs at least 3 views");
    }
  }
  SECTION("a non-finite initial guess") {
    Estimate start = PerturbedStart(spec);
    start.tool_from_cam.translation().x() = kNaN;
    Estimate estimate;
    check_failure("ceres.rp1", Run("ceres.rp1", WithStart(start), problem, &estimate),
                  "not a finite rigid transform");
  }
  SECTION("a start that puts the board behind the camera") {
    Estimate start = PerturbedStart(spec);
    start.tool_from_cam =
        start.tool_from_cam * MakeRigid(RotationFromAxisAngle(Vec3(kPi, 0, 0)), Vec3::Zero());
    for (const std::string name :
         {"ceres.rx", "ceres.rp1", "ceres.rz", "ceres.rp1k", "ceres.rp1_ml"}) {
      Estimate estimate;
      check_failure(name, Run(name, WithStart(start), problem, &estimate),
                    "cannot be evaluated at the initial guess");
    }
  }
  SECTION("no convergence within max_iterations") {
    SolverOptions options = WithStart(PerturbedStart(spec));
    options.max_iterations = 2;
    Estimate estimate;
    const Rigid untouched = estimate.tool_from_cam;
    const SolverSummary s = Run("ceres.rz", options, problem, &estimate);
    check_failure("ceres.rz", s, "did not converge in 2 iterations");
    CHECK(s.termination == rwhe::Termination::kNoConvergence);
    CHECK(s.iterations == 2);
    CHECK(estimate.tool_from_cam.isApprox(untouched));  // no silently wrong matrix
  }
}

namespace {

// problem.h's perturbation from an estimate to the truth: truth = est *
// (Exp(dtheta), dt) in rotation, t_truth = t_est + dt.
Vec6 OwnAxesError(const Rigid& estimate, const Rigid& truth) {
  Vec6 e;
  e << AxisAngleFromRotation(estimate.linear().transpose() * truth.linear()),
      truth.translation() - estimate.translation();
  return e;
}

// A copy of the problem with Gaussian pixel noise of sigma px.
Problem WithPixelNoise(const Problem& exact, double sigma, std::mt19937_64* rng) {
  std::normal_distribution<double> gauss(0.0, sigma);
  Problem noisy = exact;
  for (View& v : noisy.views) {
    for (Vec2& p : v.pixels) p += Vec2(gauss(*rng), gauss(*rng));
  }
  return noisy;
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

TEST_CASE("ceres.rz's Newton solve ends at the minimum of Ceres' LM on the log cosh residuals",
          "[solver][ceres][rz]") {
  // RZ's estimator as the paper states it: the residuals log cosh(e), squared
  // again by the least-squares solver. Ceres' LM on that problem, started at
  // ceres.rz's end, finds no lower cost and does not move it; rz gets there
  // from the registry contract's start in a few Newton steps.
  SceneSpec spec;
  const Problem exact = MakeSyntheticProblem(spec);
  std::mt19937_64 rng(23);
  for (const double sigma : {0.3, 2.0}) {
    for (const bool fit_scale : {false, true}) {
      INFO("sigma " << sigma << " px, fit_board_scale " << fit_scale);
      const Problem noisy = WithPixelNoise(exact, sigma, &rng);
      SolverOptions options = WithStart(PerturbedStart(spec));
      options.fit_board_scale = fit_scale;
      Estimate estimate;
      const SolverSummary summary = Run("ceres.rz", options, noisy, &estimate);
      INFO(summary.message);
      REQUIRE(summary.success);
      REQUIRE(estimate.base_from_target);
      CHECK(summary.iterations <= 15);
      CHECK(estimate.board_scale.has_value() == fit_scale);

      Point at(estimate.tool_from_cam, *estimate.base_from_target);
      double scale[1] = {fit_scale ? *estimate.board_scale : 1.0};
      ceres::Problem problem;
      for (double* q : {at.q_x, at.q_z}) {
        problem.AddParameterBlock(q, 4, new ceres::EigenQuaternionManifold);
      }
      std::vector<double*> blocks = {at.q_x, at.t_x, at.q_z, at.t_z};
      if (fit_scale) blocks.push_back(scale);
      for (const View& v : noisy.views) {
        problem.AddResidualBlock(
            cc::NewViewReprojectionCost(noisy.camera->K, v.base_from_tool,
                                        cc::Corners{v.target_points, v.pixels}, true, fit_scale),
            nullptr, blocks);
      }
      double cost_at_rz = 0;
      REQUIRE(problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost_at_rz, nullptr, nullptr,
                               nullptr));
      CHECK(cost_at_rz == Approx(summary.final_cost).epsilon(1e-12));  // the same cost
      ceres::Solver::Options o;
      o.linear_solver_type = ceres::DENSE_QR;
      o.max_num_iterations = 200;
      o.function_tolerance = 1e-15;
      o.gradient_tolerance = 1e-20;
      o.parameter_tolerance = 1e-15;
      ceres::Solver::Summary lm;
      ceres::Solve(o, &problem, &lm);
      INFO(lm.BriefReport());
      CHECK(lm.final_cost >= cost_at_rz * (1 - 1e-12));
      const auto read = [](const double* q, const double* t) {
        return MakeRigid(Eigen::Quaterniond(Eigen::Map<const Eigen::Quaterniond>(q)),
                         Vec3(Eigen::Map<const Vec3>(t)));
      };
      CHECK(RotationError(read(at.q_x, at.t_x), estimate.tool_from_cam) < 1e-7);
      CHECK(TranslationError(read(at.q_x, at.t_x), estimate.tool_from_cam) < 1e-7);
      CHECK(RotationError(read(at.q_z, at.t_z), *estimate.base_from_target) < 1e-7);
      CHECK(TranslationError(read(at.q_z, at.t_z), *estimate.base_from_target) < 1e-7);
      if (fit_scale) CHECK(scale[0] == Approx(*estimate.board_scale).epsilon(1e-9));
    }
  }
}
