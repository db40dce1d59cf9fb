// What PrepareProblem checks before it screens the views: the diagnosis of
// data read wrongly (diagnosis.h), then, on data that mostly agree, the
// board's scale (a size 1-5% off is a warning, more is refused), two views
// swapped, and an image or a robot pose listed twice.
#pragma once

#include <vector>

#include "rwhe/consistency.h"
#include "rwhe/dataset.h"
#include "rwhe/diagnosis.h"
#include "rwhe/problem.h"
#include "rwhe/warning.h"

namespace rwhe {

struct MotionCheckOptions {
  // Refusals become warnings (calibrate --accept-inconsistent).
  bool accept_inconsistent = false;
  // The solvers fit the board's scale (--fit-board-scale): a scale off is
  // expected, neither refused nor warned about; the views are screened at
  // the scale the motions give.
  bool fit_board_scale = false;
  // A known camera the views contradict was accepted (its focal length
  // scales the camera's translations as a board size does): the scale's
  // messages say so.
  bool camera_contradicted = false;
};

struct MotionCheck {
  // Codes board_scale, duplicate_view, inconsistent_accepted (warning.h).
  std::vector<Warning> warnings;
  // For the screening that follows (ConsistencyOptions::camera_scale): 1 /
  // the board scale the motions give when it is off, else 1.
  double camera_scale = 1.0;
  // Inconsistent data accepted as they are: no view is dropped for motion
  // consistency (the rule would drop most of them).
  bool skip_screening = false;
  ScaleFit scale;  // the board's scale as the motions see it
};

// The checks before the screening, in order: DiagnoseMotions (most pairs
// broken); the board scale (FitCameraScale: off by more than 4 sigma and
// 1% warns with the estimate and how far X moves; by more than 5% is
// refused); a pair of views whose robot poses, exchanged, make both fit
// (swapped images or pose lines: refused); the same image, or the same
// robot pose, given for two views (refused when one of them then breaks
// consistency, else a warning). Throws InputError naming the manifest or
// the pose file, the field and the fix, unless options.accept_inconsistent.
MotionCheck CheckMotions(const Dataset& dataset, const Problem& problem,
                         const ConsistencyOptions& consistency, const MotionCheckOptions& options);

}  // namespace rwhe
