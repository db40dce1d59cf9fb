// When most motions break consistency, the data are not noisy but read
// wrongly. DiagnoseMotions tests the usual mistakes, each by transforming the
// problem's robot or camera poses and counting the broken pairs again:
//   robot poses inverted (robot_poses.frame), or the setup wrong (eye_in_hand
//   vs eye_to_hand: the same inversion, told apart by where the camera ends up),
//   robot translations in the wrong units (x1000, x0.001), alone and with the
//   inversion, camera poses inverted or scaled (pose-only data; for images a
//   board square_size in the wrong units scales them too).
// Example (sim_chessboard with robot_poses.frame: tool_from_base):
//   "...: the robot poses look like base_from_tool: set robot_poses.frame:
//    base_from_tool in .../dataset.yaml (with the robot poses inverted, 100% of
//    the motion pairs agree, against 9% as given; ...)"
#pragma once

#include <string>

#include "rwhe/consistency.h"
#include "rwhe/dataset.h"
#include "rwhe/problem.h"

namespace rwhe {

struct Diagnosis {
  double given_agree = 1.0;   // share of all pairs that keep both invariants as given
  bool inconsistent = false;  // more than half of the pairs break
  // The explaining mistake, empty when none (or when consistent):
  // robot_frame | setup | robot_units | robot_frame+units | setup+units |
  // camera_frame | camera_units | camera_frame+units | board_units
  std::string fix;
  double fixed_agree = 0.0;  // share of pairs agreeing once fixed
  std::string message;       // for InputError, names the manifest and the field
};

// `problem` as PrepareProblem built it from `dataset` (before any view is
// dropped). Hypotheses are tried in the fixed order above; the first one
// with the most agreeing pairs (at least 80%) wins.
Diagnosis DiagnoseMotions(const Dataset& dataset, const Problem& problem,
                          const ConsistencyOptions& options);

// Throws InputError with the diagnosis when more than half of the pairs break.
void ThrowIfMotionsInconsistent(const Dataset& dataset, const Problem& problem,
                                const ConsistencyOptions& options);

}  // namespace rwhe
