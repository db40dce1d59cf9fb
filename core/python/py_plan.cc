// rwhe.plan: tools/plan's plan (rwhe/sim/plan_dataset.h) as a dict, and
// its pose file when `out` is given.
#include "py_plan.h"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "py_args.h"
#include "py_convert.h"
#include "py_watch.h"
#include "rwhe/output_file.h"
#include "rwhe/pose_advice.h"
#include "rwhe/pose_format.h"
#include "rwhe/sim/plan_dataset.h"

namespace rwhe_py {

using namespace pybind11::literals;

namespace {

// plan()'s arguments, checked.
struct PlanArgs {
  rwhe::PlanOptions options;
  rwhe::PlanNoise noise;
  rwhe::GeneratorOptions reach;
  int next = 0;
  rwhe::PoseFormat format = rwhe::PoseFormat::kMatrix4x4RowMajor;
  std::string out_path, manifest_path;
};

// views, next, pixel_sigma, robot_noise.
void ReadPlanSize(const py::object& views_arg, const py::object& next_arg,
                  const py::object& pixel_sigma, const py::object& robot_noise_arg, PlanArgs* a) {
  a->options.views = IntArg(views_arg, "views");
  a->next = next_arg.is_none() ? 0 : IntArg(next_arg, "next");
  if (a->options.views < 3 || a->options.views > 1000) {
    throw rwhe::InputError("views: expected 3 to 1000 poses, got " +
                           std::to_string(a->options.views));
  }
  if (!next_arg.is_none() && (a->next < 1 || a->next > 1000)) {
    throw rwhe::InputError("next: expected 1 to 1000 poses to add, got " + std::to_string(a->next));
  }
  a->noise.pixel_sigma = DoubleArg(pixel_sigma, "pixel_sigma");
  if (a->noise.pixel_sigma < 0 || a->noise.pixel_sigma > 100) {
    throw rwhe::InputError("pixel_sigma: expected 0 to 100 px");
  }
  const std::string robot_noise = StrArg(robot_noise_arg, "robot_noise", "'study' or 'none'");
  if (robot_noise != "study" && robot_noise != "none") {
    throw rwhe::InputError("robot_noise: expected 'study' or 'none', got '" + robot_noise + "'");
  }
  if (robot_noise == "none") a->noise.robot_noise = rwhe::RobotPoseNoise();
}

// The reach: make_dataset's bounds, each None for its default, and the
// workspace box.
void ReadPlanReach(const py::dict& reach_args, const py::object& workspace, PlanArgs* a) {
  rwhe::GeneratorOptions& reach = a->reach;
  const std::pair<const char*, double*> bounds[] = {{"min_distance", &reach.min_distance},
                                                    {"max_distance", &reach.max_distance},
                                                    {"max_tilt_deg", &reach.max_tilt_deg},
                                                    {"max_roll_deg", &reach.max_roll_deg},
                                                    {"edge_margin", &reach.edge_margin}};
  for (const auto& [name, field] : bounds) {
    const py::object v = reach_args[name];
    if (!v.is_none()) *field = DoubleArg(v, name);
  }
  if (!workspace.is_none()) {
    std::vector<double> box;
    for (const py::handle& v : workspace) box.push_back(DoubleArg(v, "workspace"));
    if (box.size() != 6) {
      throw rwhe::InputError(
          "workspace: expected (xmin, ymin, zmin, xmax, ymax, zmax), base frame, m");
    }
    a->options.limits.workspace = {rwhe::Vec3(box[0], box[1], box[2]),
                                   rwhe::Vec3(box[3], box[4], box[5])};
  }
}

// seed, candidates, length, pose_format, out, manifest.
void ReadPlanSearch(const py::object& seed, const py::object& candidates, const py::object& length,
                    const py::object& pose_format, const py::object& out,
                    const py::object& manifest, PlanArgs* a) {
  const int seed_value = IntArg(seed, "seed");
  if (seed_value < 0) throw rwhe::InputError("seed: expected a whole number >= 0");
  a->options.seed = static_cast<uint64_t>(seed_value);
  a->options.candidates = IntArg(candidates, "candidates");
  if (a->options.candidates < 10) throw rwhe::InputError("candidates: expected at least 10");
  a->options.length_m = DoubleArg(length, "length");
  if (a->options.length_m < 0 || a->options.length_m > 100) {
    throw rwhe::InputError("length: expected 0 to 100 m");
  }
  const std::string format_name =
      StrArg(pose_format, "pose_format", "a pose format name, e.g. 'xyz_quat_xyzw'");
  if (!rwhe::ParsePoseFormat(format_name, &a->format)) {
    throw rwhe::InputError("pose_format: unknown pose format '" + format_name + "'");
  }
  a->out_path = out.is_none() ? std::string() : PathArg(out, "out");
  a->manifest_path = PathArg(manifest, "manifest");
}

// The plan of the manifest's dataset, and its pose file when asked (runs
// without the GIL).
rwhe::DatasetPlan PlanAndWrite(const PlanArgs& a) {
  const rwhe::Dataset d = rwhe::LoadDataset(a.manifest_path);
  if (!a.out_path.empty()) {
    rwhe::CheckOutputPath("out", a.out_path);
    rwhe::CheckOutputIsNotInput("out", a.out_path, rwhe::DatasetInputs(d));
  }
  rwhe::DatasetPlan p = rwhe::PlanForDataset(d, a.reach, a.noise, a.options, a.next);
  if (!a.out_path.empty()) {
    std::vector<rwhe::Rigid> poses;
    for (const rwhe::PlannedPose& q : p.poses) poses.push_back(q.base_from_tool);
    rwhe::WriteFileAtomically(
        a.out_path, rwhe::PoseFileText(poses, a.format,
                                       std::string(a.next > 0 ? "next poses" : "planned poses") +
                                           " for " + d.manifest_path + ", base_from_tool, " +
                                           rwhe::PoseFormatName(a.format) + ", metres"));
  }
  return p;
}

py::dict PlanDict(const rwhe::DatasetPlan& plan, const PlanArgs& a) {
  std::vector<rwhe::Rigid> base_from_tool, cam_from_target;
  for (const rwhe::PlannedPose& q : plan.poses) {
    base_from_tool.push_back(q.base_from_tool);
    cam_from_target.push_back(q.cam_from_target);
  }
  const rwhe::GeneratorOptions& scene = plan.scene.scene;
  py::list advice;
  for (const std::string& line :
       rwhe::PoseAdviceLines(rwhe::AdvisePoseSet(rwhe::ProblemAtPoses(scene, plan.poses)))) {
    advice.append(line);
  }
  const auto sigma = [](const rwhe::PosePrediction& p) {
    return py::dict("X"_a = SigmaDict(p.ToolFromCam()), "Z"_a = SigmaDict(p.BaseFromTarget()));
  };
  py::dict result(
      "setup"_a = rwhe::SetupName(scene.setup), "base_from_tool"_a = PoseStack(base_from_tool),
      "cam_from_target"_a = PoseStack(cam_from_target),
      "predicted_sigma"_a = sigma(plan.prediction), "criterion_m2"_a = plan.prediction.criterion,
      "x_and_z_from"_a = plan.scene.x_and_z_from, "advice"_a = advice,
      "out"_a = a.out_path.empty() ? py::object(py::none()) : py::str(a.out_path));
  if (a.next > 0) {
    py::list steps;
    for (const rwhe::PosePrediction& p : plan.steps) steps.append(sigma(p));
    result["before"] = plan.before.ok ? py::object(sigma(plan.before)) : py::object(py::none());
    result["after_each"] = steps;
  } else {
    result["path_m"] = plan.path_m;
    result["candidates"] = plan.candidates;
  }
  return result;
}

py::dict PlanPy(const py::object& manifest, const py::object& views_arg, const py::object& next_arg,
                const py::object& pixel_sigma, const py::object& robot_noise_arg,
                const py::dict& reach_args, const py::object& workspace, const py::object& seed,
                const py::object& candidates, const py::object& length, const py::object& out,
                const py::object& pose_format) {
  return InPythonWords("manifest", [&] {
    PlanArgs a;
    ReadPlanSize(views_arg, next_arg, pixel_sigma, robot_noise_arg, &a);
    ReadPlanReach(reach_args, workspace, &a);
    ReadPlanSearch(seed, candidates, length, pose_format, out, manifest, &a);
    const rwhe::DatasetPlan plan =
        RunWatched(py::none(), [&](const rwhe::ProgressFn&) { return PlanAndWrite(a); });
    return PlanDict(plan, a);
  });
}

py::dict PlanWithReach(const py::object& manifest, const py::object& views, const py::object& next,
                       const py::object& pixel_sigma, const py::object& robot_noise,
                       const py::object& min_distance, const py::object& max_distance,
                       const py::object& max_tilt_deg, const py::object& max_roll_deg,
                       const py::object& edge_margin, const py::object& workspace,
                       const py::object& seed, const py::object& candidates,
                       const py::object& length, const py::object& out,
                       const py::object& pose_format) {
  const py::dict reach("min_distance"_a = min_distance, "max_distance"_a = max_distance,
                       "max_tilt_deg"_a = max_tilt_deg, "max_roll_deg"_a = max_roll_deg,
                       "edge_margin"_a = edge_margin);
  return PlanPy(manifest, views, next, pixel_sigma, robot_noise, reach, workspace, seed, candidates,
                length, out, pose_format);
}

}  // namespace

void DefinePlan(py::module_& m) {
  m.def("plan", &PlanWithReach, "manifest"_a, py::kw_only(), "views"_a = 10, "next"_a = py::none(),
        "pixel_sigma"_a = 0.5, "robot_noise"_a = "study", "min_distance"_a = py::none(),
        "max_distance"_a = py::none(), "max_tilt_deg"_a = py::none(), "max_roll_deg"_a = py::none(),
        "edge_margin"_a = py::none(), "workspace"_a = py::none(), "seed"_a = 1,
        "candidates"_a = rwhe::PlanOptions().candidates, "length"_a = 0.0, "out"_a = py::none(),
        "pose_format"_a = "matrix4x4_rowmajor",
        R"(Plans robot poses for a calibration, as tools/plan does.

manifest: dataset.yaml (or its folder): its setup, board and camera (its
camera: block, else calibrated from its images) and a rough X and Z (its
ground_truth, else its calibration). views: how many poses to plan; next=K
instead gives the K poses to add to the dataset's own views. The reach is
make_dataset's (min_distance, max_distance m, max_tilt_deg, max_roll_deg,
edge_margin px; None: its default), with workspace=(xmin, ymin, zmin, xmax,
ymax, zmax) a box for the tool's position (base frame, m). The noise planned
for: pixel_sigma px and robot_noise 'study' or 'none'. The criterion: X's
translation variance, plus its rotation variance times length**2 (m).
out: also write the poses (base_from_tool, path order) as a pose file in
pose_format. Returns a dict: base_from_tool and cam_from_target (N, 4, 4),
predicted_sigma {'X', 'Z'} (rotation_deg, translation_mm), criterion_m2,
advice (the pose advice's lines), x_and_z_from, and path_m and candidates
(a plan) or before and after_each (next=K). Ctrl-C stops it (KeyboardInterrupt).
Raises rwhe.InputError on bad input.)");
}

}  // namespace rwhe_py
