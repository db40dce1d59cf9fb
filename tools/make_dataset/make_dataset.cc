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
//
// Poses, rendering, occlusion and the per-view check: rwhe/sim/simulator.h
// and rwhe/sim/render.h (the rwhe::sim library). The output depends only on
// the options: the same command writes the same pixels and poses.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/sim/render.h"
#include "rwhe/sim/simulator.h"
#include "tool_main.h"

namespace fs = std::filesystem;

namespace {

struct Options {
  std::string out;
  std::string name;
  int width = 1024;
  int height = 768;
  double fx = 900.0;
  double fy = 0.0;   // 0: same as fx
  double cx = -1.0;  // < 0: width / 2
  double cy = -1.0;  // < 0: height / 2
  std::vector<double> dist = {-0.15, 0.05, 0.001, -0.0005, 0.0};
  std::string board = "chessboard";
  int cols = 0;  // 0: the board's default
  int rows = 0;
  double square = 0.0;
  double marker = 0.0;
  std::string dictionary = "DICT_5X5_100";
  std::string family = "tag36h11";
  double tag_size = 0.0;
  double tag_spacing = -1.0;  // < 0: the default
  int first_id = 0;
  std::string setup = "eye_in_hand";
  std::string pose_format = "matrix4x4_rowmajor";
  std::string camera_file;  // "": none
  bool force = false;
};

// The command line as typed (program name without its folder), for the
// manifest's header.
std::string CommandLine(int argc, char** argv) {
  std::string cmd = "make_dataset";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool plain = !a.empty() && a.find_first_of(" \t'\"\\$`*?#;&|<>()") == std::string::npos;
    cmd += " " + (plain ? a : "'" + a + "'");
  }
  return cmd;
}

// The board of the options, with each type's defaults for what was not given.
rwhe::BoardSpec MakeBoard(const Options& o) {
  rwhe::BoardSpec b;
  rwhe::ParseBoardType(o.board, &b.type);  // one of BoardSpec::Types(): CLI::IsMember
  if (b.type == rwhe::BoardType::kChessboard) {
    b.cols = o.cols ? o.cols : 9;
    b.rows = o.rows ? o.rows : 6;
    b.square_size = o.square > 0 ? o.square : 0.03;
  } else if (b.type == rwhe::BoardType::kCharuco) {
    b.cols = o.cols ? o.cols : 7;
    b.rows = o.rows ? o.rows : 5;
    b.square_size = o.square > 0 ? o.square : 0.04;
    b.marker_size = o.marker > 0 ? o.marker : 0.75 * b.square_size;
    b.dictionary = o.dictionary;
  } else {
    b.cols = o.cols ? o.cols : 4;
    b.rows = o.rows ? o.rows : 3;
    b.family = o.family;
    b.tag_size = o.tag_size > 0 ? o.tag_size : 0.05;
    b.first_id = o.first_id;
    b.tag_spacing = o.tag_spacing;
    if (b.tag_spacing < 0) {
      // Kalibr's usual 0.3 of the tag size, or a tenth of the tag size more
      // than the family's outer bits where that is too tight (tagStandard41h12).
      b.tag_spacing = 0.3 * b.tag_size;
      for (const rwhe::CodeSet& set : rwhe::AprilTagFamilies()) {
        if (set.name != b.family) continue;
        const double min_spacing = rwhe::MinTagSpacing(b.family, b.tag_size);
        if (b.tag_spacing < min_spacing) b.tag_spacing = min_spacing + 0.1 * b.tag_size;
      }
    }
  }
  return b;
}

