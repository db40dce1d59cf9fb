// The verdict (rwhe/verdict.h) on problems with a known cause: pixel noise
// alone, robot pose error, a weak pose set, no result.
#include "rwhe/verdict.h"

#include <catch2/catch.hpp>
#include <random>

#include "rwhe/sim/synthetic.h"

namespace {

// A calibration whose recommended method gives the true X and Z of `problem`.
rwhe::Calibration AtTheTruth(const rwhe::Problem& problem, const rwhe::SceneSpec& spec) {
  rwhe::Calibration c;
  c.data.problem = problem;
  rwhe::MethodResult r;
  r.method = "truth";
  r.status = rwhe::MethodStatus::kOk;
  rwhe::Estimate e;
  e.tool_from_cam = spec.tool_from_cam;
  e.base_from_target = spec.base_from_target;
  r.estimate = e;
  c.results.push_back(r);
  c.recommendation.index = 0;
  return c;
}

}  // namespace

TEST_CASE("verdict: pixel noise alone is the corners' own noise", "[verdict]") {
  rwhe::SceneSpec spec;
  spec.pixel_noise = 0.3;
  const rwhe::Problem problem = rwhe::MakeSyntheticProblem(spec);
  const rwhe::Verdict v = JudgeCalibration(AtTheTruth(problem, spec));
  CHECK(v.limit == "pixel_noise");
  CHECK(v.grade == "good");
  // Each coordinate 0.3 px: 0.42 px per corner, through PnP and the chain alike.
  CHECK(v.pnp_rms_px == Approx(0.3 * std::sqrt(2.0)).epsilon(0.15));
  CHECK(v.chain_rms_px == Approx(v.pnp_rms_px).epsilon(1e-12));
  CHECK(v.per_view_share < 0.01);
  CHECK_THAT(v.headline, Catch::Contains("good") && Catch::Contains("noise"));
  CHECK_FALSE(v.error_held_out);
}

TEST_CASE("verdict: errors that move whole views are the robot's pose error", "[verdict]") {
  rwhe::SceneSpec spec;
  spec.pixel_noise = 0.1;
  rwhe::Problem problem = rwhe::MakeSyntheticProblem(spec);
  // Each robot pose off by ~1 mm and ~0.05 deg, as a real arm's is.
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (rwhe::View& v : problem.views) {
    const rwhe::Vec3 w(n(rng), n(rng), n(rng)), t(n(rng), n(rng), n(rng));
    v.base_from_tool =
        v.base_from_tool *
        rwhe::MakeRigid(rwhe::RotationFromAxisAngle(w * (0.05 * M_PI / 180 / std::sqrt(3))),
                        t * (1e-3 / std::sqrt(3)));
  }
  const rwhe::Verdict v = JudgeCalibration(AtTheTruth(problem, spec));
  CHECK(v.limit == "robot_pose");
  CHECK(v.per_view_share > 0.9);
  CHECK(v.chain_rms_px > 3 * v.pnp_rms_px);
  CHECK(v.error_mm > 0.5);
  CHECK_THAT(v.reason, Catch::Contains("robot's pose") && Catch::Contains("px"));
  REQUIRE_FALSE(v.next.empty());
  CHECK_THAT(v.next[0], Catch::Contains("at rest"));
}

TEST_CASE("verdict: a weak pose set or a weak camera is said first", "[verdict]") {
  rwhe::SceneSpec spec;
  const rwhe::Problem problem = rwhe::MakeSyntheticProblem(spec);
  rwhe::Calibration c = AtTheTruth(problem, spec);
  c.advice.warnings.push_back({rwhe::PoseWarningKind::kFewViews, "only 4 views", "add views"});
  rwhe::Verdict v = JudgeCalibration(c);
  CHECK(v.limit == "pose_set");
  CHECK(v.grade == "usable");  // capped: good residuals, but from a weak set
  CHECK_THAT(v.reason, Catch::Contains("only 4 views"));
  c.data.warnings.push_back({"weak_intrinsics", "the camera is weak"});
  v = JudgeCalibration(c);
  CHECK(v.limit == "intrinsics");

  rwhe::Calibration none;
  none.recommendation.note = "no method succeeded";
  v = JudgeCalibration(none);
  CHECK(v.limit == "no_result");
  CHECK(v.grade == "poor");
}
