// Zhang's camera calibration as cv::calibrateCamera runs it, linear in the
// views, and its Gauss-Newton covariance (internal to core/src: the camera
// stages of intrinsics.cc and known_camera.cc).
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "rwhe/camera.h"
#include "rwhe/detect_views.h"

namespace rwhe {

// Zhang's refinement as cv::calibrateCamera (OpenCV 4.6) runs it, with the
// normal equations solved through their Schur complement instead of as one
// dense system. OpenCV's Levenberg-Marquardt (CvLevMarq) solves the damped
// normal equations of the intrinsics and every view's pose at once, a
// (6n + 9)^2 matrix by LU: cubic in the views (10 s and +75 MB at 300
// views). The views' poses couple only through the intrinsics, so with
// U the intrinsics' block of J^T J, V_i view i's pose block and W_i their
// cross block, the step is
//   (U - sum_i W_i V_i^-1 W_i^T) d_c = g_c - sum_i W_i V_i^-1 g_i,
//   d_i = V_i^-1 (g_i - W_i^T d_c),
// linear in the views. Everything else is OpenCV's: the start (its
// closed-form K, cv::initCameraMatrix2D, and each view's pose by
// cvFindExtrinsicCameraParams2, which is solvePnP's ITERATIVE method), its
// projection and Jacobian (cv::projectPoints), its damping (the diagonal
// times 1 + 10^l, l from -3, up one per rejected step up to 16, down one per
// iteration) and its stop (30 iterations, or a step below DBL_EPSILON of the
// parameters), so that the result is calibrateCamera's to rounding.
struct ZhangFit {
  cv::Matx33d K;
  std::vector<double> dist;
  std::vector<cv::Mat> rvecs, tvecs;  // 3x1 CV_64F, per view
  double rms_px = kNaN;
};

struct ZhangModel {
  // Start from `guess` (CALIB_USE_INTRINSIC_GUESS) instead of the closed form.
  std::optional<Camera> guess;
  bool rational = false;   // k1 k2 p1 p2 k3 k4 k5 k6 (CALIB_RATIONAL_MODEL)
  bool fix_k2_k3 = false;  // k2 = k3 = 0 (CALIB_FIX_K2 | CALIB_FIX_K3, no guess)
};

// The fit of `model` to the views from OpenCV's start.
ZhangFit FitZhang(const std::vector<BoardView>& views, int width, int height,
                  const ZhangModel& model);

// The Gauss-Newton covariance of Zhang's fit for the intrinsics (fx fy cx
// cy and the distortion: k1 k2 p1 p2 k3, or the rational model's 8 terms
// when the camera has them), with the views' poses marginalised (Schur
// complement):
//   S = U - sum_i W_i V_i^-1 W_i^T,  Cov = sigma^2 S^-1,
// U, W_i, V_i the intrinsics, cross and pose blocks of J^T J, sigma^2 the
// residual variance. n x n row-major (n = 9 or 12); empty when a block is
// singular.
std::vector<double> IntrinsicsCovariance(const std::vector<BoardView>& views, const Camera& camera,
                                         const std::vector<cv::Mat>& rvecs,
                                         const std::vector<cv::Mat>& tvecs);

}  // namespace rwhe
