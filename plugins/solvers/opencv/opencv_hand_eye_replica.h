// rwhe's replica, in Eigen, of OpenCV 4.6's cv::calibrateHandEye methods
// (calib3d/src/calibration_handeye.cpp): the same motion pairs i < j, the
// same per-pair terms with OpenCV's own conversions and their sign
// conventions (rot2quat and rot2quatMinimal take a quaternion's sign from
// the branch they pick; Rodrigues' small-angle and near-180-degree
// branches), the same equations and the same final steps (Tsai's
// quatMinimal2rot, Park's (M^T M)^(-1/2) M^T, Horaud's quat2rot of the
// smallest eigenvector, Andreff's joint 12-unknown system and
// normalizeRotation, Daniilidis' root choice and dualQuaternion2homogeneous),
// defects included. What differs is only how the linear algebra is done:
// OpenCV's SVD of the stacked 3K, 12K or 6K rows is replaced by the normal
// equations (or the eigenvectors of T^T T), summed from per-pair terms
// computed once, so that a subset of the views (a held-out fold) costs one
// sum over its pairs and one small solve. Where that could part from the
// SVD beyond ~1e-10 (an ill-conditioned system), Solve declines.
//
//   OpenCvHandEyeReplica park(OpenCvHandEye::kPark, problem);
//   Rigid x;
//   std::string why;
//   if (park.Solve({}, &x, &why)) ...  // all views: cv::calibrateHandEye's X
//
// Used for the held-out folds of opencv.* (opencv_solvers.cc), never for
// their full-data row, which is OpenCV's own.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rwhe/problem.h"

namespace rwhe {

// OpenCV 4.6's rot2quat: (w, x, y, z), its sign from the branch taken (the
// trace, or the largest diagonal entry), not from w >= 0.
Eigen::Vector4d OpenCvRot2Quat(const Mat3& m);

enum class OpenCvHandEye { kTsai, kPark, kHoraud, kAndreff, kDaniilidis };

class OpenCvHandEyeReplica {
 public:
  OpenCvHandEyeReplica(OpenCvHandEye method, const Problem& problem);

  // X = tool_from_cam (OpenCV's cam2gripper) from the pairs of the views i
  // with keep[i] != 0 (keep empty: every view), as RigidFromMatrix of
  // OpenCV's (R, t). False with *why where OpenCV would fail or return a
  // non-rotation, or where the replica's numerics may part from OpenCV's.
  bool Solve(const std::vector<char>& keep, Rigid* tool_from_cam, std::string* why) const;

  // Pairs whose conversion rounding could send down another branch than
  // OpenCV's (rot2quat's trace or diagonal within 1e-12 of a tie; Rodrigues'
  // sin(angle) within 1e-12 of 1e-5), or on Rodrigues' near-180-degree
  // branch: the replica may then part from OpenCV, and is not to be used.
  int fragile_pairs() const { return fragile_pairs_; }

 private:
  using Mat4d = Eigen::Matrix4d;
  using Mat8 = Eigen::Matrix<double, 8, 8>;
  using Mat12 = Eigen::Matrix<double, 12, 12>;
  using Vec12 = Eigen::Matrix<double, 12, 1>;

  // One pair's terms.
  struct Pair {
    int i = 0, j = 0;
    // The translation system (R_Aij - I) t = R t_Bij - t_Aij (Tsai, Park,
    // Horaud): c = R_Aij - I, and c^T c, c^T t_Aij.
    Mat3 c, ctc;
    Vec3 t_b, ct_ta;
    // The rotation's terms: Tsai's S^T S and S^T d (S = skew(Pg + Pc), d =
    // Pc - Pg); Park's b a^T.
    Mat3 rot3;
    Vec3 rhs3;
  };

  // Solve's steps over the pairs Uses keeps: each method's rotation (and
  // Andreff's and Daniilidis' translation with it), then the translation
  // of Tsai, Park and Horaud from the pairs' linear system (eq. 15).
  static bool Uses(const std::vector<char>& keep, const Pair& p);
  bool TsaiRotation(const std::vector<char>& keep, Mat3* r, std::string* why) const;
  bool ParkRotation(const std::vector<char>& keep, Mat3* r, std::string* why) const;
  bool HoraudRotation(const std::vector<char>& keep, Mat3* r, std::string* why) const;
  bool AndreffTransform(const std::vector<char>& keep, Mat3* r, Vec3* t, std::string* why) const;
  bool DaniilidisTransform(const std::vector<char>& keep, Mat3* r, Vec3* t, std::string* why) const;
  bool TranslationByPairs(const std::vector<char>& keep, const Mat3& r, Vec3* t,
                          std::string* why) const;

  OpenCvHandEye method_;
  int views_ = 0;
  int fragile_pairs_ = 0;
  std::vector<Pair> pairs_;
  // Horaud's (Q - W)^T (Q - W), Daniilidis' T_k^T T_k, Andreff's A_k^T A_k
  // and A_k^T b_k, one per pair.
  std::vector<Mat4d> rot4_;
  std::vector<Mat8> rot8_;
  std::vector<Mat12> ata12_;
  std::vector<Vec12> atb12_;
};

}  // namespace rwhe
