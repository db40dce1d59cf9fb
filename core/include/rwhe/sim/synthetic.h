// Synthetic scenes with a known answer: camera poses sampled around a planar
// board, robot poses that close the loop A_i X B_i = Z exactly, and the board
// corners projected through a pinhole camera. Used by tests and the dataset
// generator; fully reproducible from a seed.
#pragma once

#include <cstdint>
#include <optional>

#include "rwhe/dataset.h"
#include "rwhe/problem.h"

namespace rwhe {

struct SceneSpec {
  int num_views = 12;
  uint64_t seed = 1;
  BoardSpec board;             // default: 9x6 inner corners, 30 mm
  Rigid tool_from_cam;         // X
  Rigid base_from_target;      // Z
  Camera camera;               // default: 1280x960, f = 1000 px
  double min_distance = 0.35;  // camera centre to board centre, metres
  double max_distance = 0.6;
  double max_tilt_deg = 35.0;  // angle between optical axis and board normal
  double max_roll_deg = 45.0;  // spin about the optical axis
  double pixel_noise = 0.0;    // Gaussian sigma on pixels
  SceneSpec();
};

// A plausible X and Z for tests: camera 10 cm off the flange, board ~0.8 m
// in front of the robot.
Rigid DefaultToolFromCam();
Rigid DefaultBaseFromTarget();

// A camera looking at `target_point` from `eye` (both in the target frame),
// optical axis +z, turned by `roll` (radians) about it: target_from_cam.
Rigid TargetFromCamLookAt(const Vec3& eye, const Vec3& target_point, double roll);

// Problem with views whose poses are exact (noise-free A and B) and whose
// pixels are the projections of every corner (plus pixel_noise), all of them
// inside the image.
Problem MakeSyntheticProblem(const SceneSpec& spec);

}  // namespace rwhe
