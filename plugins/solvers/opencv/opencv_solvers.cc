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
// Guards for OpenCV 4.6 defects (fixed upstream in 4.10, opencv issue 24871 /
// PR 24897). calibrateHandEye builds every pair i < j of the absolute poses
// internally, so the guards act on its inputs, for Tsai, Horaud, Daniilidis:
//
//  1. Tsai parametrises X's rotation by tan(angle / 2) * axis: singular at a
//     180-degree X (raw Tsai is then off by 180 degrees) and an amplifier of
//     the noise near it.
//  2. Horaud, Daniilidis and Tsai need the quaternions of the tool and camera
//     motion of each pair to agree in sign, but OpenCV's rot2quat takes the
//     sign from the branch it picks (trace or largest diagonal), so motions
//     over 120 degrees can come out with opposite signs.
//  3. "Tsai fails on motions with tiny rotation": with all pairs formed, the
//     tiny pairs themselves are harmless (dropping them does not help, see
//     the tests); what goes wrong is 1's amplification of the noise in small
//     motions when X turns far. Dropping views would only cost information.
//
// One change of frames cures all three (ChooseFrames): it makes the unknown
// X' ~ I, far from 180 degrees, and makes the tool and camera rotations of
// every pair nearly equal, so that rot2quat takes the same branch for both.
// Tsai always runs in such frames. Horaud and Daniilidis do only when some
// pair's quaternion signs disagree in the given frames (checked with a
// replica of rot2quat), so on benign data they return OpenCV's own numbers.
// In the new frames the signs are checked again; should a pair still
// disagree (a motion at a branch boundary, under noise), further fixed frame
// changes are tried, and what remains is reported in the summary. Park and
// Andreff need no guard.
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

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
// Conditioning by a change of frames.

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

// New tool and camera frames (tool2, cam2). The data move to them as
//   base_from_tool2 = base_from_tool * tool_from_tool2,
//   cam2_from_target = inv(cam_from_cam2) * cam_from_target,
// so A_i X B_i = Z holds with X2 = tool2_from_cam2 = inv(tool_from_tool2) X cam_from_cam2,
// and the solution moves back as X = tool_from_tool2 * X2 * inv(cam_from_cam2).
struct FrameChange {
  Rigid tool_from_tool2 = Rigid::Identity();
  Rigid cam_from_cam2 = Rigid::Identity();

  std::vector<ViewPoses> Apply(const std::vector<ViewPoses>& poses) const {
    std::vector<ViewPoses> moved;
    moved.reserve(poses.size());
    const Rigid cam2_from_cam = cam_from_cam2.inverse();
    for (const ViewPoses& p : poses) {
      moved.push_back({p.base_from_tool * tool_from_tool2, cam2_from_cam * p.cam_from_target});
    }
    return moved;
  }
  Rigid Undo(const Rigid& tool2_from_cam2) const {
    return tool_from_tool2 * tool2_from_cam2 * cam_from_cam2.inverse();
  }
};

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
// Only used to pick a frame change, so its accuracy is not critical.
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

// Replica of OpenCV 4.6 rot2quat (calibration_handeye.cpp): (w, x, y, z)
// whose sign comes from the branch taken, not from w >= 0.
Eigen::Vector4d OpenCvRot2Quat(const Mat3& m) {
  const double trace = m.trace();
  if (trace > 0) {
    const double s = std::sqrt(trace + 1.0) * 2;
    return {0.25 * s, (m(2, 1) - m(1, 2)) / s, (m(0, 2) - m(2, 0)) / s, (m(1, 0) - m(0, 1)) / s};
  }
  if (m(0, 0) > m(1, 1) && m(0, 0) > m(2, 2)) {
    const double s = std::sqrt(1.0 + m(0, 0) - m(1, 1) - m(2, 2)) * 2;
    return {(m(2, 1) - m(1, 2)) / s, 0.25 * s, (m(0, 1) + m(1, 0)) / s, (m(0, 2) + m(2, 0)) / s};
  }
  if (m(1, 1) > m(2, 2)) {
    const double s = std::sqrt(1.0 + m(1, 1) - m(0, 0) - m(2, 2)) * 2;
    return {(m(0, 2) - m(2, 0)) / s, (m(0, 1) + m(1, 0)) / s, 0.25 * s, (m(1, 2) + m(2, 1)) / s};
  }
  const double s = std::sqrt(1.0 + m(2, 2) - m(0, 0) - m(1, 1)) * 2;
  return {(m(1, 0) - m(0, 1)) / s, (m(0, 2) + m(2, 0)) / s, (m(1, 2) + m(2, 1)) / s, 0.25 * s};
}

