// plan: which robot poses to take (issue 25). From a dataset's scene (its
// setup, board and camera, and a rough X and Z), the N robot poses whose
// calibration is predicted to be the most certain (rwhe/sim/plan.h), or the
// K poses to add to the dataset's own views.
//
//   plan --dataset datasets/sim_chessboard --views 10 --out poses.txt
//   plan --dataset D --next 3 --out next.txt --pose-format xyz_quat_xyzw --json next.json
//
// The scene: the manifest's setup and board; its camera (the `camera:`
// block), else the one calibrated from its images; X and Z from its
// ground_truth, else from calibrating it (ceres.rp1, or opencv.park when
// rp1 fails). The reach: make_dataset's bounds (--min-distance ...). The
// noise: --pixel-sigma and --robot-noise. Writes the poses (base_from_tool,
// in path order) in --pose-format, prints the predicted 1-sigma of X and Z,
// the set's pose advice, and with --json the plan. `make_dataset
// --robot-poses` renders the poses in the same scene.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "reach_options.h"
#include "rwhe/dataset.h"
#include "rwhe/output_file.h"
#include "rwhe/pose_advice.h"
#include "rwhe/report/calibration_report.h"
#include "rwhe/sim/plan_dataset.h"
#include "rwhe/sim/render.h"
#include "tool_main.h"

namespace {

using rwhe::PlannedPose;

// The 1-sigma of a 6 x 6 tangent covariance: rotation deg, translation mm.
std::string Sigmas(const rwhe::Mat6& c) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(4) << "rotation deg";
  for (int k = 0; k < 3; ++k) s << " " << rwhe::Deg(std::sqrt(c(k, k)));
  s << std::setprecision(3) << ", translation mm";
  for (int k = 3; k < 6; ++k) s << " " << 1e3 * std::sqrt(c(k, k));
  return s.str();
}

nlohmann::json SigmaJson(const rwhe::Mat6& c) {
  nlohmann::json j;
  for (int k = 0; k < 3; ++k) j["rotation_deg"].push_back(rwhe::Deg(std::sqrt(c(k, k))));
  for (int k = 3; k < 6; ++k) j["translation_mm"].push_back(1e3 * std::sqrt(c(k, k)));
  return j;
}

// The command line's values.
struct Args {
  std::string dataset_path, out, json_path, preview, pose_format = "matrix4x4_rowmajor";
  std::string robot_noise = "study", arm_name, format_names;
  rwhe::PlanOptions options;
  rwhe::PlanNoise noise;
  rwhe::GeneratorOptions scene;
  int next = 0;
  std::vector<double> workspace, joint_limits_deg;
  rwhe::PoseFormat format = rwhe::PoseFormat::kMatrix4x4RowMajor;
};

void AddFlags(CLI::App& app, Args* a) {
  app.add_option("--dataset", a->dataset_path, "dataset manifest (dataset.yaml) or its folder")
      ->required();
  CLI::Option* views =
      app.add_option("--views", a->options.views, "poses to plan")->check(CLI::Range(3, 1000));
  app.add_option("--next", a->next, "plan this many poses to add to the dataset's own views")
      ->check(CLI::Range(1, 1000))
      ->excludes(views);
  app.add_option("--out", a->out, "the poses' file (base_from_tool, one per line)")->required();
  for (rwhe::PoseFormat f : rwhe::PoseFormats()) {
    a->format_names += (a->format_names.empty() ? "" : ", ") + std::string(rwhe::PoseFormatName(f));
  }
  app.add_option("--pose-format", a->pose_format, "layout of --out: " + a->format_names);
  app.add_option("--json", a->json_path, "also write the plan as JSON");
  app.add_option("--preview", a->preview,
                 "write the board as the camera sees it at each pose (pose_01.png, ...) and the "
                 "3-D pose plot (poses.png) into this folder");
  rwhe_tools::AddReachFlags(app, &a->scene);
  app.add_option("--pixel-sigma", a->noise.pixel_sigma, "corner noise planned for, px")
      ->check(CLI::Range(0.0, 100.0));
  app.add_option("--robot-noise", a->robot_noise,
                 "robot pose noise planned for: study (the study's model) or none")
      ->check(CLI::IsMember({"study", "none"}));
  app.add_option("--candidates", a->options.candidates, "poses drawn from the reach")
      ->check(CLI::Range(10, 1000000));
  app.add_option("--seed", a->options.seed, "seed of the drawn poses")->check(rwhe_tools::Uint64());
  app.add_option("--workspace", a->workspace,
                 "xmin,ymin,zmin,xmax,ymax,zmax: keep the tool's position (base_from_tool's "
                 "translation, base frame, m) in this box")
      ->delimiter(',')
      ->expected(6);
  CLI::Option* arm_option =
      app.add_option("--arm", a->arm_name,
                     "keep only poses this arm reaches (inverse kinematics, base_from_tool as its "
                     "TCP): kuka_kr5 (the study's KR5)")
          ->check(CLI::IsMember({"kuka_kr5"}));
  app.add_option("--joint-limits-deg", a->joint_limits_deg,
                 "with --arm: min,max of each joint in turn (deg); some IK solution within them")
      ->delimiter(',')
      ->needs(arm_option);
  app.add_option("--length", a->options.length_m,
                 "criterion: X's translation variance plus its rotation variance times L^2 "
                 "(L in m; default 0, translation only)")
      ->check(CLI::Range(0.0, 100.0));
}

