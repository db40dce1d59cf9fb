#include "rwhe/sim/plan_dataset.h"

#include <optional>

#include "rwhe/calibration.h"

namespace rwhe {

void CheckPlannable(const Dataset& d) {
  if (!d.HasImages() || !d.board) {
    throw InputError(d.manifest_path +
                     " has no images and board: a plan needs the board and the camera (a "
                     "pose-only dataset has neither)");
  }
}

DatasetScene SceneOfDataset(const Dataset& d, const GeneratorOptions& reach, bool with_views) {
  CheckPlannable(d);
  DatasetScene out;
  GeneratorOptions& scene = out.scene;
  scene = reach;
  scene.setup = d.setup;
  scene.board = *d.board;
  std::optional<Calibration> calibration;
  if (!d.camera || !d.ground_truth || with_views) {
    CalibrationOptions c;
    c.methods = {"opencv.park", "ceres.rp1"};
    calibration = CalibrateDataset(d, c);
  }
  if (d.camera) {
    scene.camera = d.camera->camera;
  } else if (calibration && calibration->data.intrinsics) {
    scene.camera = calibration->data.intrinsics->camera;
  }
  if (d.ground_truth) {
    scene.x = d.ground_truth->tool_from_cam;
    scene.z = d.ground_truth->base_from_target;
    out.x_and_z_from = "the manifest's ground_truth";
  } else {
    const MethodResult* pick = nullptr;
    for (const MethodResult& r : calibration->results) {
      if (r.status == MethodStatus::kOk && (!pick || r.method == "ceres.rp1")) pick = &r;
    }
    if (!pick || !pick->estimate || !pick->estimate->base_from_target) {
      throw InputError(d.manifest_path +
                       ": no method calibrated it, so X and Z are unknown; give ground_truth in "
                       "the manifest");
    }
    scene.x = pick->estimate->tool_from_cam;
    scene.z = *pick->estimate->base_from_target;
    out.x_and_z_from = pick->method + "'s calibration of the dataset";
  }
  if (const std::string why = scene.Check(); !why.empty()) throw InputError(why);
  if (with_views) {
    for (const View& v : calibration->data.problem.views) {
      // The robot's pose as the dataset gives it (the view's A_i is its
      // solvers' form).
      const Rigid& base_from_tool = d.base_from_tool.at(v.dataset_index);
      out.views.push_back(
          {base_from_tool, CamFromTarget(scene.setup, scene.x, scene.z, base_from_tool)});
    }
  }
  return out;
}

DatasetPlan PlanForDataset(const Dataset& d, const GeneratorOptions& reach, const PlanNoise& noise,
                           const PlanOptions& options, int next) {
  if (const std::string why = options.limits.Check(); !why.empty()) throw InputError(why);
  DatasetPlan out;
  out.next = next;
  out.scene = SceneOfDataset(d, reach, next > 0);
  const GeneratorOptions& scene = out.scene.scene;
  if (next > 0) {
    out.before = PredictPoseSet(scene, noise, out.scene.views, options.length_m);
    const NextPoses n = PlanNextPoses(scene, noise, out.scene.views, next, options);
    if (!n.ok()) throw InputError(n.error);
    out.poses = n.poses;
    out.steps = n.predictions;
    out.prediction = out.steps.back();
  } else {
    const PosePlan p = PlanPoses(scene, noise, options);
    if (!p.ok()) throw InputError(p.error);
    out.poses = p.poses;
    out.prediction = p.prediction;
    out.candidates = p.candidates;
    out.path_m = p.path_m;
  }
  return out;
}

}  // namespace rwhe
