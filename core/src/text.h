// Number formatting for core's messages (internal to core/src).
#pragma once

#include <iomanip>
#include <sstream>
#include <string>

namespace rwhe {

// Fixed-point with `digits` decimals: FixedText(1.23456, 2) == "1.23".
inline std::string FixedText(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

}  // namespace rwhe
