// Pose-set advice (rwhe/pose_advice.h): the numbers on hand-built pose sets
// with a known answer, and the warnings on the weak sets users record most
// often (too few views, small rotations, every motion about one axis).
#include "rwhe/pose_advice.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>

#include "rwhe/sim/synthetic.h"
#include "test_util.h"

using namespace rwhe;

namespace {

// A camera 0.5 m in front of the board's centre looking at it (target frame:
// the camera on the board's -z side, optical axis +z along the target's z).
Rigid FrontView() {
  const Mat3 r = RotationFromAxisAngle(Vec3(0, 0, 0));
  return MakeRigid(r, Vec3(0.12, 0.075, -0.5));
}

// Views with the given camera orientations (target_from_cam rotations as
// FrontView() * Exp(turn_i), turn_i in the camera frame) and camera centres
// moved by `shift_i` (target frame): B_i = inv(target_from_cam_i) and
// A_i = Z target_from_cam_i inv(X), so that A_i X B_i = Z exactly.
Problem ProblemFromTurns(const std::vector<Vec3>& turns, const std::vector<Vec3>& shifts = {}) {
  const Rigid x = DefaultToolFromCam(), z = DefaultBaseFromTarget();
  Problem p;
  for (size_t i = 0; i < turns.size(); ++i) {
    Rigid target_from_cam = FrontView();
    target_from_cam.linear() = target_from_cam.linear() * RotationFromAxisAngle(turns[i]);
    if (i < shifts.size()) target_from_cam.translation() += shifts[i];
    View v;
    v.name = "pose " + std::to_string(i + 1);
    v.cam_from_target = target_from_cam.inverse();
    v.base_from_tool = z * target_from_cam * x.inverse();
    p.views.push_back(v);
  }
  return p;
}

// Deterministic pseudo-random numbers in [-1, 1].
double Wobble(int i, int k) { return std::sin(12.9898 * i + 78.233 * k + 0.5); }

bool Has(const PoseSetAdvice& a, PoseWarningKind kind) {
  return std::any_of(a.warnings.begin(), a.warnings.end(),
                     [&](const PoseWarning& w) { return w.kind == kind; });
}

std::string Describe(const PoseSetAdvice& a) {
  std::string s;
  for (const std::string& line : PoseAdviceLines(a)) s += line + "\n";
  return s;
}

// The camera frame's unit axis k.
Vec3 Axis(int k) { return Vec3::Unit(k); }

// 12 views turned by -50..60 deg about camera axis k, with up to
// `wobble_deg` about the other two and the camera centres moved a few cm.
Problem OneAxisProblem(int k, double wobble_deg) {
  std::vector<Vec3> turns, shifts;
  for (int i = 0; i < 12; ++i) {
    Vec3 t =
        Rad(wobble_deg) * (Wobble(i, 1) * Axis((k + 1) % 3) + Wobble(i, 2) * Axis((k + 2) % 3));
    t += Rad(-50 + 10 * i) * Axis(k);
    turns.push_back(t);
    shifts.push_back(0.05 * Vec3(Wobble(i, 3), Wobble(i, 4), Wobble(i, 5)));
  }
  return ProblemFromTurns(turns, shifts);
}

}  // namespace

TEST_CASE("pose advice: rotation spread on a known set", "[core][pose_advice]") {
  // Turns about the camera's z axis of 0, 10, 20 and 40 deg.
  const Problem p =
      ProblemFromTurns({Vec3::Zero(), Rad(10) * Axis(2), Rad(20) * Axis(2), Rad(40) * Axis(2)});
  const PoseSetAdvice a = AdvisePoseSet(p);
  CHECK(a.num_views == 4);
  CHECK(a.consecutive.count == 3);
  CHECK(a.consecutive.min_deg == Approx(10));
  CHECK(a.consecutive.median_deg == Approx(10));
  CHECK(a.consecutive.max_deg == Approx(20));
  // Pairs: 10 20 40 10 30 20, median of 20 and 20.
  CHECK(a.pairs.count == 6);
  CHECK(a.pairs.min_deg == Approx(10));
  CHECK(a.pairs.median_deg == Approx(20));
  CHECK(a.pairs.max_deg == Approx(40));
  CHECK(a.distinct_orientations == 4);
  // One axis: the second and third singular values vanish.
  CHECK(a.axis_singular_values[0] == Approx(1));
  CHECK(a.axis_singular_values[1] == Approx(0).margin(1e-6));
  CHECK(a.axis_score == Approx(0).margin(1e-6));
  CHECK(a.dominant_axis == CameraAxis::kZ);
  CHECK(std::abs(a.dominant_direction.z()) == Approx(1));
  CHECK(a.dominant_direction.z() > 0);  // sign fixed: largest component positive
}

