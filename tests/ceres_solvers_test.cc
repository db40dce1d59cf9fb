// Tests of the Ceres plugin (ceres.*): traits and the study's initialisation
// chain, the truth from a perturbed start on noise-free data, what the
// paper's n(E) aggregation does at and near the truth, the cost functors'
// Jacobians against ceres::GradientChecker, and clean failures.
// Ceres (through glog) defines CHECK, as Catch does: Ceres first, its CHECK
// dropped, then Catch, so that every CHECK below is Catch's.
#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#undef CHECK
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "ceres_costs.h"
#include "test_util.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/solver.h"

using namespace rwhe;
namespace cc = rwhe::ceres_costs;

namespace {

using rwhe_test::RotationError;
using rwhe_test::TranslationError;

const std::vector<std::string> kAllCeres = {
    "ceres.xc1",       "ceres.xc2",       "ceres.zc1",       "ceres.zc2",
    "ceres.xc1_block", "ceres.xc2_block", "ceres.zc1_block", "ceres.zc2_block",
    "ceres.rx",        "ceres.rp1",       "ceres.rz",        "ceres.rp1k",
    "ceres.rp1_ml"};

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
// where its 1e-16 rounding meets autodiff's 1e-17.)
// GradientChecker differentiates by Ridders' method from a first step of
// ridders_step times the parameter. Its default, 1e-2, reaches across the
// kinks and the trace(D) = 0 jump of n(E) from a generic point (it then
// reports 0.9 relative error for a Jacobian that central differences with a
// 1e-6 step confirm), so the n(E) costs are probed with a smaller step.
double Probe(const ceres::CostFunction& cost, const std::vector<const double*>& parameters,
             const std::vector<bool>& is_quaternion, double ridders_step = 1e-2) {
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
    REQUIRE(j.maxCoeff() - j.minCoeff() > 0);  // a block that matters
    worst = std::max(worst, (j - n).cwiseAbs().maxCoeff() / j.cwiseAbs().maxCoeff());
  }
  INFO(results.error_log);
  CHECK(worst < 1e-6);
  return worst;
}

