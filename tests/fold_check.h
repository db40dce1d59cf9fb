// Planned (capped or replica) held-out folds against exact ones: the
// test-side twin of tools/benchmark/bench_folds. Header-only, for the
// holdout and method-specific fold tests.
#pragma once

#include <catch2/catch.hpp>
#include <cmath>

#include "rwhe/holdout.h"
#include "rwhe/recommend.h"

namespace rwhe_test {

// planned / exact of a, b (1 when neither is finite).
inline double FoldRatio(double a, double b) {
  return std::isfinite(a) || std::isfinite(b) ? a / b : 1.0;
}

// The held-out px, mm and deg of both forms, and the six jackknife sigmas
// of X, of `planned` within `tol` (as a ratio) of `exact`'s.
inline void CheckSameHeldOut(const rwhe::HoldoutResult& planned, const rwhe::HoldoutResult& exact,
                             double tol) {
  for (const auto& [a, b] : {std::pair{planned.axzb, exact.axzb}, {planned.axxb, exact.axxb}}) {
    CHECK(FoldRatio(a.rrmse_px, b.rrmse_px) == Approx(1).margin(tol));
    CHECK(FoldRatio(a.mm, b.mm) == Approx(1).margin(tol));
    CHECK(FoldRatio(a.deg, b.deg) == Approx(1).margin(tol));
  }
  REQUIRE(planned.jackknife);
  REQUIRE(exact.jackknife);
  const Eigen::Matrix<double, 6, 1> sp = rwhe::SigmaDegMm(planned.jackknife->tool_from_cam);
  const Eigen::Matrix<double, 6, 1> se = rwhe::SigmaDegMm(exact.jackknife->tool_from_cam);
  for (int k = 0; k < 6; ++k) {
    INFO("X sigma component " << k << ": planned " << sp[k] << ", exact " << se[k]);
    CHECK(sp[k] / se[k] == Approx(1).margin(tol));
  }
}

}  // namespace rwhe_test
