// OpenCV's closed-form hand-eye solvers behind the rwhe::Solver interface:
//
//   opencv.tsai, opencv.park, opencv.horaud, opencv.andreff, opencv.daniilidis
//       cv::calibrateHandEye           (AX = XB, estimates X only)
//   opencv.shah, opencv.li
//       cv::calibrateRobotWorldHandEye (AX = ZB, estimates X and Z)
//
// OpenCV's x2y names mean y_from_x. The frame translation happens once per
// entry point, one commented line per argument.
//
// These are OpenCV 4.6's own results, on the poses as given: no change of
// frames, no pair dropped. Where OpenCV 4.6's known defects (fixed upstream
// in 4.10, opencv issue 24871 / PR 24897) bite, the result is kept and the
// summary's message says so, with the number that shows it:
//
//  1. Tsai parametrises X's rotation by tan(angle / 2) * axis: singular at a
//     180-degree X and an amplifier of noise near it. Noted when a
//     sign-free estimate of X turns more than 150 degrees, with its angle.
//  2. Tsai, Horaud and Daniilidis need the quaternions of the tool and
//     camera motion of each pair to agree in sign, but OpenCV's rot2quat
//     takes the sign from the branch it picks (trace or largest diagonal),
//     so motions over 120 degrees can come out with opposite signs. Noted
//     with the number of pairs that disagree (a replica of rot2quat).
//
// The guarded methods are rwhe's own: rwhe.tsai, rwhe.horaud,
// rwhe.daniilidis (plugins/solvers/rwhe). Park and Andreff have neither
// defect.
//
// Their held-out folds (rwhe/holdout.h) are solved by rwhe's Eigen replica
// of OpenCV 4.6's algorithm (opencv_hand_eye_replica.h, registered as each
// method's FoldReplica below) when, on the full data, the replica equals
// OpenCV's result to 1e-9 and none of the defects above is noted: a fold's
// motion pairs are a subset of the full data's, so a defect absent there is
// absent in every fold. Otherwise the folds are OpenCV's own.
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "closed_form_solver.h"
#include "opencv_hand_eye_replica.h"
#include "rwhe/fold_replica.h"
#include "rwhe/solver.h"

namespace rwhe {
namespace {

// ---------------------------------------------------------------------------
// Conversions between rwhe::Rigid and OpenCV's (3x3 R, 3x1 t) pairs.

// Rotations and translations of a list of transforms, as OpenCV takes them.
struct CvPoses {
  std::vector<cv::Mat> rotations;
  std::vector<cv::Mat> translations;

  void Append(const Rigid& a_from_b) {
    // Fresh buffers for every pose: cv::Mat copies share data.
    cv::Mat rotation(3, 3, CV_64F);
    cv::Mat translation(3, 1, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) rotation.at<double>(r, c) = a_from_b.linear()(r, c);
      translation.at<double>(r) = a_from_b.translation()(r);
    }
    rotations.push_back(rotation);
    translations.push_back(translation);
  }
};

// Checks an OpenCV (R, t) result and converts it. Fails (with *why) unless
// both are finite and R is a proper rotation to 1e-6.
bool RigidFromCv(const cv::Mat& rotation, const cv::Mat& translation, Rigid* a_from_b,
                 std::string* why) {
  if (rotation.rows != 3 || rotation.cols != 3 || translation.total() != 3) {
    *why = "OpenCV returned matrices of unexpected size";
    return false;
  }
  cv::Mat r, t;
  rotation.convertTo(r, CV_64F);
  translation.convertTo(t, CV_64F);
  Mat4 m = Mat4::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = r.at<double>(i, j);
    m(i, 3) = t.at<double>(i);
  }
  std::string reason;
  if (!IsRigidMatrix(m, 1e-6, &reason)) {
    *why = "OpenCV returned an invalid transform: " + reason;
    return false;
  }
  *a_from_b = RigidFromMatrix(m);
  return true;
}

// ---------------------------------------------------------------------------
// The defects' numbers.

// The poses (A_i, B_i) of one view, without the pixels.
struct ViewPoses {
  Rigid base_from_tool;   // A_i
  Rigid cam_from_target;  // B_i
};

std::vector<ViewPoses> PosesOf(const Problem& problem) {
  std::vector<ViewPoses> poses;
  poses.reserve(problem.views.size());
  for (const View& v : problem.views) poses.push_back({v.base_from_tool, v.cam_from_target});
  return poses;
}