// A generic (non-truth) point: 3 deg and 20 mm off on X and Z.
Point GenericPoint(const SceneSpec& spec) {
  return Point(spec.tool_from_cam *
                   MakeRigid(RotationFromAxisAngle(Rad(3) * Vec3(1, -2, 1).normalized()),
                             Vec3(0.02, -0.01, 0.005)),
               spec.base_from_target *
                   MakeRigid(RotationFromAxisAngle(Rad(3) * Vec3(2, 1, -1).normalized()),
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
      {"ceres.zc1", Formulation::kAXXB, false, true, "opencv.li"},
      {"ceres.zc2", Formulation::kAXZB, false, true, "opencv.li"},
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
    CHECK(summary.termination == "CONVERGENCE");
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

TEST_CASE("ceres solvers reach the truth over seeds and start directions", "[solver][ceres]") {
  // 20 scenes, random 10 deg / 50 mm start directions. Measured worst cases:
  // xc1 2e-8 rad (n(E)'s kinks), xc2 3e-10, rz 6e-11 (log cosh makes the cost
  // quartic at a zero residual, so LM converges linearly), the rest <= 1e-11.
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss;
  auto direction = [&] { return Vec3(gauss(rng), gauss(rng), gauss(rng)).normalized(); };
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    SceneSpec spec;
    spec.seed = seed;
    const Problem problem = MakeSyntheticProblem(spec);
    Estimate start;
    auto perturbation = [&] {
      return MakeRigid(RotationFromAxisAngle(Rad(10) * direction()), 0.05 * direction());
    };
    start.tool_from_cam = spec.tool_from_cam * perturbation();
    start.base_from_target = spec.base_from_target * perturbation();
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
  for (const std::string& name :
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
      double uv[2];
      REQUIRE(model.Project(intrinsics, dist.data(), Vec3(v.cam_from_target * w), uv));
      v.raw_pixels.emplace_back(uv[0], uv[1]);
    }
  }
  // The problem's camera, the start, is off by 1% in f and 3 px in c.
  problem.camera->K << 1.01 * spec.camera.K(0, 0), 0, spec.camera.K(0, 2) + 3,  //
      0, 0.995 * spec.camera.K(1, 1), spec.camera.K(1, 2) - 2,                   //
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

TEST_CASE("n(E): 0.5 at the truth, never below, and a jump across trace 0", "[solver][ceres]") {
  // RotationMatrixToQuaternion on a zero block takes its trace >= 0 branch:
  // w = sqrt(0 + 1) / 2, so n(0) = 0.5, not 0.
  CHECK(cc::PaperNorm<double>(Mat3::Zero(), Vec3::Zero()) == 0.5);
  // |q(D)| >= 0.5 for every D: the truth is each residual's minimum.
  std::mt19937 rng(1);
  std::normal_distribution<double> gauss;
  for (int k = 0; k < 1000; ++k) {
    Mat3 d;
    for (int i = 0; i < 9; ++i) d(i) = 0.1 * gauss(rng);
    CHECK(cc::PaperNorm<double>(d, Vec3::Zero()) >= 0.5);
  }
  // Across trace(D) = 0 the two branches disagree for a non-rotation block:
  // D = diag(2a, -a, -a) + eps I gives 0.5 (+O(eps)) on the trace >= 0 side
  // and sqrt(1 + 4a) / 2 on the other. n is discontinuous there.
  const double a = 0.01;
  const Mat3 d = Vec3(2 * a, -a, -a).asDiagonal();
  const double above = cc::PaperNorm<double>(d + 1e-9 * Mat3::Identity(), Vec3::Zero());
  const double below = cc::PaperNorm<double>(d - 1e-9 * Mat3::Identity(), Vec3::Zero());
  CHECK(above == Approx(0.5).margin(1e-8));
  CHECK(below == Approx(0.5 * std::sqrt(1 + 4 * a)).margin(1e-8));
  CHECK(below - above > 0.009);
  // The translation norm has a finite (zero) derivative at 0 under autodiff.
  using Jet = ceres::Jet<double, 3>;
  const Eigen::Matrix<Jet, 3, 1> zero(Jet(0.0, 0), Jet(0.0, 1), Jet(0.0, 2));
  const Jet norm = cc::SafeNorm(zero);
  CHECK(norm.a == 0.0);
  CHECK(norm.v.allFinite());
}

// One LM run on the summed n(E) view costs of zc1 or zc2 from a start, as
// the study ran it; returns the end (X, Z) and its cost.
template <cc::Residual kResidual>
double SingleViewCostRun(const Problem& problem, const Estimate& start, Rigid* x, Rigid* z) {
  Point p(start.tool_from_cam, *start.base_from_target);
  ceres::Problem lm;
  for (double* q : {p.q_x, p.q_z}) lm.AddParameterBlock(q, 4, new ceres::EigenQuaternionManifold);
  for (const View& v : problem.views) {
    lm.AddResidualBlock(
        cc::NewViewCost<kResidual, cc::Aggregation::kPaperNorm>(v.base_from_tool, v.cam_from_target),
        nullptr, p.q_x, p.t_x, p.q_z, p.t_z);
  }
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_QR;
  o.function_tolerance = o.parameter_tolerance = 1e-12;
  o.gradient_tolerance = 1e-20;
  o.max_num_iterations = 1000;
  ceres::Solver::Summary summary;
  ceres::Solve(o, &lm, &summary);
  const auto read = [](const double* q, const double* t) {
    return MakeRigid(Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized(),
                     Vec3(t[0], t[1], t[2]));
  };
  *x = read(p.q_x, p.t_x);
  *z = read(p.q_z, p.t_z);
  return summary.final_cost;
}

TEST_CASE("one LM run of the paper's zc1 / zc2 stalls on a fold; the methods' second start "
          "reaches the truth",
          "[solver][ceres]") {
  // On exact data the truth minimises every n(E) (each residual 0.5, cost
  // N / 8 in Ceres' 1/2 sum r^2), but n is kinked there and jumps where
  // RotationMatrixToQuaternion changes branch (see the test above). From the
  // 10 deg / 50 mm start a single LM run, as in the study, creeps onto such
  // a fold and stops ("parameter tolerance reached") at a point of higher
  // cost, although the cost falls all the way along the straight path from
  // there to the truth: measured 0.06 rad / 26 mm (zc1) and 0.08 rad / 29 mm
  // (zc2) off X; from a 0.3 deg start still ~2.5e-3 rad off. Where it stops,
  // one view's D sits on a branch switch: zc1 on a tie of the two largest
  // diagonal entries (with trace(D) < 0), zc2 on trace(D) = 0. So ceres.zc1
  // and ceres.zc2 minimise the same cost from a second start too, their
  // smooth block twin's optimum, and keep the lower end: the truth here.
  SceneSpec spec;
  const Problem problem = MakeSyntheticProblem(spec);
  const double truth_cost = problem.views.size() * 0.5 * 0.5 * 0.5;
  for (const std::string name : {"ceres.zc1", "ceres.zc2"}) {
    INFO(name);
    Rigid x, z;
    const double stalled_cost =
        name == "ceres.zc1"
            ? SingleViewCostRun<cc::Residual::kZc1>(problem, PerturbedStart(spec), &x, &z)
            : SingleViewCostRun<cc::Residual::kZc2>(problem, PerturbedStart(spec), &x, &z);
    CHECK(stalled_cost > truth_cost + 1e-3);
    CHECK(RotationError(x, spec.tool_from_cam) > 1e-2);
    CHECK(RotationError(x, spec.tool_from_cam) < Rad(10));
    // The fold: the smallest distance of a view's D to a branch switch.
    double closest = 1.0;
    for (const View& v : problem.views) {
      const Rigid tool_from_base = v.base_from_tool.inverse();
      const Mat3 d = name == "ceres.zc1"
                         ? Mat3((tool_from_base * z).linear() - (x * v.cam_from_target).linear())
                         : Mat3(tool_from_base.linear() -
                                (x * v.cam_from_target * z.inverse()).linear());
      Vec3 diagonal = d.diagonal();
      std::sort(diagonal.data(), diagonal.data() + 3);
      closest = std::min(closest, name == "ceres.zc1" && d.trace() < 0
                                      ? diagonal(2) - diagonal(1)
                                      : std::abs(d.trace()));
    }
    CHECK(closest < 1e-9);

    // The method: both starts, the lower end kept, and said so.
    Estimate estimate;
    const SolverSummary summary = Run(name, WithStart(PerturbedStart(spec)), problem, &estimate);
    INFO(summary.message);
    REQUIRE(summary.success);
    CHECK(summary.message.find("kept the " + name + "_block start") != std::string::npos);
    CHECK(summary.message.find("n(E) is non-smooth") != std::string::npos);
    CHECK(summary.final_cost < stalled_cost - 1e-3);
    CHECK(summary.final_cost == Approx(truth_cost).epsilon(1e-9));
    CHECK(RotationError(estimate.tool_from_cam, spec.tool_from_cam) < 1e-9);
    CHECK(TranslationError(estimate.tool_from_cam, spec.tool_from_cam) < 1e-9);
    CHECK(RotationError(*estimate.base_from_target, spec.base_from_target) < 1e-9);
    CHECK(TranslationError(*estimate.base_from_target, spec.base_from_target) < 1e-9);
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
    // Generic data too: on exact data trace(A_ij - X B_ij inv(X)) = tr(R_Aij) -
    // tr(R_Bij) = 0 for every X (conjugation keeps the trace), so xc2's n(E)
    // sits on the branch boundary of RotationMatrixToQuaternion and rounding
    // picks the branch. One degree of noise on A_ij moves it off.
    const Rigid one_degree = MakeRigid(RotationFromAxisAngle(Rad(1) * Vec3::UnitY()), Vec3::Zero());
    const Rigid a = m.tool_j_from_tool_i * one_degree;
    const Rigid& b = m.cam_j_from_cam_i;
    std::vector<std::unique_ptr<ceres::CostFunction>> motion_costs, view_costs;
    motion_costs.emplace_back(NewMotionCost<Residual::kXc1, Aggregation::kPaperNorm>(a, b));
    motion_costs.emplace_back(NewMotionCost<Residual::kXc2, Aggregation::kPaperNorm>(a, b));
    motion_costs.emplace_back(NewMotionCost<Residual::kXc1, Aggregation::kBlock>(a, b, 0.3));
    motion_costs.emplace_back(NewMotionCost<Residual::kXc2, Aggregation::kBlock>(a, b, 0.3));
    const Rigid& base_from_tool = v.base_from_tool;
    const Rigid& cam_from_target = v.cam_from_target;
    view_costs.emplace_back(
        NewViewCost<Residual::kZc1, Aggregation::kPaperNorm>(base_from_tool, cam_from_target));
    view_costs.emplace_back(
        NewViewCost<Residual::kZc2, Aggregation::kPaperNorm>(base_from_tool, cam_from_target));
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
      CHECK(Probe(*view_costs[k], x_and_z, {true, false, true, false}, step) < 1e-6);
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
    for (const std::string& name :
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
    for (const std::string& name :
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
    CHECK(s.termination == "NO_CONVERGENCE");
    CHECK(s.iterations == 2);
    CHECK(estimate.tool_from_cam.isApprox(untouched));  // no silently wrong matrix
  }
}