// The pose format, the noise and the limits from the flags; 0, or 2 with
// the message printed.
int ApplyFlags(Args* a) {
  if (!rwhe::ParsePoseFormat(a->pose_format, &a->format)) {
    std::cerr << "plan: --pose-format " << a->pose_format << " is not one of " << a->format_names
              << "\n";
    return 2;
  }
  if (a->robot_noise == "none") a->noise.robot_noise = rwhe::RobotPoseNoise();
  rwhe::PlanLimits& limits = a->options.limits;
  const std::vector<double>& w = a->workspace;
  if (!w.empty()) limits.workspace = {rwhe::Vec3(w[0], w[1], w[2]), rwhe::Vec3(w[3], w[4], w[5])};
  if (a->arm_name == "kuka_kr5") limits.arm = rwhe::Arm::KukaKr5();
  const std::vector<double>& j = a->joint_limits_deg;
  if (j.size() % 2 != 0) {
    std::cerr << "plan: --joint-limits-deg needs a min,max pair per joint\n";
    return 2;
  }
  for (size_t k = 0; k + 1 < j.size(); k += 2) {
    limits.joint_limits.emplace_back(rwhe::Rad(j[k]), rwhe::Rad(j[k + 1]));
  }
  if (const std::string why = limits.Check(); !why.empty()) {
    std::cerr << "plan: " << why << "\n";
    return 2;
  }
  return 0;
}

// The output paths usable (throws as the library's checks do; 2 for a
// --preview that is a file).
int CheckOutputs(const rwhe::Dataset& d, const Args& a) {
  rwhe::CheckOutputPath("--out", a.out);
  rwhe::CheckOutputPath("--json", a.json_path);
  if (!a.preview.empty() && std::filesystem::exists(a.preview) &&
      !std::filesystem::is_directory(a.preview)) {
    std::cerr << "plan: --preview " << a.preview << " is a file, not a folder\n";
    return 2;
  }
  rwhe::CheckOutputIsNotInput("--out", a.out, rwhe::DatasetInputs(d));
  rwhe::CheckOutputIsNotInput("--json", a.json_path, rwhe::DatasetInputs(d));
  return 0;
}

// The plan's summary on stdout: the set, its limits, the predicted sigmas
// and the pose advice.
void PrintPlan(const rwhe::Dataset& d, const rwhe::DatasetPlan& plan, const Args& a) {
  const rwhe::GeneratorOptions& planned = plan.scene.scene;
  if (a.next > 0) {
    std::cout << "dataset " << d.name << ": " << plan.scene.views.size() << " views; X and Z from "
              << plan.scene.x_and_z_from << "\n";
    if (plan.before.ok) std::cout << "  now: X " << Sigmas(plan.before.ToolFromCam()) << "\n";
    for (size_t k = 0; k < plan.steps.size(); ++k) {
      std::cout << "  + pose " << k + 1 << ": X " << Sigmas(plan.steps[k].ToolFromCam()) << "\n";
    }
  } else {
    std::cout << "plan for " << d.name << ": " << plan.poses.size() << " poses from "
              << plan.candidates << " candidates; X and Z from " << plan.scene.x_and_z_from << "\n";
    std::cout << "  tool path " << std::fixed << std::setprecision(2) << plan.path_m
              << " m through them in order (1 rad of turn counted as "
              << 0.5 * (planned.min_distance + planned.max_distance) << " m)\n";
  }
  const rwhe::PlanLimits& limits = a.options.limits;
  if (limits.workspace) {
    const auto& [lo, hi] = *limits.workspace;
    std::cout << "  tool position within x " << lo.x() << ".." << hi.x() << ", y " << lo.y() << ".."
              << hi.y() << ", z " << lo.z() << ".." << hi.z() << " m (--workspace)\n";
  }
  if (limits.arm) {
    std::cout << "  every pose reached by " << a.arm_name << "'s inverse kinematics"
              << (limits.joint_limits.empty() ? "" : " within --joint-limits-deg") << "\n";
  }
  std::cout << "predicted 1-sigma (ceres.rp1, " << a.noise.pixel_sigma << " px, robot noise "
            << a.robot_noise << "):\n  X " << Sigmas(plan.prediction.ToolFromCam()) << "\n  Z "
            << Sigmas(plan.prediction.BaseFromTarget()) << "\n";
  const rwhe::PoseSetAdvice advice = rwhe::AdvisePoseSet(rwhe::ProblemAtPoses(planned, plan.poses));
  std::cout << "pose set:\n";
  for (const std::string& line : rwhe::PoseAdviceLines(advice)) std::cout << "  " << line << "\n";
}

