// make_dataset: renders a planar chessboard seen by a camera on a robot's tool
// (eye-in-hand) from sampled poses with a known tool_from_cam (X) and
// base_from_target (Z), through a pinhole camera with OpenCV lens distortion,
// and writes a dataset in the dataset.yaml format (rwhe::WriteDataset) with
// the true camera under `camera_truth` for information.
//
//   make_dataset --out datasets/sim_chessboard --views 12 --seed 1
//
// Poses: rwhe::MakeSyntheticProblem, keeping the views whose every corner is
// at least --edge-margin px inside the distorted image and whose outer squares
// are whole. With --check (default) each rendered view must also be found by
// cv::findChessboardCorners, in the board's corner order (or its reverse for a
// board that looks the same turned by 180 degrees: cols + rows even), within
// 0.5 px of the truth; views that fail are skipped (and reported). The output depends only
// on the options: the same command writes the same pixels and poses.
#include <CLI/CLI.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "render.h"
#include "rwhe/dataset.h"
#include "rwhe/synthetic.h"

namespace fs = std::filesystem;

namespace {

struct Options {
  std::string out;
  std::string name;
  int views = 12;
  uint64_t seed = 1;
  int width = 1024;
  int height = 768;
  double fx = 900.0;
  double fy = 0.0;  // 0: same as fx
  double cx = -1.0;  // < 0: width / 2
  double cy = -1.0;  // < 0: height / 2
  std::vector<double> dist = {-0.15, 0.05, 0.001, -0.0005, 0.0};
  int cols = 9;
  int rows = 6;
  double square = 0.03;
  double noise = 1.5;
  double blur = 0.8;
  int supersample = 16;
  double min_distance = 0.35;
  double max_distance = 0.6;
  double max_tilt_deg = 35.0;
  double max_roll_deg = 45.0;
  double edge_margin = 20.0;
  bool check = true;
  bool force = false;
};

// Reproducible per-view noise seeds (SplitMix64 of the run seed and the view).
uint64_t ViewSeed(uint64_t seed, int view) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ull * static_cast<uint64_t>(view + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::string Num(double v) {
  std::ostringstream s;
  s << std::setprecision(15) << v;
  return s.str();
}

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

// The generator's own files in `dir` (what --force may replace).
bool IsOurFile(const fs::path& p) {
  static const std::regex image(R"(im_\d+\.png)");
  const std::string f = p.filename().string();
  return f == "dataset.yaml" || f == "RobotPosesVec.txt" || std::regex_match(f, image);
}

std::string CheckOptions(const Options& o) {
  if (o.views < 1) return "--views must be at least 1";
  if (o.width < 64 || o.height < 64) return "--width and --height must be at least 64 px";
  if (!(o.fx > 0) || o.fy < 0) return "--fx (and --fy) must be positive";
  if (o.dist.size() != 4 && o.dist.size() != 5) {
    return "--dist takes 4 or 5 comma-separated numbers: k1,k2,p1,p2[,k3]";
  }
  if (o.cols < 2 || o.rows < 2) return "--cols and --rows (inner corners) must be at least 2";
  if (o.cols == o.rows) {
    return "--cols and --rows must differ: a square board has no unique corner order";
  }
  if (!(o.square > 0) || o.square > 10) {
    return "--square is the square side in metres (0 < s <= 10)";
  }
  if (o.noise < 0 || o.blur < 0) return "--noise and --blur must not be negative";
  if (o.supersample < 1 || o.supersample > 64) return "--supersample must be in 1..64";
  if (!(o.min_distance > 0) || o.max_distance < o.min_distance) {
    return "need 0 < --min-distance <= --max-distance (metres)";
  }
  if (o.max_tilt_deg < 0 || o.max_tilt_deg >= 80) return "--max-tilt must be in [0, 80) degrees";
  if (o.max_roll_deg < 0 || o.max_roll_deg > 180) return "--max-roll must be in [0, 180] degrees";
  if (o.edge_margin < 0) return "--edge-margin must not be negative";
  return "";
}

// Detects the board the way a user would and compares with the truth, in the
// board's own corner order. Returns the largest error in px, or -1 if the
// board was not found.
double DetectionError(const cv::Mat& gray, const rwhe::LensCamera& cam,
                      const rwhe::BoardSpec& board, const rwhe::Rigid& cam_from_target) {
  std::vector<cv::Point2f> found;
  if (!cv::findChessboardCorners(gray, cv::Size(board.cols, board.rows), found,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE) ||
      static_cast<int>(found.size()) != board.NumCorners()) {
    return -1.0;
  }
  std::vector<rwhe::Vec2> truth(board.NumCorners());
  for (int id = 0; id < board.NumCorners(); ++id) {
    cam.Project(cam_from_target * board.CornerPoint(id), &truth[id]);
  }
  double side = 1e9;
  for (int id = 0; id < board.NumCorners(); ++id) {
    if ((id + 1) % board.cols != 0) side = std::min(side, (truth[id + 1] - truth[id]).norm());
    if (id + board.cols < board.NumCorners()) {
      side = std::min(side, (truth[id + board.cols] - truth[id]).norm());
    }
  }
  const int half = std::max(2, static_cast<int>(0.4 * side));
  cv::cornerSubPix(gray, found, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-5));
  // A board with cols + rows even looks the same turned by 180 degrees, so a
  // detector may number it from the opposite corner: accept either order.
  const bool symmetric = (board.cols + board.rows) % 2 == 0;
  double worst = 0.0, worst_reversed = 0.0;
  const int n = board.NumCorners();
  for (int id = 0; id < n; ++id) {
    const rwhe::Vec2 f(found[id].x, found[id].y);
    worst = std::max(worst, (f - truth[id]).norm());
    worst_reversed = std::max(worst_reversed, (f - truth[n - 1 - id]).norm());
  }
  return symmetric ? std::min(worst, worst_reversed) : worst;
}

// Writes the smaller of two lossless encodings: noisy images compress better
// with Huffman coding alone, clean ones with the default deflate strategy.
bool WritePng(const std::string& path, const cv::Mat& gray) {
  std::vector<uchar> best;
  for (int strategy : {cv::IMWRITE_PNG_STRATEGY_DEFAULT, cv::IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY}) {
    std::vector<uchar> buf;
    if (!cv::imencode(".png", gray, buf,
                      {cv::IMWRITE_PNG_COMPRESSION, 9, cv::IMWRITE_PNG_STRATEGY, strategy})) {
      return false;
    }
    if (best.empty() || buf.size() < best.size()) best.swap(buf);
  }
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(best.data()), static_cast<std::streamsize>(best.size()));
  return static_cast<bool>(f);
}