int Run(int argc, char** argv) {
  Options o;
  rwhe::GeneratorOptions g;
  CLI::App app{
      "Renders a calibration board (chessboard, ChArUco, AprilTag grid) seen from sampled "
      "robot poses with a known answer, eye-in-hand or eye-to-hand, and writes dataset.yaml, "
      "RobotPosesVec.txt and the images into --out. The same options give the same bytes."};
  app.add_option("--out", o.out, "output folder (new or empty; --force replaces a dataset)")
      ->required();
  app.add_option("--name", o.name, "dataset name (default: the folder's name)");
  app.add_option("--views", g.views, "number of views")->capture_default_str();
  app.add_option("--seed", g.seed, "random seed: poses, occluders and noise")
      ->capture_default_str();
  app.add_option("--setup", o.setup,
                 "eye_in_hand (camera on the tool) or eye_to_hand (camera fixed, board on the "
                 "tool)")
      ->check(CLI::IsMember({"eye_in_hand", "eye_to_hand"}))
      ->capture_default_str();
  // Camera.
  app.add_option("--width", o.width, "image width, px")->capture_default_str();
  app.add_option("--height", o.height, "image height, px")->capture_default_str();
  app.add_option("--fx", o.fx, "focal length along x, px")->capture_default_str();
  app.add_option("--fy", o.fy, "focal length along y, px (default: fx)");
  app.add_option("--cx", o.cx, "principal point x, px (default: width / 2)");
  app.add_option("--cy", o.cy, "principal point y, px (default: height / 2)");
  app.add_option("--dist", o.dist, "distortion k1,k2,p1,p2[,k3] (OpenCV model)")
      ->delimiter(',')
      ->expected(4, 5)
      ->capture_default_str();
  // Board (the manifest's board fields, datasets/README.md).
  app.add_option("--board", o.board, "board type: chessboard, charuco or apriltag")
      ->check(CLI::IsMember(rwhe::BoardSpec::Types()))
      ->capture_default_str();
  app.add_option("--cols", o.cols,
                 "along x: inner corners (chessboard, default 9), squares (charuco, 7), tags "
                 "(apriltag, 4)");
  app.add_option("--rows", o.rows,
                 "along y: inner corners (chessboard, 6), squares (charuco, odd, 5), tags "
                 "(apriltag, 3)");
  app.add_option("--square", o.square, "square side, m (chessboard 0.03, charuco 0.04)");
  app.add_option("--marker", o.marker, "charuco: marker side, m (default 0.75 of --square)");
  app.add_option("--dictionary", o.dictionary, "charuco: ArUco dictionary (OpenCV's name)")
      ->capture_default_str();
  app.add_option("--family", o.family, "apriltag: tag36h11, tag25h9, tag16h5 or tagStandard41h12")
      ->capture_default_str();
  app.add_option("--tag-size", o.tag_size,
                 "apriltag: side of the detected square, m (default 0.05; datasets/README.md)");
  app.add_option("--tag-spacing", o.tag_spacing,
                 "apriltag: gap between neighbouring tags' squares, m (default 0.3 of --tag-size)");
  app.add_option("--first-id", o.first_id, "apriltag: id of the top-left tag")
      ->capture_default_str();
  // Rendering.
  app.add_option("--noise", g.render.noise_sigma, "Gaussian sensor noise sigma, grey levels")
      ->capture_default_str();
  app.add_option("--blur", g.render.blur_sigma, "Gaussian blur sigma, px (0: none)")
      ->capture_default_str();
  app.add_option("--supersample", g.render.supersample, "n x n rays per edge pixel (anti-aliasing)")
      ->capture_default_str();
  app.add_option("--occlusion", g.occlusion,
                 "fraction of the views with a grey card over part of the board (charuco and "
                 "apriltag only)")
      ->capture_default_str();
  // Poses.
  app.add_option("--min-distance", g.min_distance, "camera to board centre, min, m")
      ->capture_default_str();
  app.add_option("--max-distance", g.max_distance, "camera to board centre, max, m")
      ->capture_default_str();
  app.add_option("--max-tilt", g.max_tilt_deg, "optical axis to board normal, max, degrees")
      ->capture_default_str();
  app.add_option("--max-roll", g.max_roll_deg, "spin about the optical axis, max (+-), degrees")
      ->capture_default_str();
  app.add_option("--edge-margin", g.edge_margin,
                 "every corner at least this far inside the image, px")
      ->capture_default_str();
  app.add_flag("--check,!--no-check", g.check,
               "detect each view and skip those not read as they should (default: on)");
  // Files.
  std::string format_names;
  for (rwhe::PoseFormat f : rwhe::PoseFormats()) {
    format_names += (format_names.empty() ? "" : ", ") + std::string(rwhe::PoseFormatName(f));
  }
  app.add_option("--pose-format", o.pose_format,
                 "layout of the robot pose file (datasets/README.md): " + format_names)
      ->capture_default_str();
  app.add_option("--camera-file", o.camera_file,
                 "also write the true camera to this file beside the manifest (OpenCV "
                 "FileStorage, .yaml or .xml) and name it in the manifest's camera: block "
                 "(known intrinsics)");
  app.add_flag("--force", o.force, "replace a dataset already in --out");
  if (const int code = rwhe_tools::Parse(app, argc, argv, "make_dataset"); code >= 0) return code;

  if (o.dist.size() != 4 && o.dist.size() != 5) {
    std::cerr << "make_dataset: --dist takes 4 or 5 comma-separated numbers: k1,k2,p1,p2[,k3]\n";
    return 2;
  }
  if (!(o.fx > 0) || o.fy < 0) {
    std::cerr << "make_dataset: --fx (and --fy) must be positive\n";
    return 2;
  }
  rwhe::DatasetFileOptions files;
  if (!rwhe::ParsePoseFormat(o.pose_format, &files.pose_format)) {
    std::cerr << "make_dataset: --pose-format " << o.pose_format << " is not one of "
              << format_names << "\n";
    return 2;
  }
  if (!o.camera_file.empty()) {
    if (const std::string why = rwhe::CheckCameraFileName(o.camera_file); !why.empty()) {
      std::cerr << "make_dataset: --camera-file: " << why << "\n";
      return 2;
    }
    files.camera_file = o.camera_file;
  }
  std::vector<double> dist(5, 0.0);  // k3 = 0 when 4 are given
  for (size_t i = 0; i < o.dist.size(); ++i) dist[i] = o.dist[i];
  g.camera =
      rwhe::Camera::Make(o.width, o.height, o.fx, o.fy > 0 ? o.fy : o.fx,
                         o.cx >= 0 ? o.cx : 0.5 * o.width, o.cy >= 0 ? o.cy : 0.5 * o.height, dist);
  g.board = MakeBoard(o);
  g.setup = o.setup == "eye_to_hand" ? rwhe::Setup::kEyeToHand : rwhe::Setup::kEyeInHand;
  g.SetDefaultTruth();
  if (const std::string why = g.Check(); !why.empty()) {
    std::cerr << "make_dataset: " << why << "\n";
    return 2;
  }

  // Output folder: new or empty, or --force to replace the generator's files.
  const fs::path out(o.out);
  if (fs::exists(out)) {
    if (!fs::is_directory(out)) {
      std::cerr << "make_dataset: --out " << o.out << " exists and is not a folder\n";
      return 2;
    }
    std::vector<fs::path> ours, others;
    for (const auto& e : fs::directory_iterator(out)) {
      const std::string f = e.path().filename().string();
      (rwhe::IsGeneratedFile(f) || f == o.camera_file ? ours : others).push_back(e.path());
    }
    if (!others.empty()) {
      std::cerr << "make_dataset: --out " << o.out << " holds other files (e.g. "
                << others.front().filename().string() << "); choose an empty folder\n";
      return 2;
    }
    if (!ours.empty() && !o.force) {
      std::cerr << "make_dataset: --out " << o.out
                << " already holds a dataset; pass --force to replace it\n";
      return 2;
    }
  }

  const rwhe::GeneratedDataset d = rwhe::GenerateDataset(g, &std::cout);
  if (!d.ok()) {
    std::cerr << "make_dataset: " << d.error << "\n";
    return 1;
  }
  if (fs::exists(out)) {
    for (const auto& e : fs::directory_iterator(out)) fs::remove(e.path());  // ours only (above)
  }
  std::string name = o.name.empty() ? out.filename().string() : o.name;
  if (name.empty()) name = out.parent_path().filename().string();
  rwhe::WriteGeneratedDataset(out.string(), name, g, d, CommandLine(argc, argv), files);
  std::cout << "wrote " << d.views.size() << " views to " << (out / "dataset.yaml").string()
            << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return rwhe_tools::Main("make_dataset", Run, argc, argv); }
