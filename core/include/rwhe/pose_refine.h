// PnP from a nearby start, for the many re-posings of the intrinsics'
// sensitivity (prepare.cc) and the study's trials.
#pragma once

#include <vector>

#include "rwhe/problem.h"

namespace rwhe {

// The same optimum from a nearby start (*cam_from_target, a fraction of a
// pixel off): Gauss-Newton on the 6 pose parameters, each step halved until
// the reprojection cost does not rise, at a tenth of PoseFromPixels' time
// (cv::solvePnP's Mat copies and CvLevMarq). It ends where PoseFromPixels'
// LM ends, closer: its cost is never above LM's, which stops at FLT_EPSILON
// steps, up to ~2e-7 rad away along the pose's flattest direction
// (study_test). False when it fails (then fall back to PoseFromPixels).
bool RefinePoseFromPixels(const std::vector<Vec3>& target_points, const std::vector<Vec2>& pixels,
                          const Mat3& K, Rigid* cam_from_target);

}  // namespace rwhe