// Relative motions of the pair (i, j) as OpenCV forms them:
//   tool_j_from_tool_i = inv(A_j) A_i,  cam_j_from_cam_i = B_j inv(B_i).
Rigid ToolMotion(const ViewPoses& i, const ViewPoses& j) {
  return j.base_from_tool.inverse() * i.base_from_tool;
}
Rigid CamMotion(const ViewPoses& i, const ViewPoses& j) {
  return j.cam_from_target * i.cam_from_target.inverse();
}

// Skew part of a rotation, vee((R - R^T) / 2) = sin(angle) * axis: continuous
// and free of sign choices (it fades out at 0 and 180 degrees).
Vec3 SkewVector(const Mat3& r) {
  return 0.5 * Vec3(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));
}

// A quick, sign-robust estimate of X's rotation. A_ij X = X B_ij gives
// R_Aij = R_X R_Bij R_X^T, so the skew vectors satisfy a_ij = R_X b_ij for
// every pair; R_X is the Kabsch fit, the rotation nearest to sum a b^T.
// Used to check that X is observable and for the defects' numbers, never
// for the result, so its accuracy is not critical.
// Fails (with *why) when the skew vectors do not span two directions:
// no rotation at all, rotations about one axis only, or (contrived) every
// motion within rounding of 180 degrees.
bool QuickToolFromCamRotation(const std::vector<ViewPoses>& poses, Mat3* rotation,
                              std::string* why) {
  Mat3 sum = Mat3::Zero();
  for (size_t i = 0; i < poses.size(); ++i) {
    for (size_t j = i + 1; j < poses.size(); ++j) {
      sum += SkewVector(ToolMotion(poses[i], poses[j]).linear()) *
             SkewVector(CamMotion(poses[i], poses[j]).linear()).transpose();
    }
  }
  const Vec3 singular_values = Eigen::JacobiSVD<Mat3>(sum).singularValues();
  if (!sum.allFinite() || singular_values(0) < 1e-12 ||
      singular_values(1) < 1e-9 * singular_values(0)) {
    *why = "the motions rotate about fewer than two distinct axes: X is not observable";
    return false;
  }
  *rotation = NearestRotation(sum);
  return true;
}

// Number of view pairs i < j whose tool and camera motion quaternions, as
// OpenCV's rot2quat computes them, disagree in sign. R_B = R_X^T R_A R_X
// means q_cam = +-conj(q_X) q_tool q_X, so each q_cam is compared with the
// q_tool carried through the estimate of X's rotation (dot <= 0: disagree).
int CountQuaternionSignFlips(const std::vector<ViewPoses>& poses,
                             const Mat3& tool_from_cam_rotation) {
  const Eigen::Quaterniond q_x(tool_from_cam_rotation);
  int flips = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    for (size_t j = i + 1; j < poses.size(); ++j) {
      const Eigen::Vector4d t = OpenCvRot2Quat(ToolMotion(poses[i], poses[j]).linear());
      const Eigen::Vector4d c = OpenCvRot2Quat(CamMotion(poses[i], poses[j]).linear());
      const Eigen::Quaterniond q_tool(t(0), t(1), t(2), t(3));
      const Eigen::Quaterniond q_cam(c(0), c(1), c(2), c(3));
      if ((q_x.conjugate() * q_tool * q_x).coeffs().dot(q_cam.coeffs()) <= 0) ++flips;
    }
  }
  return flips;
}

std::string PairCount(int count, size_t num_views) {
  return std::to_string(count) + " of " + std::to_string(num_views * (num_views - 1) / 2) +
         " motion pairs";
}

// ---------------------------------------------------------------------------
// Shared solve steps.

// One line for a cv::Exception (what() spans several lines).
std::string CvErrorMessage(const cv::Exception& e) {
  return "OpenCV failed in " + e.func + ": " + e.err;
}

// ---------------------------------------------------------------------------
// AX = XB: cv::calibrateHandEye.

enum class HandEyeMethod { kTsai, kPark, kHoraud, kAndreff, kDaniilidis };

struct HandEyeMethodInfo {
  const char* name;
  cv::HandEyeCalibrationMethod cv_method;
  bool tan_half_angle;  // defect 1: Tsai's parameter
  bool quaternions;     // defect 2: needs quaternion signs that agree
};

