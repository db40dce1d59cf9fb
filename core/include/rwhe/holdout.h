// How well a method predicts a view it did not see: leave-one-view-out
// (LOVO) solves, the held-out error of each view, and the jackknife
// uncertainty of X and Z from the same solves.
//
// Fold i solves the problem without view i, then predicts view i's board:
//  - AXZB: cam_i_from_target = inv(X) inv(A_i) Z (X and Z of the fold; Z by
//    the chordal average of the fold's views for a method that gives X only);
//  - AXXB: the motions that involve view i, (i-1 -> i) and (i -> i+1):
//    view j's board predicted from view j - 1 as inv(X) A_ij X B_{j-1}.
// Each prediction is scored at the board's corners, in pixels (undistorted,
// as every metric) and in millimetres: each corner's pixel miss scaled to
// its predicted depth (depth / f), i.e. how far across the line of sight the
// predicted corner lands from the seen one. (Not against the PnP board pose:
// its depth is PnP's least certain coordinate, and a method that refines the
// camera would be held against another camera's pose.) Pose-only data have
// no corners: the mm error is the distance between the predicted and the
// given target origin.
//
//   rwhe::HoldoutResult h = rwhe::LeaveOneViewOut("ceres.rp1", problem, estimate, options);
//   std::printf("held-out %.2f px, %.2f mm\n", h.axzb.rrmse_px, h.axzb.mm);
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rwhe/problem.h"
#include "rwhe/solver.h"