// Number of view pairs i < j whose tool and camera motion quaternions, as
// OpenCV's rot2quat computes them, disagree in sign. R_B = R_X^T R_A R_X
// means q_cam = +-conj(q_X) q_tool q_X, so each q_cam is compared with the
// q_tool carried through the estimate of X's rotation (dot <= 0: disagree).
// Valid in any frames; in conditioned ones (X2 ~ I) it is q_tool . q_cam.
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

// Fixed rotations tried, in order, as a common change of the tool and camera
// frames (X2 = D^T X' D stays ~ I): each moves the motion axes, and so the
// rot2quat branches, differently. The first is the identity.
std::vector<Mat3> FallbackRotations() {
  std::vector<Mat3> rotations = {Mat3::Identity()};
  const Vec3 axes[] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ(), Vec3(1, 1, 1).normalized(),
                       Vec3(1, -2, 3).normalized()};
  for (const Vec3& axis : axes) {
    rotations.push_back(RotationFromAxisAngle(axis * (kPi / 2)));
    rotations.push_back(RotationFromAxisAngle(axis * (2 * kPi / 3)));
  }
  return rotations;
}

// When a method runs in conditioned frames.
enum class Conditioning {
  kNever,        // Park (log maps), Andreff (Kronecker): no defect to guard
  kAlways,       // Tsai: its tan(angle / 2) parameter degrades continuously
  kOnSignFlips,  // Horaud, Daniilidis: only quaternion signs matter
};

std::string PairCount(int count, size_t num_views) {
  return std::to_string(count) + " of " + std::to_string(num_views * (num_views - 1) / 2) +
         " motion pairs";
}

// The frames a method runs in. Conditioned frames make X2 ~ I; among
// FallbackRotations() the first under which no pair (or else the fewest)
// has quaternions of opposite sign is taken. Pairs that still disagree are
// motions at a rot2quat branch boundary under noise; with X2 ~ I they carry
// almost no weight (their Tsai row skew(P_tool + P_cam) vanishes, Horaud
// keeps the solution an eigenvector), so a few are tolerated and reported in
// *note. Fails (with *why) when X is not observable, or when more than a
// tenth of the pairs disagree: then X2 ~ I cannot be trusted.
bool ChooseFrames(const std::vector<ViewPoses>& poses, Conditioning conditioning,
                  FrameChange* change, std::string* note, std::string* why) {
  *change = FrameChange();
  if (conditioning == Conditioning::kNever) return true;
  Mat3 tool_from_cam_rotation;
  if (!QuickToolFromCamRotation(poses, &tool_from_cam_rotation, why)) return false;
  if (conditioning == Conditioning::kOnSignFlips) {
    const int given_flips = CountQuaternionSignFlips(poses, tool_from_cam_rotation);
    if (given_flips == 0) return true;  // frames as given: OpenCV's own result
    *note = PairCount(given_flips, poses.size()) +
            " with opposite quaternion signs in the given frames; ";
  }
  int fewest_flips = -1;
  size_t best = 0;
  const std::vector<Mat3> candidates = FallbackRotations();
  for (size_t k = 0; k < candidates.size() && fewest_flips != 0; ++k) {
    FrameChange candidate;
    // tool_from_tool2 = D; cam_from_cam2 = R_X^T D, so X2 = D^T (X R_X^T) D ~ I.
    candidate.tool_from_tool2 = MakeRigid(candidates[k], Vec3::Zero());
    candidate.cam_from_cam2 =
        MakeRigid(tool_from_cam_rotation.transpose() * candidates[k], Vec3::Zero());
    const int flips = CountQuaternionSignFlips(candidate.Apply(poses), Mat3::Identity());
    if (fewest_flips < 0 || flips < fewest_flips) {
      fewest_flips = flips;
      best = k;
      *change = candidate;
    }
  }
  if (static_cast<size_t>(10 * fewest_flips) > poses.size() * (poses.size() - 1) / 2) {
    *why = PairCount(fewest_flips, poses.size()) +
           " keep quaternions of opposite sign under OpenCV's rot2quat after every frame "
           "change tried: the motions do not fit one X (the result would be wrong)";
    return false;
  }
  *note += "conditioned frames";
  if (best > 0) *note += " (fallback " + std::to_string(best) + ")";
  if (fewest_flips > 0) {
    *note += ", in which " + PairCount(fewest_flips, poses.size()) +
             " keep opposite quaternion signs (motions at a rot2quat branch boundary; "
             "negligible weight once X' ~ I)";
  }
  return true;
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
  Conditioning conditioning;
};