HandEyeMethodInfo Info(HandEyeMethod method) {
  switch (method) {
    case HandEyeMethod::kTsai:
      return {"opencv.tsai", cv::CALIB_HAND_EYE_TSAI, true, true};
    case HandEyeMethod::kPark:
      return {"opencv.park", cv::CALIB_HAND_EYE_PARK, false, false};
    case HandEyeMethod::kHoraud:
      return {"opencv.horaud", cv::CALIB_HAND_EYE_HORAUD, false, true};
    case HandEyeMethod::kAndreff:
      return {"opencv.andreff", cv::CALIB_HAND_EYE_ANDREFF, false, false};
    case HandEyeMethod::kDaniilidis:
      return {"opencv.daniilidis", cv::CALIB_HAND_EYE_DANIILIDIS, false, true};
  }
  throw std::logic_error("unknown HandEyeMethod");  // programmer error
}

// Defect 1 is noted past this angle of X (Tsai's noise gain 1 / cos^2(angle
// / 2) is 15 there; kuka_1's X, at 121 degrees, is not noted).
constexpr double kNear180Deg = 150.0;

// The status note of OpenCV 4.6's defects that bite on these poses (empty:
// none). The result stays OpenCV's; the note says how far to trust it.
std::string DefectNote(const HandEyeMethodInfo& info, const std::vector<ViewPoses>& poses,
                       const Mat3& tool_from_cam_rotation) {
  std::string note;
  const auto add = [&note](const std::string& s) { note += (note.empty() ? "" : "; ") + s; };
  const std::string guarded = std::string("rwhe.") + (info.name + 7);  // "opencv.x" -> "rwhe.x"
  if (info.tan_half_angle) {
    const double angle = Deg(RotationAngle(tool_from_cam_rotation));
    if (angle > kNear180Deg) {
      char deg[32];
      std::snprintf(deg, sizeof deg, "%.1f", angle);
      add(std::string("OpenCV 4.6 defect: X turns ") + deg +
          " deg, where Tsai's tan(angle / 2) parameter is ill-conditioned (singular at 180 "
          "deg); this is OpenCV's result, " +
          guarded + " is guarded (opencv issue 24871)");
    }
  }
  if (info.quaternions) {
    const int flips = CountQuaternionSignFlips(poses, tool_from_cam_rotation);
    if (flips > 0) {
      add("OpenCV 4.6 defect: " + PairCount(flips, poses.size()) +
          " with opposite quaternion signs under OpenCV's rot2quat (motions over 120 deg); "
          "this is OpenCV's result, " +
          guarded +
          " keeps the signs consistent (opencv "
          "issue 24871)");
    }
  }
  return note;
}

// Runs cv::calibrateHandEye on the views' poses; returns X or fails with *why.
bool CalibrateHandEye(const std::vector<ViewPoses>& poses, cv::HandEyeCalibrationMethod method,
                      Rigid* tool_from_cam, std::string* why) {
  CvPoses gripper2base, target2cam;
  for (const ViewPoses& p : poses) {
    gripper2base.Append(p.base_from_tool);  // R_gripper2base = base_from_tool (A_i)
    target2cam.Append(p.cam_from_target);   // R_target2cam = cam_from_target (B_i)
  }
  cv::Mat cam2gripper_r, cam2gripper_t;  // R_cam2gripper = tool_from_cam (X)
  try {
    cv::calibrateHandEye(gripper2base.rotations, gripper2base.translations, target2cam.rotations,
                         target2cam.translations, cam2gripper_r, cam2gripper_t, method);
  } catch (const cv::Exception& e) {
    *why = CvErrorMessage(e);
    return false;
  }
  return RigidFromCv(cam2gripper_r, cam2gripper_t, tool_from_cam, why);
}

template <HandEyeMethod kMethod>
class OpenCvHandEyeSolver : public ClosedFormSolver<Formulation::kAXXB> {
  const char* Name() const override { return Info(kMethod).name; }

  void SolveViews(const Problem& problem, Estimate* estimate,
                  SolverSummary* summary) const override {
    const HandEyeMethodInfo info = Info(kMethod);
    const std::vector<ViewPoses> poses = PosesOf(problem);
    std::string note, why;
    if (info.tan_half_angle || info.quaternions) {
      // Tsai and Horaud return an arbitrary rotation, Daniilidis NaNs, where
      // X is not observable: a failure that says why. The same sign-free
      // estimate of X gives the defects' numbers.
      Mat3 tool_from_cam_rotation;
      if (!QuickToolFromCamRotation(poses, &tool_from_cam_rotation, &why)) {
        return SetFailure(info.name, why, summary);
      }
      note = DefectNote(info, poses, tool_from_cam_rotation);
    }
    if (!CalibrateHandEye(poses, info.cv_method, &estimate->tool_from_cam, &why)) {
      return SetFailure(info.name, why, summary);
    }
    estimate->base_from_target.reset();
    summary->success = true;
    summary->message = std::string(info.name) + ": closed form on " + std::to_string(poses.size()) +
                       " views" + (note.empty() ? "" : "; " + note);
  }
};

