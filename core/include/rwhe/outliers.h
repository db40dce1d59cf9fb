// Views that do not fit the others: a robot pose reported wrong (a shifted
// or turned TCP, a pose from another moment), a board pose from a bad
// detection. Found by their held-out error (rwhe/holdout.h): each view is
// predicted by a closed-form solve on all the others, so an outlier cannot
// hide by pulling the fit towards itself.
//
// Rule, one view per round: score s_i = the view's held-out AXZB error
// (px at its corners; for pose-only data mm at the target origin plus the
// orientation error times the camera-to-board distance). With m the median
// of the scores and d = 1.4826 * MAD (a robust sigma), the worst view is an
// outlier when
//   s_i > m + k * d   and   s_i > ratio * m   and   s_i > floor
// (k = 5, ratio = 3, floor 0.2 px or 0.2 mm by default: the last two keep a
// clean set with a tiny spread, e.g. exact data, from losing views to
// rounding). It is dropped and the rest are scored again, until none is an
// outlier, a quarter of the views are gone, or 6 remain.
//
//   rwhe::ScreenResult s = rwhe::ScreenViews(problem);
//   for (const auto& o : s.outliers) std::printf("%s: %s\n", o.name.c_str(), o.reason.c_str());
//   use(s.kept);
#pragma once

#include <string>
#include <vector>

#include "rwhe/prepare.h"
#include "rwhe/problem.h"
#include "rwhe/solve.h"
#include "rwhe/solver.h"

namespace rwhe {

struct ScreenOptions {
  // The closed form that predicts each view; the first registered one of
  // these is used.
  std::vector<std::string> methods = {"rwhe.li", "opencv.park"};
  double k_mad = 5.0;
  double ratio = 3.0;
  double floor = 0.2;          // px (pose-only: mm)
  double max_fraction = 0.25;  // of the views, at most this many dropped
  int min_views = 6;           // never fewer kept
  int threads = 1;
};

struct OutlierView {
  std::string name;        // View::name
  int dataset_index = -1;  // View::dataset_index
  double score = 0;        // px, or mm for pose-only data
  double median = 0;       // the scores' median in that round
  double threshold = 0;    // the round's threshold
  std::string reason;      // one line for the user
};

struct ScreenResult {
  Problem kept;
  std::vector<OutlierView> outliers;  // in the order they were dropped
  std::string method;                 // the closed form that scored the views ("" if none)
  std::vector<double> scores;         // first round: every view's score, in problem order
  std::string unit;                   // "px" or "mm"
  std::string note;                   // why screening did not run or stopped early
};

ScreenResult ScreenViews(const Problem& problem, const ScreenOptions& options = ScreenOptions());

// ScreenViews on data->problem; the outliers leave the problem and join
// data->dropped, and their ViewRecord becomes unused with the reason.
ScreenResult DropOutlierViews(PreparedData* data, const ScreenOptions& options = ScreenOptions());

}  // namespace rwhe
