// Eigen's symmetric eigen solver and Jacobi SVD compiled once, in
// core/src/linalg.cc, instead of in every file that calls them: each
// instantiation costs seconds of compile time (~7 s for one
// SelfAdjointEigenSolver of a fixed size at -O3), and most files that use them
// take one or two sizes each.
//
// The results are Eigen's own, bit for bit: sizes 4 to 9 go through the
// dynamic-size solver, which runs the same algorithm as the fixed-size one
// and gave the same bits on 20000 random matrices of each size; 3x3 through
// the fixed-size solver (Eigen has a direct tridiagonalisation of its own for
// it: other bits than the dynamic one), as do sizes not listed here (12:
// other bits too), which callers keep as they were.
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

namespace rwhe {

// Eigen::SelfAdjointEigenSolver of a symmetric N x N matrix (its lower
// triangle is read): ok false where the solver fails; eigenvalues ascending,
// eigenvectors as columns in the same order. N = 3, 4, 6, 8 or 9.
template <int N>
struct SymmetricEigenResult {
  bool ok = false;
  Eigen::Matrix<double, N, 1> values;
  Eigen::Matrix<double, N, N> vectors;
};
template <int N>
SymmetricEigenResult<N> SymmetricEigen(const Eigen::Matrix<double, N, N>& m);
template <>
SymmetricEigenResult<3> SymmetricEigen(const Eigen::Matrix3d& m);

// The same for a matrix of any size (options: Eigen::ComputeEigenvectors or
// Eigen::EigenvaluesOnly).
Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> SymmetricEigenDynamic(
    const Eigen::MatrixXd& m, int options = Eigen::ComputeEigenvectors);

// Eigen::JacobiSVD<Eigen::MatrixXd>(m, options) (Eigen::ComputeThinU, ...).
Eigen::JacobiSVD<Eigen::MatrixXd> JacobiSvd(const Eigen::MatrixXd& m, unsigned options);

}  // namespace rwhe
