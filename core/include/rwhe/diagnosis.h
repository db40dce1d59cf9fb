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
// CheckMotions (motion_check.h) runs the diagnosis before the screening.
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

// "board.square_size is probably 0.01950 m (you gave 0.03500 m): the
// camera's translations are 1.795 +- 0.004 times the robot's": the board
// size that the motions give (`fit`), for a message naming the manifest
// (or, for pose-only data, the camera pose file) and the field to set.
std::string BoardScaleMessage(const Dataset& dataset, const ScaleFit& fit);

}  // namespace rwhe