// The folds of opencv.<method> by rwhe's replica (the header's comment).
template <HandEyeMethod kMethod>
class OpenCvHandEyeFoldReplica : public FoldReplica {
 public:
  bool Prepare(const Problem& problem, const Estimate& full, const SolverOptions& /*options*/,
               std::string* note) override {
    const HandEyeMethodInfo info = Info(kMethod);
    const char* paper = info.name + 7;  // "opencv.park" -> "park"
    poses_ = PosesOf(problem);
    if (info.tan_half_angle || info.quaternions) {
      Mat3 rotation;
      std::string why;
      if (!QuickToolFromCamRotation(poses_, &rotation, &why)) {
        *note = why;
        return false;
      }
      if (const std::string defect = DefectNote(info, poses_, rotation); !defect.empty()) {
        *note = "OpenCV's own folds: " + defect;
        return false;
      }
    }
    replica_.emplace(Replicated(), problem);
    if (replica_->fragile_pairs() > 0) {
      *note = "OpenCV's own folds: " + PairCount(replica_->fragile_pairs(), poses_.size()) +
              " where rounding could decide OpenCV's conversion branch";
      return false;
    }
    Rigid x;
    std::string why;
    if (!replica_->Solve({}, &x, &why)) {
      *note = "OpenCV's own folds: the replica declines the full data: " + why;
      return false;
    }
    const double diff =
        std::max((x.linear() - full.tool_from_cam.linear()).cwiseAbs().maxCoeff(),
                 (x.translation() - full.tool_from_cam.translation()).cwiseAbs().maxCoeff());
    char diff_text[32];
    std::snprintf(diff_text, sizeof diff_text, "%.0e", diff);
    if (!(diff <= kReplicaTolerance)) {
      *note = std::string("OpenCV's own folds: the replica is ") + diff_text +
              " from OpenCV on the full data";
      return false;
    }
    std::string name = paper;
    name[0] = static_cast<char>(name[0] - 'a' + 'A');
    *note = "folds by rwhe's replica of OpenCV's " + name +
            ", equal to OpenCV on the full data to " + diff_text;
    return true;
  }

  bool Solve(const std::vector<char>& keep, Estimate* estimate, std::string* why) const override {
    const HandEyeMethodInfo info = Info(kMethod);
    if (info.tan_half_angle || info.quaternions) {
      // The solver's own observability check, on the fold's views.
      std::vector<ViewPoses> kept;
      for (size_t k = 0; k < poses_.size(); ++k) {
        if (keep[k]) kept.push_back(poses_[k]);
      }
      Mat3 rotation;
      if (!QuickToolFromCamRotation(kept, &rotation, why)) return false;
    }
    if (!replica_->Solve(keep, &estimate->tool_from_cam, why)) return false;
    estimate->base_from_target.reset();
    return true;
  }

 private:
  // The replica's largest difference from OpenCV's X on the full data (the
  // rotation's entries, the translation's in metres).
  static constexpr double kReplicaTolerance = 1e-9;

  static OpenCvHandEye Replicated() {
    switch (kMethod) {
      case HandEyeMethod::kTsai:
        return OpenCvHandEye::kTsai;
      case HandEyeMethod::kPark:
        return OpenCvHandEye::kPark;
      case HandEyeMethod::kHoraud:
        return OpenCvHandEye::kHoraud;
      case HandEyeMethod::kAndreff:
        return OpenCvHandEye::kAndreff;
      case HandEyeMethod::kDaniilidis:
        return OpenCvHandEye::kDaniilidis;
    }
    throw std::logic_error("unknown HandEyeMethod");  // programmer error
  }

  std::vector<ViewPoses> poses_;
  std::optional<OpenCvHandEyeReplica> replica_;
};

// ---------------------------------------------------------------------------
// AX = ZB: cv::calibrateRobotWorldHandEye.

enum class RobotWorldMethod { kShah, kLi };

