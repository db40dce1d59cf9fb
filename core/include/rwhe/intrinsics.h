// The camera stage of PrepareProblem (prepare.h) without a known camera:
// Zhang's method over the detected views, with its covariance and the
// weaknesses of a fit the views cannot support.
//
//   rwhe::CameraCalibration cal = rwhe::CalibrateFromViews(det.views, 1024, 768, "dataset.yaml");
//   for (const std::string& w : cal.weaknesses) std::cerr << w << "\n";
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rwhe/camera.h"
#include "rwhe/detect_views.h"
#include "rwhe/problem.h"

namespace rwhe {

// The camera of the problem and where it came from.
struct CameraCalibration {
  Camera camera;
  bool estimated = true;  // false: given by the user (camera: block, --intrinsics)
  std::string source;     // "Zhang's method over 12 views", or the file / manifest
  int views = 0;          // views it was fitted to, or checked on
  // Reprojection rms of the raw corners, px: of Zhang's fit, or (known
  // camera) of each view's PnP pose through the given camera.
  double rms_px = kNaN;
  // Estimated only: 1-sigma of fx fy cx cy k1 k2 p1 p2 k3, px and unitless:
  // the root of the covariance's diagonal below; empty with it.
  std::vector<double> stddev;
  // Estimated only: the 9 x 9 covariance (row-major) of fx .. k3, the
  // Gauss-Newton covariance of Zhang's fit with the views' poses
  // marginalised, sigma^2 = residual sum / (2 points - parameters); empty
  // when it could not be formed.
  std::vector<double> covariance;
  // Estimated only: how far the hand-eye result may move with the
  // intrinsics' uncertainty: the 1-sigma of X's rotation (deg) and
  // translation (mm, root of the covariance's trace) of opencv.park, the
  // covariance above propagated through PnP and the solve by finite
  // differences. NaN when not computed (no solver registered).
  double x_sensitivity_deg = kNaN;
  double x_sensitivity_mm = kNaN;
  // Estimated and weak only: the same views fitted with the distortion
  // reduced to k1 p1 p2 (k2 = k3 = 0), a model few views can support, and
  // how far X (opencv.park) moves between the two fits (NaN: not computed).
  std::optional<Camera> reduced;
  double model_shift_deg = kNaN;
  double model_shift_mm = kNaN;
  // Estimated only: what makes the estimate weak, one phrase each ("only 8
  // views", "principal point 24 px from the image centre"); PrepareProblem
  // turns them into one warning with the sensitivity above.
  std::vector<std::string> weaknesses;
  // Known only (CheckKnownCamera): the views' own estimate of the camera,
  // in the given camera's model, and the 1-sigma of fx fy cx cy and its
  // distortion terms; absent / empty when not checked.
  std::optional<Camera> refit;
  std::vector<double> refit_stddev;
  std::vector<std::string> warnings;  // a weak estimate, or a known camera that does not fit
  std::vector<std::string> notes;     // conversions and assumptions (e.g. ViSP's model)
};
const std::vector<std::string>& IntrinsicNames();  // fx fy cx cy k1 k2 p1 p2 k3

// Zhang's method (cv::calibrateCamera, k1 k2 p1 p2 k3) over the views'
// corners, with the standard deviations and the warnings of a weak fit:
// few views, a principal point far from the centre or poorly determined,
// distortion the views cannot support. Throws InputError when the fit fails.
CameraCalibration CalibrateFromViews(const std::vector<BoardView>& views, int width, int height,
                                     const std::string& source_for_errors);

}  // namespace rwhe
