#include "test_util.h"

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <sys/wait.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <regex>
#include <sstream>

#include "rwhe/apriltag_family.h"
#include "rwhe/noise.h"
#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/solver.h"
#include "rwhe/study.h"

namespace fs = std::filesystem;

namespace rwhe_test {

const rwhe::Problem& UncheckedProblem(const std::string& manifest) {
  static std::map<std::string, rwhe::Problem> cache;
  auto it = cache.find(manifest);
  if (it != cache.end()) return it->second;
  rwhe::PrepareOptions o;
  o.check_consistency = false;
  o.intrinsics_sensitivity = false;
  return cache.emplace(manifest, rwhe::PrepareProblem(rwhe::LoadDataset(manifest), o).problem)
      .first->second;
}

std::string SharedDataset(const std::string& name) {
  const char* env = std::getenv("RWHE_SHARED_DIR");
  const fs::path shared = env ? fs::path(env) : fs::path(RWHE_SOURCE_DIR) / ".." / "shared";
  const fs::path manifest = shared / "datasets" / name / "dataset.yaml";
  return fs::exists(manifest) ? manifest.string() : std::string();
}

bool RequireShared(const std::string& name) {
  if (!SharedDataset(name).empty()) return true;
  const char* require = std::getenv("RWHE_REQUIRE_SHARED");
  if (require && std::string(require) == "1") {
    FAIL("../shared/datasets/" + name +
         " is missing but RWHE_REQUIRE_SHARED=1: CI must run beside ../shared");
  }
  WARN("SKIPPED: ../shared/datasets/" + name +
       " not found (set RWHE_SHARED_DIR to the folder that holds datasets/)");
  return false;
}

namespace {

// The folders TempDir made, removed at exit.
class TempDirs {
 public:
  ~TempDirs() {
    const char* keep = std::getenv("RWHE_KEEP_TEST_DIRS");
    if (keep && std::string(keep) == "1") return;
    std::error_code ec;
    for (const fs::path& dir : dirs_) fs::remove_all(dir, ec);
  }
  void Add(const fs::path& dir) { dirs_.push_back(dir); }