void WriteMatrix(std::ostream& out, const rwhe::Mat3& m, const std::string& indent) {
  for (int r = 0; r < 3; ++r) {
    out << indent << "- [" << Num(m(r, 0)) << ", " << Num(m(r, 1)) << ", " << Num(m(r, 2))
        << "]\n";
  }
}

int Run(const Options& o, const std::string& command) {
  if (const std::string why = CheckOptions(o); !why.empty()) {
    std::cerr << "make_dataset: " << why << "\n";
    return 2;
  }
  std::array<double, 5> dist{};
  for (size_t i = 0; i < o.dist.size(); ++i) dist[i] = o.dist[i];
  const rwhe::LensCamera cam = rwhe::LensCamera::Make(
      o.width, o.height, o.fx, o.fy > 0 ? o.fy : o.fx, o.cx >= 0 ? o.cx : 0.5 * o.width,
      o.cy >= 0 ? o.cy : 0.5 * o.height, dist);
  if (const std::string why = cam.Check(); !why.empty()) {
    std::cerr << "make_dataset: camera: " << why << "\n";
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
      (IsOurFile(e.path()) ? ours : others).push_back(e.path());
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
    for (const fs::path& p : ours) fs::remove(p);
  }
  fs::create_directories(out);

  rwhe::BoardSpec board;
  board.type = "chessboard";
  board.cols = o.cols;
  board.rows = o.rows;
  board.square_size = o.square;

  rwhe::SceneSpec scene;
  scene.seed = o.seed;
  scene.board = board;
  scene.camera.K = cam.K;
  scene.camera.width = cam.width;
  scene.camera.height = cam.height;
  scene.min_distance = o.min_distance;
  scene.max_distance = o.max_distance;
  scene.max_tilt_deg = o.max_tilt_deg;
  scene.max_roll_deg = o.max_roll_deg;
  // Candidates in the sampler's order; the first views do not depend on how
  // many are asked for, so the result depends on the options only.
  scene.num_views = 200 * o.views;
  const rwhe::Problem candidates = rwhe::MakeSyntheticProblem(scene);

  rwhe::RenderOptions render;
  render.supersample = o.supersample;
  render.noise_sigma = o.noise;
  render.blur_sigma = o.blur;

  rwhe::DatasetWriteSpec spec;
  spec.name = o.name.empty() ? out.filename().string() : o.name;
  if (spec.name.empty()) spec.name = out.parent_path().filename().string();
  spec.source = "rendered by rwhe tools/make_dataset (seed " + std::to_string(o.seed) + ")";
  spec.kind = "synthetic (ray-cast chessboard, pinhole camera with lens distortion)";
  spec.image_width = o.width;
  spec.image_height = o.height;
  spec.board = board;
  spec.ground_truth = rwhe::GroundTruth{scene.tool_from_cam, scene.base_from_target};

  int skipped_visibility = 0, skipped_detection = 0;
  for (size_t c = 0; c < candidates.views.size(); ++c) {
    const rwhe::View& v = candidates.views[c];
    if (static_cast<int>(spec.image_names.size()) == o.views) break;
    if (!rwhe::BoardFullyVisible(cam, board, v.cam_from_target, o.edge_margin)) {
      ++skipped_visibility;
      continue;
    }
    const int index = static_cast<int>(spec.image_names.size());
    render.noise_seed = ViewSeed(o.seed, static_cast<int>(c));
    const cv::Mat gray = rwhe::RenderChessboard(cam, board, v.cam_from_target, render);
    const rwhe::Rigid target_from_cam = v.cam_from_target.inverse();
    const rwhe::Vec3 centre(0.5 * (board.cols - 1) * board.square_size,
                            0.5 * (board.rows - 1) * board.square_size, 0.0);
    const double distance = (target_from_cam.translation() - centre).norm();
    const double tilt = rwhe::Deg(std::acos(std::abs(target_from_cam.rotation()(2, 2))));
    std::string note;
    if (o.check) {
      const double err = DetectionError(gray, cam, board, v.cam_from_target);
      if (err < 0 || err > 0.5) {
        ++skipped_detection;
        std::cerr << "  skipped a view: "
                  << (err < 0 ? "cv::findChessboardCorners did not find the board"
                              : "corners detected " + Num(err) + " px from the truth")
                  << "\n";
        continue;
      }
      std::ostringstream s;
      s << std::fixed << std::setprecision(3) << ", detection max error " << err << " px";
      note = s.str();
    }
    char file[32];
    std::snprintf(file, sizeof(file), "im_%02d.png", index + 1);
    if (!WritePng((out / file).string(), gray)) {
      std::cerr << "make_dataset: cannot write " << (out / file).string() << "\n";
      return 1;
    }
    spec.image_names.push_back(file);
    spec.base_from_tool.push_back(v.base_from_tool);
    std::cout << file << ": distance " << std::fixed << std::setprecision(3) << distance
              << " m, tilt " << std::setprecision(1) << tilt << " deg" << note << "\n";
  }
  if (static_cast<int>(spec.image_names.size()) < o.views) {
    std::cerr << "make_dataset: found only " << spec.image_names.size() << " of " << o.views
              << " views that show the whole board (" << skipped_visibility
              << " poses left part of it outside the image, " << skipped_detection
              << " failed detection); widen --min-distance/--max-distance or lower "
                 "--edge-margin\n";
    return 1;
  }

  rwhe::WriteDataset(out.string(), spec);

  // Header (how to regenerate) and, for information, the true camera.
  const fs::path manifest = out / "dataset.yaml";
  std::stringstream body;
  {
    std::ifstream in(manifest);
    body << in.rdbuf();
  }
  std::ofstream yaml(manifest, std::ios::trunc);
  yaml << "# Generated by rwhe tools/make_dataset (build/bin/make_dataset); to regenerate,\n"
       << "# from the project root:\n"
       << "#   " << command << "\n";
  yaml << body.str();
  yaml << "camera_truth:   # the renderer's camera, for information (not read by calibration)\n"
       << "  K:\n";
  WriteMatrix(yaml, cam.K, "    ");
  yaml << "  dist: [" << Num(dist[0]) << ", " << Num(dist[1]) << ", " << Num(dist[2]) << ", "
       << Num(dist[3]) << ", " << Num(dist[4]) << "]   # k1, k2, p1, p2, k3 (OpenCV model)\n";
  yaml << "generator:   # rendering settings, for information\n"
       << "  seed: " << o.seed << "\n"
       << "  noise_sigma: " << Num(o.noise) << "   # grey levels, Gaussian\n"
       << "  blur_sigma: " << Num(o.blur) << "   # px, Gaussian, before noise\n"
       << "  supersample: " << o.supersample << "   # n x n rays per edge pixel\n"
       << "  grey_levels: {black: " << Num(render.black) << ", white: " << Num(render.white)
       << ", background: " << Num(render.background) << "}\n"
       << "  board_margin_squares: " << Num(render.margin_squares) << "\n";
  if (!yaml) {
    std::cerr << "make_dataset: cannot write " << manifest.string() << "\n";
    return 1;
  }
  std::cout << "wrote " << spec.image_names.size() << " views to " << manifest.string() << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "Renders a chessboard seen by a camera on a robot's tool (eye-in-hand) from sampled "
      "poses with a known tool_from_cam and base_from_target, and writes dataset.yaml, "
      "RobotPosesVec.txt and the images into --out."};
  app.add_option("--out", o.out, "output folder (new or empty; --force replaces a dataset)")
      ->required();
  app.add_option("--name", o.name, "dataset name (default: the folder's name)");
  app.add_option("--views", o.views, "number of views")->capture_default_str();
  app.add_option("--seed", o.seed, "random seed: poses and noise")->capture_default_str();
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
  app.add_option("--cols", o.cols, "board inner corners along x")->capture_default_str();
  app.add_option("--rows", o.rows, "board inner corners along y")->capture_default_str();
  app.add_option("--square", o.square, "square side, m")->capture_default_str();
  app.add_option("--noise", o.noise, "Gaussian sensor noise sigma, grey levels")
      ->capture_default_str();
  app.add_option("--blur", o.blur, "Gaussian blur sigma, px (0: none)")->capture_default_str();
  app.add_option("--supersample", o.supersample, "n x n rays per edge pixel (anti-aliasing)")
      ->capture_default_str();
  app.add_option("--min-distance", o.min_distance, "camera to board centre, min, m")
      ->capture_default_str();
  app.add_option("--max-distance", o.max_distance, "camera to board centre, max, m")
      ->capture_default_str();
  app.add_option("--max-tilt", o.max_tilt_deg, "optical axis to board normal, max, degrees")
      ->capture_default_str();
  app.add_option("--max-roll", o.max_roll_deg, "spin about the optical axis, max, degrees")
      ->capture_default_str();
  app.add_option("--edge-margin", o.edge_margin,
                 "every corner at least this far inside the image, px")
      ->capture_default_str();
  app.add_flag("--check,!--no-check", o.check,
               "detect each view with cv::findChessboardCorners; skip views that fail "
               "(default: on)");
  app.add_flag("--force", o.force, "replace a dataset already in --out");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help, or the error and a hint
    return code == 0 ? 0 : 2;
  }
  try {
    return Run(o, CommandLine(argc, argv));
  } catch (const std::exception& e) {
    std::cerr << "make_dataset: " << e.what() << "\n";
    return 1;
  }
}
