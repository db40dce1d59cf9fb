// make_dataset: renders a planar board (chessboard, ChArUco or AprilTag grid)
// seen by a camera on a robot's tool (eye-in-hand) or fixed beside the robot
// with the board on the tool (eye-to-hand), from sampled poses with a known
// answer, through a pinhole camera with OpenCV lens distortion, and writes a
// dataset in the dataset.yaml format with the true camera under
// `camera_truth` for information.
//
//   make_dataset --out datasets/sim_chessboard --views 12 --seed 1
//   make_dataset --out /tmp/c --board charuco --cols 7 --rows 5 --square 0.04
//                --marker 0.03 --dictionary DICT_5X5_100 --occlusion 0.3
//   make_dataset --out /tmp/t --board apriltag --cols 4 --rows 3 --tag-size 0.05
//                --tag-spacing 0.015 --setup eye_to_hand
//   make_dataset --out /tmp/f --width 640 --height 480 --camera-file camera.yaml
//                --pose-format xyz_quat_xyzw      (known intrinsics, ROS pose order)
//   make_dataset --out /tmp/p --robot-poses plan.txt --pose-format xyz_quat_xyzw
//                (the views at these robot poses, in the scene the other options give)
//
// This file only reads the flags and prints: the board and camera defaults,
// the output folder's checks, poses, rendering, occlusion, the per-view check
// and the files are the rwhe::sim library's (rwhe/sim/simulator.h,
// rwhe/sim/render.h). The output depends only on the options: the same
// command writes the same pixels and poses.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "board_options.h"
#include "reach_options.h"
#include "rwhe/dataset.h"
#include "rwhe/image_file.h"
#include "rwhe/output_file.h"
#include "rwhe/sim/generated_files.h"
#include "rwhe/sim/render.h"
#include "rwhe/sim/simulator.h"
#include "tool_main.h"

