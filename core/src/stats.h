// Small statistics for core's checks (internal to core/src).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "rwhe/rigid.h"

namespace rwhe {

// The median (the mean of the middle two for an even count); NaN when empty.
inline double Median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  const double upper = v[m];
  if (v.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + m));
}

// median + k * 1.4826 * MAD (k robust sigmas above the median), at least
// `floor`.
inline double RobustLimit(const std::vector<double>& v, double k, double floor) {
  const double med = Median(v);
  std::vector<double> dev;
  for (double x : v) dev.push_back(std::abs(x - med));
  return std::max(floor, med + k * 1.4826 * Median(dev));
}

}  // namespace rwhe
