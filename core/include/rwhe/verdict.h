// Is this calibration good, and what limits it? The answer the report (and
// calibrate) gives first, judged from the recommended method's residuals,
// the held-out error, the pose-set advice and the camera's warnings.
//
// The residual test: each view's corners are fitted by its own board pose
// (PnP, Problem::View::cam_from_target) to `pnp_rms_px`, the corners' own
// noise and the lens model's misfit; through the robot, inv(X) inv(A_i) Z,
// to `chain_rms_px`. The difference is error that moves a view's corners
// together, i.e. a per-view pose error: the robot's pose at the image (its
// accuracy, or its timing against the shutter), which no number of
// corners averages away within a view. `per_view_share` = 1 - pnp^2 /
// chain^2 of the squared error is that part.
//
// Limits, first that applies:
//   no_result     no method gave a result
//   intrinsics    the camera is weak or does not fit (weak_intrinsics,
//                 camera_mismatch warnings)
//   pose_set      the pose set is weak (PoseSetAdvice::warnings)
//   robot_pose    more than 3/4 of the squared corner error is per view,
//                 and that part is more than 0.1 px rms (below it, the fit
//                 is at the noise floor whatever the ratio)
//   pixel_noise   the rest: the chain fits about as well as each view alone
//   pose_noise    pose-only data: the robot's and the camera's pose errors
//                 cannot be told apart
// Grades on the held-out error at the board's corners (mm; in-sample where
// the folds were off): good <= 1 mm, usable <= 5 mm, poor beyond, and poor
// for no_result; intrinsics and pose_set cap the grade at usable.
#pragma once

#include <string>
#include <vector>

#include "rwhe/calibration.h"

namespace rwhe {

struct Verdict {
  std::string grade;              // good | usable | poor
  std::string limit;              // see above
  std::string headline;           // "usable: limited by the robot's pose error (...)"
  std::string reason;             // the numbers behind it, one or two sentences
  std::vector<std::string> next;  // what to do next, most useful first
  double pnp_rms_px = kNaN;       // image data only
  double chain_rms_px = kNaN;     // image data only
  double per_view_share = kNaN;
  double error_mm = kNaN;       // the graded error: held out, else in-sample
  bool error_held_out = false;  // error_mm is the held-out one
};

Verdict JudgeCalibration(const Calibration& calibration);

}  // namespace rwhe
