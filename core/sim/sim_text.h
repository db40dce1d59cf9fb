// Numbers as the generator writes them into messages, progress lines and the
// manifest (private to rwhe::sim: simulator.cc and generated_files.cc).
#pragma once

#include <iomanip>
#include <sstream>
#include <string>

namespace rwhe::sim_text {

// 15 significant digits, shortest form: 0.045, 1e-07.
inline std::string Num(double v) {
  std::ostringstream s;
  s << std::setprecision(15) << v;
  return s.str();
}

// `digits` decimals.
inline std::string Fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

}  // namespace rwhe::sim_text
