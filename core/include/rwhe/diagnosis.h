// When most motions break consistency, the data are not noisy but read
// wrongly. DiagnoseMotions tests the usual mistakes, each by transforming the
// problem's robot or camera poses and counting the broken pairs again:
//   robot poses inverted (robot_poses.frame), or the setup wrong (eye_in_hand
//   vs eye_to_hand: the same inversion, told apart by where the camera ends up),
//   robot translations in the wrong units (x1000, x0.001), alone and with the
//   inversion, camera poses inverted or scaled (pose-only data; for images a
//   board square_size in the wrong units scales them too), the board's size
//   off by another factor (FitCameraScale), the images and poses paired one
//   or two lines apart, and the angles of the pose file read another way
//   (quaternion order, rotation vectors in degrees, KUKA angles in radians
//   or in C B A order, one 6-number format for the other, a matrix by
//   columns).
// Example (sim_chessboard with robot_poses.frame: tool_from_base):
//   "...: the robot poses look like base_from_tool: set robot_poses.frame:
//    base_from_tool in .../dataset.yaml (with the robot poses inverted, 100% of
//    the motion pairs agree, against 9% as given; ...)"
//
// CheckMotions is what PrepareProblem runs before it screens the views: the
// diagnosis above, then, on data that mostly agree, the board's scale (a
// size 1-5% off is a warning, more is refused), two views swapped, and an
// image or a robot pose listed twice.
#pragma once

#include <string>
#include <vector>

#include "rwhe/consistency.h"
#include "rwhe/dataset.h"
#include "rwhe/problem.h"
#include "rwhe/warning.h"

namespace rwhe {

struct Diagnosis {
  double given_agree = 1.0;   // share of all pairs that keep both invariants as given
  bool inconsistent = false;  // more than half of the pairs break
  // The explaining mistake, empty when none (or when consistent):
  // robot_frame | setup | robot_units | robot_frame+units | setup+units |
  // camera_frame | camera_units | camera_frame+units | board_units |
  // robot_quaternion_order | camera_quaternion_order | board_scale |
  // pose_shift | rotvec_degrees | kuka_radians | kuka_cba | kuka_cba_radians |
  // format_kuka | format_rotvec | matrix_by_columns
  std::string fix;
  double fixed_agree = 0.0;  // share of pairs agreeing once fixed
  std::string message;       // for InputError, names the manifest and the field
  // Inconsistent data: the board's scale as the motions see it (with fix ==
  // board_scale, the camera's translations are scale.factor times the
  // robot's: ConsistencyOptions::camera_scale = 1 / it). pose_shift: image i
  // pairs with pose i + shift.
  ScaleFit scale;
  int shift = 0;
};

// `problem` as PrepareProblem built it from `dataset` (before any view is
// dropped). Hypotheses are tried in the fixed order above; the first one
// with the most agreeing pairs (at least 80%) wins.
Diagnosis DiagnoseMotions(const Dataset& dataset, const Problem& problem,
                          const ConsistencyOptions& options);

struct MotionCheckOptions {
  // Refusals become warnings (calibrate --accept-inconsistent).
  bool accept_inconsistent = false;
  // The solvers fit the board's scale (--fit-board-scale): a scale off is
  // expected, neither refused nor warned about; the views are screened at
  // the scale the motions give.
  bool fit_board_scale = false;
  // A known camera the views contradict was accepted (its focal length
  // scales the camera's translations as a board size does): the scale's
  // messages say so.
  bool camera_contradicted = false;
};

struct MotionCheck {
  // Codes board_scale, duplicate_view, inconsistent_accepted (warning.h).
  std::vector<Warning> warnings;
  // For the screening that follows (ConsistencyOptions::camera_scale): 1 /
  // the board scale the motions give when it is off, else 1.
  double camera_scale = 1.0;
  // Inconsistent data accepted as they are: no view is dropped for motion
  // consistency (the rule would drop most of them).
  bool skip_screening = false;
  ScaleFit scale;  // the board's scale as the motions see it
};

// The checks before the screening, in order: DiagnoseMotions (most pairs
// broken); the board scale (FitCameraScale: off by more than 4 sigma and
// 1% warns with the estimate and how far X moves; by more than 5% is
// refused); a pair of views whose robot poses, exchanged, make both fit
// (swapped images or pose lines: refused); the same image, or the same
// robot pose, given for two views (refused when one of them then breaks
// consistency, else a warning). Throws InputError naming the manifest or
// the pose file, the field and the fix, unless options.accept_inconsistent.
MotionCheck CheckMotions(const Dataset& dataset, const Problem& problem,
                         const ConsistencyOptions& consistency, const MotionCheckOptions& options);

}  // namespace rwhe