 private:
  std::vector<fs::path> dirs_;
};

TempDirs& MadeDirs() {
  static TempDirs dirs;
  return dirs;
}

}  // namespace

std::string TempDir(const std::string& tag) {
  std::random_device rd;
  const fs::path dir =
      fs::temp_directory_path() / ("rwhe_test_" + tag + "_" + std::to_string(rd()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  MadeDirs().Add(dir);
  return dir.string();
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

int CountLines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

ToolRun RunTool(const std::string& binary, const std::string& args) {
  const fs::path dir = TempDir("tool");
  const std::string cmd =
      binary + " " + args + " > " + (dir / "out").string() + " 2> " + (dir / "err").string();
  ToolRun r;
  const int status = std::system(cmd.c_str());
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile((dir / "out").string());
  r.err = ReadFile((dir / "err").string());
  fs::remove_all(dir);
  return r;
}

rwhe::BoardSpec TestBoard(const std::string& type) {
  rwhe::BoardSpec b;
  if (!rwhe::ParseBoardType(type, &b.type)) throw std::invalid_argument("board type " + type);
  switch (b.type) {
    case rwhe::BoardType::kChessboard:
      b.cols = 9, b.rows = 6, b.square_size = 0.03;
      break;
    case rwhe::BoardType::kCharuco:
      b.cols = 7, b.rows = 5, b.square_size = 0.04, b.marker_size = 0.03;
      b.dictionary = "DICT_5X5_100";
      break;
    case rwhe::BoardType::kAprilTag:
      b.cols = 4, b.rows = 3, b.tag_size = 0.05, b.tag_spacing = 0.015, b.family = "tag36h11";
      break;
  }
  return b;
}

double RotationError(const rwhe::Rigid& estimate, const rwhe::Rigid& truth) {
  return rwhe::GeodesicAngle(estimate.linear(), truth.linear());
}

double TranslationError(const rwhe::Rigid& estimate, const rwhe::Rigid& truth) {
  return (estimate.translation() - truth.translation()).norm();
}

bool RigidNearMatcher::match(const rwhe::Rigid& estimate) const {
  rot_ = RotationError(estimate, truth_);
  trans_ = TranslationError(estimate, truth_);
  return rot_ < rot_rad_ && trans_ < trans_m_;
}

std::string RigidNearMatcher::describe() const {
  std::ostringstream s;
  s << std::setprecision(3) << "is within " << rot_rad_ << " rad and " << trans_m_
    << " m of the truth (off by " << rot_ << " rad and " << trans_ << " m)";
  return s.str();
}

rwhe::SolverSummary RunSolver(const std::string& name, const rwhe::Problem& problem,
                              rwhe::Estimate* estimate, const rwhe::SolverOptions& options) {
  rwhe::SolverSummary summary;
  rwhe::SolverRegistry().Create(name)->Solve(options, problem, estimate, &summary);
  return summary;
}

std::vector<std::string> ProjectSolvers() {
  std::vector<std::string> names;
  for (const std::string& n : rwhe::SolverRegistry().Names()) {
    if (n.rfind("test.", 0) != 0) names.push_back(n);
  }
  return names;
}

std::string PoseLine(const rwhe::Rigid& a_from_b) {
  std::ostringstream s;
  s << std::setprecision(17);
  const rwhe::Mat4 m = a_from_b.matrix();
  for (int k = 0; k < 16; ++k) s << (k ? " " : "") << m(k / 4, k % 4);
  return s.str() + "\n";
}

std::string MatrixYaml(const rwhe::Rigid& t) {
  std::ostringstream s;
  s << std::setprecision(17) << "[";
  const rwhe::Mat4 m = t.matrix();
  for (int r = 0; r < 4; ++r) {
    s << (r ? ", [" : "[");
    for (int c = 0; c < 4; ++c) s << (c ? ", " : "") << m(r, c);
    s << "]";
  }
  return s.str() + "]";
}

std::string WriteEyeToHandPoseOnlyDataset(const std::string& dir, const rwhe::Problem& problem,
                                          const rwhe::Rigid& base_from_cam,
                                          const rwhe::Rigid& tool_from_target) {
  rwhe::Problem robot_frames = problem;
  for (rwhe::View& v : robot_frames.views) v.base_from_tool = v.base_from_tool.inverse();
  const std::string manifest =
      WritePoseOnlyDataset(dir, robot_frames,
                           "ground_truth:\n  base_from_cam: " + MatrixYaml(base_from_cam) +
                               "\n  tool_from_target: " + MatrixYaml(tool_from_target) + "\n");
  // The writer says eye_in_hand; this scene is the other setup.
  std::string text = ReadFile(manifest);
  text.replace(text.find("setup: eye_in_hand"), 18, "setup: eye_to_hand");
  std::ofstream(manifest) << text;
  return manifest;
}

std::string WritePlaceholderImageDataset(const std::string& dir, const std::string& extra) {
  std::string poses;
  for (int i = 1; i <= 3; ++i) {
    std::ofstream(fs::path(dir) / ("im" + std::to_string(i) + ".png")) << "x";
    poses += PoseLine(rwhe::Rigid::Identity());
  }
  std::ofstream(fs::path(dir) / "poses.txt") << poses;
  std::ofstream(fs::path(dir) / "dataset.yaml")
      << "images: \"im*.png\"\nimage_size: [640, 480]\n"
         "robot_poses: {file: poses.txt, frame: base_from_tool, units: m}\n"
         "board: {type: chessboard, inner_corners: [9, 6], square_size: 0.03}\n"
      << extra;
  return (fs::path(dir) / "dataset.yaml").string();
}

std::string WritePoseOnlyDataset(const std::string& dir, const rwhe::Problem& problem,
                                 const std::string& extra) {
  std::string robot, cam;
  for (const rwhe::View& v : problem.views) {
    robot += PoseLine(v.base_from_tool);
    cam += PoseLine(v.cam_from_target);
  }
  std::ofstream(fs::path(dir) / "robot.txt") << robot;
  std::ofstream(fs::path(dir) / "cam.txt") << cam;
  const fs::path manifest = fs::path(dir) / "dataset.yaml";
  std::ofstream(manifest) << "name: poses\nsetup: eye_in_hand\n"
                             "robot_poses: {file: robot.txt, format: matrix4x4_rowmajor, frame: "
                             "base_from_tool, units: m}\n"
                             "camera_poses: {file: cam.txt, format: matrix4x4_rowmajor, frame: "
                             "cam_from_target, units: m}\n"
                          << extra;
  return manifest.string();
}

std::string Num17(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string YamlList(const std::vector<double>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + Num17(v[i]);
  return s + "]";
}

}  // namespace rwhe_test

// ---- Helpers of the test files named after their sources (issue 26 item
// 6; test_util.h says which files share each).
namespace rwhe_test {

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

rwhe::Camera DistortedCamera() {
  return rwhe::Camera::Make(1280, 960, 1000.0, 1003.0, 645.0, 476.0,
                            {-0.21, 0.09, 0.0012, -0.0007, -0.01});
}

std::vector<rwhe::BoardView> DistortedViews(int n, uint64_t seed, const rwhe::Camera& camera,
                                            double noise_px) {
  rwhe::SceneSpec spec;
  spec.num_views = n;
  spec.seed = seed;
  spec.camera = camera.Pinhole();
  const rwhe::Problem p = rwhe::MakeSyntheticProblem(spec);
  std::mt19937_64 rng(seed + 1000);
  std::normal_distribution<double> gauss(0.0, noise_px);
  std::vector<rwhe::BoardView> views;
  for (size_t i = 0; i < p.views.size(); ++i) {
    rwhe::BoardView bv;
    bv.index = i;
    for (size_t k = 0; k < p.views[i].target_points.size(); ++k) {
      rwhe::Vec2 px;
      REQUIRE(camera.Project(p.views[i].cam_from_target * p.views[i].target_points[k], &px));
      bv.ids.push_back(p.views[i].corner_ids[k]);
      bv.target_points.push_back(p.views[i].target_points[k]);
      bv.raw_pixels.push_back(px + rwhe::Vec2(gauss(rng), gauss(rng)));
    }
    views.push_back(bv);
  }
  REQUIRE(static_cast<int>(views.size()) == n);
  return views;
}

CvFit OpenCvFit(const std::vector<rwhe::BoardView>& views, int width, int height, int flags,
                const rwhe::Camera* guess) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (const rwhe::BoardView& v : views) {
    object.emplace_back();
    image.emplace_back();
    for (const rwhe::Vec3& p : v.target_points) object.back().emplace_back(p.x(), p.y(), p.z());
    for (const rwhe::Vec2& q : v.raw_pixels) image.back().emplace_back(q.x(), q.y());
  }
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F), dist;
  if (guess) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) K.at<double>(r, c) = guess->K(r, c);
    dist = cv::Mat(guess->dist, true);
  }
  std::vector<cv::Mat> rvecs, tvecs;
  CvFit fit;
  fit.rms = cv::calibrateCamera(object, image, cv::Size(width, height), K, dist, rvecs, tvecs,
                                flags | cv::CALIB_USE_LU);
  // With CALIB_RATIONAL_MODEL OpenCV returns 14 terms, the last 6 zero.
  std::vector<double> d(dist.begin<double>(), dist.end<double>());
  if (d.size() == 14) {
    for (size_t k = 8; k < 14; ++k) CHECK(d[k] == 0.0);
    d.resize(8);
  }
  fit.camera = rwhe::Camera::Make(width, height, K.at<double>(0, 0), K.at<double>(1, 1),
                                  K.at<double>(0, 2), K.at<double>(1, 2), d);
  return fit;
}

CameraDifference CompareCameras(const rwhe::Camera& a, const rwhe::Camera& b) {
  CameraDifference d;
  const double av[4] = {a.fx(), a.fy(), a.cx(), a.cy()};
  const double bv[4] = {b.fx(), b.fy(), b.cx(), b.cy()};
  for (int k = 0; k < 4; ++k) d.k_rel = std::max(d.k_rel, std::abs(av[k] / bv[k] - 1));
  REQUIRE(a.dist.size() == b.dist.size());
  for (size_t k = 0; k < a.dist.size(); ++k) {
    d.dist_abs = std::max(d.dist_abs, std::abs(a.dist[k] - b.dist[k]));
  }
  return d;
}

rwhe::Problem SeededScene(int views, uint64_t seed) {
  rwhe::SceneSpec spec;
  spec.num_views = views;
  spec.seed = seed;
  return rwhe::MakeSyntheticProblem(spec);
}

rwhe::Problem NoisyPnpScene(const rwhe::Problem& clean, double sigma_px, uint64_t trial) {
  rwhe::StudyOptions o;
  rwhe::NoiseRng rng(99, 0, trial);
  return rwhe::NoisyProblem(clean, sigma_px, o, &rng);
}

rwhe::Estimate SolveOk(const std::string& method, const rwhe::Problem& p) {
  const rwhe::MethodResult r = rwhe::RunMethod(method, p, std::nullopt);
  INFO(method << ": " << r.message);
  REQUIRE(r.status == rwhe::MethodStatus::kOk);
  return *r.estimate;
}

fs::path CopyShipped(const std::string& tag, const std::function<std::string(std::string)>& edit) {
  const fs::path shipped = fs::path(RWHE_SOURCE_DIR) / "datasets/sim_chessboard";
  const fs::path dir = TempDir(tag);
  for (const auto& e : fs::directory_iterator(shipped)) {
    fs::copy_file(e.path(), dir / e.path().filename());
  }
  if (edit) {
    const std::string manifest = (dir / "dataset.yaml").string();
    const std::string text = edit(ReadFile(manifest));
    std::ofstream(manifest, std::ios::trunc) << text;
  }
  return dir;
}

const rwhe::DetectionResult& ShippedDetections() {
  static const rwhe::DetectionResult det =
      rwhe::DetectBoards(rwhe::LoadDataset(Shipped("sim_chessboard")), rwhe::DetectOptions());
  return det;
}

std::string Shipped(const std::string& name) {
  return std::string(RWHE_SOURCE_DIR) + "/datasets/" + name + "/dataset.yaml";
}

std::string CopyWith(const std::string& name, const std::string& tag, const std::string& from,
                     const std::string& to) {
  const fs::path dir = TempDir(tag);
  fs::copy(fs::path(Shipped(name)).parent_path(), dir,
           fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  const std::string manifest = (dir / "dataset.yaml").string();
  std::string text = ReadFile(manifest);
  const size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  text.replace(at, from.size(), to);
  std::ofstream(manifest, std::ios::trunc) << text;
  return manifest;
}

std::string PrepareError(const rwhe::Dataset& d) {
  try {
    rwhe::PrepareProblem(d, rwhe::PrepareOptions());
  } catch (const rwhe::InputError& e) {
    return e.what();
  }
  return "";
}

std::string CopyDataset(const std::string& name, const std::string& dir,
                        const std::map<std::string, std::string>& edits,
                        const std::vector<rwhe::Rigid>* poses) {
  const fs::path src = fs::path(Shipped(name)).parent_path();
  std::istringstream in(ReadFile(Shipped(name)));
  std::ostringstream out;
  std::string line;
  while (std::getline(in, line)) {
    for (const auto& [key, value] : edits) {
      if (line.rfind(key + ":", 0) == 0) line = key + ": " + value;
    }
    if (line.rfind("images:", 0) == 0) {
      // Prefix every listed image with the source folder.
      line = std::regex_replace(line, std::regex("(im_[0-9]+\\.png)"), src.string() + "/$1");
    }
    out << line << "\n";
  }
  const fs::path manifest = fs::path(dir) / "dataset.yaml";
  std::ofstream(manifest) << out.str();
  if (poses) {
    std::ofstream f(fs::path(dir) / "RobotPosesVec.txt");
    for (const rwhe::Rigid& a : *poses) f << PoseLine(a) << "\n";
  } else {
    fs::copy_file(src / "RobotPosesVec.txt", fs::path(dir) / "RobotPosesVec.txt");
  }
  return manifest.string();
}

std::vector<std::string> FewViewsDropped(rwhe::Problem p) {
  const rwhe::ConsistencyOptions options;
  std::vector<rwhe::DroppedView> dropped;
  std::vector<rwhe::CorrectedView> corrected;
  rwhe::EnforceConsistency(&p, options, nullptr, "", &dropped, &corrected);
  rwhe::DropLoopOutliers(&p, options, &dropped);
  std::vector<std::string> names;
  for (const rwhe::DroppedView& d : dropped) names.push_back(d.image);
  return names;
}

void CheckShiftedViewDropped(const rwhe::Problem& clean, const std::vector<size_t>& views) {
  for (size_t v : views) {
    for (int axis = 0; axis < 3; ++axis) {
      rwhe::Problem p = clean;
      p.views[v].base_from_tool.translation()[axis] += 0.02;
      INFO("view " << p.views[v].name << " shifted along base "
                   << "xyz"[axis]);
      CHECK(FewViewsDropped(p) == std::vector<std::string>{p.views[v].name});
    }
  }
}

}  // namespace rwhe_test

// ---------------------------------------------------------------------------
// Shared by the test files named after the plugins' sources (test_util.h).
namespace rwhe_test {

using namespace rwhe;

namespace {

// Target-frame plane -> image homography of a pinhole camera at cam_from_target.
cv::Matx33d PlaneHomography(const Mat3& K, const Rigid& cam_from_target) {
  const Mat3 R = cam_from_target.linear();
  const Vec3 t = cam_from_target.translation();
  Mat3 H;
  H.col(0) = R.col(0);
  H.col(1) = R.col(1);
  H.col(2) = t;
  H = K * H;
  cv::Matx33d out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = H(r, c);
  return out;
}

using Family = rwhe::AprilTagFamilyEntry;
const Family& FamilyNamed(const std::string& name) {
  if (const Family* f = rwhe::FindAprilTagFamily(name)) return *f;
  throw std::logic_error("no family " + name);
}

}  // namespace

Vec2 Apply(const cv::Matx33d& H, const Vec3& p) {
  const cv::Vec3d q = H * cv::Vec3d(p.x(), p.y(), 1.0);
  return Vec2(q[0] / q[2], q[1] / q[2]);
}

cv::Mat RenderView(const FlatBoard& flat, const cv::Matx33d& image_from_target,
                   const RenderSpec& spec) {
  const double s = spec.supersample;
  // Final pixel x is the mean of samples s x + 0 .. s - 1: centre s x + (s - 1) / 2.
  const cv::Matx33d big_from_image(s, 0, (s - 1) / 2, 0, s, (s - 1) / 2, 0, 0, 1);
  const cv::Matx33d big_from_flat =
      big_from_image * image_from_target * flat.flat_from_target.inv();
  cv::Mat big;
  cv::warpPerspective(flat.image, big, big_from_flat,
                      cv::Size(spec.width * spec.supersample, spec.height * spec.supersample),
                      cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(110));
  cv::Mat out;
  cv::resize(big, out, cv::Size(spec.width, spec.height), 0, 0, cv::INTER_AREA);
  cv::Mat f;
  out.convertTo(f, CV_32F);
  // Paper is not pure white nor ink pure black.
  f = 30.0 + f * (200.0 / 255.0);
  if (spec.blur_sigma > 0) cv::GaussianBlur(f, f, cv::Size(0, 0), spec.blur_sigma);
  if (spec.noise_sigma > 0) {
    cv::Mat noise(f.size(), CV_32F);
    cv::RNG rng(spec.seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, spec.noise_sigma);
    f += noise;
  }
  f.convertTo(out, CV_8U);
  return out;
}

FamilyInfo Info(const std::string& name) {
  const Family& fam = FamilyNamed(name);
  apriltag_family_t* tf = fam.create();
  const FamilyInfo info{tf->width_at_border, tf->total_width, static_cast<int>(tf->ncodes)};
  fam.destroy(tf);
  return info;
}

FlatBoard AprilTagFlat(const BoardSpec& b, int bits_px) {
  const Family& fam = FamilyNamed(b.family);
  apriltag_family_t* tf = fam.create();
  const int border = tf->width_at_border, total = tf->total_width;
  const double px_per_m = bits_px * border / b.tag_size;
  const int margin = (total - border) / 2 * bits_px + 2 * bits_px;
  const int pitch_px = static_cast<int>(std::lround((b.tag_size + b.tag_spacing) * px_per_m));
  const int side_px = border * bits_px;
  FlatBoard flat;
  flat.image = cv::Mat(2 * margin + (b.rows - 1) * pitch_px + side_px,
                       2 * margin + (b.cols - 1) * pitch_px + side_px, CV_8UC1, cv::Scalar(255));
  for (int t = 0; t < b.cols * b.rows; ++t) {
    image_u8_t* tag = apriltag_to_image(tf, b.first_id + t);
    const cv::Mat bits(tag->height, tag->width, CV_8UC1, tag->buf, tag->stride);
    cv::Mat big;
    cv::resize(bits, big, cv::Size(), bits_px, bits_px, cv::INTER_NEAREST);
    const int offset = (total - border) / 2 * bits_px;
    const int x = margin + (t % b.cols) * pitch_px - offset;
    const int y = margin + (t / b.cols) * pitch_px - offset;
    big.copyTo(flat.image(cv::Rect(x, y, big.cols, big.rows)));
    image_u8_destroy(tag);
  }
  fam.destroy(tf);
  // Target x (m) -> flat edge coordinate margin + x * px_per_m -> centre coordinate - 0.5.
  flat.flat_from_target =
      cv::Matx33d(px_per_m, 0, margin - 0.5, 0, px_per_m, margin - 0.5, 0, 0, 1);
  return flat;
}

BoardSpec TagBoard(const std::string& family, int cols, int rows, int first_id) {
  const FamilyInfo info = Info(family);
  BoardSpec b;
  b.type = BoardType::kAprilTag;
  b.family = family;
  b.cols = cols;
  b.rows = rows;
  const double bit = 0.01;  // m
  b.tag_size = info.width_at_border * bit;
  b.tag_spacing = (info.total_width - info.width_at_border + 1) * bit;
  b.first_id = first_id;
  return b;
}

BoardSpec CharucoSpec(int cols, int rows) {
  BoardSpec b;
  b.type = BoardType::kCharuco;
  b.cols = cols;
  b.rows = rows;
  b.square_size = 0.04;
  b.marker_size = 0.03;
  b.dictionary = "DICT_5X5_100";
  return b;
}

FlatBoard CharucoFlat(const BoardSpec& b, int square_px) {
  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_5X5_100);
  const auto board = cv::aruco::CharucoBoard::create(
      b.cols, b.rows, static_cast<float>(b.square_size), static_cast<float>(b.marker_size), dict);
  const int margin = square_px;
  FlatBoard flat;
  board->draw(cv::Size(b.cols * square_px + 2 * margin, b.rows * square_px + 2 * margin),
              flat.image, margin, 1);
  const double px_per_m = square_px / b.square_size;
  flat.flat_from_target =
      cv::Matx33d(px_per_m, 0, margin - 0.5, 0, px_per_m, margin - 0.5, 0, 0, 1);
  return flat;
}

Scene ViewOf(const Vec3& board_centre, double distance, double tilt_deg, const Vec2& shift) {
  Scene s;
  s.K << 1100, 0, 640, 0, 1100, 480, 0, 0, 1;
  const Mat3 R = RotationFromAxisAngle(Vec3(0.8, 0.5, 0.1).normalized() * Rad(tilt_deg));
  // Centre of the board on the optical axis (plus a shift in metres).
  const Vec3 t = Vec3(shift.x(), shift.y(), distance) - R * board_centre;
  s.cam_from_target = MakeRigid(R, t);
  s.H = PlaneHomography(s.K, s.cam_from_target);
  return s;
}

CornerErrors Errors(const Detection& d, const cv::Matx33d& H) {
  CornerErrors e;
  for (size_t i = 0; i < d.ids.size(); ++i) {
    const Vec2 v = d.pixels[i] - Apply(H, d.target_points[i]);
    const double err = v.norm();
    e.bias += v;
    e.mean += err;
    e.max = std::max(e.max, err);
    ++e.n;
  }
  if (e.n) e.mean /= e.n, e.bias /= e.n;
  return e;
}

Detection Run(const std::string& detector, const cv::Mat& image, const BoardSpec& board,
              const DetectorOptions& options) {
  return DetectorRegistry().Create(detector)->Detect(image, board, options);
}

const std::string kDatasets = std::string(RWHE_SOURCE_DIR) + "/datasets/";

cv::Mat Read(const std::string& file) {
  cv::Mat img = cv::imread(file, cv::IMREAD_GRAYSCALE);
  REQUIRE(!img.empty());
  return img;
}

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

Rigid SolveToolFromCam(const std::string& name, const Problem& problem) {
  Estimate estimate;
  const SolverSummary summary = RunSolver(name, problem, &estimate);
  INFO(name << ": " << summary.message);
  REQUIRE(summary.success);
  return estimate.tool_from_cam;
}

const std::vector<std::string> kAllCeres = {
    "ceres.xc1",       "ceres.xc2",       "ceres.zc1",       "ceres.zc2", "ceres.xc1_block",
    "ceres.xc2_block", "ceres.zc1_block", "ceres.zc2_block", "ceres.rx",  "ceres.rp1",
    "ceres.rz",        "ceres.rp1k",      "ceres.rp1_ml"};

Estimate PerturbedStart(const SceneSpec& spec) {
  Estimate init;
  init.tool_from_cam =
      spec.tool_from_cam *
      MakeRigid(RotationFromAxisAngle(Rad(10) * Vec3(1, 1, 0).normalized()), Vec3(0.05, 0, 0));
  init.base_from_target =
      spec.base_from_target *
      MakeRigid(RotationFromAxisAngle(Rad(10) * Vec3(0, 1, 1).normalized()), Vec3(0, 0.05, 0));
  return init;
}

SolverOptions WithStart(const Estimate& start) {
  SolverOptions options;
  options.initial = start;
  return options;
}

SolverSummary Run(const std::string& name, const SolverOptions& options, const Problem& problem,
                  Estimate* estimate) {
  return RunSolver(name, problem, estimate, options);
}

CeresPoint::CeresPoint(const Rigid& x, const Rigid& z) {
  Write(x, q_x, t_x);
  Write(z, q_z, t_z);
}

void CeresPoint::Write(const Rigid& r, double* q, double* t) {
  const Eigen::Quaterniond quaternion(r.linear());
  std::copy(quaternion.coeffs().data(), quaternion.coeffs().data() + 4, q);
  for (int k = 0; k < 3; ++k) t[k] = r.translation()(k);
}

Problem WithPixelNoise(const Problem& exact, double sigma, std::mt19937_64* rng) {
  std::normal_distribution<double> gauss(0.0, sigma);
  Problem noisy = exact;
  for (View& v : noisy.views) {
    for (Vec2& p : v.pixels) p += Vec2(gauss(*rng), gauss(*rng));
  }
  return noisy;
}

}  // namespace rwhe_test
