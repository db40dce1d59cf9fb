// Uncertainty (Estimate::uncertainty, problem.h's convention: R = R_est
// Exp(dtheta) about the estimate's own axes, t = t_est + dt) from the
// Jacobian at the optimum, sigma^2 (J^T J)^-1 (JacobianUncertainty; left
// empty when J is rank-deficient or the computation fails; the solve
// stands), for the methods with a zero-mean least-squares residual:
//  - the _block variants, rx (X only for xc*_block and rx), rp1 and rp1k
//    (X's and Z's blocks of the joint covariance with the camera), with
//    sigma^2 = 2 cost / (residuals - free parameters): the residuals are
//    unweighted, their variance is estimated from the fit;
//  - rz: its log(cosh(e)) residuals are not Gaussian and their Gauss-Newton
//    matrix is not an inverse covariance; the covariance is rp1's (plain
//    pixel residuals, scaled as above) at RZ's optimum;
//  - rp1_ml: unscaled, its residuals being whitened already (the pixels by
//    the sigma_px re-estimated from them, the N_i by the prior's given
//    sigmas, which a common scale would wrongly stretch).
// n(E) methods get none: 1 + |e| is not a zero-mean residual (core
// jackknifes them). Measured on 12 generated views with 0.5 px noise (80
// trials): rp1's predicted sigma of the 6 components of X within 0.97-1.14
// of the Monte-Carlo spread (Z 0.88-1.18), 95% intervals covering 96% (Z 95%).
#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <optional>
#include <vector>

#include "ceres_costs.h"
#include "ceres_solver_internal.h"
#include "rwhe/linalg.h"
#include "rwhe/solver.h"

