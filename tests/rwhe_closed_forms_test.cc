// Tests of rwhe's own closed forms (plugins/solvers/rwhe): rwhe.shah, rwhe.li,
// rwhe.andreff, and the registry contract of rwhe.tsai, rwhe.park,
// rwhe.horaud, rwhe.daniilidis (their agreement with OpenCV and the defect
// guards: hand_eye_closed_forms_test.cc). Exact recovery, clean failures, and the joint-solve
// defect of OpenCV 4.6's Li and Andreff (methods.md, "Known defects of the joint linear solves")
// shown on a near-circular pose set, where the rwhe.* forms, whose translations are solved with the
// rotations fixed, stay close.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/solver.h"
#include "test_util.h"

using namespace rwhe;

namespace {

using rwhe_test::RigidNear;
using rwhe_test::RotationError;
using rwhe_test::RunSolver;
using rwhe_test::TranslationError;

const std::vector<std::string> kClosedForms = {"rwhe.shah",      "rwhe.li",   "rwhe.andreff",
                                               "rwhe.tsai",      "rwhe.park", "rwhe.horaud",
                                               "rwhe.daniilidis"};
bool IsAxzb(const std::string& name) { return name == "rwhe.shah" || name == "rwhe.li"; }

// Camera looking at the target origin from `centre_in_target`, rolled by
// `roll` about its optical axis (z forward, x right, y down): target_from_cam.
Rigid LookAtOrigin(const Vec3& centre_in_target, double roll) {
  const Vec3 z = (-centre_in_target).normalized();
  const Vec3 up_hint = std::abs(z.dot(Vec3::UnitY())) < 0.9 ? Vec3::UnitY() : Vec3::UnitX();
  const Vec3 x = up_hint.cross(z).normalized();
  const Vec3 y = z.cross(x);
  Mat3 r;
  r << x, y, z;
  return MakeRigid(r * RotationFromAxisAngle(roll * Vec3::UnitZ()), centre_in_target);
}

// Near-circular pose set: the camera circles one board point (the target
// origin) at 0.5 m, 30 degrees off the board normal, with a small wobble in
// tilt and roll so that the motions turn about more than one axis. Robot
// poses close the loop exactly, A_i = Z inv(B_i) inv(X); then every B_i gets
// a small PnP-like error (0.3 mrad, 0.3 mm per component), the effect of
// sub-pixel corner noise. Z's lever arm is ~1.6 m, as on a robot cell.
struct CircleScene {
  Rigid tool_from_cam;
  Rigid base_from_target;
  Problem problem;
};

CircleScene NearCircularScene(uint64_t seed) {
  CircleScene scene;
  scene.tool_from_cam =
      MakeRigid(RotationFromAxisAngle(Vec3(0.1, -0.2, 1.4)), Vec3(0.03, -0.05, 0.12));
  scene.base_from_target =
      MakeRigid(RotationFromAxisAngle(Vec3(0.0, 0.1, 3.0)), Vec3(1.2, 0.9, -0.6));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const int n = 16;
  for (int i = 0; i < n; ++i) {
    const double phi = 2 * kPi * i / n;
    const double tilt = Rad(30) + Rad(3) * std::sin(3 * phi);
    const Vec3 centre =
        0.5 * Vec3(std::sin(tilt) * std::cos(phi), std::sin(tilt) * std::sin(phi), -std::cos(tilt));
    const Rigid target_from_cam = LookAtOrigin(centre, Rad(20) * std::sin(2 * phi));
    View v;
    v.name = "pose " + std::to_string(i + 1);
    v.base_from_tool = scene.base_from_target * target_from_cam * scene.tool_from_cam.inverse();
    const Vec3 w(gauss(rng), gauss(rng), gauss(rng));
    const Vec3 t(gauss(rng), gauss(rng), gauss(rng));
    v.cam_from_target =
        MakeRigid(RotationFromAxisAngle(3e-4 * w), 3e-4 * t) * target_from_cam.inverse();
    scene.problem.views.push_back(v);
  }
  return scene;
}

}  // namespace

TEST_CASE("rwhe closed forms are registered with their traits", "[classical][solver]") {
  for (const std::string& name : kClosedForms) {
    INFO(name);
    REQUIRE(SolverRegistry().Has(name));
    const SolverTraits traits = SolverRegistry().Create(name)->Traits();
    const bool axzb = IsAxzb(name);
    CHECK(traits.formulation == (axzb ? Formulation::kAXZB : Formulation::kAXXB));
    CHECK(traits.estimates_base_from_target == axzb);
    CHECK_FALSE(traits.needs_initial_guess);
    CHECK_FALSE(traits.needs_pixels);
    CHECK(traits.min_views == 3);
  }
}

