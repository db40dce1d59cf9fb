// SolveMethod and RunMethod (solve.h): one registered method on a problem,
// its result checked (rigid, finite, a usable camera) and scored.
#include "rwhe/solve.h"

#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <string>

#include "rwhe/cancel.h"
#include "rwhe/view_pose.h"

namespace rwhe {

namespace {

bool IsUsableTransform(const Rigid& t) {
  std::string why;
  return IsRigidMatrix(t.matrix(), 1e-6, &why);
}
}  // namespace

const char* MethodStatusName(MethodStatus s) {
  switch (s) {
    case MethodStatus::kOk:
      return "ok";
    case MethodStatus::kFailed:
      return "failed";
    case MethodStatus::kSkipped:
      return "skipped";
  }
  return "?";
}

namespace {

// SolveMethod's work; a throwing solver (a plugin's, or ours on an input
// its checks missed) is caught by SolveMethod.
MethodResult SolveMethodOrThrow(const std::string& name, const Problem& problem,
                                const SolverOptions& options) {
  MethodResult r;
  r.method = name;
  const std::unique_ptr<Solver> solver = SolverRegistry().Create(name);
  const SolverTraits traits = solver->Traits();
  r.form = traits.formulation;
  if (traits.needs_pixels && !problem.HasPixels()) {
    r.status = MethodStatus::kSkipped;
    r.message = "needs board corners and intrinsics; this dataset gives camera poses only";
    return r;
  }
  if (static_cast<int>(problem.views.size()) < traits.min_views) {
    r.status = MethodStatus::kFailed;
    r.message = "needs at least " + std::to_string(traits.min_views) + " views";
    return r;
  }
  if (const std::string error = options.Check(); !error.empty()) {
    r.message = "invalid options: " + error;
    return r;
  }
  Estimate estimate;
  const auto start = std::chrono::steady_clock::now();
  solver->Solve(options, problem, &estimate, &r.summary);
  r.time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  r.message = r.summary.message;
  if (!r.summary.IsSolutionUsable()) {
    r.status = MethodStatus::kFailed;
    return r;
  }
  if (!IsUsableTransform(estimate.tool_from_cam) ||
      (estimate.base_from_target && !IsUsableTransform(*estimate.base_from_target))) {
    r.status = MethodStatus::kFailed;
    r.message = "solver returned a non-rigid or non-finite transform";
    return r;
  }
  r.base_from_target_estimated = traits.estimates_base_from_target && estimate.base_from_target;
  if (estimate.refined_camera) {
    if (const std::string why = estimate.refined_camera->CheckModel(); !why.empty()) {
      r.status = MethodStatus::kFailed;
      r.message = "solver returned an unusable camera: " + why;
      return r;
    }
  }
  if (!estimate.base_from_target) {
    // With a fitted board scale, the camera poses of the board it found.
    estimate.base_from_target = AverageBaseFromTarget(
        estimate.board_scale ? ScaleBoard(problem, *estimate.board_scale) : problem,
        estimate.tool_from_cam);
  }
  r.estimate = estimate;
  r.status = MethodStatus::kOk;
  return r;
}

}  // namespace

MethodResult SolveMethod(const std::string& name, const Problem& problem,
                         const SolverOptions& options) {
  // An unknown name is the caller's mistake, not the method's: it throws.
  if (!SolverRegistry().Has(name)) SolverRegistry().Create(name);
  std::string why;
  try {
    return SolveMethodOrThrow(name, problem, options);
  } catch (const Cancelled&) {
    throw;  // not the method's failure: the caller stopped (rwhe/cancel.h)
  } catch (const std::exception& e) {
    why = std::string("the solver threw an exception: ") + e.what();
  } catch (...) {
    why = "the solver threw an exception that is not a std::exception";
  }
  MethodResult r;
  r.method = name;
  r.status = MethodStatus::kFailed;
  r.message = why;
  return r;
}

MethodResult RunMethod(const std::string& name, const Problem& problem,
                       const std::optional<GroundTruth>& truth, const SolverOptions& options) {
  MethodResult r = SolveMethod(name, problem, options);
  if (r.status != MethodStatus::kOk) return r;
  const Estimate& estimate = *r.estimate;
  // A method that refined the camera is scored with its own camera: the raw
  // corners undistorted again by it (pose metrics use the same B_i as all).
  // A method that fitted the board scale is scored on the board it found.
  const bool rescored = estimate.refined_camera || estimate.board_scale;
  Problem scored;
  if (rescored) {
    scored = estimate.refined_camera ? WithCamera(problem, *estimate.refined_camera) : problem;
    if (estimate.board_scale) scored = ScaleBoard(scored, *estimate.board_scale);
  }
  const Problem& p = rescored ? scored : problem;
  r.metrics_axxb = MetricsAXXB(p, estimate.tool_from_cam);
  r.metrics_axzb = MetricsAXZB(p, estimate.tool_from_cam, *estimate.base_from_target);
  r.view_rrmse_px = PerViewRrmse(p, r.form, estimate.tool_from_cam, *estimate.base_from_target);
  if (truth) {
    AddAbsoluteErrors(estimate.tool_from_cam, *truth, &r.metrics_axxb);
    AddAbsoluteErrors(estimate.tool_from_cam, *truth, &r.metrics_axzb);
  }
  // A rigid, finite X and Z with errors that are not finite (an input of
  // absurd magnitude): no number of such a result can be trusted.
  for (const Metrics* m : {&r.metrics_axxb, &r.metrics_axzb}) {
    const bool finite = std::isfinite(m->e_rR_deg) && std::isfinite(m->e_rt_mm) &&
                        (!p.HasPixels() || std::isfinite(m->rrmse_px)) &&
                        (!truth || (std::isfinite(m->e_aR_deg) && std::isfinite(m->e_at_mm)));
    if (!finite) {
      r.status = MethodStatus::kFailed;
      r.message = "its error metrics are not finite (check the input's magnitudes and units)";
      r.estimate.reset();
      return r;
    }
  }
  return r;
}

}  // namespace rwhe
