// Closed-form solvers of rwhe's own, in Eigen, without the joint-solve defect
// of OpenCV 4.6 (README, Methods: the joint-solve defect of
// opencv.li and opencv.andreff):
//
//   rwhe.shah     AX = ZB. M. Shah, "Solving the robot-world/hand-eye
//                 calibration problem using the Kronecker product", ASME J.
//                 Mechanisms Robotics 5(3), 2013. R_X and R_Z from the top
//                 singular pair of sum_i kron(R_Bi, R_Ai^T); translations by
//                 the paper's direct form (HandeyeShah.m), not OpenCV's
//                 inverted loop.
//   rwhe.li       AX = ZB. A. Li, L. Wang, D. Wu, "Simultaneous robot-world
//                 and hand-eye calibration using dual-quaternions and
//                 Kronecker product", Int. J. Phys. Sci. 5(10), 2010. Li's
//                 joint linear system in (R_X, R_Z, t_X, t_Z); only its
//                 rotation blocks are kept.
//   rwhe.andreff  AX = XB. N. Andreff, R. Horaud, B. Espiau, "Robot hand-eye
//                 calibration using structure-from-motion", IJRR 20(3), 2001.
//                 R_X from the null vector of the Kronecker rows of every
//                 motion pair i < j (as OpenCV forms them).
//
// The fix, for all three: the linear rotation rows fix the rotation blocks
// only up to a scale s; solving the translations in the same system lets them
// absorb (1 - s) times the lever arm. So each method (1) solves its rotations,
// (2) takes the nearest rotation (det +1) of each 3x3 block, and (3) solves the
// translations by linear least squares with those rotations fixed:
//   AX = ZB (A_i X B_i = Z):  R_Ai t_X - t_Z = -t_Ai - R_Ai R_X t_Bi
//   AX = XB (A_ij X = X B_ij): (R_Aij - I) t_X = R_X t_Bij - t_Aij
// Measured in methods.md: kuka_1 Li 7.82 -> 2.50 px, Shah 2.531 -> 2.496 px,
// Andreff 2.58 -> 2.54 px.
//
// Degenerate data (fewer than 3 views, motions about fewer than two axes,
// rank-deficient systems, non-finite numbers) come back as a failed summary.
#include <Eigen/Dense>
#include <cmath>
#include <string>
#include <vector>

#include "closed_form_solver.h"
#include "rwhe/linalg.h"
#include "rwhe/solver.h"