TEST_CASE("rwhe closed forms recover the truth on noise-free data", "[classical][solver]") {
  const SceneSpec spec;
  const Problem problem = MakeSyntheticProblem(spec);
  for (const std::string& name : kClosedForms) {
    Estimate estimate;
    const SolverSummary summary = RunSolver(name, problem, &estimate);
    INFO(name << ": " << summary.message);
    REQUIRE(summary.success);
    CHECK_THAT(estimate.tool_from_cam, RigidNear(spec.tool_from_cam, 1e-9, 1e-9));
    if (!IsAxzb(name)) {
      CHECK_FALSE(estimate.base_from_target.has_value());
    } else {
      REQUIRE(estimate.base_from_target.has_value());
      CHECK_THAT(*estimate.base_from_target, RigidNear(spec.base_from_target, 1e-9, 1e-9));
    }
  }
}

TEST_CASE("rwhe closed forms fail cleanly on degenerate data", "[classical][solver]") {
  const Problem good = MakeSyntheticProblem(SceneSpec());
  SECTION("fewer than three views") {
    Problem problem = good;
    problem.views.resize(2);
    for (const std::string& name : kClosedForms) {
      Estimate estimate;
      SolverSummary summary;
      REQUIRE_NOTHROW(summary = RunSolver(name, problem, &estimate));
      INFO(name << ": " << summary.message);
      CHECK_FALSE(summary.success);
      CHECK_THAT(summary.message,
                 Catch::StartsWith(name + ": ") && Catch::Contains("at least 3 views, got 2"));
    }
  }
  SECTION("no motion at all") {
    Problem problem = good;
    problem.views.resize(4);
    for (View& v : problem.views) v = problem.views[0];
    for (const std::string& name : kClosedForms) {
      Estimate estimate;
      SolverSummary summary;
      REQUIRE_NOTHROW(summary = RunSolver(name, problem, &estimate));
      INFO(name << ": " << summary.message);
      CHECK_FALSE(summary.success);
      CHECK_THAT(summary.message, Catch::StartsWith(name + ": "));
      CHECK(summary.message.find('\n') == std::string::npos);
    }
  }
  SECTION("rotations about one axis only") {
    // Every tool pose turns about the base z axis: X's rotation is not
    // observable (its angle about that axis is free).
    Problem problem;
    const Rigid x = MakeRigid(RotationFromAxisAngle(Vec3(0.3, 0.2, 0.1)), Vec3(0.1, 0, 0.05));
    const Rigid z = MakeRigid(Mat3::Identity(), Vec3(1, 0, 0));
    for (int i = 0; i < 6; ++i) {
      View v;
      v.base_from_tool = MakeRigid(RotationFromAxisAngle(Rad(20 * i) * Vec3::UnitZ()),
                                   Vec3(0.1 * i, 0.05 * i * i, 0.3));
      v.cam_from_target = x.inverse() * v.base_from_tool.inverse() * z;
      problem.views.push_back(v);
    }
    for (const std::string& name : kClosedForms) {
      Estimate estimate;
      SolverSummary summary;
      REQUIRE_NOTHROW(summary = RunSolver(name, problem, &estimate));
      INFO(name << ": " << summary.message);
      CHECK_FALSE(summary.success);
      CHECK_THAT(summary.message, Catch::StartsWith(name + ": "));
    }
  }
  SECTION("non-finite poses") {
    Problem problem = good;
    problem.views[1].cam_from_target.translation()(0) = kNaN;
    for (const std::string& name : kClosedForms) {
      Estimate estimate;
      SolverSummary summary;
      REQUIRE_NOTHROW(summary = RunSolver(name, problem, &estimate));
      INFO(name << ": " << summary.message);
      CHECK_FALSE(summary.success);
      CHECK_THAT(summary.message, Catch::StartsWith(name + ": "));
    }
  }
}