namespace rwhe {
namespace ceres_solver {

namespace {

// A (q, t) block pair's tangent covariance in problem.h's convention. Ceres
// 2.1's EigenQuaternionManifold::Plus(q, d) is [cos|d|, sin|d| d / |d|] * q
// (manifold.h; a left product): R(q + d) = Exp(2 d) R(q), a rotation of
// angle 2 |d| about d in the parent frame. problem.h perturbs R on the
// right, about its own axes: Exp(2 d) R = R Exp(2 R^T d), so dtheta = 2 R^T d
// (the translation's tangent is dt itself).
Mat6 ToOwnAxes(const Mat3& rotation, const Mat6& tangent) {
  Mat6 map = Mat6::Identity();
  map.topLeftCorner<3, 3>() = 2.0 * rotation.transpose();
  return map * tangent * map.transpose();
}

}  // namespace

// sigma^2 (J^T J)^-1 of X (and of Z with with_z) at the problem's current
// point, u's arrays being its parameter blocks. With residual_variance,
// sigma^2 = 2 cost / (residuals - free parameters); otherwise 1 (whitened
// residuals). Empty when J is rank-deficient (the smallest eigenvalue of
// J^T J, scaled to a unit diagonal, under 1e-14 of the largest: Ceres'
// DENSE_SVD test) or not finite: the solve itself stands.
//
// J^T J is formed densely from the Jacobian in the tangent spaces and
// Cholesky-solved for the columns of X and Z: these problems have 12 to
// ~200 free parameters (rp1_ml: 12 + 6 per view), and ceres::Covariance's
// sparse QR of the 28560-row J of kuka_1 cost more than rp1's whole solve.
std::optional<Uncertainty> JacobianUncertainty(ceres::Problem* problem, const Unknowns& u,
                                               bool with_z, bool residual_variance) {
  // Ceres names blocks by mutable pointers; Evaluate does not write them.
  std::vector<double*> wanted = {const_cast<double*>(u.q_x), const_cast<double*>(u.t_x)};
  if (with_z) {
    wanted.insert(wanted.end(), {const_cast<double*>(u.q_z), const_cast<double*>(u.t_z)});
  }
  // The board scale's column (a tangent of 1) after X's and Z's (3 each).
  const int rigid_columns = 3 * static_cast<int>(wanted.size());
  if (u.fit_board_scale) wanted.push_back(const_cast<double*>(u.board_scale));
  for (const double* b : wanted) {
    if (problem->IsParameterBlockConstant(b)) return std::nullopt;
  }
  // The free blocks, X's and Z's first, and their columns.
  ceres::Problem::EvaluateOptions evaluate;
  evaluate.parameter_blocks = wanted;
  std::vector<double*> all;
  problem->GetParameterBlocks(&all);
  for (double* b : all) {
    if (std::find(wanted.begin(), wanted.end(), b) == wanted.end() &&
        !problem->IsParameterBlockConstant(b)) {
      evaluate.parameter_blocks.push_back(b);
    }
  }
  double cost = 0;
  ceres::CRSMatrix jacobian;
  if (!problem->Evaluate(evaluate, &cost, nullptr, nullptr, &jacobian)) return std::nullopt;
  const int n = jacobian.num_cols;
  const int dof = jacobian.num_rows - n;
  if (residual_variance && dof <= 0) return std::nullopt;
  const double variance = residual_variance ? 2.0 * cost / dof : 1.0;

  // Accumulated into the lower triangle, column ca's entries contiguous
  // (Eigen's column-major storage), each entry's products in the same order
  // as before: the same sums, at a fraction of the strided writes' time.
  Eigen::MatrixXd jtj = Eigen::MatrixXd::Zero(n, n);  // lower triangle
  double* const jtj_data = jtj.data();
  for (int r = 0; r < jacobian.num_rows; ++r) {
    const int end = jacobian.rows[r + 1];
    for (int a = jacobian.rows[r]; a < end; ++a) {
      const double va = jacobian.values[a];
      const int ca = jacobian.cols[a];
      for (int b = a; b < end; ++b) {
        const int cb = jacobian.cols[b];
        jtj_data[static_cast<size_t>(std::min(ca, cb)) * n + std::max(ca, cb)] +=
            va * jacobian.values[b];
      }
    }
  }
  jtj.triangularView<Eigen::StrictlyUpper>() = jtj.transpose();
  if (!jtj.allFinite()) return std::nullopt;
  // Scaled to a unit diagonal, so that the rank test does not depend on the
  // units (radians against metres).
  const Eigen::VectorXd diagonal = jtj.diagonal();
  if (!(diagonal.minCoeff() > 0)) return std::nullopt;
  const Eigen::VectorXd scale = diagonal.cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd scaled = scale.asDiagonal() * jtj * scale.asDiagonal();
  const Eigen::VectorXd eigenvalues =
      SymmetricEigenDynamic(scaled, Eigen::EigenvaluesOnly).eigenvalues();
  if (!(eigenvalues(0) > 1e-14 * eigenvalues(n - 1))) return std::nullopt;
  // The first m columns of (J^T J)^-1 = s S^-1 s (S the scaled matrix, s
  // the scale), X's and Z's tangents (and the board scale's).
  const int m = rigid_columns + (u.fit_board_scale ? 1 : 0);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, m);
  rhs.topRows(m) = scale.head(m).asDiagonal();
  const Eigen::MatrixXd columns = scale.asDiagonal() * scaled.llt().solve(rhs);
  const Eigen::MatrixXd tangent = variance * columns.topRows(m);
  if (!tangent.allFinite()) return std::nullopt;
  Uncertainty out;
  out.source = UncertaintySource::kJacobian;
  const Rigid x = Unknowns::Read(u.q_x, u.t_x);
  out.tool_from_cam = ToOwnAxes(x.linear(), tangent.topLeftCorner<6, 6>());
  if (with_z) {
    const Rigid z = Unknowns::Read(u.q_z, u.t_z);
    out.base_from_target = ToOwnAxes(z.linear(), tangent.block<6, 6>(6, 6));
  }
  if (u.fit_board_scale) out.board_scale_variance = tangent(rigid_columns, rigid_columns);
  return out;
}

}  // namespace ceres_solver
}  // namespace rwhe
