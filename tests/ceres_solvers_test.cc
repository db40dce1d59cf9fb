// Tests of the Ceres plugin's solvers (plugins/solvers/ceres/ceres_solvers.cc,
// ceres.*): traits and the study's initialisation chain, the truth from a
// perturbed start on noise-free data, pairing by corner id, rp1k's camera,
// one LM run of the released n(E), and clean failures. The cost functors are
// in ceres_costs_test.cc, the covariances in ceres_uncertainty_test.cc,
// rz's Newton solve in ceres_rz_test.cc.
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

using rwhe_test::kAllCeres;
using rwhe_test::PerturbedStart;
using rwhe_test::RotationError;
using rwhe_test::Run;
using rwhe_test::TranslationError;
using rwhe_test::WithStart;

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