TEST_CASE("pose advice: a diverse 12-view set gives no warning", "[core][pose_advice]") {
  SceneSpec spec;  // 12 views, tilts up to 35 deg, rolls up to 45 deg
  const Problem p = MakeSyntheticProblem(spec);
  REQUIRE(p.views.size() == 12);
  const PoseSetAdvice a = AdvisePoseSet(p);
  INFO(Describe(a));
  CHECK(a.warnings.empty());
  CHECK_FALSE(a.Weak());
  CHECK(a.num_views == 12);
  CHECK(a.pairs.max_deg > 30);
  CHECK(a.axis_score > 0.3);
  CHECK(a.condition_number < 5);
  // Cameras 0.35-0.6 m from the board centre, tilted up to 35 deg.
  CHECK(a.board_distance_m > 0.35);
  CHECK(a.board_distance_m < 0.6);
  CHECK(a.translation_spread > 0.3);
  const std::vector<std::string> lines = PoseAdviceLines(a);
  REQUIRE(!lines.empty());
  CHECK(lines.front() == "pose set: 12 views, 12 tool orientations");
  CHECK(lines.back() == "  no weakness found");
}

TEST_CASE("pose advice: motions about one camera axis warn and name it", "[core][pose_advice]") {
  for (int k = 0; k < 3; ++k) {
    const PoseSetAdvice a = AdvisePoseSet(OneAxisProblem(k, 1.0));
    INFO("axis " << k << "\n" << Describe(a));
    CHECK(a.dominant_axis == static_cast<CameraAxis>(k));
    CHECK(a.axis_singular_values[1] < 0.1);
    CHECK(a.condition_number > 100);
    REQUIRE(a.warnings.size() == 1);
    const PoseWarning& w = a.warnings[0];
    CHECK(w.kind == PoseWarningKind::kParallelAxes);
    const std::string name = CameraAxisName(static_cast<CameraAxis>(k));
    CHECK_THAT(w.message, Catch::Contains("nearly parallel") &&
                              Catch::Contains("about the camera's " + name + " axis"));
    const std::string others[3] = {"y and z", "x and z", "x and y"};
    CHECK(w.advice == "add views rotated about the camera's " + others[k] + " axes");
  }
}

TEST_CASE("pose advice: motions about two axes are enough", "[core][pose_advice]") {
  // Tilts about the camera's x and y axes only, no roll: the axes lie in a
  // plane (but for the small z turn of composing two tilts), the weakest
  // direction is the camera's z axis, and X is still well determined (Tsai
  // & Lenz), so no warning.
  std::vector<Vec3> turns;
  for (int i = 0; i < 12; ++i) {
    const double phi = 2 * kPi * i / 12.0;
    turns.push_back(Rad(25) * Vec3(std::cos(phi), std::sin(phi), 0));
  }
  const PoseSetAdvice a = AdvisePoseSet(ProblemFromTurns(turns));
  INFO(Describe(a));
  CHECK(a.axis_score < 0.2);
  CHECK(a.weakest_axis == CameraAxis::kZ);
  CHECK(a.axis_singular_values[1] > 0.9);
  CHECK(a.condition_number < 2.5);
  CHECK(a.warnings.empty());
}

TEST_CASE("pose advice: 4 views warn about the count", "[core][pose_advice]") {
  SceneSpec spec;
  spec.num_views = 4;
  const PoseSetAdvice a = AdvisePoseSet(MakeSyntheticProblem(spec));
  INFO(Describe(a));
  REQUIRE(!a.warnings.empty());
  const PoseWarning& w = a.warnings[0];
  CHECK(w.kind == PoseWarningKind::kFewViews);
  CHECK(w.message == "only 4 views");
  CHECK(w.advice == "add views: 8-12 views are recommended");
  CHECK(std::string(PoseWarningKindName(w.kind)) == "few_views");
}

TEST_CASE("pose advice: rotations of a few degrees warn about the spread", "[core][pose_advice]") {
  // 12 views turned by at most 2 deg about varied axes: every pair within 4 deg.
  std::vector<Vec3> turns, shifts;
  for (int i = 0; i < 12; ++i) {
    turns.push_back(Rad(2) * Vec3(Wobble(i, 1), Wobble(i, 2), Wobble(i, 3)).normalized() *
                    std::abs(Wobble(i, 4)));
    shifts.push_back(0.1 * Vec3(Wobble(i, 5), Wobble(i, 6), 0));
  }
  const PoseSetAdvice a = AdvisePoseSet(ProblemFromTurns(turns, shifts));
  INFO(Describe(a));
  CHECK(a.pairs.max_deg < 5);
  CHECK(Has(a, PoseWarningKind::kSmallRotations));
  CHECK_FALSE(Has(a, PoseWarningKind::kFewViews));
  for (const PoseWarning& w : a.warnings) {
    if (w.kind != PoseWarningKind::kSmallRotations) continue;
    CHECK_THAT(w.message, Catch::StartsWith("rotations span only "));
    CHECK(w.advice == "rotate the tool over 30 deg or more between views");
  }
}

