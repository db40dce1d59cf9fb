#include "rwhe/pose_advice.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "rwhe/linalg.h"
#include "stats.h"
#include "text.h"

namespace rwhe {

namespace {

AngleSpread SpreadOf(const std::vector<double>& angles_rad) {
  AngleSpread s;
  s.count = static_cast<int>(angles_rad.size());
  if (angles_rad.empty()) return s;
  s.min_deg = Deg(*std::min_element(angles_rad.begin(), angles_rad.end()));
  s.max_deg = Deg(*std::max_element(angles_rad.begin(), angles_rad.end()));
  s.median_deg = Deg(Median(angles_rad));
  return s;
}

// The camera axis with the largest component of a unit direction (sign
// irrelevant); ties go to the earlier axis.
CameraAxis NearestCameraAxis(const Vec3& d) {
  int best = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(d[k]) > std::abs(d[best])) best = k;
  return static_cast<CameraAxis>(best);
}

// A direction with a fixed sign (largest component positive), so that the
// reported vectors do not depend on the eigen solver's choice of sign.
Vec3 Oriented(const Vec3& d) {
  const int k = static_cast<int>(NearestCameraAxis(d));
  return d[k] < 0 ? Vec3(-d) : d;
}

// "the camera's x and y axes": the two axes other than `axis`.
std::string OtherAxes(CameraAxis axis) {
  std::string names;
  for (CameraAxis a : {CameraAxis::kX, CameraAxis::kY, CameraAxis::kZ}) {
    if (a == axis) continue;
    names += names.empty() ? std::string(CameraAxisName(a)) + " and " : CameraAxisName(a);
  }
  return "the camera's " + names + " axes";
}

std::string Or(double v, int digits) {
  if (std::isinf(v)) return "inf";
  return std::isfinite(v) ? FixedText(v, digits) : "n/a";
}

std::string SpreadText(const AngleSpread& s) {
  return Or(s.min_deg, 1) + " / " + Or(s.median_deg, 1) + " / " + Or(s.max_deg, 1) + " deg";
}

// Axis diversity and conditioning from the camera motions of all pairs.
void AnalyseAxes(const Problem& problem, PoseSetAdvice* advice) {
  Mat3 scatter = Mat3::Zero();  // W^T W = sum w^2 n n^T
  int motions = 0;
  for (size_t i = 0; i < problem.views.size(); ++i) {
    for (size_t j = i + 1; j < problem.views.size(); ++j) {
      const Rigid b = problem.views[j].cam_from_target * problem.views[i].cam_from_target.inverse();
      const Vec3 aa = AxisAngleFromRotation(b.linear());
      const double angle = aa.norm();
      ++motions;
      if (angle < 1e-12) continue;
      const Vec3 a = (2.0 * std::sin(0.5 * angle) / angle) * aa;  // w n, w = 2 sin(theta / 2)
      scatter += a * a.transpose();
    }
  }
  if (motions == 0) return;
  // Eigenvalues ascending: s3^2 <= s2^2 <= s1^2.
  const SymmetricEigenResult<3> eig = SymmetricEigen<3>(scatter);
  const Vec3 lambda = eig.values.cwiseMax(0.0);
  const double s1 = std::sqrt(lambda[2]), s2 = std::sqrt(lambda[1]), s3 = std::sqrt(lambda[0]);
  if (!(s1 > 0)) return;  // no motion rotates: nothing to say about axes
  advice->axis_singular_values = Vec3(1.0, s2 / s1, s3 / s1);
  advice->axis_score = s3 / s1;
  advice->dominant_direction = Oriented(eig.vectors.col(2));
  advice->weakest_direction = Oriented(eig.vectors.col(0));
  advice->dominant_axis = NearestCameraAxis(advice->dominant_direction);
  advice->weakest_axis = NearestCameraAxis(advice->weakest_direction);
  // N = trace(S) I - S: eigenvalues s2^2 + s3^2 (smallest) .. s1^2 + s2^2.
  const double n_min = lambda[1] + lambda[0], n_max = lambda[2] + lambda[1];
  advice->condition_number =
      n_min > 1e-12 * n_max ? n_max / n_min : std::numeric_limits<double>::infinity();
}

void AnalyseTranslations(const Problem& problem, PoseSetAdvice* advice) {
  if (problem.views.empty()) return;
  Vec3 centre = Vec3::Zero();
  int points = 0;
  for (const View& v : problem.views) {
    for (const Vec3& p : v.target_points) centre += p;
    points += static_cast<int>(v.target_points.size());
  }
  if (points > 0) centre /= points;
  std::vector<Vec3> eyes;  // camera centres, target frame
  std::vector<double> distances;
  for (const View& v : problem.views) {
    eyes.push_back(v.cam_from_target.inverse().translation());
    distances.push_back((eyes.back() - centre).norm());
  }
  double span = 0;
  for (size_t i = 0; i < eyes.size(); ++i)
    for (size_t j = i + 1; j < eyes.size(); ++j) span = std::max(span, (eyes[i] - eyes[j]).norm());
  advice->camera_span_m = span;
  advice->board_distance_m = Median(distances);
  if (advice->board_distance_m > 0) advice->translation_spread = span / advice->board_distance_m;
}

void AddWarnings(const PoseAdviceThresholds& t, PoseSetAdvice* a) {
  if (a->num_views < t.min_views) {
    a->warnings.push_back(
        {PoseWarningKind::kFewViews, "only " + std::to_string(a->num_views) + " views",
         "add views: " + std::to_string(t.min_views) + "-12 views are recommended"});
  }
  if (a->pairs.count > 0 && a->pairs.max_deg < t.min_rotation_span_deg) {
    a->warnings.push_back({PoseWarningKind::kSmallRotations,
                           "rotations span only " + FixedText(a->pairs.max_deg, 1) + " deg",
                           "rotate the tool over " + FixedText(t.min_rotation_span_deg, 0) +
                               " deg or more between views"});
  }
  if (!std::isfinite(a->axis_singular_values[1])) return;
  const std::string cond =
      std::isfinite(a->condition_number) ? FixedText(a->condition_number, 0) : "infinite";
  if (a->axis_singular_values[1] < t.min_second_axis) {
    a->warnings.push_back(
        {PoseWarningKind::kParallelAxes,
         std::string("rotation axes are nearly parallel (all motions turn about the camera's ") +
             CameraAxisName(a->dominant_axis) + " axis; second axis " +
             FixedText(a->axis_singular_values[1], 2) + " of the first, condition number " + cond +
             ")",
         "add views rotated about " + OtherAxes(a->dominant_axis)});
  } else if (!(a->condition_number <= t.max_condition)) {
    a->warnings.push_back({PoseWarningKind::kIllConditioned,
                           "the rotation system is ill-conditioned (condition number " + cond +
                               ": X's rotation about the camera's " +
                               CameraAxisName(a->dominant_axis) + " axis is the least determined)",
                           std::string("add views rotated about the camera's ") +
                               CameraAxisName(a->weakest_axis) + " axis"});
  }
}

}  // namespace

