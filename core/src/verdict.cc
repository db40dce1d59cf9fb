#include "rwhe/verdict.h"

#include <cmath>
#include <cstdio>

#include "rwhe/recommend.h"

namespace rwhe {
namespace {

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

bool HasWarning(const std::vector<Warning>& warnings, const char* code) {
  for (const Warning& w : warnings) {
    if (w.code == code) return true;
  }
  return false;
}

// The squared corner errors of every view, through its own pose (PnP) and
// through the robot, in image pixels (image data), and at the board's
// corners in the camera frame (mm, every kind of data).
struct Residuals {
  double pnp_px2 = 0, chain_px2 = 0, chain_mm2 = 0;
  size_t pixels = 0, corners = 0;
};

Residuals Measure(const Problem& p, const Estimate& e) {
  Residuals r;
  const Camera* camera = p.camera ? (e.refined_camera ? &*e.refined_camera : &*p.camera) : nullptr;
  for (const View& v : p.views) {
    const Rigid chain =
        e.tool_from_cam.inverse() * v.base_from_tool.inverse() * *e.base_from_target;
    // The detected corners as the image has them (through the lens model),
    // else the undistorted ones (synthetic problems) through the pinhole.
    const bool raw = v.raw_pixels.size() == v.target_points.size();
    const std::vector<Vec2>& seen = raw ? v.raw_pixels : v.pixels;
    for (size_t j = 0; j < v.target_points.size(); ++j) {
      const Vec3 at_pnp = v.cam_from_target * v.target_points[j];
      const Vec3 at_chain = chain * v.target_points[j];
      r.chain_mm2 += 1e6 * (at_chain - at_pnp).squaredNorm();
      ++r.corners;
      if (!camera || j >= seen.size()) continue;
      Vec2 pnp, through;
      const bool ok = raw ? p.camera->Project(at_pnp, &pnp) && camera->Project(at_chain, &through)
                          : p.camera->ProjectPinhole(at_pnp, &pnp) &&
                                camera->ProjectPinhole(at_chain, &through);
      if (!ok) continue;
      r.pnp_px2 += (pnp - seen[j]).squaredNorm();
      r.chain_px2 += (through - seen[j]).squaredNorm();
      ++r.pixels;
    }
  }
  return r;
}

}  // namespace

Verdict JudgeCalibration(const Calibration& c) {
  Verdict out;
  const int index = c.recommendation.index;
  if (index < 0 || index >= static_cast<int>(c.results.size()) || !c.results[index].estimate ||
      !c.results[index].estimate->base_from_target) {
    out.grade = "poor";
    out.limit = "no_result";
    out.headline = "poor: no method gave a result";
    out.reason = c.recommendation.note;
    out.next = {"read the methods' messages (the table's notes) and the warnings above"};
    return out;
  }
  const MethodResult& r = c.results[index];
  const Problem& p = c.data.problem;
  const Residuals res = Measure(p, *r.estimate);
  if (res.pixels > 0) {
    out.pnp_rms_px = std::sqrt(res.pnp_px2 / res.pixels);
    out.chain_rms_px = std::sqrt(res.chain_px2 / res.pixels);
    out.per_view_share = res.chain_px2 > 0 ? std::max(0.0, 1 - res.pnp_px2 / res.chain_px2) : 0;
  }
  const double in_sample_mm = res.corners ? std::sqrt(res.chain_mm2 / res.corners) : kNaN;
  out.error_held_out = r.holdout && std::isfinite(r.holdout->axzb.mm);
  out.error_mm = out.error_held_out ? r.holdout->axzb.mm : in_sample_mm;

  std::string sigma;
  if (r.uncertainty) {
    const Eigen::Matrix<double, 6, 1> s = SigmaDegMm(r.uncertainty->tool_from_cam);
    sigma = "X is known to " + Fixed(s.tail<3>().norm(), 2) + " mm and " +
            Fixed(s.head<3>().norm(), 3) + " deg (1-sigma, all axes together); ";
  }
  // Two decimals, more below 0.1 mm (a noise-free render's 0.004 mm is not 0.00).
  const std::string error = Fixed(out.error_mm, out.error_mm < 0.1 ? 4 : 2) + " mm " +
                            (out.error_held_out ? "held out" : "in-sample (folds off)") +
                            " at the board's corners";

  const bool camera_weak = HasWarning(c.data.warnings, "weak_intrinsics") ||
                           HasWarning(c.data.warnings, "camera_mismatch");
  const bool poses_weak = c.advice.Weak();
  if (camera_weak) {
    out.limit = "intrinsics";
    out.headline = "limited by the camera's intrinsics";
    out.reason = "the camera is weakly determined or does not fit the views (see the warnings)";
    out.next = {
        "calibrate the camera on its own with more tilted views of the board, or give a "
        "trusted camera file (--intrinsics)",
        "then run the hand-eye calibration again"};
  } else if (poses_weak) {
    out.limit = "pose_set";
    out.headline = "limited by the pose set";
    out.reason = c.advice.warnings.front().message;
    for (const PoseWarning& w : c.advice.warnings) out.next.push_back(w.advice);
  } else if (std::isfinite(out.per_view_share) && out.per_view_share > 0.75 &&
             out.chain_rms_px * std::sqrt(out.per_view_share) > 0.1) {
    out.limit = "robot_pose";
    out.headline = "limited by the robot's pose error";
    out.reason = "each view's corners fit their own board pose to " + Fixed(out.pnp_rms_px, 3) +
                 " px but the robot's chain inv(X) inv(A) Z to " + Fixed(out.chain_rms_px, 3) +
                 " px: " + Fixed(100 * out.per_view_share, 0) +
                 "% of the squared corner error moves whole views together, which is the "
                 "robot's pose at each image being off (its accuracy, or its timing against "
                 "the shutter), not the corners";
    out.next = {
        "take each image with the arm at rest (no motion blur, no latency between the "
        "pose read and the shutter)",
        "more views, spread in orientation, average the pose error down (it falls as "
        "1 / sqrt(views))",
        "ceres.rp1_ml models the robot's pose error: compare its row"};
  } else {
    out.limit = std::isfinite(out.per_view_share) ? "pixel_noise" : "pose_noise";
    if (out.limit == "pixel_noise") {
      out.headline = "limited by the corners' own noise";
      out.reason = "the robot's chain fits the corners to " + Fixed(out.chain_rms_px, 3) +
                   " px, about as well as each view's own pose (" + Fixed(out.pnp_rms_px, 3) +
                   " px): what is left is detection noise, not the poses";
      out.next = {"more views tighten X (as 1 / sqrt(views))",
                  "sharper, better lit images of a flat board lower the corner noise"};
    } else {
      out.headline = "limited by the pose data";
      out.reason =
          "pose-only data: the robot's and the camera's pose errors cannot be told "
          "apart; the views' board poses through the robot scatter by " +
          Fixed(in_sample_mm, 2) + " mm";
      out.next = {"more views, spread in orientation, average the pose error down"};
    }
  }
  out.grade = out.error_mm <= 1 ? "good" : out.error_mm <= 5 ? "usable" : "poor";
  if ((camera_weak || poses_weak) && out.grade == "good") out.grade = "usable";
  out.headline = out.grade + ": " + out.headline + " (" + error + ")";
  out.reason = sigma + out.reason;
  return out;
}

}  // namespace rwhe
