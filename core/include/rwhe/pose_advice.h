// Pose-set advice: is this set of views able to determine X (and Z) well,
// and if not, which views to add. A pure, deterministic function of the
// problem's poses (A_i = base_from_tool_i, B_i = cam_from_target_i); it uses
// no solver and no pixels, so pose-only problems work alike.
//
//   const rwhe::PoseSetAdvice advice = rwhe::AdvisePoseSet(problem);
//   for (const std::string& line : rwhe::PoseAdviceLines(advice)) std::puts(line.c_str());
//
// For six views that only roll the camera about its optical axis, 8 deg apart:
//   pose set: 6 views, 6 tool orientations
//     rotation between views (min / median / max): consecutive 8.0 / 8.0 / 8.0 deg,
//       all pairs 8.0 / 16.0 / 40.0 deg
//     rotation axes (camera frame): singular values 1.00 0.02 0.00, score 0.00, mostly
//       about the camera's z axis, least about its y axis; condition number 2957.7
//     camera centres: span 108 mm at 502 mm from the board (ratio 0.22)
//     warning: only 6 views: add views: 8-12 views are recommended
//     warning: rotation axes are nearly parallel (all motions turn about the camera's z
//       axis; second axis 0.02 of the first, condition number 2958): add views rotated
//       about the camera's x and y axes
// (long lines wrapped here). Each warning is a PoseWarning: a kind, the
// message (before the colon) and the advice (after it).
//
// What it measures, and why (Tsai & Lenz, "A new technique for fully
// autonomous and efficient 3D robotics hand/eye calibration", IEEE T-RA
// 5(3), 1989: the error of X falls (1) as the angle between the
// motions' rotation axes grows, (2) as the motions' rotation angles grow,
// (3) with a closer board and (4) smaller translations between stations,
// and (5) with more motions):
//
// * Rotation spread: the angles of the relative motions A_ij = inv(A_j) A_i
//   (tool_j_from_tool_i), of consecutive views and of all pairs i < j. The
//   largest pair angle is the largest angle between two tool orientations.
// * Axis diversity: every pair's camera motion B_ij = B_j inv(B_i)
//   (cam_j_from_cam_i) has a rotation axis n_ij and angle theta_ij; the axis
//   is the same vector in cam_i and cam_j, so it reads as "about the camera's
//   x axis". The rows w_ij n_ij^T, w_ij = 2 sin(theta_ij / 2) (the length of
//   Tsai's modified Rodrigues vector: ~theta for small turns, a half turn
//   still counts, and the axis' sign does not matter), are stacked into W;
//   its singular values s1 >= s2 >= s3, divided by s1, say how the axes
//   spread: one axis (s2 ~ 0), a plane (s3 ~ 0) or all directions.
// * Conditioning: the 3x3 normal matrix N = sum w^2 (I - n n^T) =
//   sum [a]x^T [a]x, a = w n. To first order it is the information matrix
//   of the rotation of X in any least-squares fit of alpha = R_X beta (a
//   small error dtheta of R_X moves each beta by dtheta x beta, and
//   sum |dtheta x a|^2 = dtheta^T N dtheta), and it is exactly the normal
//   matrix of Tsai's translation step (R_A - I) t_X = R_X t_B - t_A, since
//   (R_A - I)^T (R_A - I) = w^2 (I - n_A n_A^T) with n_A = R_X n. So
//   cond(N) = (s1^2 + s2^2) / (s2^2 + s3^2), and sqrt(cond(N)) is the ratio
//   of the largest to the smallest 1-sigma among the three rotation angles
//   (and translation components) of X, for equal noise on every motion. It
//   is infinite when every motion turns about one axis and finite as soon
//   as two axes differ: motions about two axes determine X (Tsai & Lenz); axes in
//   a plane (s3 = 0) with s1 = s2 give cond(N) = 2. Park & Martin's
//   M = sum alpha beta^T would instead need three axes (it is singular for
//   coplanar axes although X is well determined), so N is the measure
//   here. With fewer than two views, or no motion that rotates, N is zero
//   and cond(N), like the axis numbers, is NaN.
// * Translation spread: the camera centres in the target frame (the
//   translations of inv(B_i)); their span (largest distance between two
//   of them) and their median distance to the board's centre (the centroid
//   of the views' target points, the target origin for pose-only data).
//   Reported, never warned about: Tsai & Lenz's (3) and (4) favour a close
//   board and small translations, so a small spread is no weakness for X.
#pragma once

#include <string>
#include <vector>

#include "rwhe/problem.h"

