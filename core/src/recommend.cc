#include "rwhe/recommend.h"

#include <cmath>

namespace rwhe {

Recommendation Recommend(const std::vector<MethodResult>& results, bool has_pixels) {
  Recommendation best;
  best.unit = has_pixels ? "px" : "mm";
  bool any_folds = false;
  for (const MethodResult& r : results) any_folds = any_folds || r.holdout.has_value();
  for (size_t k = 0; k < results.size(); ++k) {
    const MethodResult& r = results[k];
    if (r.status != MethodStatus::kOk) continue;
    double value = kNaN;
    if (any_folds) {
      if (!r.holdout || r.holdout->folds_solved < std::ceil(0.8 * r.holdout->folds)) continue;
      value = has_pixels ? r.holdout->axzb.rrmse_px : r.holdout->axzb.mm;
    } else {
      value = has_pixels ? r.metrics_axzb.rrmse_px : r.metrics_axzb.e_rt_mm;
    }
    if (!std::isfinite(value)) continue;
    if (best.index < 0 || value < best.value) {
      best.index = static_cast<int>(k);
      best.method = r.method;
      best.value = value;
    }
  }
  const std::string what =
      has_pixels ? "AXZB rrmse at the board's corners, px" : "AXZB error at the target origin, mm";
  best.rule = any_folds ? "lowest held-out " + what + " (each view predicted by a solve without it)"
                        : "lowest in-sample " + what + " (held-out folds were off)";
  if (best.index < 0) best.note = "no method succeeded with a finite " + what;
  return best;
}

Eigen::Matrix<double, 6, 1> SigmaDegMm(const Mat6& covariance) {
  Eigen::Matrix<double, 6, 1> s;
  for (int k = 0; k < 6; ++k) {
    const double sd = std::sqrt(std::max(0.0, covariance(k, k)));
    s[k] = k < 3 ? Deg(sd) : 1e3 * sd;
  }
  return s;
}

PoseReport MakePoseReport(const Rigid& a_from_b, const std::optional<Mat6>& covariance) {
  PoseReport p;
  const Mat3 R = a_from_b.linear();
  p.translation_mm = 1e3 * a_from_b.translation();
  p.quaternion = CanonicalQuaternion(R);
  const Vec3 ypr = YawPitchRollFromRotation(R);
  p.rpy_deg = Vec3(Deg(ypr[2]), Deg(ypr[1]), Deg(ypr[0]));
  if (!covariance || !covariance->allFinite()) return p;
  const Eigen::Matrix<double, 6, 1> s = SigmaDegMm(*covariance);
  p.sigma_rotation_deg = s.head<3>();
  p.sigma_translation_mm = s.tail<3>();
  // d(roll, pitch, yaw) / d(theta) by central differences, R Exp(theta).
  Mat3 J;
  const double h = 1e-6;
  for (int c = 0; c < 3; ++c) {
    Vec3 d = Vec3::Zero();
    d[c] = h;
    const Vec3 plus = YawPitchRollFromRotation(R * RotationFromAxisAngle(d));
    const Vec3 minus = YawPitchRollFromRotation(R * RotationFromAxisAngle(-d));
    Vec3 diff = plus - minus;
    for (int k = 0; k < 3; ++k) diff[k] = std::remainder(diff[k], 2 * kPi);
    J.col(c) = Vec3(diff[2], diff[1], diff[0]) / (2 * h);  // roll, pitch, yaw
  }
  const Mat3 rpy = J * covariance->topLeftCorner<3, 3>() * J.transpose();
  p.sigma_rpy_deg =
      Vec3(Deg(std::sqrt(std::max(0.0, rpy(0, 0)))), Deg(std::sqrt(std::max(0.0, rpy(1, 1)))),
           Deg(std::sqrt(std::max(0.0, rpy(2, 2)))));
  return p;
}

}  // namespace rwhe