HandEyeMethodInfo Info(HandEyeMethod method) {
  switch (method) {
    case HandEyeMethod::kTsai:
      return {"opencv.tsai", cv::CALIB_HAND_EYE_TSAI, Conditioning::kAlways};
    case HandEyeMethod::kPark:
      return {"opencv.park", cv::CALIB_HAND_EYE_PARK, Conditioning::kNever};
    case HandEyeMethod::kHoraud:
      return {"opencv.horaud", cv::CALIB_HAND_EYE_HORAUD, Conditioning::kOnSignFlips};
    case HandEyeMethod::kAndreff:
      return {"opencv.andreff", cv::CALIB_HAND_EYE_ANDREFF, Conditioning::kNever};
    case HandEyeMethod::kDaniilidis:
      return {"opencv.daniilidis", cv::CALIB_HAND_EYE_DANIILIDIS, Conditioning::kOnSignFlips};
  }
  throw std::logic_error("unknown HandEyeMethod");  // programmer error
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
    cv::calibrateHandEye(gripper2base.rotations, gripper2base.translations,
                         target2cam.rotations, target2cam.translations, cam2gripper_r,
                         cam2gripper_t, method);
  } catch (const cv::Exception& e) {
    *why = CvErrorMessage(e);
    return false;
  }
  return RigidFromCv(cam2gripper_r, cam2gripper_t, tool_from_cam, why);
}

template <HandEyeMethod kMethod>
class OpenCvHandEyeSolver : public Solver {
 public:
  SolverTraits Traits() const override {
    SolverTraits traits;
    traits.formulation = Formulation::kAXXB;
    traits.estimates_base_from_target = false;
    return traits;
  }

  void Solve(const SolverOptions& /*options*/, const Problem& problem, Estimate* estimate,
             SolverSummary* summary) const override {
    const HandEyeMethodInfo info = Info(kMethod);
    if (!CheckViewCount(problem, Traits().min_views, info.name, summary)) return;
    const std::vector<ViewPoses> poses = PosesOf(problem);
    FrameChange change;
    std::string note, why;
    if (!ChooseFrames(poses, info.conditioning, &change, &note, &why)) {
      return SetFailure(info.name, why, summary);
    }
    Rigid tool2_from_cam2;
    if (!CalibrateHandEye(change.Apply(poses), info.cv_method, &tool2_from_cam2, &why)) {
      return SetFailure(info.name, why, summary);
    }
    estimate->tool_from_cam = change.Undo(tool2_from_cam2);
    estimate->base_from_target.reset();
    summary->success = true;
    summary->message = std::string(info.name) + ": closed form on " +
                       std::to_string(poses.size()) + " views" +
                       (note.empty() ? "" : "; " + note);
  }
};

// ---------------------------------------------------------------------------
// AX = ZB: cv::calibrateRobotWorldHandEye.

enum class RobotWorldMethod { kShah, kLi };

template <RobotWorldMethod kMethod>
class OpenCvRobotWorldSolver : public Solver {
 public:
  SolverTraits Traits() const override {
    SolverTraits traits;
    traits.formulation = Formulation::kAXZB;
    traits.estimates_base_from_target = true;
    return traits;
  }

  void Solve(const SolverOptions& /*options*/, const Problem& problem, Estimate* estimate,
             SolverSummary* summary) const override {
    const bool shah = kMethod == RobotWorldMethod::kShah;
    const char* name = shah ? "opencv.shah" : "opencv.li";
    if (!CheckViewCount(problem, Traits().min_views, name, summary)) return;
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
          shah ? cv::CALIB_ROBOT_WORLD_HAND_EYE_SHAH : cv::CALIB_ROBOT_WORLD_HAND_EYE_LI);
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
    summary->message = std::string(name) + ": closed form on " +
                       std::to_string(problem.views.size()) + " views";
  }
};

using TsaiSolver = OpenCvHandEyeSolver<HandEyeMethod::kTsai>;
using ParkSolver = OpenCvHandEyeSolver<HandEyeMethod::kPark>;
using HoraudSolver = OpenCvHandEyeSolver<HandEyeMethod::kHoraud>;
using AndreffSolver = OpenCvHandEyeSolver<HandEyeMethod::kAndreff>;
using DaniilidisSolver = OpenCvHandEyeSolver<HandEyeMethod::kDaniilidis>;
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

}  // namespace rwhe
