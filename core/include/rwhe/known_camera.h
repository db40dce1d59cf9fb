// The camera stage of PrepareProblem (prepare.h) with a camera the user
// gave (the manifest's camera:, calibrate --intrinsics): its reprojection of
// the views, and the views' own refit held against it.
#pragma once

#include <vector>

#include "rwhe/camera_file.h"
#include "rwhe/detect_views.h"
#include "rwhe/intrinsics.h"

namespace rwhe {

// A camera the user gave; checks it against the views (PnP rms) and warns
// when it does not fit them.
CameraCalibration UseKnownCamera(const KnownCamera& known, const std::vector<BoardView>& views);

// A known camera (cal from UseKnownCamera) checked against the views' own
// estimate, as the robot's motions are checked against the camera's: one
// Zhang fit (cv::calibrateCamera) of the views, started from the given
// camera and in its model, with the Gauss-Newton covariance of
// CalibrateFromViews. A focal length, the principal point or the
// distortion's shift of the outermost corners seen that differs from the
// refit by more than 4 of its sigmas and by more than a practical floor
// (1.5% of f; 2% of the image diagonal; 2 px or 0.25% of the diagonal)
// contradicts the views: InputError naming the camera's source, what it
// gives, what the views give (1-sigma) and the fix; with
// accept_inconsistent a warning in cal->warnings instead. Fewer than 3
// views or an undetermined refit: not checked (a note). Sets cal->refit.
void CheckKnownCamera(const std::vector<BoardView>& views, bool accept_inconsistent,
                      CameraCalibration* cal);

}  // namespace rwhe