namespace {

// The command line.
struct Flags {
  rwhe::GeneratorOptions g;
  rwhe::CameraRequest camera;
  rwhe_tools::BoardFlags board;
  std::string out;
  std::string name;
  std::string setup = "eye_in_hand";
  std::string pose_format = "matrix4x4_rowmajor";
  std::string camera_file;  // "": none
  std::string robot_poses;  // "": sampled poses
  std::string robot_pose_units = "m";
  std::string robot_noise = "none";
  bool force = false;
  std::string format_names;  // the pose formats, for messages
};

// The camera, the board and the renderer's flags.
void AddSceneFlags(CLI::App& app, Flags* f) {
  // Camera.
  app.add_option("--width", f->camera.width, "image width, px");
  app.add_option("--height", f->camera.height, "image height, px");
  app.add_option("--fx", f->camera.fx, "focal length along x, px");
  app.add_option("--fy", f->camera.fy, "focal length along y, px (default: fx)");
  app.add_option("--cx", f->camera.cx, "principal point x, px (default: width / 2)");
  app.add_option("--cy", f->camera.cy, "principal point y, px (default: height / 2)");
  app.add_option("--dist", f->camera.dist, "distortion k1,k2,p1,p2[,k3] (OpenCV model)")
      ->delimiter(',')
      ->expected(4, 5);
  // Board (the manifest's board fields, datasets/README.md).
  f->board.Add(app);
  // Rendering.
  app.add_option("--noise", f->g.render.noise_sigma, "Gaussian sensor noise sigma, grey levels");
  app.add_option("--blur", f->g.render.blur_sigma, "Gaussian blur sigma, px (0: none)");
  app.add_option("--supersample", f->g.render.supersample,
                 "n x n rays per edge pixel (anti-aliasing)");
  app.add_option("--occlusion", f->g.occlusion,
                 "fraction of the views with a grey card over part of the board (charuco and "
                 "apriltag only)");
}

// The poses' and the files' flags (`views`: --views, which --robot-poses excludes).
void AddPoseAndFileFlags(CLI::App& app, CLI::Option* views, Flags* f) {
  rwhe_tools::AddReachFlags(app, &f->g);
  app.add_option("--robot-poses", f->robot_poses,
                 "render one view at each robot pose (base_from_tool) of this file, in the "
                 "--pose-format layout, instead of sampled poses; the scene (X, Z, board, "
                 "camera, noise) is the one the other options give")
      ->excludes(views);
  app.add_option("--robot-pose-units", f->robot_pose_units,
                 "units of the --robot-poses translations (m or mm)")
      ->check(CLI::IsMember({"m", "mm"}));
  app.add_option("--robot-noise", f->robot_noise,
                 "write the robot poses as a robot with this noise reports them: none (the "
                 "true poses) or study (the study's model, N * base_from_tool drawn per view; "
                 "the images and the ground truth stay the noise-free ones)")
      ->check(CLI::IsMember({"none", "study"}));
  app.add_flag("--check,!--no-check", f->g.check,
               "detect each view and skip those not read as they should (default: on)");
  // Files.
  for (rwhe::PoseFormat format : rwhe::PoseFormats()) {
    f->format_names +=
        (f->format_names.empty() ? "" : ", ") + std::string(rwhe::PoseFormatName(format));
  }
  app.add_option("--pose-format", f->pose_format,
                 "layout of the robot pose file (datasets/README.md): " + f->format_names);
  app.add_option("--camera-file", f->camera_file,
                 "also write the true camera to this file beside the manifest (OpenCV "
                 "FileStorage, .yaml or .xml) and name it in the manifest's camera: block "
                 "(known intrinsics)");
  app.add_flag("--force", f->force, "replace a dataset already in --out");
}

void AddFlags(CLI::App& app, Flags* f) {
  app.add_option("--out", f->out, "output folder (new or empty; --force replaces a dataset)")
      ->required();
  app.add_option("--name", f->name, "dataset name (default: the folder's name)");
  CLI::Option* views = app.add_option("--views", f->g.views, "number of views");
  app.add_option("--seed", f->g.seed, "random seed: poses, occluders and noise")
      ->check(rwhe_tools::Uint64());
  app.add_option("--setup", f->setup,
                 "eye_in_hand (camera on the tool) or eye_to_hand (camera fixed, board on the "
                 "tool)")
      ->check(CLI::IsMember({"eye_in_hand", "eye_to_hand"}));
  AddSceneFlags(app, f);
  AddPoseAndFileFlags(app, views, f);
}

// The camera's size and model, and the files' options; "" when valid, else
// why not.
std::string CheckCameraAndFiles(const Flags& f, rwhe::DatasetFileOptions* files) {
  // Bounded as calibrate bounds a manifest's image_size (rwhe/image_file.h).
  if (f.camera.width < 1 || f.camera.height < 1 ||
      static_cast<long long>(f.camera.width) * f.camera.height > rwhe::kMaxImagePixels) {
    return "--width " + std::to_string(f.camera.width) + " --height " +
           std::to_string(f.camera.height) + ": give a positive size of at most " +
           std::to_string(rwhe::kMaxImagePixels / 1000000) +
           " megapixels (e.g. --width 1024 --height 768)";
  }
  if (const std::string why = f.camera.Check(); !why.empty()) return why;
  if (!rwhe::ParsePoseFormat(f.pose_format, &files->pose_format)) {
    return "--pose-format " + f.pose_format + " is not one of " + f.format_names;
  }
  if (!f.camera_file.empty()) {
    if (const std::string why = rwhe::CheckCameraFileName(f.camera_file); !why.empty()) {
      return "--camera-file: " + why;
    }
    files->camera_file = f.camera_file;
  }
  return "";
}

// The generator's options from the flags (into f->g); "" when valid, else
// why not.
std::string MakeGeneratorOptions(const rwhe::DatasetFileOptions& files, Flags* f) {
  rwhe::GeneratorOptions& g = f->g;
  g.camera = f->camera.Make();
  g.board = f->board.Make();
  g.setup = f->setup == "eye_to_hand" ? rwhe::Setup::kEyeToHand : rwhe::Setup::kEyeInHand;
  g.SetDefaultTruth();
  if (f->robot_noise == "study") g.robot_noise = rwhe::RobotPoseNoise::Study();
  if (!f->robot_poses.empty()) {
    // ReadPoseFile throws an InputError naming the file and the line.
    g.robot_poses = rwhe::ReadPoseFile(f->robot_poses, files.pose_format, f->robot_pose_units);
    if (g.robot_poses.empty()) {
      return "--robot-poses " + f->robot_poses + ": no pose in the file (one pose per line, " +
             f->pose_format + ")";
    }
  }
  return g.Check();
}

int Run(int argc, char** argv) {
  Flags f;
  CLI::App app{
      "Renders a calibration board (chessboard, ChArUco, AprilTag grid) seen from sampled "
      "robot poses with a known answer, eye-in-hand or eye-to-hand, and writes dataset.yaml, "
      "RobotPosesVec.txt and the images into --out. The same options give the same bytes."};
  AddFlags(app, &f);
  if (const int code = rwhe_tools::Parse(app, argc, argv, "make_dataset"); code >= 0) return code;

  rwhe::DatasetFileOptions files;
  std::string why = CheckCameraAndFiles(f, &files);
  if (why.empty()) why = MakeGeneratorOptions(files, &f);
  if (why.empty()) why = rwhe::CheckOutputFolder(f.out, files, f.force);
  if (!why.empty()) {
    std::cerr << "make_dataset: " << why << "\n";
    return 2;
  }
  rwhe::CheckOutputPath("--out", f.out, rwhe::OutputKind::kFolder, "dataset.yaml");

  const rwhe::GeneratedDataset d = rwhe::GenerateDataset(f.g, &std::cout);
  if (!d.ok()) {  // the options admit no view (a board too large for the image, ...)
    std::cerr << "make_dataset: "
              << (f.robot_poses.empty() ? "" : "--robot-poses " + f.robot_poses + ": ") << d.error
              << "\n";
    return 2;
  }
  rwhe::RemoveGeneratedFiles(f.out, files);
  std::vector<std::string> command{"make_dataset"};
  command.insert(command.end(), argv + 1, argv + argc);
  rwhe::WriteGeneratedDataset(f.out, f.name.empty() ? rwhe::DatasetNameOfFolder(f.out) : f.name,
                              f.g, d, rwhe::CommandText(command), files);
  std::cout << "wrote " << d.views.size() << " views to "
            << (std::filesystem::path(f.out) / "dataset.yaml").string() << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return rwhe_tools::Main("make_dataset", Run, argc, argv); }
