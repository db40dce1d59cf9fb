// From a Problem to every asked method's result with its metrics: the
// initialisation chain (each iterative method seeded by its default_init),
// the methods of one level in parallel, then the held-out folds of all of
// them together. The steps before (dataset -> Problem) are PrepareProblem
// (prepare.h); one method alone is RunMethod (solve.h).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rwhe/consistency.h"
#include "rwhe/dataset.h"
#include "rwhe/detector.h"
#include "rwhe/holdout.h"
#include "rwhe/metrics.h"
#include "rwhe/prepare.h"
#include "rwhe/problem.h"
#include "rwhe/solve.h"
#include "rwhe/solver.h"
#include "rwhe/warning.h"

namespace rwhe {

struct RunOptions {
  SolverOptions solver;
  // The closed-form method at the root of the initialisation chain: it
  // replaces the root each iterative method names in Traits().default_init
  // (the study's opencv.li). Empty: the study's chain as is. rwhe.shah by
  // default: the root decides only the start (README, Methods, has the
  // measurements behind the choice).
  std::string init = "rwhe.shah";
  // Held-out folds (rwhe/holdout.h): held-out errors and the jackknife
  // error bars, at one solve per fold and method. kUncertainty
  // runs them only for the methods that give no error bars of their own
  // (the closed forms, the n(E) costs), for whom the jackknife is the only
  // source; the others keep their Jacobian's.
  enum class Holdout { kOff, kAll, kUncertainty };
  Holdout holdout = Holdout::kOff;
  int max_folds = 0;  // 0: one view left out per fold (see LeaveOneViewOut)
  // Threads for the methods of one level of the chain (all closed forms,
  // then the methods they seed, ...) and for the held-out folds of all
  // methods together; results do not depend on it.
  int threads = 1;
};

// Runs the named methods, each once, in order. An iterative method is seeded
// by its Traits().default_init (run first, also when not named), with the
// chain's closed-form root replaced by options.init; a method whose seed
// failed fails with the reason. Z of a seed that gives X only is the chordal
// average of A_i X B_i. Returns the results of the named methods.
// `progress`, when given, hears ("solving", 0 and names.size()) and, with
// folds, ("held-out views", 0 and the number of methods held out).
std::vector<MethodResult> RunMethods(const std::vector<std::string>& names, const Problem& problem,
                                     const std::optional<GroundTruth>& truth,
                                     const RunOptions& options = RunOptions(),
                                     const ProgressFn& progress = ProgressFn());

}  // namespace rwhe
