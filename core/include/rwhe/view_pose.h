// From a view's detected corners to its board pose, the stages of
// PrepareProblem (prepare.h) after the camera: corners far from the camera's
// reprojection removed, the rest undistorted, and cam_from_target by PnP.
#pragma once

#include <vector>

#include "rwhe/camera.h"
#include "rwhe/dataset.h"
#include "rwhe/detect_views.h"
#include "rwhe/problem.h"

namespace rwhe {

// Corners far from the camera's reprojection of their view's PnP pose (a
// detector caught by an occluder's edge or a reflection) are removed, with
// a note in `corrected`; a view left with fewer than 4 corners drops out.
// Far: more than max(1 px, 10 robust sigmas). Returns whether anything was
// removed (an estimated camera must then be calibrated again).
bool RejectFarCorners(const Dataset& dataset, const Camera& camera, std::vector<BoardView>* views,
                      std::vector<DroppedView>* dropped, std::vector<CorrectedView>* corrected);

// Undistorted pixels (pinhole K) and cam_from_target by PnP (IPPE + LM) on
// them; false when PnP fails or gives a non-finite pose.
bool ViewPose(const BoardView& board_view, const Camera& camera, View* view);
// The PnP of ViewPose alone: cam_from_target from target points and their
// undistorted pixels through the pinhole K (IPPE, then LM).
bool PoseFromPixels(const std::vector<Vec3>& target_points, const std::vector<Vec2>& pixels,
                    const Mat3& K, Rigid* cam_from_target);
// The same corners with the board's corner order reversed (id k <-> N-1-k):
// what a chessboard detector returns when it starts from the opposite corner.
BoardView ReverseCornerOrder(const BoardView& board_view);

// The problem's views with pixels undistorted again by another camera (the
// raw corners stay).
Problem WithCamera(const Problem& problem, const Camera& camera);

}  // namespace rwhe