namespace rwhe {

// The thresholds of the warnings, with the reasoning. The defaults follow the
// rule of thumb 8-12 views with rotations over 30 deg about at least two axes
// (Tsai & Lenz; Shiu & Ahmad 1989: two motions with non-parallel axes are the
// minimum, more views average the noise down). None of them fires on the four
// study datasets (kuka_1, kuka_3, CS_synthetic_1, CS_synthetic_3).
struct PoseAdviceThresholds {
  // Fewer views than this warns. Each view adds n - 1 pairs; from about 8
  // views the error of X falls slowly (roughly as 1 / sqrt(motions)), and
  // two views (one motion) cannot determine X at all.
  int min_views = 8;
  // The largest angle between two tool orientations below this warns: the
  // axis of a motion, and with it X, is determined to ~noise / angle, so
  // motions of a few degrees amplify the pose noise tenfold or more.
  double min_rotation_span_deg = 30.0;
  // s2 / s1 of the stacked axes below this warns that the axes are nearly
  // parallel. 0.3 is two equally weighted axes 33 deg apart (s2 / s1 =
  // tan(half the angle)) or axes fanned evenly over +-30 deg; then cond(N)
  // is 6-12, X's worst rotation angle 2.5-3.5x as uncertain as its best,
  // and Tsai & Lenz's error, ~1 / sin(angle between the axes), is 1.8x
  // that of perpendicular axes.
  double min_second_axis = 0.3;
  // cond(N) above this warns that the rotation system is ill-conditioned,
  // when the axes are not already reported nearly parallel (for s2 / s1 >=
  // 0.3, cond(N) <= 12.1, so with the defaults it never fires alone; it is
  // there for callers that lower min_second_axis).
  double max_condition = 25.0;
};

enum class PoseWarningKind {
  kFewViews,        // fewer than min_views views
  kSmallRotations,  // largest angle between two tool orientations below the span threshold
  kParallelAxes,    // the motions turn about nearly one axis
  kIllConditioned,  // cond(N) above max_condition
};
// "few_views" / "small_rotations" / "parallel_axes" / "ill_conditioned"
const char* PoseWarningKindName(PoseWarningKind kind);

struct PoseWarning {
  PoseWarningKind kind = PoseWarningKind::kFewViews;
  std::string message;  // what is weak, with the number
  std::string advice;   // which views to add
};

// The camera's own axes (OpenCV optical frame: x right, y down, z forward).
enum class CameraAxis { kX, kY, kZ };
const char* CameraAxisName(CameraAxis axis);  // "x" / "y" / "z"

// Angles in degrees over a set of motions; NaN (and count 0) when empty.
struct AngleSpread {
  int count = 0;
  double min_deg = kNaN;
  double median_deg = kNaN;  // the mean of the middle two for an even count
  double max_deg = kNaN;
};

struct PoseSetAdvice {
  int num_views = 0;

  // Rotation spread of the tool motions A_ij.
  AngleSpread consecutive;  // views i, i + 1 (depends on the views' order)
  AngleSpread pairs;        // all pairs i < j; max_deg: the largest angle between two views
  // Views whose tool orientation differs by more than 1 deg from that of
  // every earlier view (greedy, in view order). Reported, not warned about:
  // pairs of one orientation (pure translations) tell AX = XB nothing but
  // still determine R_X in the AXZB form (their translations differ by
  // R_A R_X dt_B), and the study's sets repeat one orientation often.
  int distinct_orientations = 0;

  // Axis diversity of the camera motions B_ij (all pairs), camera frame.
  Vec3 axis_singular_values = Vec3::Constant(kNaN);  // s1 >= s2 >= s3, divided by s1
  double axis_score = kNaN;                          // s3 / s1, 0 (a plane or one axis) .. 1
  Vec3 dominant_direction = Vec3::Constant(kNaN);    // unit, the strongest axis (s1)
  Vec3 weakest_direction = Vec3::Constant(kNaN);     // unit, the weakest axis (s3)
  CameraAxis dominant_axis = CameraAxis::kZ;         // the camera axis nearest to each
  CameraAxis weakest_axis = CameraAxis::kZ;          // (sign irrelevant)

  // Conditioning of the rotation system: cond(N), N = sum [a]x^T [a]x.
  double condition_number = kNaN;

  // Translation spread of the camera centres, target frame.
  double camera_span_m = kNaN;       // largest distance between two camera centres
  double board_distance_m = kNaN;    // median distance of a camera centre to the board centre
  double translation_spread = kNaN;  // camera_span_m / board_distance_m

  std::vector<PoseWarning> warnings;  // in the order of PoseWarningKind
  bool Weak() const { return !warnings.empty(); }
};

// Deterministic: the same views in the same order give the same numbers.
PoseSetAdvice AdvisePoseSet(const Problem& problem,
                            const PoseAdviceThresholds& thresholds = PoseAdviceThresholds());

// A short block for the console (degrees, millimetres): the numbers, then
// one "warning: message: advice" line per warning, or "no weakness found".
std::vector<std::string> PoseAdviceLines(const PoseSetAdvice& advice);

}  // namespace rwhe
