// The shape every rwhe command-line tool shares (COLMAP-style): CLI11 parsing
// with one line on a bad option, and a main() that catches at the top. Bad
// input (rwhe::InputError, an unknown registry name) exits 2 with one line on
// stderr naming the problem; anything else is a bug and exits 1.
//
//   int Run(int argc, char** argv) {
//     CLI::App app{"..."};
//     ...
//     if (const int code = rwhe_tools::Parse(app, argc, argv, "calibrate"); code >= 0) return code;
//     ...
//   }
//   int main(int argc, char** argv) { return rwhe_tools::Main("calibrate", Run, argc, argv); }
#pragma once

#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <string>

#include "rwhe/dataset.h"

namespace rwhe_tools {

// Parses the command line. Returns -1 to go on, or the exit code to return
// at once: 0 after --help, 2 after a bad option (reported on one line).
inline int Parse(CLI::App& app, int argc, char** argv, const char* tool) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: %s (see --help)\n", tool, e.what());
    return 2;
  }
  return -1;
}

// A number for a table: fixed-point with `digits` decimals, "-" when not finite.
inline std::string Fixed(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

inline int Main(const char* tool, int (*run)(int, char**), int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const rwhe::InputError& e) {
    std::fprintf(stderr, "%s: %s\n", tool, e.what());
    return 2;
  } catch (const std::invalid_argument& e) {  // unknown method, detector or plugin name
    std::fprintf(stderr, "%s: %s\n", tool, e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: internal error: %s\n", tool, e.what());
    return 1;
  }
}

}  // namespace rwhe_tools
