// One method to use, and its X and Z in the forms people paste: 4x4,
// translation + unit quaternion, roll-pitch-yaw, each with its 1-sigma.
//
// The rule (Recommend): among the methods that succeeded and whose
// held-out folds (rwhe/holdout.h) solved at least 80% of the time, the one
// with the lowest held-out AXZB error: px at the board's corners when the
// data have them, else mm at the target origin. The AXZB prediction of a
// view it did not see (its board through inv(X) inv(A_i) Z) is what a user
// does with a calibration, it is defined for every method (Z by the chordal
// average for the AXXB ones), and it is honest: a method that overfits the
// views it saw does not win by it. Ties go to the earlier method in the
// list. Without folds (RunOptions::holdout off) the in-sample AXZB rrmse
// decides, and the rule says so.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rwhe/pipeline.h"

namespace rwhe {

struct Recommendation {
  int index = -1;  // into the results; -1: none qualifies
  std::string method;
  double value = kNaN;  // the criterion's value for it
  std::string unit;     // "px" or "mm"
  std::string rule;     // one line: what decided
  std::string note;     // why none qualified
};

Recommendation Recommend(const std::vector<MethodResult>& results, bool has_pixels);

// A transform with its error bars, for reports: 1-sigma of the rotation
// about the transform's own axes (deg), of the translation (mm), and of the
// roll, pitch, yaw angles (deg, R = Rz(yaw) Ry(pitch) Rx(roll): URDF's rpy,
// fixed axes x then y then z), propagated to first order.
struct PoseReport {
  Vec3 translation_mm;
  Eigen::Quaterniond quaternion;  // canonical sign (w >= 0)
  Vec3 rpy_deg;                   // roll, pitch, yaw
  std::optional<Vec3> sigma_rotation_deg;
  std::optional<Vec3> sigma_translation_mm;
  std::optional<Vec3> sigma_rpy_deg;
};
PoseReport MakePoseReport(const Rigid& a_from_b, const std::optional<Mat6>& covariance);

// 1-sigma of a covariance in Uncertainty's convention: [rotation deg x3,
// translation mm x3].
Eigen::Matrix<double, 6, 1> SigmaDegMm(const Mat6& covariance);

}  // namespace rwhe
