// SolveMethod and RunMethod (solve.h): one method on a problem, checked and
// scored.
#include "rwhe/solve.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <stdexcept>

#include "rwhe/metrics.h"
#include "rwhe/registry.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

namespace {

rwhe::Problem Scene(int views) {
  rwhe::SceneSpec spec;
  spec.num_views = views;
  spec.pixel_noise = 0.2;
  return rwhe::MakeSyntheticProblem(spec);
}

}  // namespace

TEST_CASE("SolveMethod: an X-only method gets Z by the chordal average, unscored", "[solve]") {
  const rwhe::Problem p = Scene(12);
  const rwhe::MethodResult r = rwhe::SolveMethod("opencv.park", p, rwhe::SolverOptions());
  REQUIRE(r.status == rwhe::MethodStatus::kOk);
  REQUIRE(r.estimate);
  REQUIRE(r.estimate->base_from_target);
  CHECK_FALSE(r.base_from_target_estimated);
  CHECK(r.form == rwhe::Formulation::kAXXB);
  // Z is the chordal average of A_i X B_i, to the last bit.
  const rwhe::Rigid z = rwhe::AverageBaseFromTarget(p, r.estimate->tool_from_cam);
  CHECK(r.estimate->base_from_target->matrix() == z.matrix());
  CHECK_THAT(r.estimate->tool_from_cam,
             rwhe_test::RigidNear(rwhe::DefaultToolFromCam(), 2e-3, 2e-3));
  // No scoring: the metrics and the per-view errors stay empty.
  CHECK(std::isnan(r.metrics_axxb.e_rR_deg));
  CHECK(std::isnan(r.metrics_axzb.rrmse_px));
  CHECK(r.view_rrmse_px.empty());
}

TEST_CASE("RunMethod: the estimate of SolveMethod, scored in both forms and against the truth",
          "[solve]") {
  const rwhe::Problem p = Scene(12);
  const rwhe::GroundTruth truth{rwhe::DefaultToolFromCam(), rwhe::DefaultBaseFromTarget()};
  const rwhe::MethodResult solved = rwhe::SolveMethod("opencv.park", p, rwhe::SolverOptions());
  const rwhe::MethodResult r = rwhe::RunMethod("opencv.park", p, truth);
  REQUIRE(r.status == rwhe::MethodStatus::kOk);
  REQUIRE(solved.estimate);
  CHECK(r.estimate->tool_from_cam.matrix() == solved.estimate->tool_from_cam.matrix());
  CHECK(r.view_rrmse_px.size() == p.views.size());
  // 0.2 px of noise: a fraction of a pixel of reprojection error, and X
  // within a few tenths of a millimetre and hundredths of a degree.
  CHECK(r.metrics_axzb.rrmse_px > 0.05);
  CHECK(r.metrics_axzb.rrmse_px < 1.0);
  CHECK(r.metrics_axxb.e_aR_deg < 0.1);
  CHECK(r.metrics_axxb.e_at_mm < 2.0);
  CHECK(r.metrics_axzb.e_at_mm == r.metrics_axxb.e_at_mm);
}

TEST_CASE("SolveMethod: skipped without pixels, failed with too few views, unknown names throw",
          "[solve]") {
  rwhe::Problem pose_only = Scene(12);
  pose_only.camera.reset();
  for (const std::string& name : rwhe::SolverRegistry().Names()) {
    if (!rwhe::SolverRegistry().Create(name)->Traits().needs_pixels) continue;
    const rwhe::MethodResult r = rwhe::SolveMethod(name, pose_only, rwhe::SolverOptions());
    INFO(name);
    CHECK(r.status == rwhe::MethodStatus::kSkipped);
    CHECK_FALSE(r.estimate);
  }
  const rwhe::Problem two = Scene(2);
  const rwhe::MethodResult few = rwhe::SolveMethod("opencv.park", two, rwhe::SolverOptions());
  CHECK(few.status == rwhe::MethodStatus::kFailed);
  CHECK(few.message == "needs at least 3 views");
  CHECK_THROWS(rwhe::SolveMethod("no.such_method", two, rwhe::SolverOptions()));
  CHECK(std::string(rwhe::MethodStatusName(rwhe::MethodStatus::kSkipped)) == "skipped");
}
