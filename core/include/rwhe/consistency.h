// Motion consistency: for a rigid X, every relative motion of the tool and
// of the camera is the same screw seen from two frames, A_ij X = X B_ij, so
// their rotation angles agree. A view whose pairs break that with most other
// views has a robot pose that does not belong to its image (misaligned
// files, a flipped detection); PrepareProblem names it and fixes or drops it.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "rwhe/prepare.h"
#include "rwhe/problem.h"

namespace rwhe {

struct ConsistencyOptions {
  // |angle(A_ij) - angle(B_ij)| above this counts as a broken pair.
  double angle_tol_deg = 1.0;
};

// Share of the other kept views with which view v breaks the invariants.
double BrokenFraction(const Problem& problem, const std::vector<bool>& kept, size_t v,
                      const ConsistencyOptions& options);

// Indices of views that break the invariants with more than half of the others.
struct ConsistencyReport {
  std::vector<int> bad_views;
  std::vector<double> bad_fraction;  // per bad view: share of its pairs that break
};
ConsistencyReport CheckMotionConsistency(const Problem& problem, double tol_deg);

// Repeatedly takes the view that breaks the invariants with the largest
// share (over half) of the others; `alternative(v, &view)` may offer another
// reading of view v (the corner order reversed), kept when it fits, with
// `alternative_note` in `corrected`. Otherwise the view is dropped with the
// reason. Removes the dropped views from `problem`.
using AlternativeView = std::function<bool(size_t v, View* alternative)>;
void EnforceConsistency(Problem* problem, const ConsistencyOptions& options,
                        const AlternativeView& alternative, const std::string& alternative_note,
                        std::vector<DroppedView>* dropped, std::vector<CorrectedView>* corrected);

// Throws InputError (naming `source`) when the robot's rotations cannot
// determine X: fewer than two motions rotating about non-parallel axes.
void CheckMotionNotDegenerate(const Problem& problem, const std::string& source);

}  // namespace rwhe
