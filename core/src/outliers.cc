#include "rwhe/outliers.h"

#include <algorithm>
#include <cmath>

#include "rwhe/holdout.h"
#include "rwhe/pipeline.h"
#include "stats.h"
#include "text.h"

namespace rwhe {

namespace {

// A view's score: held-out px at its corners, or for pose-only data the mm
// at the target origin with the orientation error as a displacement at the
// camera-to-board distance.
double Score(const Problem& problem, const HeldOutView& h) {
  if (!h.solved) return kNaN;
  if (problem.HasPixels() && h.axzb.corners > 0) return h.axzb.rrmse_px;
  const double distance_mm = 1e3 * problem.views[h.view].cam_from_target.translation().norm();
  return std::hypot(h.axzb.mm, Rad(h.axzb.deg) * distance_mm);
}

}  // namespace

ScreenResult ScreenViews(const Problem& problem, const ScreenOptions& options) {
  ScreenResult out;
  out.kept = problem;
  out.unit = problem.HasPixels() ? "px" : "mm";
  for (const std::string& m : options.methods) {
    if (SolverRegistry().Has(m)) {
      out.method = m;
      break;
    }
  }
  if (out.method.empty()) {
    out.note = "no closed-form method to screen the views with is registered";
    return out;
  }
  const size_t n0 = problem.views.size();
  const size_t max_drop = static_cast<size_t>(std::floor(options.max_fraction * n0));
  while (true) {
    const Problem& p = out.kept;
    const MethodResult full = RunMethod(out.method, p, std::nullopt);
    if (full.status != MethodStatus::kOk) {
      out.note = out.method + " failed on the views: " + full.message;
      return out;
    }
    const HoldoutResult h =
        LeaveOneViewOut(out.method, p, *full.estimate, SolverOptions(), options.threads);
    std::vector<double> scores, finite;
    for (const HeldOutView& v : h.views) {
      scores.push_back(Score(p, v));
      if (std::isfinite(scores.back())) finite.push_back(scores.back());
    }
    if (out.outliers.empty()) out.scores = scores;
    if (finite.size() < 3) {
      out.note = "too few views could be predicted to screen them";
      return out;
    }
    const double median = Median(finite);
    const double threshold =
        std::max(RobustLimit(finite, options.k_mad, options.floor), options.ratio * median);
    size_t worst = 0;
    for (size_t i = 1; i < scores.size(); ++i) {
      if (!(scores[i] <= scores[worst])) worst = i;  // NaN never worst
    }
    if (!(scores[worst] > threshold)) return out;
    if (out.outliers.size() >= max_drop || static_cast<int>(p.views.size()) <= options.min_views) {
      out.note = "view " + p.views[worst].name + " does not fit (held-out " +
                 FixedText(scores[worst], 2) + " " + out.unit + ", threshold " +
                 FixedText(threshold, 2) +
                 ") but is kept: at most a quarter of the views are "
                 "dropped and at least " +
                 std::to_string(options.min_views) + " kept";
      return out;
    }
    OutlierView o;
    o.name = p.views[worst].name;
    o.dataset_index = p.views[worst].dataset_index;
    o.score = scores[worst];
    o.median = median;
    o.threshold = threshold;
    o.reason = "does not fit the other views: predicted from them (" + out.method +
               ") its board is off by " + FixedText(o.score, 2) + " " + out.unit +
               " against a median of " + FixedText(median, 2) + " " + out.unit + " (threshold " +
               FixedText(threshold, 2) + "); check its robot pose and image";
    out.outliers.push_back(o);
    out.kept = WithoutView(p, worst);
  }
}

ScreenResult DropOutlierViews(PreparedData* data, const ScreenOptions& options) {
  ScreenResult s = ScreenViews(data->problem, options);
  if (s.outliers.empty()) return s;
  data->problem = s.kept;
  for (const OutlierView& o : s.outliers) {
    data->dropped.push_back({o.name, "outlier: " + o.reason});
    if (o.dataset_index >= 0 && o.dataset_index < static_cast<int>(data->views.size())) {
      ViewRecord& v = data->views[o.dataset_index];
      v.used = false;
      v.reason = "outlier: " + o.reason;
    }
  }
  return s;
}

}  // namespace rwhe
