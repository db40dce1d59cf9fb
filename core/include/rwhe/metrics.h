// The error metrics of the study (Ali et al. 2019, section 4), computed
// once, here, for every method alike. Angles in degrees, lengths in mm,
// reprojection in px; a metric that does not apply is NaN (null in JSON).
#pragma once

#include <functional>
#include <optional>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/problem.h"
#include "rwhe/solver.h"

namespace rwhe {

struct Metrics {
  double e_rR_deg = kNaN;
  double e_rt_mm = kNaN;
  double rrmse_px = kNaN;
  double e_aR_deg = kNaN;
  double e_at_mm = kNaN;
};

// The metrics as rows of one table, for every output that lists them (the
// JSON keys, the text table's headers and the Markdown columns read it), in
// the study's order.
struct MetricField {
  const char* key;       // JSON key: "e_rR_deg"
  const char* header;    // text table: "e_rR deg"
  const char* markdown;  // Markdown column: "e_rR (deg)"
  int digits;            // decimals shown in tables
  bool needs_truth;      // an error against ground truth
  double Metrics::*value;
};
const std::vector<MetricField>& MetricFields();

// AXXB form over consecutive motions; uses X only.
Metrics MetricsAXXB(const Problem& problem, const Rigid& tool_from_cam);
// AXZB form over absolute views; uses X and Z.
Metrics MetricsAXZB(const Problem& problem, const Rigid& tool_from_cam,
                    const Rigid& base_from_target);
// Reprojection rms of each view, px, in a form's own terms: AXZB view i
// through inv(X) inv(A_i) Z; AXXB view j predicted from view j - 1 through
// inv(X) A_ij X B_{j-1} (NaN for the first view). All NaN without pixels.
std::vector<double> PerViewRrmse(const Problem& problem, Formulation form,
                                 const Rigid& tool_from_cam, const Rigid& base_from_target);
// For each corner of view `seen` that view `pred` also saw (paired by id):
// f(p, pixel), p the corner moved into pred's camera by cam_pred_from_target
// (metres), pixel pred's undistorted pixel of it. The pairing every
// reprojection metric and held-out prediction uses.
void ForEachPairedCorner(const View& seen, const View& pred, const Rigid& cam_pred_from_target,
                         const std::function<void(const Vec3& p, const Vec2& pixel)>& f);
// Adds e_aR / e_at against ground truth X.
void AddAbsoluteErrors(const Rigid& tool_from_cam, const GroundTruth& truth, Metrics* m);

}  // namespace rwhe
