// The raw (distorted) corners through a full camera: each view's pose by
// PnP and each corner's reprojection error (internal to core/src: the
// camera stages of known_camera.cc and view_pose.cc).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "rwhe/camera.h"
#include "rwhe/detect_views.h"

namespace rwhe {

// PnP through the full camera (distortion included) on the raw corners.
bool RawPose(const BoardView& bv, const Camera& camera, cv::Mat* rvec, cv::Mat* tvec);

// Reprojection error of each corner of each view through `camera` at the
// given poses.
std::vector<std::vector<double>> CornerErrors(const std::vector<BoardView>& views,
                                              const Camera& camera,
                                              const std::vector<cv::Mat>& rvecs,
                                              const std::vector<cv::Mat>& tvecs);

double Rms(const std::vector<std::vector<double>>& errors);

// Each view's pose through `camera`; views where PnP fails get a NaN pose
// (their corners then count as far).
void RawPoses(const std::vector<BoardView>& views, const Camera& camera,
              std::vector<cv::Mat>* rvecs, std::vector<cv::Mat>* tvecs);

}  // namespace rwhe