const char* PoseWarningKindName(PoseWarningKind kind) {
  switch (kind) {
    case PoseWarningKind::kFewViews:
      return "few_views";
    case PoseWarningKind::kSmallRotations:
      return "small_rotations";
    case PoseWarningKind::kParallelAxes:
      return "parallel_axes";
    case PoseWarningKind::kIllConditioned:
      return "ill_conditioned";
  }
  return "unknown";
}

const char* CameraAxisName(CameraAxis axis) {
  switch (axis) {
    case CameraAxis::kX:
      return "x";
    case CameraAxis::kY:
      return "y";
    case CameraAxis::kZ:
      return "z";
  }
  return "?";
}

PoseSetAdvice AdvisePoseSet(const Problem& problem, const PoseAdviceThresholds& thresholds) {
  PoseSetAdvice advice;
  advice.num_views = static_cast<int>(problem.views.size());
  std::vector<double> consecutive, pairs;
  for (size_t i = 0; i < problem.views.size(); ++i) {
    for (size_t j = i + 1; j < problem.views.size(); ++j) {
      const Rigid a = problem.views[j].base_from_tool.inverse() * problem.views[i].base_from_tool;
      const double angle = RotationAngle(a.linear());
      pairs.push_back(angle);
      if (j == i + 1) consecutive.push_back(angle);
    }
  }
  std::vector<Mat3> orientations;
  for (const View& v : problem.views) {
    const Mat3 r = v.base_from_tool.linear();
    if (std::none_of(orientations.begin(), orientations.end(),
                     [&](const Mat3& o) { return GeodesicAngle(o, r) <= Rad(1.0); }))
      orientations.push_back(r);
  }
  advice.distinct_orientations = static_cast<int>(orientations.size());
  advice.consecutive = SpreadOf(consecutive);
  advice.pairs = SpreadOf(pairs);
  AnalyseAxes(problem, &advice);
  AnalyseTranslations(problem, &advice);
  AddWarnings(thresholds, &advice);
  return advice;
}

std::vector<std::string> PoseAdviceLines(const PoseSetAdvice& a) {
  std::vector<std::string> lines;
  lines.push_back("pose set: " + std::to_string(a.num_views) + " views, " +
                  std::to_string(a.distinct_orientations) + " tool orientations");
  lines.push_back("  rotation between views (min / median / max): consecutive " +
                  SpreadText(a.consecutive) + ", all pairs " + SpreadText(a.pairs));
  const Vec3& s = a.axis_singular_values;
  lines.push_back("  rotation axes (camera frame): singular values " + Or(s[0], 2) + " " +
                  Or(s[1], 2) + " " + Or(s[2], 2) + ", score " + Or(a.axis_score, 2) +
                  (std::isfinite(a.axis_score)
                       ? std::string(", mostly about the camera's ") +
                             CameraAxisName(a.dominant_axis) + " axis, least about its " +
                             CameraAxisName(a.weakest_axis) + " axis"
                       : std::string()) +
                  "; condition number " + Or(a.condition_number, 1));
  lines.push_back("  camera centres: span " + Or(1000 * a.camera_span_m, 0) + " mm at " +
                  Or(1000 * a.board_distance_m, 0) + " mm from the board (ratio " +
                  Or(a.translation_spread, 2) + ")");
  for (const PoseWarning& w : a.warnings)
    lines.push_back("  warning: " + w.message + ": " + w.advice);
  if (a.warnings.empty()) {
    lines.push_back("  no weakness found");
  } else {
    lines.push_back("  a good set: 8-12 views with rotations over 30 deg about at least two axes");
  }
  return lines;
}

}  // namespace rwhe
