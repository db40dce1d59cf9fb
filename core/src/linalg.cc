#include "rwhe/linalg.h"

namespace rwhe {

Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> SymmetricEigenDynamic(const Eigen::MatrixXd& m,
                                                                     int options) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(m, options);
}

Eigen::JacobiSVD<Eigen::MatrixXd> JacobiSvd(const Eigen::MatrixXd& m, unsigned options) {
  return Eigen::JacobiSVD<Eigen::MatrixXd>(m, options);
}

// Sizes 4 to 9: the dynamic-size solver (see linalg.h).
template <int N>
SymmetricEigenResult<N> SymmetricEigen(const Eigen::Matrix<double, N, N>& m) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Eigen::MatrixXd(m),
                                                           Eigen::ComputeEigenvectors);
  SymmetricEigenResult<N> result;
  result.ok = eig.info() == Eigen::Success;
  result.values = eig.eigenvalues();
  result.vectors = eig.eigenvectors();
  return result;
}

// 3x3: Eigen's fixed-size solver.
template <>
SymmetricEigenResult<3> SymmetricEigen(const Eigen::Matrix3d& m) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m);
  SymmetricEigenResult<3> result;
  result.ok = eig.info() == Eigen::Success;
  result.values = eig.eigenvalues();
  result.vectors = eig.eigenvectors();
  return result;
}

template SymmetricEigenResult<4> SymmetricEigen(const Eigen::Matrix<double, 4, 4>&);
template SymmetricEigenResult<6> SymmetricEigen(const Eigen::Matrix<double, 6, 6>&);
template SymmetricEigenResult<8> SymmetricEigen(const Eigen::Matrix<double, 8, 8>&);
template SymmetricEigenResult<9> SymmetricEigen(const Eigen::Matrix<double, 9, 9>&);

}  // namespace rwhe
