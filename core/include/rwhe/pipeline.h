// From a dataset to a Problem (detection, intrinsics, undistortion, PnP, view
// bookkeeping, motion-consistency check) and from a Problem to every method's
// result with its metrics.
#pragma once

#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/detector.h"
#include "rwhe/metrics.h"
#include "rwhe/problem.h"
#include "rwhe/solver.h"

namespace rwhe {

struct Intrinsics {
  Mat3 K = Mat3::Identity();
  std::vector<double> dist;  // k1 k2 p1 p2 k3 (OpenCV order)
  double rms_px = 0.0;
  int width = 0;
  int height = 0;
};

struct DroppedView {
  std::string image;
  std::string reason;
};

struct CorrectedView {
  std::string image;
  std::string what;  // e.g. "corner order reversed (flipped detection)"
};

struct PrepareOptions {
  std::string detector = "auto";  // a registered name, or auto: the one named by board.type
  DetectorOptions detector_options;
  // Motion-consistency tolerance: |angle(A_ij) - angle(B_ij)| above this
  // counts as a broken pair.
  double consistency_tol_deg = 1.0;
  bool check_consistency = true;
};

struct PreparedData {
  Problem problem;
  std::optional<Intrinsics> intrinsics;  // absent for pose-only data
  size_t total_views = 0;
  std::vector<DroppedView> dropped;
  std::vector<CorrectedView> corrected;
};

// Throws InputError for unusable input (missing images, too few usable views).
PreparedData PrepareProblem(const Dataset& dataset, const PrepareOptions& options);

// Motion-consistency check on a problem: returns indices of views that break
// the rotation-angle invariant with most other views.
struct ConsistencyReport {
  std::vector<int> bad_views;
  std::vector<double> bad_fraction;  // per view: share of pairs that break
};
ConsistencyReport CheckMotionConsistency(const Problem& problem, double tol_deg);

struct MethodResult {
  std::string method;
  std::string init;  // iterative methods: the method whose estimate seeded it
  Formulation form = Formulation::kAXXB;
  std::string status = "failed";  // ok | failed | skipped
  std::string message;
  std::optional<Estimate> estimate;
  bool base_from_target_estimated = false;  // false: Z from the chordal average
  Metrics metrics_axxb;
  Metrics metrics_axzb;
  double time_ms = 0.0;
  SolverSummary summary;
  const Metrics& OwnMetrics() const {
    return form == Formulation::kAXXB ? metrics_axxb : metrics_axzb;
  }
};

// Runs one registered method and scores it in both forms. An iterative
// method needs options.initial (see RunMethods for the chain).
MethodResult RunMethod(const std::string& name, const Problem& problem,
                       const std::optional<GroundTruth>& truth,
                       const SolverOptions& options = SolverOptions());

struct RunOptions {
  SolverOptions solver;
  // The closed-form method at the root of the initialisation chain: it
  // replaces the root each iterative method names in Traits().default_init
  // (the study's opencv.li). Empty: the study's chain as is. Park-Martin by
  // default: from it the study's pose methods all beat Table 2 on kuka_1
  // (Li's start leaves zc1 at 3.97 px against the paper's 2.58) and do better
  // on CS_synthetic_1/3; the reprojection methods reach the same minimum from
  // every root.
  std::string init = "opencv.park";
};

// Runs the named methods, each once, in order. An iterative method is seeded
// by its Traits().default_init (run first, also when not named), with the
// chain's closed-form root replaced by options.init; a method whose seed
// failed fails with the reason. Z of a seed that gives X only is the chordal
// average of A_i X B_i. Returns the results of the named methods.
std::vector<MethodResult> RunMethods(const std::vector<std::string>& names,
                                     const Problem& problem,
                                     const std::optional<GroundTruth>& truth,
                                     const RunOptions& options = RunOptions());

}  // namespace rwhe