template <RobotWorldMethod kMethod>
class OpenCvRobotWorldSolver : public ClosedFormSolver<Formulation::kAXZB> {
  static constexpr bool kShah = kMethod == RobotWorldMethod::kShah;
  const char* Name() const override { return kShah ? "opencv.shah" : "opencv.li"; }

  void SolveViews(const Problem& problem, Estimate* estimate,
                  SolverSummary* summary) const override {
    const char* name = Name();
    CvPoses world2cam, base2gripper;
    for (const View& v : problem.views) {
      // R_world2cam = cam_from_target (B_i).
      world2cam.Append(v.cam_from_target);
      // R_base2gripper = tool_from_base = inv(A_i).
      base2gripper.Append(v.base_from_tool.inverse());
    }
    cv::Mat base2world_r, base2world_t;    // R_base2world = target_from_base = inv(Z)
    cv::Mat gripper2cam_r, gripper2cam_t;  // R_gripper2cam = cam_from_tool = inv(X)
    try {
      cv::calibrateRobotWorldHandEye(
          world2cam.rotations, world2cam.translations, base2gripper.rotations,
          base2gripper.translations, base2world_r, base2world_t, gripper2cam_r, gripper2cam_t,
          kShah ? cv::CALIB_ROBOT_WORLD_HAND_EYE_SHAH : cv::CALIB_ROBOT_WORLD_HAND_EYE_LI);
    } catch (const cv::Exception& e) {
      return SetFailure(name, CvErrorMessage(e), summary);
    }
    Rigid target_from_base, cam_from_tool;
    std::string why;
    if (!RigidFromCv(base2world_r, base2world_t, &target_from_base, &why) ||
        !RigidFromCv(gripper2cam_r, gripper2cam_t, &cam_from_tool, &why)) {
      return SetFailure(name, why, summary);
    }
    estimate->tool_from_cam = cam_from_tool.inverse();
    estimate->base_from_target = target_from_base.inverse();
    summary->success = true;
    summary->message =
        std::string(name) + ": closed form on " + std::to_string(problem.views.size()) + " views";
  }
};

using TsaiSolver = OpenCvHandEyeSolver<HandEyeMethod::kTsai>;
using ParkSolver = OpenCvHandEyeSolver<HandEyeMethod::kPark>;
using HoraudSolver = OpenCvHandEyeSolver<HandEyeMethod::kHoraud>;
using AndreffSolver = OpenCvHandEyeSolver<HandEyeMethod::kAndreff>;
using DaniilidisSolver = OpenCvHandEyeSolver<HandEyeMethod::kDaniilidis>;
using TsaiFolds = OpenCvHandEyeFoldReplica<HandEyeMethod::kTsai>;
using ParkFolds = OpenCvHandEyeFoldReplica<HandEyeMethod::kPark>;
using HoraudFolds = OpenCvHandEyeFoldReplica<HandEyeMethod::kHoraud>;
using AndreffFolds = OpenCvHandEyeFoldReplica<HandEyeMethod::kAndreff>;
using DaniilidisFolds = OpenCvHandEyeFoldReplica<HandEyeMethod::kDaniilidis>;
using ShahSolver = OpenCvRobotWorldSolver<RobotWorldMethod::kShah>;
using LiSolver = OpenCvRobotWorldSolver<RobotWorldMethod::kLi>;

}  // namespace

RWHE_REGISTER_SOLVER(TsaiSolver, "opencv.tsai");
RWHE_REGISTER_SOLVER(ParkSolver, "opencv.park");
RWHE_REGISTER_SOLVER(HoraudSolver, "opencv.horaud");
RWHE_REGISTER_SOLVER(AndreffSolver, "opencv.andreff");
RWHE_REGISTER_SOLVER(DaniilidisSolver, "opencv.daniilidis");
RWHE_REGISTER_SOLVER(ShahSolver, "opencv.shah");
RWHE_REGISTER_SOLVER(LiSolver, "opencv.li");
RWHE_REGISTER_FOLD_REPLICA(TsaiFolds, "opencv.tsai");
RWHE_REGISTER_FOLD_REPLICA(ParkFolds, "opencv.park");
RWHE_REGISTER_FOLD_REPLICA(HoraudFolds, "opencv.horaud");
RWHE_REGISTER_FOLD_REPLICA(AndreffFolds, "opencv.andreff");
RWHE_REGISTER_FOLD_REPLICA(DaniilidisFolds, "opencv.daniilidis");

}  // namespace rwhe
