// rwhe/linalg.h: the decompositions compiled once give Eigen's fixed-size
// solvers' results bit for bit (the solvers and closed forms that call them
// used the fixed-size ones before), on random symmetric matrices, well and
// badly conditioned.
#include "rwhe/linalg.h"

#include <catch2/catch.hpp>
#include <random>

namespace {

template <int N>
Eigen::Matrix<double, N, N> RandomSymmetric(std::mt19937_64* rng, int trial) {
  std::normal_distribution<double> g;
  Eigen::Matrix<double, N, N> a;
  for (int i = 0; i < N * N; ++i) a.data()[i] = g(*rng);
  if (trial % 3 == 1) a.col(0) = 1e-3 * a.col(1) + 1e-9 * a.col(0);  // near singular
  return a.transpose() * a;
}

template <int N>
int SymmetricEigenMismatches(int trials) {
  std::mt19937_64 rng(N);
  int mismatches = 0;
  for (int t = 0; t < trials; ++t) {
    const Eigen::Matrix<double, N, N> m = RandomSymmetric<N>(&rng, t);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> fixed(m);
    const rwhe::SymmetricEigenResult<N> shared = rwhe::SymmetricEigen<N>(m);
    if (!shared.ok || shared.values != fixed.eigenvalues() ||
        shared.vectors != fixed.eigenvectors()) {
      ++mismatches;
    }
  }
  return mismatches;
}

}  // namespace

TEST_CASE("SymmetricEigen gives Eigen's fixed-size solver's bits", "[linalg]") {
  // The smallest and the largest size through the dynamic-size solver (6
  // and 8 take the same code; 3 is Eigen's fixed solver itself): each size
  // checked here costs ~7 s of compile time.
  CHECK(SymmetricEigenMismatches<4>(500) == 0);
  CHECK(SymmetricEigenMismatches<9>(500) == 0);
}

TEST_CASE("JacobiSvd gives Eigen's fixed-size 9x9 SVD's bits", "[linalg]") {
  using Mat9 = Eigen::Matrix<double, 9, 9>;
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g;
  int mismatches = 0;
  for (int t = 0; t < 500; ++t) {
    Mat9 m;
    for (int i = 0; i < 81; ++i) m.data()[i] = g(rng);
    const unsigned options = Eigen::ComputeFullU | Eigen::ComputeFullV;
    const Eigen::JacobiSVD<Mat9> fixed(m, options);
    const Eigen::JacobiSVD<Eigen::MatrixXd> shared = rwhe::JacobiSvd(m, options);
    if (shared.singularValues() != fixed.singularValues() || shared.matrixU() != fixed.matrixU() ||
        shared.matrixV() != fixed.matrixV()) {
      ++mismatches;
    }
  }
  CHECK(mismatches == 0);
}
