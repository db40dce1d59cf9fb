// A cheaper stand-in for a method's held-out folds (rwhe/holdout.h): an
// exact replica of the method's algorithm that the folds may use instead of
// the method itself, where it is shown on the whole data to give the
// method's own result. The full-data row stays the method's; only the folds
// change solver, and the fold note says so.
//
// A plugin registers one under the method's name:
//   RWHE_REGISTER_FOLD_REPLICA(ParkReplica, "opencv.park");
// and LeaveViewsOut (FoldSolve::kPlanned) then calls, once per run,
//   replica->Prepare(problem, full_estimate, fold_options, &note)
// and, if it agreed, replica->Solve(keep, &estimate, &why) for each fold; a
// fold the replica declines is solved by the method.
#pragma once

#include <string>
#include <vector>

#include "rwhe/problem.h"
#include "rwhe/registry.h"
#include "rwhe/solver.h"

namespace rwhe {

class FoldReplica {
 public:
  virtual ~FoldReplica() = default;
  FoldReplica() = default;
  FoldReplica(const FoldReplica&) = delete;
  FoldReplica& operator=(const FoldReplica&) = delete;

  // On the whole problem and the method's own estimate on it: whether the
  // replica may solve the folds (it equals the method there, and none of
  // the conditions under which it could part from the method in a fold
  // holds). options: what each fold would be solved with (the fold plan's:
  // the start, the step cap). *note: the fold note when true ("folds by
  // rwhe's replica of OpenCV's Park, equal to OpenCV on the full data to
  // 3e-12"), why not when false.
  virtual bool Prepare(const Problem& problem, const Estimate& full, const SolverOptions& options,
                       std::string* note) = 0;
  // The fold on the views i of the prepared problem with keep[i] != 0: X
  // (and Z, for a method that estimates it; otherwise left unset). False,
  // with *why, where the replica declines this fold. Called concurrently.
  virtual bool Solve(const std::vector<char>& keep, Estimate* estimate, std::string* why) const = 0;
};

Registry<FoldReplica>& FoldReplicaRegistry();

#define RWHE_REGISTER_FOLD_REPLICA(Class, name) \
  RWHE_REGISTER_IN(::rwhe::FoldReplicaRegistry(), ::rwhe::FoldReplica, Class, name)

}  // namespace rwhe
