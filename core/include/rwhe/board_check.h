// Whether the detected corners fit the board the manifest describes. A
// board given transposed (board.squares: [5, 7] for a ChArUco board of 7 x 5
// squares, board.tags: [3, 4] for a 4 x 3 AprilTag grid) is still detected,
// every code found, but each id is placed where the other layout has it: no
// plane maps the board's points onto the corners, and every pose and motion
// after it is wrong. A chessboard cannot be told from its transpose (either
// count finds it, the frame turned by 90 deg): given with fewer columns than
// rows it gets a note saying which side Z's x axis runs along.
//
//   const std::vector<std::string> notes =
//       rwhe::CheckBoardLayout(dataset, detection.views, detect_options);
#pragma once

#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/detect_views.h"

namespace rwhe {

// How well a plane maps the board's points onto one view's raw corners: the
// rms of a least-squares homography's residuals, px, and the board's pitch
// (square, or tag pitch) in the image, px; NaN with fewer than 8 corners.
struct PlaneFit {
  double rms_px = kNaN;
  double pitch_px = kNaN;
  // Misfit: residuals above a third of the pitch (lens distortion stays far
  // below: sim_franka's k1 -0.05 gives 0.01 pitches, a fisheye's edges 0.1).
  bool Fits() const { return !(rms_px > pitch_px / 3); }
};
PlaneFit FitBoardPlane(const BoardView& view, double pitch_m);

// Throws InputError naming the board field when most views misfit the
// board as given and the board transposed fits them (the first misfitting
// images detected again with cols and rows exchanged), or, when it does not,
// says that the corners fit no plane (check the board's fields). Returns
// the notes for the warnings (a chessboard given with cols < rows).
std::vector<std::string> CheckBoardLayout(const Dataset& dataset,
                                          const std::vector<BoardView>& views,
                                          const DetectOptions& options);

}  // namespace rwhe
