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

int Run(int argc, char** argv) {
  CLI::App app{
      "Plans robot poses for a calibration: the N poses whose X is predicted to be the most "
      "certain (or, with --next K, the K poses to add to the dataset's views), from the "
      "dataset's setup, board, camera and a rough X and Z."};
  std::string dataset_path, out, json_path, pose_format = "matrix4x4_rowmajor";
  std::string robot_noise = "study";
  rwhe::PlanOptions options;
  rwhe::PlanNoise noise;
  rwhe::GeneratorOptions scene;
  int next = 0;
  app.add_option("--dataset", dataset_path, "dataset manifest (dataset.yaml) or its folder")
      ->required();
  CLI::Option* views =
      app.add_option("--views", options.views, "poses to plan")->check(CLI::Range(3, 1000));
  app.add_option("--next", next, "plan this many poses to add to the dataset's own views")
      ->check(CLI::Range(1, 1000))
      ->excludes(views);
  app.add_option("--out", out, "the poses' file (base_from_tool, one per line)")->required();
  std::string format_names;
  for (rwhe::PoseFormat f : rwhe::PoseFormats()) {
    format_names += (format_names.empty() ? "" : ", ") + std::string(rwhe::PoseFormatName(f));
  }
  app.add_option("--pose-format", pose_format, "layout of --out: " + format_names);
  app.add_option("--json", json_path, "also write the plan as JSON");
  std::string preview;
  app.add_option("--preview", preview,
                 "write the board as the camera sees it at each pose (pose_01.png, ...) and the "
                 "3-D pose plot (poses.png) into this folder");
  rwhe_tools::AddReachFlags(app, &scene);
  app.add_option("--pixel-sigma", noise.pixel_sigma, "corner noise planned for, px")
      ->check(CLI::Range(0.0, 100.0));
  app.add_option("--robot-noise", robot_noise,
                 "robot pose noise planned for: study (the study's model) or none")
      ->check(CLI::IsMember({"study", "none"}));
  app.add_option("--candidates", options.candidates, "poses drawn from the reach")
      ->check(CLI::Range(10, 1000000));
  app.add_option("--seed", options.seed, "seed of the drawn poses")->check(rwhe_tools::Uint64());
  std::vector<double> workspace, joint_limits_deg;
  std::string arm_name;
  app.add_option("--workspace", workspace,
                 "xmin,ymin,zmin,xmax,ymax,zmax: keep the tool's position (base_from_tool's "
                 "translation, base frame, m) in this box")
      ->delimiter(',')
      ->expected(6);
  CLI::Option* arm_option =
      app.add_option("--arm", arm_name,
                     "keep only poses this arm reaches (inverse kinematics, base_from_tool as its "
                     "TCP): kuka_kr5 (the study's KR5)")
          ->check(CLI::IsMember({"kuka_kr5"}));
  app.add_option("--joint-limits-deg", joint_limits_deg,
                 "with --arm: min,max of each joint in turn (deg); some IK solution within them")
      ->delimiter(',')
      ->needs(arm_option);
  app.add_option("--length", options.length_m,
                 "criterion: X's translation variance plus its rotation variance times L^2 "
                 "(L in m; default 0, translation only)")
      ->check(CLI::Range(0.0, 100.0));
  if (const int code = rwhe_tools::Parse(app, argc, argv, "plan"); code >= 0) return code;

  rwhe::PoseFormat format;
  if (!rwhe::ParsePoseFormat(pose_format, &format)) {
    std::cerr << "plan: --pose-format " << pose_format << " is not one of " << format_names << "\n";
    return 2;
  }
  if (robot_noise == "none") noise.robot_noise = rwhe::RobotPoseNoise();
  if (!workspace.empty()) {
    options.limits.workspace = {rwhe::Vec3(workspace[0], workspace[1], workspace[2]),
                                rwhe::Vec3(workspace[3], workspace[4], workspace[5])};
  }
  if (arm_name == "kuka_kr5") options.limits.arm = rwhe::Arm::KukaKr5();
  if (joint_limits_deg.size() % 2 != 0) {
    std::cerr << "plan: --joint-limits-deg needs a min,max pair per joint\n";
    return 2;
  }
  for (size_t k = 0; k + 1 < joint_limits_deg.size(); k += 2) {
    options.limits.joint_limits.emplace_back(rwhe::Rad(joint_limits_deg[k]),
                                             rwhe::Rad(joint_limits_deg[k + 1]));
  }
  if (const std::string why = options.limits.Check(); !why.empty()) {
    std::cerr << "plan: " << why << "\n";
    return 2;
  }
  const rwhe::Dataset d = rwhe::LoadDataset(dataset_path);
  rwhe::CheckPlannable(d);  // before the output checks: the dataset's problem first
  rwhe::CheckOutputPath("--out", out);
  rwhe::CheckOutputPath("--json", json_path);
  if (!preview.empty() && std::filesystem::exists(preview) &&
      !std::filesystem::is_directory(preview)) {
    std::cerr << "plan: --preview " << preview << " is a file, not a folder\n";
    return 2;
  }
  rwhe::CheckOutputIsNotInput("--out", out, rwhe::DatasetInputs(d));
  rwhe::CheckOutputIsNotInput("--json", json_path, rwhe::DatasetInputs(d));

  const rwhe::DatasetPlan plan = rwhe::PlanForDataset(d, scene, noise, options, next);
  const rwhe::GeneratorOptions& planned = plan.scene.scene;
  const std::vector<PlannedPose>& poses = plan.poses;
  const rwhe::PosePrediction& prediction = plan.prediction;
  if (next > 0) {
    std::cout << "dataset " << d.name << ": " << plan.scene.views.size() << " views; X and Z from "
              << plan.scene.x_and_z_from << "\n";
    if (plan.before.ok) std::cout << "  now: X " << Sigmas(plan.before.ToolFromCam()) << "\n";
    for (size_t k = 0; k < plan.steps.size(); ++k) {
      std::cout << "  + pose " << k + 1 << ": X " << Sigmas(plan.steps[k].ToolFromCam()) << "\n";
    }
  } else {
    std::cout << "plan for " << d.name << ": " << poses.size() << " poses from " << plan.candidates
              << " candidates; X and Z from " << plan.scene.x_and_z_from << "\n";
    std::cout << "  tool path " << std::fixed << std::setprecision(2) << plan.path_m
              << " m through them in order (1 rad of turn counted as "
              << 0.5 * (planned.min_distance + planned.max_distance) << " m)\n";
  }
  if (options.limits.workspace) {
    const auto& [lo, hi] = *options.limits.workspace;
    std::cout << "  tool position within x " << lo.x() << ".." << hi.x() << ", y " << lo.y() << ".."
              << hi.y() << ", z " << lo.z() << ".." << hi.z() << " m (--workspace)\n";
  }
  if (options.limits.arm) {
    std::cout << "  every pose reached by " << arm_name << "'s inverse kinematics"
              << (options.limits.joint_limits.empty() ? "" : " within --joint-limits-deg") << "\n";
  }
  std::cout << "predicted 1-sigma (ceres.rp1, " << noise.pixel_sigma << " px, robot noise "
            << robot_noise << "):\n  X " << Sigmas(prediction.ToolFromCam()) << "\n  Z "
            << Sigmas(prediction.BaseFromTarget()) << "\n";
  const rwhe::PoseSetAdvice advice = rwhe::AdvisePoseSet(rwhe::ProblemAtPoses(planned, poses));
  std::cout << "pose set:\n";
  for (const std::string& line : rwhe::PoseAdviceLines(advice)) std::cout << "  " << line << "\n";

  std::vector<rwhe::Rigid> base_from_tool;
  for (const PlannedPose& p : poses) base_from_tool.push_back(p.base_from_tool);
  rwhe::WriteFileAtomically(
      out, rwhe::PoseFileText(base_from_tool, format,
                              std::string(next > 0 ? "next poses" : "planned poses") + " for " +
                                  d.manifest_path + ", base_from_tool, " +
                                  rwhe::PoseFormatName(format) + ", metres"));
  std::cout << "wrote " << poses.size() << " poses to " << out << "\n";
  if (!preview.empty()) {
    // The rendering: make_dataset's (its default supersampling, blur and
    // grey noise), through the scene's camera with its distortion.
    std::filesystem::create_directories(preview);
    const rwhe::RenderOptions render;
    for (size_t k = 0; k < poses.size(); ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "pose_%02zu.png", k + 1);
      const std::string path = (std::filesystem::path(preview) / name).string();
      if (!cv::imwrite(path, rwhe::RenderBoard(planned.camera, planned.board,
                                               poses[k].cam_from_target, render))) {
        std::cerr << "plan: cannot write " << path << "\n";
        return 2;
      }
    }
    const std::string plot = rwhe::PosePlotPng(
        rwhe::ProblemAtPoses(planned, poses), planned.setup, planned.board, planned.x, planned.z,
        std::string(next > 0 ? "next poses" : "planned poses") + " for " + d.name +
            " (robot base frame, " + rwhe::SetupName(planned.setup) + ")",
        "--preview: the pose plot");
    rwhe::WriteFileAtomically((std::filesystem::path(preview) / "poses.png").string(), plot);
    std::cout << "wrote the preview to " << preview << ": pose_01.png .. pose_"
              << (poses.size() < 10 ? "0" : "") << poses.size()
              << ".png (the board at each pose), poses.png (the poses in 3-D)\n";
  }
  if (!json_path.empty()) {
    nlohmann::json j;
    j["dataset"] = d.manifest_path;
    j["x_and_z_from"] = plan.scene.x_and_z_from;
    j["pixel_sigma"] = noise.pixel_sigma;
    j["robot_noise"] = robot_noise;
    j["criterion_m2"] = prediction.criterion;
    j["length_m"] = options.length_m;
    j["predicted_sigma"]["tool_from_cam"] = SigmaJson(prediction.ToolFromCam());
    j["predicted_sigma"]["base_from_target"] = SigmaJson(prediction.BaseFromTarget());
    if (next == 0) j["path_m"] = plan.path_m;
    for (size_t k = 0; k < plan.steps.size(); ++k) {
      j["after_each"].push_back(SigmaJson(plan.steps[k].ToolFromCam()));
    }
    for (const PlannedPose& p : poses) {
      nlohmann::json pose;
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c)
          pose["base_from_tool"].push_back(p.base_from_tool.matrix()(r, c));
      }
      j["poses"].push_back(pose);
    }
    rwhe::WriteFileAtomically(json_path, j.dump(2) + "\n");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return rwhe_tools::Main("plan", Run, argc, argv); }