// "planned poses" or "next poses".
std::string SetName(const Args& a) { return a.next > 0 ? "next poses" : "planned poses"; }

void WritePoseFile(const rwhe::Dataset& d, const rwhe::DatasetPlan& plan, const Args& a) {
  std::vector<rwhe::Rigid> base_from_tool;
  for (const PlannedPose& p : plan.poses) base_from_tool.push_back(p.base_from_tool);
  rwhe::WriteFileAtomically(
      a.out, rwhe::PoseFileText(base_from_tool, a.format,
                                SetName(a) + " for " + d.manifest_path + ", base_from_tool, " +
                                    rwhe::PoseFormatName(a.format) + ", metres"));
  std::cout << "wrote " << plan.poses.size() << " poses to " << a.out << "\n";
}

// The rendering: make_dataset's (its default supersampling, blur and grey
// noise), through the scene's camera with its distortion, and the pose
// plot. 0, or 2 when an image cannot be written.
int WritePreview(const rwhe::Dataset& d, const rwhe::DatasetPlan& plan, const Args& a) {
  const rwhe::GeneratorOptions& planned = plan.scene.scene;
  const std::vector<PlannedPose>& poses = plan.poses;
  std::filesystem::create_directories(a.preview);
  const rwhe::RenderOptions render;
  for (size_t k = 0; k < poses.size(); ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "pose_%02zu.png", k + 1);
    const std::string path = (std::filesystem::path(a.preview) / name).string();
    if (!cv::imwrite(path, rwhe::RenderBoard(planned.camera, planned.board,
                                             poses[k].cam_from_target, render))) {
      std::cerr << "plan: cannot write " << path << "\n";
      return 2;
    }
  }
  const std::string plot = rwhe::PosePlotPng(
      rwhe::ProblemAtPoses(planned, poses), planned.setup, planned.board, planned.x, planned.z,
      SetName(a) + " for " + d.name + " (robot base frame, " + rwhe::SetupName(planned.setup) + ")",
      "--preview: the pose plot");
  rwhe::WriteFileAtomically((std::filesystem::path(a.preview) / "poses.png").string(), plot);
  std::cout << "wrote the preview to " << a.preview << ": pose_01.png .. pose_"
            << (poses.size() < 10 ? "0" : "") << poses.size()
            << ".png (the board at each pose), poses.png (the poses in 3-D)\n";
  return 0;
}

void WriteJson(const rwhe::Dataset& d, const rwhe::DatasetPlan& plan, const Args& a) {
  const rwhe::PosePrediction& prediction = plan.prediction;
  nlohmann::json j;
  j["dataset"] = d.manifest_path;
  j["x_and_z_from"] = plan.scene.x_and_z_from;
  j["pixel_sigma"] = a.noise.pixel_sigma;
  j["robot_noise"] = a.robot_noise;
  j["criterion_m2"] = prediction.criterion;
  j["length_m"] = a.options.length_m;
  j["predicted_sigma"]["tool_from_cam"] = SigmaJson(prediction.ToolFromCam());
  j["predicted_sigma"]["base_from_target"] = SigmaJson(prediction.BaseFromTarget());
  if (a.next == 0) j["path_m"] = plan.path_m;
  for (size_t k = 0; k < plan.steps.size(); ++k) {
    j["after_each"].push_back(SigmaJson(plan.steps[k].ToolFromCam()));
  }
  for (const PlannedPose& p : plan.poses) {
    nlohmann::json pose;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) pose["base_from_tool"].push_back(p.base_from_tool.matrix()(r, c));
    }
    j["poses"].push_back(pose);
  }
  rwhe::WriteFileAtomically(a.json_path, j.dump(2) + "\n");
}

int Run(int argc, char** argv) {
  CLI::App app{
      "Plans robot poses for a calibration: the N poses whose X is predicted to be the most "
      "certain (or, with --next K, the K poses to add to the dataset's views), from the "
      "dataset's setup, board, camera and a rough X and Z."};
  Args a;
  AddFlags(app, &a);
  if (const int code = rwhe_tools::Parse(app, argc, argv, "plan"); code >= 0) return code;
  if (const int code = ApplyFlags(&a); code != 0) return code;
  const rwhe::Dataset d = rwhe::LoadDataset(a.dataset_path);
  rwhe::CheckPlannable(d);  // before the output checks: the dataset's problem first
  if (const int code = CheckOutputs(d, a); code != 0) return code;
  const rwhe::DatasetPlan plan = rwhe::PlanForDataset(d, a.scene, a.noise, a.options, a.next);
  PrintPlan(d, plan, a);
  WritePoseFile(d, plan, a);
  if (!a.preview.empty()) {
    if (const int code = WritePreview(d, plan, a); code != 0) return code;
  }
  if (!a.json_path.empty()) WriteJson(d, plan, a);
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return rwhe_tools::Main("plan", Run, argc, argv); }
