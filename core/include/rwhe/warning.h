// The warnings a run gives the user (PreparedData::warnings, calibrate's
// table and --json), each with a stable code.
#pragma once

#include <string>

namespace rwhe {

// A warning for the user, with a stable code per kind that a program can
// switch on (calibrate --json: "warnings": [{"code", "message"}, ...]);
// message is the line printed. The codes, all in this one place (a new kind
// of warning gets its code here):
//   view_dropped       a view left out: board not found, robot pose not
//                      fitting its image, an outlier (one per view; from
//                      PreparedData::dropped)
//   view_corrected     a view's detection corrected, e.g. its corner order
//                      reversed (one per view; from PreparedData::corrected)
//   weak_intrinsics    the camera estimated from the views is weak
//   camera_mismatch    a known camera (camera:, --intrinsics) does not fit
//                      the views
//   weak_pose_set      a weakness of the pose set (one per
//                      PoseSetAdvice::warnings)
//   outlier_screening  the outlier screening's note
//   method_left_out    a method of --methods all left out (visp.handeye on
//                      many views)
//   board_scale        the board's size 1-5% off as the robot's motions see
//                      it (CheckMotions; more is refused)
//   board_frame        a chessboard given with fewer columns than rows: the
//                      side Z's x axis runs along (CheckBoardLayout)
//   duplicate_view     the same image with the same robot pose given twice,
//                      or a robot that did not move between two views
//   inconsistent_accepted  a refusal of the diagnosis (motions that
//                      disagree, a board size off, swapped or repeated
//                      views) run past with --accept-inconsistent
//   other              anything else
struct Warning {
  std::string code;
  std::string message;
};

}  // namespace rwhe
