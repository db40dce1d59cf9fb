// The 3-D plot of a calibration's poses (the report's `poses` section, plan
// --preview's poses.png), drawn by gnuplot (rwhe/report/gnuplot.h).
//
//   const std::string png = rwhe::PosePlotPng(problem, setup, board, x, z, "title", "--report");
#pragma once

#include <optional>
#include <string>

#include "rwhe/dataset.h"
#include "rwhe/problem.h"

namespace rwhe {

// The `poses` section's 3-D plot as PNG bytes (1200 x 620): in the robot's
// base frame (mm) the tool positions in order, each camera's axes and image
// pyramid, the board's outline, and the board's origin as each view sees it
// through the robot, X and Z (the problem's A_i and cam_from_target, X and
// Z in the solvers' form); `title` heads it. Throws InputError naming
// `what` when gnuplot is missing or fails.
std::string PosePlotPng(const Problem& problem, Setup setup, const std::optional<BoardSpec>& board,
                        const Rigid& x, const Rigid& z, const std::string& title,
                        const std::string& what);

}  // namespace rwhe