namespace rwhe {

// Pooled prediction error: RMS over the predicted corners (px and mm) and
// over the predictions (deg, the angle between predicted and measured board
// orientation). NaN where nothing was predicted.
struct PredictionError {
  double rrmse_px = kNaN;
  double mm = kNaN;
  double deg = kNaN;
  size_t corners = 0;      // corners behind rrmse_px / mm
  size_t predictions = 0;  // board poses predicted
};

struct HeldOutView {
  int view = -1;  // index in problem.views
  bool solved = false;
  std::string failure;   // when not solved
  PredictionError axzb;  // the view through inv(X) inv(A_i) Z
  PredictionError axxb;  // the motions into and out of the view
};

struct HoldoutResult {
  std::vector<HeldOutView> views;  // one per view of the problem
  int folds = 0;                   // folds run
  int folds_asked = 0;             // folds asked for (more than `folds` when the plan cut them)
  int folds_solved = 0;
  // An iterative method's LM steps per fold from the full estimate, kept
  // where they stop; 0: each fold solved to convergence (or a closed form).
  int max_steps = 0;
  // How the folds depart from exact folds as asked (capped steps, fewer
  // folds), for the output; empty when they do not.
  std::string note;
  PredictionError axzb;  // pooled over the solved folds
  PredictionError axxb;
  // Jackknife covariance of the K fold estimates about the full estimate:
  // (K - 1) / K sum (d_k - mean d)(d_k - mean d)^T, d_k the fold's X (and
  // Z) as the perturbation of problem.h's Uncertainty. Absent with fewer
  // than 3 solved folds.
  std::optional<Uncertainty> jackknife;
  double time_ms = 0.0;  // the folds' solves and predictions, summed (not wall)
  const PredictionError& Own(Formulation form) const {
    return form == Formulation::kAXXB ? axxb : axzb;
  }
};

// The problem without view `left_out` (dataset indices kept).
Problem WithoutView(const Problem& problem, size_t left_out);

// The problem without the views i with i % folds == fold (dataset indices
// kept).
Problem WithoutFold(const Problem& problem, size_t fold, size_t folds);

// How the folds of a method are solved.
enum class FoldSolve {
  // Each method's plan (PlanFolds), the default: folds as cheap as their
  // results allow.
  kPlanned,
  // Every fold solved to convergence from the full estimate, as many folds
  // as asked: the reference the plan is checked against
  // (tools/benchmark/bench_folds).
  kExact,
};

// A method's folds as LeaveViewsOut runs them.
struct FoldPlan {
  int folds = 0;      // folds run (views i % folds == k left out in fold k)
  int max_steps = 0;  // LM steps per fold from the full estimate; 0: to convergence
  std::string note;   // as HoldoutResult::note
};

// The plan of `method` on `views` views with `max_folds` asked (0: one per
// view). kExact: the folds asked, each to convergence. kPlanned:
//  - rp1, rp1k, rp1_ml, rx and the _block variants, whose costs are smooth
//    and nearly quadratic at their minimum, take one Gauss-Newton step from
//    the full estimate (the pixel sigma held at the full solve's for rp1_ml,
//    its robot pose corrections started at the full solve's; rp1, rp1k and
//    rp1_ml from the full data's per-view normal equations, one Jacobian for
//    all folds: plugins/solvers/ceres/ceres_fold_steps.cc), the influence
//    update (at the full optimum a fold's gradient is minus the left-out
//    views' own); how close they come to exact folds, and at what cost, is
//    measured by bench_folds (README, Speed);
//  - the others are solved to convergence: the n(E) methods (xc1, xc2, zc1,
//    zc2), whose cost is kinked at its minimum (a few steps fall short in
//    the jackknife, while their exact folds are cheap); rz, whose
//    (log cosh)^2 is quartic near a zero residual (a few Newton steps are
//    not close enough on every dataset);
//    closed forms re-solve each fold (opencv.*'s by fold_replica.h's copy);
//  - visp.handeye takes at most 3 Gauss-Newton steps on ViSP's VVS cost
//    from ViSP's full estimate (its Eigen copy; ViSP's own calibrate is not
//    called per fold).
FoldPlan PlanFolds(const std::string& method, size_t views, int max_folds,
                   FoldSolve solve = FoldSolve::kPlanned);

// Runs the folds of one method: `max_folds` 0 (or at least the number of
// views) leaves out one view at a time; fewer folds leave out the views
// i % folds == k together (fold k), each view still predicted by a solve
// that did not see it, at a fraction of the solves, and the jackknife is
// then the grouped (delete-d) one, (K - 1) / K sum over the K folds.
// An iterative method starts each fold from
// `full` (the method's estimate on all views, its refined camera included),
// not from its chain: for a cost with one minimum near it this is the
// fold's optimum at a fraction of the chain's time, and with `solve`
// kPlanned the fold takes only the plan's steps towards it (PlanFolds). A
// method that estimates the pixel noise (rp1_ml) holds it at the full
// solve's in every fold, and starts its robot pose corrections there. The
// folds compute no error bars of their own and are not scored beyond the
// prediction. `threads` > 1 runs folds in parallel (OpenMP); results do not
// depend on it.
HoldoutResult LeaveOneViewOut(const std::string& method, const Problem& problem,
                              const Estimate& full, const SolverOptions& options = SolverOptions(),
                              int threads = 1, int max_folds = 0,
                              FoldSolve solve = FoldSolve::kPlanned);

// One method for LeaveViewsOut: its estimate on all views, and the time
// that took (the slowest methods' folds are started first).
struct HoldoutJob {
  std::string method;
  Estimate full;
  double full_time_ms = 0.0;
};

// LeaveOneViewOut of several methods, every fold of all of them in one
// parallel loop (with 2 threads, one slow method's folds no longer leave a
// core idle at its end). Results in the order of `jobs`, as each alone.
std::vector<HoldoutResult> LeaveViewsOut(const std::vector<HoldoutJob>& jobs,
                                         const Problem& problem, const SolverOptions& options,
                                         int threads, int max_folds,
                                         FoldSolve solve = FoldSolve::kPlanned);

// The jackknife covariance of a set of transforms about `center`, in the
// convention of Uncertainty (radians about center's own axes, metres).
Mat6 JackknifeCovariance(const Rigid& center, const std::vector<Rigid>& folds);

}  // namespace rwhe