TEST_CASE("on a near-circular pose set the joint solve is far off, rwhe's forms are not",
          "[classical][solver]") {
  const CircleScene scene = NearCircularScene(7);
  Estimate cv_li, rw_li, cv_andreff, rw_andreff, rw_shah;
  REQUIRE(RunSolver("opencv.li", scene.problem, &cv_li).success);
  REQUIRE(RunSolver("rwhe.li", scene.problem, &rw_li).success);
  REQUIRE(RunSolver("rwhe.shah", scene.problem, &rw_shah).success);
  REQUIRE(RunSolver("rwhe.andreff", scene.problem, &rw_andreff).success);
  const SolverSummary cv_andreff_summary = RunSolver("opencv.andreff", scene.problem, &cv_andreff);
  const double cv_li_x = TranslationError(cv_li.tool_from_cam, scene.tool_from_cam);
  const double cv_li_z = TranslationError(*cv_li.base_from_target, scene.base_from_target);
  const double rw_li_x = TranslationError(rw_li.tool_from_cam, scene.tool_from_cam);
  const double rw_li_z = TranslationError(*rw_li.base_from_target, scene.base_from_target);
  const double rw_shah_x = TranslationError(rw_shah.tool_from_cam, scene.tool_from_cam);
  const double rw_shah_z = TranslationError(*rw_shah.base_from_target, scene.base_from_target);
  const double rw_andreff_x = TranslationError(rw_andreff.tool_from_cam, scene.tool_from_cam);
  INFO("t_X / t_Z errors, mm: opencv.li "
       << 1e3 * cv_li_x << " / " << 1e3 * cv_li_z << ", rwhe.li " << 1e3 * rw_li_x << " / "
       << 1e3 * rw_li_z << ", rwhe.shah " << 1e3 * rw_shah_x << " / " << 1e3 * rw_shah_z
       << "; t_X: rwhe.andreff " << 1e3 * rw_andreff_x << ", opencv.andreff "
       << (cv_andreff_summary.success
               ? std::to_string(1e3 *
                                TranslationError(cv_andreff.tool_from_cam, scene.tool_from_cam))
               : cv_andreff_summary.message));
  // Measured (seed 7): opencv.li 640 / 1650 mm (its rotation rows' scale
  // collapses and the translations take the lever arm with it), rwhe.li
  // 5.6 / 0.33 mm (its rotations still come from the joint solve), rwhe.shah
  // 0.38 / 0.33 mm, rwhe.andreff 0.36 mm; opencv.andreff fails outright
  // (OpenCV's normalizeRotation: determinant(R) is null).
  CHECK(std::max(cv_li_x, cv_li_z) > 0.1);
  CHECK(std::max(rw_li_x, rw_li_z) < 0.010);
  CHECK(std::max(rw_shah_x, rw_shah_z) < 0.002);
  CHECK(rw_andreff_x < 0.002);
  CHECK(RotationError(rw_li.tool_from_cam, scene.tool_from_cam) < Rad(1.0));  // 0.62 deg
  CHECK(RotationError(rw_shah.tool_from_cam, scene.tool_from_cam) < Rad(0.1));
  CHECK(RotationError(rw_andreff.tool_from_cam, scene.tool_from_cam) < Rad(0.1));
}

TEST_CASE("kuka_1: rwhe closed forms beat the joint solves",
          "[classical][dataset][shared][kuka_1]") {
  if (!rwhe_test::RequireShared("kuka_1")) return;
  const Dataset dataset = LoadDataset(rwhe_test::SharedDataset("kuka_1"));
  const PreparedData data = PrepareProblem(dataset, PrepareOptions());
  // methods.md: Li 7.82 -> 2.50 px, Shah 2.531 -> 2.496 px, Andreff 2.58 -> 2.54 px
  // (measured here: 2.5052, 2.4961, 2.5352).
  const std::vector<std::pair<std::string, double>> bounds = {
      {"rwhe.li", 2.51}, {"rwhe.shah", 2.50}, {"rwhe.andreff", 2.54}};
  for (const auto& [name, bound] : bounds) {
    const MethodResult r = RunMethod(name, data.problem, dataset.ground_truth);
    INFO(name << ": " << r.message << "; rrmse " << r.OwnMetrics().rrmse_px << " px");
    REQUIRE(r.status == rwhe::MethodStatus::kOk);
    CHECK(r.OwnMetrics().rrmse_px < bound);
  }
}

TEST_CASE("kuka_3: rwhe.li's two steps beat the joint solve",
          "[classical][dataset][shared][kuka_3]") {
  if (!rwhe_test::RequireShared("kuka_3")) return;
  const Dataset dataset = LoadDataset(rwhe_test::SharedDataset("kuka_3"));
  const PreparedData data = PrepareProblem(dataset, PrepareOptions());
  // Issue 10: rwhe.li <= 2.4 px where opencv.li's joint solve gives 3.87.
  const MethodResult li = RunMethod("rwhe.li", data.problem, dataset.ground_truth);
  const MethodResult joint = RunMethod("opencv.li", data.problem, dataset.ground_truth);
  INFO("rwhe.li " << li.OwnMetrics().rrmse_px << " px, opencv.li " << joint.OwnMetrics().rrmse_px
                  << " px");
  REQUIRE(li.status == rwhe::MethodStatus::kOk);
  CHECK(li.OwnMetrics().rrmse_px <= 2.4);
  CHECK(li.OwnMetrics().rrmse_px < joint.OwnMetrics().rrmse_px);
}
