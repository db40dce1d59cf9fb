// One registered method on a Problem: its estimate (SolveMethod), and the
// estimate scored in both forms (RunMethod). Used by the pipeline's chain
// (pipeline.h), the held-out folds (holdout.h) and the intrinsics'
// sensitivity (prepare.h).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rwhe/holdout.h"
#include "rwhe/metrics.h"
#include "rwhe/problem.h"
#include "rwhe/solver.h"

namespace rwhe {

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
// method needs options.initial (see RunMethods in pipeline.h for the chain).
MethodResult RunMethod(const std::string& name, const Problem& problem,
                       const std::optional<GroundTruth>& truth,
                       const SolverOptions& options = SolverOptions());

// RunMethod without the scoring: status, message, summary, time and the
// estimate (base_from_target always set, the chordal average of A_i X B_i
// for a method that gives X only); the metrics stay empty. For callers that
// score the estimate their own way (the held-out folds).
MethodResult SolveMethod(const std::string& name, const Problem& problem,
                         const SolverOptions& options);

}  // namespace rwhe
