// A plan for a dataset (the plan tool's and Python's rwhe.plan): the scene
// from the manifest, then PlanPoses or PlanNextPoses (rwhe/sim/plan.h).
//
//   rwhe::GeneratorOptions reach;  // make_dataset's bounds
//   const rwhe::DatasetPlan p = rwhe::PlanForDataset(rwhe::LoadDataset(path), reach,
//                                                    rwhe::PlanNoise(), rwhe::PlanOptions(), 0);
//   p.poses[k].base_from_tool      // in path order; p.prediction: X's and Z's covariance
#pragma once

#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/sim/plan.h"

namespace rwhe {

// A dataset's scene: its setup and board; its camera (the `camera:` block,
// else calibrated from its images); X and Z from its ground_truth, else from
// calibrating it (ceres.rp1, or opencv.park when rp1 fails); the reach as
// given. `views`: the dataset's own usable views (with_views), the robot's
// poses as the dataset gives them.
struct DatasetScene {
  GeneratorOptions scene;
  std::string x_and_z_from;  // "the manifest's ground_truth" or "<method>'s calibration ..."
  std::vector<PlannedPose> views;
};
// Throws InputError naming the manifest for a pose-only dataset (no board
// and camera: CheckPlannable), one that no method calibrates, or a scene the
// reach refuses.
void CheckPlannable(const Dataset& d);
DatasetScene SceneOfDataset(const Dataset& d, const GeneratorOptions& reach, bool with_views);

struct DatasetPlan {
  DatasetScene scene;
  int next = 0;                       // 0: a plan of options.views poses; else poses to add
  std::vector<PlannedPose> poses;     // a plan: in path order; next: in the order added
  PosePrediction prediction;          // of the plan, or of the views and every added pose
  PosePrediction before;              // next: the dataset's own views alone
  std::vector<PosePrediction> steps;  // next: after each added pose
  int candidates = 0;                 // a plan: the candidates that show the board
  double path_m = 0;                  // a plan: the tool path through the poses in order
};
// The plan: `next` == 0 gives options.views poses for the scene, else the
// `next` poses to add to the dataset's views. Throws InputError with the
// reason when no plan can be made.
DatasetPlan PlanForDataset(const Dataset& d, const GeneratorOptions& reach, const PlanNoise& noise,
                           const PlanOptions& options, int next);

}  // namespace rwhe
