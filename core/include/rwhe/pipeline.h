// From a dataset to a Problem (detection, intrinsics, undistortion, PnP, view
// bookkeeping, motion-consistency check) and from a Problem to every method's
// result with its metrics.
#pragma once

#include <string>
#include <vector>

#include "rwhe/consistency.h"
#include "rwhe/dataset.h"
#include "rwhe/detector.h"
#include "rwhe/holdout.h"
#include "rwhe/metrics.h"
#include "rwhe/prepare.h"
#include "rwhe/problem.h"
#include "rwhe/solver.h"
#include "rwhe/warning.h"

namespace rwhe {

// What PrepareProblem did with each view of the dataset, in dataset order.
struct ViewRecord {
  std::string image;  // Dataset::ViewName
  bool used = false;
  std::string reason;                    // why not used
  Rigid base_from_tool;                  // the robot's pose as the manifest gives it (metres)
  std::optional<Rigid> cam_from_target;  // PnP (or the given camera pose), when there is one
  int corners = 0;                       // board corners detected (0 for pose-only data)
};

struct PrepareOptions {
  std::string detector = "auto";  // a registered name, or auto: the one named by board.type
  DetectorOptions detector_options;
  // Motion-consistency tolerance: |angle(A_ij) - angle(B_ij)| above this
  // counts as a broken pair.
  double consistency_tol_deg = 1.0;
  bool check_consistency = true;
  // A user who knows better (calibrate --accept-inconsistent): what the
  // diagnosis would refuse (motions that disagree, a board scale or a known
  // camera that the views contradict) becomes a warning, and the run goes on.
  bool accept_inconsistent = false;
  // Estimated intrinsics: how far X moves with their 1-sigma (opencv.park,
  // 9 extra PnP and solve rounds, a few ms each).
  bool intrinsics_sensitivity = true;
  int threads = 0;      // images detected in parallel (DetectOptions::threads)
  ProgressFn progress;  // may be empty; called from one thread at a time
};

struct PreparedData {
  Problem problem;
  // The camera and its provenance; absent for pose-only data.
  std::optional<CameraCalibration> intrinsics;
  size_t total_views = 0;
  std::vector<DroppedView> dropped;
  std::vector<CorrectedView> corrected;
  std::vector<ViewRecord> views;  // every view of the dataset
  // The board's scale as the robot and camera motions see it (CheckMotions):
  // factor 1 within its sigma when the board's size is right. Invalid
  // without the consistency check or with too few rotating pairs.
  ScaleFit board_scale;
  // Things the user should know before trusting the result (a weak camera
  // estimate, a known camera that does not fit), one line each, with their
  // codes (Warning).
  std::vector<Warning> warnings;
};

// The stages of prepare.h in order: detection, the camera (known or Zhang's
// method, far corners rejected), PnP, the motion-consistency check (flips
// fixed, misfits dropped), the degeneracy check. Throws InputError for
// unusable input (missing images, too few usable views, ...).
PreparedData PrepareProblem(const Dataset& dataset, const PrepareOptions& options);

enum class MethodStatus {
  kOk,
  kFailed,   // the method ran and gave no usable estimate (message says why)
  kSkipped,  // the method does not apply to this data (e.g. needs pixels)
};
const char* MethodStatusName(MethodStatus s);  // "ok" / "failed" / "skipped"

struct MethodResult {
  std::string method;
  std::string init;  // iterative methods: the method whose estimate seeded it
  Formulation form = Formulation::kAXXB;
  MethodStatus status = MethodStatus::kFailed;
  std::string message;
  std::optional<Estimate> estimate;
  bool base_from_target_estimated = false;  // false: Z from the chordal average
  Metrics metrics_axxb;
  Metrics metrics_axzb;
  // Reprojection rms of each of the problem's views in the method's own form
  // (PerViewRrmse), px; empty when the method gave no estimate.
  std::vector<double> view_rrmse_px;
  double time_ms = 0.0;
  SolverSummary summary;
  // RunOptions::holdout: the leave-one-view-out folds (held-out error per
  // view and pooled, jackknife covariance).
  std::optional<HoldoutResult> holdout;
  // The error bars of X and Z. With held-out folds, their jackknife: it
  // sees every error that differs between views (pixels, the robot's pose,
  // the board pose), where a Jacobian sees only the residuals' spread as if
  // independent (README, "How much to trust a result", has the numbers on
  // the study's datasets). Without folds: the method's Jacobian error bars,
  // when it gives them. Absent without either.
  std::optional<Uncertainty> uncertainty;
  // The method's own (Jacobian) error bars, also when `uncertainty` is the
  // jackknife.
  std::optional<Uncertainty> uncertainty_jacobian;
  // The held-out error in the method's own form (NaN without folds).
  double CvRrmsePx() const { return holdout ? holdout->Own(form).rrmse_px : kNaN; }
  const Metrics& OwnMetrics() const {
    return form == Formulation::kAXXB ? metrics_axxb : metrics_axzb;
  }
};

// Runs one registered method and scores it in both forms. An iterative
// method needs options.initial (see RunMethods for the chain).
MethodResult RunMethod(const std::string& name, const Problem& problem,
                       const std::optional<GroundTruth>& truth,
                       const SolverOptions& options = SolverOptions());

// RunMethod without the scoring: status, message, summary, time and the
// estimate (base_from_target always set, the chordal average of A_i X B_i
// for a method that gives X only); the metrics stay empty. For callers that
// score the estimate their own way (the held-out folds).
MethodResult SolveMethod(const std::string& name, const Problem& problem,
                         const SolverOptions& options);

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
