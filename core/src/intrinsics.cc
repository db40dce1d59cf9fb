// CalibrateFromViews (intrinsics.h): Zhang's method over the detected
// views, its covariance, and what makes the estimate weak.
#include "rwhe/intrinsics.h"

#include <algorithm>
#include <cmath>

#include "rwhe/errors.h"
#include "text.h"
#include "zhang_fit.h"

namespace rwhe {

namespace {

// What makes a Zhang estimate weak (CameraCalibration::weaknesses). The
// limits are set so that the study's datasets and the shipped ones pass
// (measured values in the tests) and a few-view or one-tag set does not.
std::vector<std::string> Weaknesses(const CameraCalibration& cal,
                                    const std::vector<BoardView>& views) {
  std::vector<std::string> out;
  const Camera& c = cal.camera;
  const double diag = std::hypot(c.width, c.height);
  if (cal.views < 10) out.push_back("only " + std::to_string(cal.views) + " views");
  const double off = std::hypot(c.cx() - 0.5 * (c.width - 1), c.cy() - 0.5 * (c.height - 1));
  if (off > 0.05 * diag) {
    out.push_back("principal point " + FixedText(off, 0) + " px from the image centre");
  }
  const std::vector<double>& s = cal.stddev;
  if (s.size() >= 9) {
    const double pp_sigma = std::max(s[2], s[3]);
    if (pp_sigma > 0.005 * diag) {
      out.push_back("principal point poorly determined (sigma " + FixedText(pp_sigma, 1) + " px)");
    }
    if (std::max(s[0], s[1]) > 0.01 * c.fx()) {
      out.push_back("focal length poorly determined (sigma " + FixedText(std::max(s[0], s[1]), 1) +
                    " px)");
    }
    // A distortion term the views cannot support: not significant (under two
    // sigmas) yet, at its sigma, moving the outermost corner seen by more
    // than a pixel.
    double reach = 0;  // normalised radius of the outermost corner
    for (const BoardView& v : views)
      for (const Vec2& p : v.raw_pixels)
        reach = std::max(reach, std::hypot((p.x() - c.cx()) / c.fx(), (p.y() - c.cy()) / c.fy()));
    const double r = reach, r2 = r * r;
    const double effect[5] = {r * r2, r * r2 * r2, 2 * r2, 2 * r2, r * r2 * r2 * r2};
    for (int k = 0; k < 5; ++k) {
      const double value = k < static_cast<int>(c.dist.size()) ? c.dist[k] : 0.0;
      const double px = c.fx() * s[4 + k] * effect[k];
      if (std::abs(value) < 2 * s[4 + k] && px > 1.0) {
        out.push_back(IntrinsicNames()[4 + k] + " = " + FixedText(value, 3) + " +- " +
                      FixedText(s[4 + k], 3) +
                      " is not supported by the views (its sigma moves the "
                      "outermost corners by " +
                      FixedText(px, 1) + " px)");
      }
    }
  }
  return out;
}

}  // namespace

const std::vector<std::string>& IntrinsicNames() {
  static const std::vector<std::string> names{"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  return names;
}

CameraCalibration CalibrateFromViews(const std::vector<BoardView>& views, int width, int height,
                                     const std::string& source_for_errors) {
  CameraCalibration cal;
  cal.views = static_cast<int>(views.size());
  cal.estimated = true;
  cal.source = "Zhang's method over " + std::to_string(views.size()) + " views";
  // calibrateCamera's fit (flags 0: k1 k2 p1 p2 k3), linear in the views
  // (FitZhang). IntrinsicsCovariance below marginalises the poses view by
  // view, where calibrateCamera's stdDeviations would invert the normal
  // matrix of all of them.
  const ZhangFit fit = FitZhang(views, width, height, ZhangModel());
  cal.rms_px = fit.rms_px;
  cal.camera.width = width;
  cal.camera.height = height;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) cal.camera.K(r, c) = fit.K(r, c);
  cal.camera.dist = fit.dist;
  if (!cal.camera.K.allFinite() || !std::isfinite(cal.rms_px)) {
    throw InputError(source_for_errors + ": camera calibration failed (non-finite result)");
  }
  // Views that leave an intrinsic undetermined (one small board, few
  // views) leave the covariance singular: say so, and keep no covariance
  // to propagate.
  cal.covariance = IntrinsicsCovariance(views, cal.camera, fit.rvecs, fit.tvecs);
  for (size_t k = 0; k < 9 && cal.covariance.size() == 81; ++k) {
    cal.stddev.push_back(std::sqrt(cal.covariance[k * 9 + k]));
  }
  if (cal.covariance.empty()) {
    cal.weaknesses.push_back(
        "the views do not determine all the intrinsics (their standard "
        "deviations are undefined)");
  }
  std::vector<std::string> weak = Weaknesses(cal, views);
  cal.weaknesses.insert(cal.weaknesses.begin(), weak.begin(), weak.end());
  if (!cal.weaknesses.empty()) {
    // calibrateCamera with CALIB_FIX_K2 | CALIB_FIX_K3 (and no guess: k2 = k3 = 0).
    ZhangModel reduced_model;
    reduced_model.fix_k2_k3 = true;
    const ZhangFit r = FitZhang(views, width, height, reduced_model);
    Camera reduced = cal.camera;
    for (int i = 0; i < 3; ++i)
      for (int c = 0; c < 3; ++c) reduced.K(i, c) = r.K(i, c);
    reduced.dist = r.dist;
    if (std::isfinite(r.rms_px) && reduced.CheckModel().empty()) cal.reduced = reduced;
  }
  return cal;
}

}  // namespace rwhe
