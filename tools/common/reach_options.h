// The reach flags that make_dataset and plan share: where the camera may be
// relative to the board (rwhe::GeneratorOptions' distance, tilt, roll and
// edge-margin bounds, their defaults make_dataset's).
//
//   rwhe::GeneratorOptions g;
//   rwhe_tools::AddReachFlags(app, &g);
#pragma once

#include <CLI/CLI.hpp>

#include "rwhe/sim/simulator.h"

namespace rwhe_tools {

inline void AddReachFlags(CLI::App& app, rwhe::GeneratorOptions* g) {
  app.add_option("--min-distance", g->min_distance, "camera to board centre, min, m");
  app.add_option("--max-distance", g->max_distance, "camera to board centre, max, m");
  app.add_option("--max-tilt", g->max_tilt_deg, "optical axis to board normal, max, degrees");
  app.add_option("--max-roll", g->max_roll_deg, "spin about the optical axis, max (+-), degrees");
  app.add_option("--edge-margin", g->edge_margin,
                 "every corner at least this far inside the image, px");
}

}  // namespace rwhe_tools
