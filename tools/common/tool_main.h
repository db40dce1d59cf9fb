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

#include <malloc.h>
#include <sys/resource.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/prepare.h"
#include "rwhe/solver.h"
#include "rwhe/study.h"
#include "rwhe/version.h"
#include "tool_util.h"

namespace rwhe_tools {

// The first option of `app` (or of its subcommands) given a number that is
// not finite ("nan", "inf"): CLI11 reads them as doubles and its range
// checks let NaN through. Options of a floating type only (type names with
// FLOAT); "" when there is none.
inline std::string NonFiniteOption(const CLI::App& app) {
  for (const CLI::Option* o : app.get_options()) {
    if (o->get_type_name().find("FLOAT") == std::string::npos) continue;
    for (const std::string& value : o->results()) {
      char* end = nullptr;
      const double v = std::strtod(value.c_str(), &end);
      if (end != value.c_str() && !std::isfinite(v)) return o->get_name() + " " + value;
    }
  }
  for (const CLI::App* sub : app.get_subcommands()) {
    const std::string bad = NonFiniteOption(*sub);
    if (!bad.empty()) return bad;
  }
  return "";
}

// A check for a positive, finite number (CLI::PositiveNumber prints its
// range up to DBL_MAX in full, and lets NaN through).
inline CLI::Validator PositiveFinite() {
  return CLI::Validator(
      [](std::string& value) {
        char* end = nullptr;
        const double v = std::strtod(value.c_str(), &end);
        if (end == value.c_str() || *end != '\0' || !std::isfinite(v) || v <= 0) {
          return value + " is not a positive finite number";
        }
        return std::string();
      },
      "POSITIVE");
}

// A check for an unsigned 64-bit number given in full (CLI11 clamps
// 2^64 to 2^64 - 1 and wraps -1 round): digits only, at most 2^64 - 1.
inline CLI::Validator Uint64() {
  return CLI::Validator(
      [](std::string& value) {
        uint64_t v = 0;
        const char* end = value.data() + value.size();
        const auto [ptr, ec] = std::from_chars(value.data(), end, v);
        if (value.empty() || ptr != end || ec != std::errc()) {
          return value + " is not a whole number from 0 to 18446744073709551615";
        }
        return std::string();
      },
      "UINT64");
}

// Every option's default (the value bound before parsing) in --help, but
// where the help text says it in words ("(default: fx)"): there the bound
// value is a placeholder (0, -1) that means "the type's default".
inline void ShowDefaults(CLI::App& app) {
  for (CLI::Option* o : app.get_options()) {
    if (o->get_type_size() == 0 || !o->get_default_str().empty()) continue;  // flags
    if (o->get_description().find("default") != std::string::npos) continue;
    o->capture_default_str();
    if (o->get_default_str() == "[]") o->default_str("");  // an empty list: no default shown
  }
  for (CLI::App* sub : app.get_subcommands({})) ShowDefaults(*sub);
}

// Parses the command line, with --version ("calibrate 0.1.0 (rwhe)") and the
// options' defaults in --help. Returns -1 to go on, or the exit code to
// return at once: 0 after --help or --version, 2 after a bad option
// (reported on one line), including a number that is not finite.
inline int Parse(CLI::App& app, int argc, char** argv, const char* tool) {
  app.set_version_flag("--version", std::string(tool) + " " + rwhe::Version() + " (rwhe)");
  ShowDefaults(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: %s (see --help)\n", tool, e.what());
    return 2;
  }
  const std::string bad = NonFiniteOption(app);
  if (!bad.empty()) {
    std::fprintf(stderr, "%s: %s: give a finite number (see --help)\n", tool, bad.c_str());
    return 2;
  }
  return -1;
}

}  // namespace rwhe_tools