TEST_CASE("pose advice: pose-only problems work", "[core][pose_advice]") {
  SceneSpec spec;
  const Problem with_corners = MakeSyntheticProblem(spec);
  Problem poses_only;
  for (const View& v : with_corners.views) {
    View p;
    p.name = v.name;
    p.base_from_tool = v.base_from_tool;
    p.cam_from_target = v.cam_from_target;
    poses_only.views.push_back(p);
  }
  REQUIRE_FALSE(poses_only.HasPixels());
  const PoseSetAdvice a = AdvisePoseSet(with_corners);
  const PoseSetAdvice b = AdvisePoseSet(poses_only);
  INFO(Describe(b));
  CHECK(b.warnings.empty());
  // Rotations are the same; the distance is taken to the target origin
  // (a corner of the board) instead of the corners' centroid.
  CHECK(b.pairs.median_deg == a.pairs.median_deg);
  CHECK(b.axis_score == a.axis_score);
  CHECK(b.condition_number == a.condition_number);
  CHECK(b.camera_span_m == a.camera_span_m);
  CHECK(b.board_distance_m > 0.3);
  CHECK(b.board_distance_m < 0.7);
}

TEST_CASE("pose advice: deterministic, and pairs do not depend on the order",
          "[core][pose_advice]") {
  SceneSpec spec;
  spec.num_views = 10;
  Problem p = MakeSyntheticProblem(spec);
  const PoseSetAdvice a = AdvisePoseSet(p);
  const PoseSetAdvice again = AdvisePoseSet(p);
  CHECK(PoseAdviceLines(a) == PoseAdviceLines(again));
  CHECK(a.axis_score == again.axis_score);
  std::reverse(p.views.begin(), p.views.end());
  const PoseSetAdvice reversed = AdvisePoseSet(p);
  CHECK(reversed.pairs.median_deg == Approx(a.pairs.median_deg));
  CHECK(reversed.pairs.max_deg == Approx(a.pairs.max_deg));
  CHECK(reversed.axis_score == Approx(a.axis_score));
  CHECK(reversed.condition_number == Approx(a.condition_number));
  CHECK(reversed.camera_span_m == Approx(a.camera_span_m));
}

TEST_CASE("pose advice: empty and single-view problems", "[core][pose_advice]") {
  const PoseSetAdvice none = AdvisePoseSet(Problem());
  CHECK(none.num_views == 0);
  CHECK(none.pairs.count == 0);
  CHECK(std::isnan(none.pairs.max_deg));
  CHECK(std::isnan(none.condition_number));
  REQUIRE(none.warnings.size() == 1);
  CHECK(none.warnings[0].kind == PoseWarningKind::kFewViews);
  // 4 lines of numbers, the warning, and what a good set looks like.
  const std::vector<std::string> lines = PoseAdviceLines(none);
  REQUIRE(lines.size() == 6);
  CHECK_THAT(lines[5], Catch::Contains("8-12 views with rotations over 30 deg"));

  const PoseSetAdvice one = AdvisePoseSet(ProblemFromTurns({Vec3::Zero()}));
  CHECK(one.num_views == 1);
  CHECK(std::isnan(one.axis_score));
  CHECK(one.camera_span_m == 0);
  REQUIRE(one.warnings.size() == 1);
  CHECK(one.warnings[0].kind == PoseWarningKind::kFewViews);
}

TEST_CASE("pose advice: a lowered axis threshold lets the condition number warn",
          "[core][pose_advice]") {
  // Motions about the camera's x axis, wobbling by up to 6 deg about y and z.
  const Problem p = OneAxisProblem(0, 6.0);
  PoseAdviceThresholds t;
  const PoseSetAdvice strict = AdvisePoseSet(p, t);
  INFO(Describe(strict));
  CHECK(Has(strict, PoseWarningKind::kParallelAxes));
  CHECK_FALSE(Has(strict, PoseWarningKind::kIllConditioned));
  t.min_second_axis = 0.05;
  const PoseSetAdvice lowered = AdvisePoseSet(p, t);
  INFO(Describe(lowered));
  CHECK_FALSE(Has(lowered, PoseWarningKind::kParallelAxes));
  REQUIRE(Has(lowered, PoseWarningKind::kIllConditioned));
  CHECK(lowered.condition_number > t.max_condition);
  CHECK(lowered.dominant_axis == CameraAxis::kX);
  CHECK(lowered.weakest_axis != CameraAxis::kX);
  for (const PoseWarning& w : lowered.warnings) {
    if (w.kind != PoseWarningKind::kIllConditioned) continue;
    CHECK_THAT(w.message, Catch::StartsWith("the rotation system is ill-conditioned (condition "
                                            "number "));
    CHECK(w.advice == std::string("add views rotated about the camera's ") +
                          CameraAxisName(lowered.weakest_axis) + " axis");
  }
}

TEST_CASE("pose advice: views of one orientation count once", "[core][pose_advice]") {
  // Two views translated at the same orientation, a third turned by 10 deg.
  const Problem p = ProblemFromTurns({Vec3::Zero(), Vec3::Zero(), Rad(10) * Axis(0)},
                                     {Vec3::Zero(), Vec3(0.1, 0, 0), Vec3::Zero()});
  const PoseSetAdvice a = AdvisePoseSet(p);
  CHECK(a.distinct_orientations == 2);
  CHECK(a.pairs.min_deg == Approx(0).margin(1e-9));
  CHECK(a.camera_span_m == Approx(0.1));
}