namespace rwhe {
namespace {

using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat9 = Eigen::Matrix<double, 9, 9>;

// Relative singular value below which a linear system counts as rank-deficient.
constexpr double kRankTolerance = 1e-10;

// kron(p, q) of two 3x3 matrices: (3i + k, 3j + l) = p(i, j) q(k, l), so that
// vec(P Q S) = kron(S^T, P) vec(Q) for column-major vec (Eigen's storage).
Mat9 Kron(const Mat3& p, const Mat3& q) {
  Mat9 k;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) k.block<3, 3>(3 * i, 3 * j) = p(i, j) * q;
  return k;
}

Mat3 Unvec(const Vec9& v) { return Eigen::Map<const Mat3>(v.data()); }

// A 3x3 block of a homogeneous solution, known up to scale: the sign that
// makes det > 0, then the nearest rotation. Fails for a (near-)singular block.
bool RotationFromBlock(const Mat3& block, const char* what, Mat3* rotation, std::string* why) {
  const double det = block.determinant();
  if (!std::isfinite(det) || std::abs(det) < 1e-12 * std::pow(block.norm(), 3)) {
    *why = std::string("the linear solution's ") + what + " block is singular";
    return false;
  }
  *rotation = NearestRotation(det > 0 ? block : Mat3(-block));
  return true;
}

// Linear least squares x = argmin |m x - b|, failing (with *why) when m is
// rank-deficient: the smallest singular value below kRankTolerance of the
// largest, or below 1e-8.
bool LeastSquares(const Eigen::MatrixXd& m, const Eigen::VectorXd& b, const char* what,
                  Eigen::VectorXd* x, std::string* why) {
  if (!m.allFinite() || !b.allFinite()) {
    *why = std::string("non-finite numbers in the ") + what + " system";
    return false;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd =
      JacobiSvd(m, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& s = svd.singularValues();
  // Relative, and absolute for systems of rounding noise (no motion at all).
  if (s.size() < m.cols() || !(s(s.size() - 1) > kRankTolerance * s(0)) ||
      !(s(s.size() - 1) > 1e-8)) {
    *why = std::string("the ") + what + " system is rank-deficient (" + std::to_string(m.cols()) +
           " unknowns): the motions do not determine them";
    return false;
  }
  *x = svd.solve(b);
  return true;
}

// Translations of AX = ZB with the rotations fixed, stacked over the views:
//   [R_Ai  -I] [t_X; t_Z] = -t_Ai - R_Ai R_X t_Bi.
bool AxzbTranslations(const Problem& problem, const Mat3& r_x, Vec3* t_x, Vec3* t_z,
                      std::string* why) {
  const int n = static_cast<int>(problem.views.size());
  Eigen::MatrixXd m(3 * n, 6);
  Eigen::VectorXd b(3 * n);
  for (int i = 0; i < n; ++i) {
    const Rigid& a = problem.views[i].base_from_tool;
    const Rigid& bi = problem.views[i].cam_from_target;
    m.block<3, 3>(3 * i, 0) = a.linear();
    m.block<3, 3>(3 * i, 3) = -Mat3::Identity();
    b.segment<3>(3 * i) = -a.translation() - a.linear() * r_x * bi.translation();
  }
  Eigen::VectorXd x;
  if (!LeastSquares(m, b, "translation", &x, why)) return false;
  *t_x = x.head<3>();
  *t_z = x.tail<3>();
  return true;
}

// Shah: A_i X B_i = Z gives R_X = R_Ai^T R_Z R_Bi^T, vec(R_X) = M_i vec(R_Z)
// with the orthogonal M_i = kron(R_Bi, R_Ai^T). K = sum M_i has its largest
// singular value n exactly at (vec R_X, vec R_Z), up to a common scale.
bool ShahRotations(const Problem& problem, Mat3* r_x, Mat3* r_z, std::string* why) {
  Mat9 k = Mat9::Zero();
  for (const View& v : problem.views) {
    k += Kron(v.cam_from_target.linear(), v.base_from_tool.linear().transpose());
  }
  if (!k.allFinite()) {
    *why = "non-finite numbers in the poses";
    return false;
  }
  // The dynamic-size SVD: the same bits as Eigen::JacobiSVD<Mat9> (linalg.h).
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd =
      JacobiSvd(k, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec9 s = svd.singularValues();
  if (!(s(0) - s(1) > kRankTolerance * s(0))) {
    *why =
        "the top singular value of the Kronecker sum is repeated: the rotations turn about "
        "fewer than two axes, R_X and R_Z are not determined";
    return false;
  }
  return RotationFromBlock(Unvec(svd.matrixU().col(0)), "R_X", r_x, why) &&
         RotationFromBlock(Unvec(svd.matrixV().col(0)), "R_Z", r_z, why);
}

// Li: unknowns u = [vec R_X; vec R_Z; t_X; t_Z] (24), per view
//   kron(R_Bi^T, R_Ai) vec R_X - vec R_Z                       = 0     (9 rows)
//   kron(t_Bi^T, R_Ai) vec R_X + R_Ai t_X - t_Z                = -t_Ai (3 rows)
// solved jointly as Li and OpenCV do; only the rotation blocks are kept.
bool LiRotations(const Problem& problem, Mat3* r_x, Mat3* r_z, std::string* why) {
  const int n = static_cast<int>(problem.views.size());
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(12 * n, 24);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(12 * n);
  for (int i = 0; i < n; ++i) {
    const Rigid& a = problem.views[i].base_from_tool;
    const Rigid& bi = problem.views[i].cam_from_target;
    m.block<9, 9>(12 * i, 0) = Kron(bi.linear().transpose(), a.linear());
    m.block<9, 9>(12 * i, 9) = -Mat9::Identity();
    for (int j = 0; j < 3; ++j) m.block<3, 3>(12 * i + 9, 3 * j) = bi.translation()(j) * a.linear();
    m.block<3, 3>(12 * i + 9, 18) = a.linear();
    m.block<3, 3>(12 * i + 9, 21) = -Mat3::Identity();
    b.segment<3>(12 * i + 9) = -a.translation();
  }
  Eigen::VectorXd u;
  if (!LeastSquares(m, b, "joint linear", &u, why)) return false;
  const Mat3 block_x = Unvec(u.segment<9>(0));
  const Mat3 block_z = Unvec(u.segment<9>(9));
  // The rotation rows are homogeneous: both blocks share one scale (and sign).
  const double sign = block_x.determinant() < 0 ? -1.0 : 1.0;
  return RotationFromBlock(sign * block_x, "R_X", r_x, why) &&
         RotationFromBlock(sign * block_z, "R_Z", r_z, why);
}

// Every pair i < j, as cv::calibrateHandEye forms them:
//   A_ij = inv(A_j) A_i (tool_j_from_tool_i),  B_ij = B_j inv(B_i) (cam_j_from_cam_i).
std::vector<Motion> AllPairMotions(const Problem& problem) {
  std::vector<Motion> motions;
  const int n = static_cast<int>(problem.views.size());
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const View& vi = problem.views[i];
      const View& vj = problem.views[j];
      motions.push_back({i, j, vj.base_from_tool.inverse() * vi.base_from_tool,
                         vj.cam_from_target * vi.cam_from_target.inverse()});
    }
  }
  return motions;
}

// Andreff: R_Aij R_X = R_X R_Bij, i.e. (I9 - kron(R_Bij, R_Aij)) vec R_X = 0
// (vec(R_Aij R_X R_Bij^T) = vec R_X). R_X spans the null space of the stacked
// rows: the eigenvector of the smallest eigenvalue of their 9x9 normal matrix,
// which must be simple.
bool AndreffRotation(const std::vector<Motion>& motions, Mat3* r_x, std::string* why) {
  Mat9 normal = Mat9::Zero();
  for (const Motion& mo : motions) {
    const Mat9 rows =
        Mat9::Identity() - Kron(mo.cam_j_from_cam_i.linear(), mo.tool_j_from_tool_i.linear());
    normal += rows.transpose() * rows;
  }
  if (!normal.allFinite()) {
    *why = "non-finite numbers in the poses";
    return false;
  }
  const SymmetricEigenResult<9> eig = SymmetricEigen<9>(normal);
  const Vec9& ev = eig.values;  // ascending
  // The second eigenvalue is a sum of squared rotation differences (~ angle^2
  // per pair): below 1e-12 per pair the motions hardly turn at all.
  if (!eig.ok || !(ev(1) - ev(0) > kRankTolerance * ev(8)) ||
      !(ev(1) > 1e-12 * static_cast<double>(motions.size()))) {
    *why =
        "the rotation rows have a null space of more than one dimension: the motions turn "
        "about fewer than two axes, R_X is not determined";
    return false;
  }
  return RotationFromBlock(Unvec(eig.vectors.col(0)), "R_X", r_x, why);
}

// (R_Aij - I) t_X = R_X t_Bij - t_Aij, stacked over the motions.
bool AndreffTranslation(const std::vector<Motion>& motions, const Mat3& r_x, Vec3* t_x,
                        std::string* why) {
  const int n = static_cast<int>(motions.size());
  Eigen::MatrixXd m(3 * n, 3);
  Eigen::VectorXd b(3 * n);
  for (int k = 0; k < n; ++k) {
    const Rigid& a = motions[k].tool_j_from_tool_i;
    const Rigid& bk = motions[k].cam_j_from_cam_i;
    m.block<3, 3>(3 * k, 0) = a.linear() - Mat3::Identity();
    b.segment<3>(3 * k) = r_x * bk.translation() - a.translation();
  }
  Eigen::VectorXd x;
  if (!LeastSquares(m, b, "translation", &x, why)) return false;
  *t_x = x;
  return true;
}

bool FiniteRigid(const Rigid& t) { return t.matrix().allFinite(); }

enum class RobotWorldMethod { kShah, kLi };

template <RobotWorldMethod kMethod>
class RobotWorldSolver : public ClosedFormSolver<Formulation::kAXZB> {
  static constexpr bool kShah = kMethod == RobotWorldMethod::kShah;
  const char* Name() const override { return kShah ? "rwhe.shah" : "rwhe.li"; }

  void SolveViews(const Problem& problem, Estimate* estimate,
                  SolverSummary* summary) const override {
    const char* name = Name();
    Mat3 r_x, r_z;
    Vec3 t_x, t_z;
    std::string why;
    const bool rotations =
        kShah ? ShahRotations(problem, &r_x, &r_z, &why) : LiRotations(problem, &r_x, &r_z, &why);
    if (!rotations || !AxzbTranslations(problem, r_x, &t_x, &t_z, &why)) {
      return SetFailure(name, why, summary);
    }
    const Rigid tool_from_cam = MakeRigid(r_x, t_x);
    const Rigid base_from_target = MakeRigid(r_z, t_z);
    if (!FiniteRigid(tool_from_cam) || !FiniteRigid(base_from_target)) {
      return SetFailure(name, "the solution is not finite", summary);
    }
    estimate->tool_from_cam = tool_from_cam;
    estimate->base_from_target = base_from_target;
    summary->success = true;
    summary->message = std::string(name) + ": closed form on " +
                       std::to_string(problem.views.size()) +
                       " views; translations solved with the rotations fixed";
  }
};

class AndreffSolver : public ClosedFormSolver<Formulation::kAXXB> {
  const char* Name() const override { return "rwhe.andreff"; }

  void SolveViews(const Problem& problem, Estimate* estimate,
                  SolverSummary* summary) const override {
    const char* name = Name();
    const std::vector<Motion> motions = AllPairMotions(problem);
    Mat3 r_x;
    Vec3 t_x;
    std::string why;
    if (!AndreffRotation(motions, &r_x, &why) || !AndreffTranslation(motions, r_x, &t_x, &why)) {
      return SetFailure(name, why, summary);
    }
    const Rigid tool_from_cam = MakeRigid(r_x, t_x);
    if (!FiniteRigid(tool_from_cam)) return SetFailure(name, "the solution is not finite", summary);
    estimate->tool_from_cam = tool_from_cam;
    estimate->base_from_target.reset();
    summary->success = true;
    summary->message = std::string(name) + ": closed form on " +
                       std::to_string(problem.views.size()) + " views (" +
                       std::to_string(motions.size()) +
                       " motion pairs); translation solved with the rotation fixed";
  }
};

using ShahSolver = RobotWorldSolver<RobotWorldMethod::kShah>;
using LiSolver = RobotWorldSolver<RobotWorldMethod::kLi>;

}  // namespace

RWHE_REGISTER_SOLVER(ShahSolver, "rwhe.shah");
RWHE_REGISTER_SOLVER(LiSolver, "rwhe.li");
RWHE_REGISTER_SOLVER(AndreffSolver, "rwhe.andreff");

}  // namespace rwhe
