#include <dlfcn.h>

#include <cmath>

#include "rwhe/dataset.h"
#include "rwhe/detector.h"
#include "rwhe/solver.h"

namespace rwhe {

// Function-local statics: safe to use from registrars in any translation unit
// or shared module, whatever the static initialisation order.
Registry<Solver>& SolverRegistry() {
  static Registry<Solver> registry("solver");
  return registry;
}

Registry<Detector>& DetectorRegistry() {
  static Registry<Detector> registry("detector");
  return registry;
}

void LoadPlugin(const std::string& path) {
  SolverRegistry().TakeConflicts();
  DetectorRegistry().TakeConflicts();
  if (!dlopen(path.c_str(), RTLD_NOW | RTLD_GLOBAL)) {
    const char* why = dlerror();
    throw InputError("cannot load plugin " + path + ": " + (why ? why : "unknown reason"));
  }
  std::string taken;
  const auto add = [&taken](auto& registry) {
    for (const std::string& n : registry.TakeConflicts()) {
      taken += (taken.empty() ? "" : ", ") + registry.kind() + " '" + n + "'";
    }
  };
  add(SolverRegistry());
  add(DetectorRegistry());
  if (!taken.empty()) {
    throw InputError("plugin " + path + " registers " + taken +
                     ", already registered by rwhe or an earlier --plugin: rename it in the "
                     "plugin (e.g. 'lab.park'), or load only one of the two");
  }
}

const char* TerminationName(Termination t) {
  switch (t) {
    case Termination::kNotIterative:
      return "NOT_ITERATIVE";
    case Termination::kConvergence:
      return "CONVERGENCE";
    case Termination::kNoConvergence:
      return "NO_CONVERGENCE";
    case Termination::kFailure:
      return "FAILURE";
  }
  return "?";
}

const char* FormulationName(Formulation f) { return f == Formulation::kAXXB ? "AXXB" : "AXZB"; }

std::string SolverOptions::Check() const {
  if (max_iterations <= 0) return "max_iterations must be positive";
  if (pixel_sigma && !(std::isfinite(*pixel_sigma) && *pixel_sigma > 0)) {
    return "pixel_sigma must be positive and finite";
  }
  if (robot_noise) return robot_noise->Check();
  return "";
}

bool CheckViewCount(const Problem& problem, int min_views, const std::string& method,
                    SolverSummary* summary) {
  summary->success = false;
  summary->iterations = 0;
  if (static_cast<int>(problem.views.size()) >= min_views) return true;
  summary->message = method + ": needs at least " + std::to_string(min_views) + " views, got " +
                     std::to_string(problem.views.size());
  return false;
}

void SetFailure(const std::string& method, const std::string& why, SolverSummary* summary) {
  summary->success = false;
  summary->message = method + ": " + why;
}

}  // namespace rwhe
