// bench_pipeline: the whole pipeline on one dataset's images, stock OpenCV
// against rwhe's calibrate, in one run.
//
//   bench_pipeline [--dataset ../shared/datasets/kuka_1/dataset.yaml] [--repeat 3]
//
// Stock: the pipeline as OpenCV's tutorials write it, single-threaded code
// (OpenCV's own internal threading at its default): per image cv::imread
// (grayscale), cv::findChessboardCorners (ADAPTIVE_THRESH | NORMALIZE_IMAGE)
// and cv::cornerSubPix (half-window 11 x 11, EPS + COUNT 30, 0.001; the
// half-window shrinks below half the image's smallest square should 11 be
// too large); then cv::calibrateCamera (default flags), cv::solvePnP per view
// (default, iterative), the 5 cv::calibrateHandEye methods and the 2
// cv::calibrateRobotWorldHandEye methods, with the robot poses in the frames
// rwhe gives OpenCV (plugins/solvers/opencv/opencv_solvers.cc).
//
// It is timed twice: in this process, stage by stage, and as a whole
// process (bench_pipeline --stock-only run as a child, start-up and dataset
// loading included), which is what the calibrate runs are compared with.
// calibrate (the binary next to this one) runs as a child in several
// configurations, each with --timings --json; its stage table comes from the
// JSON's timings_ms. Every child's wall time is the median of --repeat runs
// (the configurations interleaved, so that a burst of load elsewhere hits
// them alike), its peak RSS is wait4()'s ru_maxrss. Temporary files go to a
// fresh folder under the system's temporary directory, removed at the end.
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "rwhe/dataset.h"
#include "tool_main.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double>(to - from).count();
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// ---------------------------------------------------------------------------
// The stock OpenCV pipeline.

struct StockResult {
  std::vector<std::pair<std::string, double>> stages;   // (stage, s) in order
  std::vector<std::pair<std::string, double>> methods;  // (method, s)
  std::vector<std::string> results;                     // one line per method: X's translation
  size_t images = 0, views = 0;
  int subpix_half = 11;        // the smallest half-window used
  size_t subpix_narrowed = 0;  // images where 11 was too large
  double smallest_square_px = 0;
  double rms_px = 0;
  double total_s = 0;
};

cv::Mat CvRotation(const rwhe::Rigid& a_from_b) {
  cv::Mat r(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.at<double>(i, j) = a_from_b.linear()(i, j);
  return r;
}

cv::Mat CvTranslation(const rwhe::Rigid& a_from_b) {
  cv::Mat t(3, 1, CV_64F);
  for (int i = 0; i < 3; ++i) t.at<double>(i) = a_from_b.translation()(i);
  return t;
}

std::string TranslationMm(const cv::Mat& t) {
  char line[96];
  std::snprintf(line, sizeof line, "t = (%.1f, %.1f, %.1f) mm", 1000 * t.at<double>(0),
                1000 * t.at<double>(1), 1000 * t.at<double>(2));
  return line;
}

// The smallest distance between neighbouring corners of a cols x rows grid.
double SmallestSquare(const std::vector<cv::Point2f>& corners, int cols, int rows) {
  double side = 1e30;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const cv::Point2f p = corners[r * cols + c];
      if (c + 1 < cols) side = std::min(side, cv::norm(corners[r * cols + c + 1] - p));
      if (r + 1 < rows) side = std::min(side, cv::norm(corners[(r + 1) * cols + c] - p));
    }
  }
  return side;
}

// The board's corners in the target frame, as OpenCV takes them.
std::vector<cv::Point3f> ObjectPoints(const rwhe::BoardSpec& board) {
  std::vector<cv::Point3f> object;
  for (int id = 0; id < board.NumCorners(); ++id) {
    const rwhe::Vec3 p = board.CornerPoint(id);
    object.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.0f);
  }
  return object;
}

// The images' corners as the tutorials find them, and the time of each step.
struct StockCorners {
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  std::vector<size_t> used;  // dataset view of each detected image
  double decode_s = 0, detect_s = 0, subpix_s = 0;
};

// cv::imread, cv::findChessboardCorners and cv::cornerSubPix per image
// (`object`: the board's corners); the half-windows used and the smallest
// square into `out`.
StockCorners FindStockCorners(const rwhe::Dataset& dataset, const std::vector<cv::Point3f>& object,
                              StockResult* out) {
  const rwhe::BoardSpec& board = *dataset.board;
  const cv::Size pattern(board.cols, board.rows);
  StockCorners c;
  out->smallest_square_px = 1e30;
  const cv::TermCriteria subpix_stop(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.001);
  for (size_t i = 0; i < dataset.image_files.size(); ++i) {
    const Clock::time_point t0 = Clock::now();
    const cv::Mat gray = cv::imread(dataset.image_files[i], cv::IMREAD_GRAYSCALE);
    const Clock::time_point t1 = Clock::now();
    c.decode_s += Seconds(t0, t1);
    if (gray.empty()) throw rwhe::InputError(dataset.image_files[i] + ": cannot read the image");
    std::vector<cv::Point2f> corners;
    const bool found = cv::findChessboardCorners(
        gray, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
    const Clock::time_point t2 = Clock::now();
    c.detect_s += Seconds(t1, t2);
    if (!found) continue;
    // The tutorial's 11 x 11 half-window (23 x 23 px), unless it would reach
    // past half of this image's smallest square into the next corner.
    const double square = SmallestSquare(corners, board.cols, board.rows);
    out->smallest_square_px = std::min(out->smallest_square_px, square);
    const int half = std::clamp(static_cast<int>(std::ceil(0.5 * square)) - 1, 1, 11);
    out->subpix_half = std::min(out->subpix_half, half);
    if (half < 11) ++out->subpix_narrowed;
    cv::cornerSubPix(gray, corners, cv::Size(half, half), cv::Size(-1, -1), subpix_stop);
    c.subpix_s += Seconds(t2, Clock::now());
    c.object_points.push_back(object);
    c.image_points.push_back(corners);
    c.used.push_back(i);
  }
  return c;
}

// cam_from_target by PnP; the robot in OpenCV's frames as rwhe gives them:
// R_gripper2base = base_from_tool (A_i), R_target2cam = cam_from_target
// (B_i), R_base2gripper = inv(A_i). Eye-to-hand data are turned into the
// eye-in-hand form first, as PrepareProblem does (A_i -> inv(A_i)).
struct StockPoses {
  std::vector<cv::Mat> target2cam_r, target2cam_t, gripper2base_r, gripper2base_t;
  std::vector<cv::Mat> base2gripper_r, base2gripper_t;
};

void SolvePnpPoses(const StockCorners& c, const cv::Mat& K, const cv::Mat& dist,
                   StockPoses* poses) {
  for (size_t k = 0; k < c.used.size(); ++k) {
    cv::Mat rvec, tvec, r;
    cv::solvePnP(c.object_points[k], c.image_points[k], K, dist, rvec, tvec);
    cv::Rodrigues(rvec, r);
    poses->target2cam_r.push_back(r);
    poses->target2cam_t.push_back(tvec);
  }
}

void AddRobotPoses(const rwhe::Dataset& dataset, const std::vector<size_t>& used,
                   StockPoses* poses) {
  for (size_t i : used) {
    rwhe::Rigid a = dataset.base_from_tool[i];
    if (dataset.setup == rwhe::Setup::kEyeToHand) a = a.inverse();
    poses->gripper2base_r.push_back(CvRotation(a));
    poses->gripper2base_t.push_back(CvTranslation(a));
    poses->base2gripper_r.push_back(CvRotation(a.inverse()));
    poses->base2gripper_t.push_back(CvTranslation(a.inverse()));
  }
}

// The 5 cv::calibrateHandEye and the 2 cv::calibrateRobotWorldHandEye
// methods, each timed, with X's translation.
void RunOpenCvMethods(const StockPoses& p, StockResult* out) {
  const std::pair<const char*, cv::HandEyeCalibrationMethod> hand_eye[] = {
      {"TSAI", cv::CALIB_HAND_EYE_TSAI},
      {"PARK", cv::CALIB_HAND_EYE_PARK},
      {"HORAUD", cv::CALIB_HAND_EYE_HORAUD},
      {"ANDREFF", cv::CALIB_HAND_EYE_ANDREFF},
      {"DANIILIDIS", cv::CALIB_HAND_EYE_DANIILIDIS}};
  for (const auto& [name, method] : hand_eye) {
    const Clock::time_point m0 = Clock::now();
    cv::Mat x_r, x_t;  // R_cam2gripper = tool_from_cam (X)
    cv::calibrateHandEye(p.gripper2base_r, p.gripper2base_t, p.target2cam_r, p.target2cam_t, x_r,
                         x_t, method);
    out->methods.emplace_back(name, Seconds(m0, Clock::now()));
    out->results.push_back(std::string(name) + ": X " + TranslationMm(x_t));
  }
  const std::pair<const char*, cv::RobotWorldHandEyeCalibrationMethod> robot_world[] = {
      {"SHAH", cv::CALIB_ROBOT_WORLD_HAND_EYE_SHAH}, {"LI", cv::CALIB_ROBOT_WORLD_HAND_EYE_LI}};
  for (const auto& [name, method] : robot_world) {
    const Clock::time_point m0 = Clock::now();
    cv::Mat z_r, z_t, y_r, y_t;  // base2world = inv(Z), gripper2cam = inv(X)
    cv::calibrateRobotWorldHandEye(p.target2cam_r, p.target2cam_t, p.base2gripper_r,
                                   p.base2gripper_t, z_r, z_t, y_r, y_t, method);
    out->methods.emplace_back(name, Seconds(m0, Clock::now()));
    const cv::Mat x_t = -y_r.t() * y_t;  // tool_from_cam = inv(cam_from_tool)
    out->results.push_back(std::string(name) + ": X " + TranslationMm(x_t));
  }
}

StockResult RunStock(const std::string& manifest) {
  StockResult out;
  const Clock::time_point start = Clock::now();
  const rwhe::Dataset dataset = rwhe::LoadDataset(manifest);
  if (!dataset.board || dataset.board->type != rwhe::BoardType::kChessboard) {
    throw rwhe::InputError(manifest + ": the stock pipeline needs a chessboard dataset");
  }
  const std::vector<cv::Point3f> object = ObjectPoints(*dataset.board);
  const Clock::time_point loaded = Clock::now();
  const StockCorners corners = FindStockCorners(dataset, object, &out);
  out.images = dataset.image_files.size();
  out.views = corners.used.size();
  if (corners.used.size() < 3) {
    throw rwhe::InputError(manifest + ": the board was found in < 3 images");
  }

  const Clock::time_point c0 = Clock::now();
  cv::Mat K, dist;
  std::vector<cv::Mat> rvecs, tvecs;
  out.rms_px = cv::calibrateCamera(corners.object_points, corners.image_points,
                                   cv::Size(dataset.image_width, dataset.image_height), K, dist,
                                   rvecs, tvecs);
  const Clock::time_point c1 = Clock::now();
  StockPoses poses;
  SolvePnpPoses(corners, K, dist, &poses);
  const Clock::time_point c2 = Clock::now();
  AddRobotPoses(dataset, corners.used, &poses);
  RunOpenCvMethods(poses, &out);
  const Clock::time_point end = Clock::now();
  out.stages = {{"load", Seconds(start, loaded)}, {"decode", corners.decode_s},
                {"detect", corners.detect_s},     {"subpix", corners.subpix_s},
                {"calibrate", Seconds(c0, c1)},   {"pnp", Seconds(c1, c2)},
                {"hand-eye", Seconds(c2, end)}};
  out.total_s = Seconds(start, end);
  return out;
}

void PrintStock(const StockResult& s) {
  std::printf(
      "stock OpenCV pipeline (in process): %zu of %zu images with the board, "
      "calibrateCamera rms %.3f px; cornerSubPix half-window 11, narrowed in %zu images "
      "to as little as %d (smallest imaged square %.1f px)\n",
      s.views, s.images, s.rms_px, s.subpix_narrowed, s.subpix_half, s.smallest_square_px);
  for (const auto& [stage, sec] : s.stages) std::printf("  %-12s %8.3f s\n", stage.c_str(), sec);
  std::printf("  %-12s %8.3f s\n", "total", s.total_s);
  for (size_t k = 0; k < s.methods.size(); ++k) {
    std::printf("    %-12s %8.2f ms  %s\n", s.methods[k].first.c_str(), 1000 * s.methods[k].second,
                s.results[k].c_str());
  }
}

// ---------------------------------------------------------------------------
// Child processes.

struct ChildRun {
  double wall_s = 0;
  double cpu_s = 0;   // user + system
  double rss_mb = 0;  // peak resident set
};

// Runs argv[0] with stdout and stderr into the given files; throws when it
// cannot start or does not exit 0 (naming the stderr file).
ChildRun RunChild(const std::vector<std::string>& args, const fs::path& out_file,
                  const fs::path& err_file) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const Clock::time_point start = Clock::now();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    const int out = open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out < 0 || err < 0 || dup2(out, 1) < 0 || dup2(err, 2) < 0) _exit(127);
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  if (wait4(pid, &status, 0, &usage) != pid) throw std::runtime_error("wait4 failed");
  ChildRun run;
  run.wall_s = Seconds(start, Clock::now());
  run.cpu_s = usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
              1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  run.rss_mb = usage.ru_maxrss / 1024.0;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw std::runtime_error(args[0] + " failed (status " + std::to_string(status) + "), see " +
                             err_file.string());
  }
  return run;
}

struct Config {
  Config(std::string n, std::vector<std::string> a, bool c = true)
      : name(std::move(n)), args(std::move(a)), calibrate(c) {}
  std::string name;
  std::vector<std::string> args;  // calibrate's options, or the whole command
  bool calibrate;                 // a calibrate run, with a JSON holding timings_ms
  std::vector<ChildRun> runs;
  std::vector<nlohmann::json> jsons;
};

// A fresh folder under the system's temporary directory, removed on exit.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "bench_pipeline.XXXXXX").string();
    if (!mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// Per stage of the configuration's runs (in the first run's order): the
// median wall and CPU time (the process's, every thread) and the median peak
// RSS at the stage's end.
void PrintStages(const Config& c) {
  if (c.jsons.empty()) return;
  std::printf("  %s: calibrate's stages (median of %zu runs)\n", c.name.c_str(), c.jsons.size());
  const nlohmann::json& first = c.jsons.front()["timings_ms"];
  for (size_t k = 0; k < first.size(); ++k) {
    const std::string stage = first[k]["stage"];
    std::vector<double> ms, cpu, rss;
    for (const nlohmann::json& j : c.jsons) {
      for (const nlohmann::json& s : j["timings_ms"]) {
        if (s["stage"] != stage) continue;
        ms.push_back(s["ms"].get<double>());
        if (s.contains("cpu_ms")) cpu.push_back(s["cpu_ms"].get<double>());
        if (s.contains("peak_rss_mb")) rss.push_back(s["peak_rss_mb"].get<double>());
      }
    }
    std::printf("    %-28s %9.3f s %9s s CPU %8s MB\n", stage.c_str(), Median(ms) / 1000,
                cpu.empty() ? "-" : rwhe_tools::Fixed(Median(cpu) / 1000, 3).c_str(),
                rss.empty() ? "-" : rwhe_tools::Fixed(Median(rss), 1).c_str());
  }
}

// The configuration's solves: each method's median solve and held-out time.
void PrintMethods(const Config& c) {
  if (c.jsons.empty()) return;
  std::printf("  %s: each method's solve and held-out folds (median ms)\n", c.name.c_str());
  const nlohmann::json& first = c.jsons.front()["results"];
  for (size_t k = 0; k < first.size(); ++k) {
    std::vector<double> solve, folds;
    for (const nlohmann::json& j : c.jsons) {
      const nlohmann::json& r = j["results"][k];
      solve.push_back(r["time_ms"].get<double>());
      if (r["holdout"].is_object()) folds.push_back(r["holdout"]["time_ms"].get<double>());
    }
    std::printf("    %-22s %10.2f %10s\n", first[k]["method"].get<std::string>().c_str(),
                Median(solve), folds.empty() ? "-" : rwhe_tools::Fixed(Median(folds), 1).c_str());
  }
}

std::string SelfPath() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot read /proc/self/exe");
  return self.string();
}

struct Flags {
  std::string dataset_path = RWHE_SOURCE_DIR "/../shared/datasets/kuka_1/dataset.yaml";
  std::string calibrate;
  int repeat = 3;
  bool stock_only = false, skip_methods = false;
};

void AddFlags(CLI::App& app, Flags* f) {
  app.add_option("--dataset", f->dataset_path, "dataset manifest (dataset.yaml), a chessboard")
      ->capture_default_str();
  app.add_option("--repeat", f->repeat, "runs of each configuration (median)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--calibrate", f->calibrate, "calibrate binary (default: the one next to this)");
  app.add_flag("--stock-only", f->stock_only,
               "run the stock pipeline once in this process, print its stages and exit");
  app.add_flag("--no-method-table", f->skip_methods, "do not print each method's solve time");
}

// The stock pipeline in process: once to warm the file cache and OpenCV's
// thread pool, then `repeat` times; the run of the median total.
StockResult MedianStock(const std::string& dataset_path, int repeat) {
  RunStock(dataset_path);
  std::vector<StockResult> stock;
  for (int k = 0; k < repeat; ++k) stock.push_back(RunStock(dataset_path));
  std::sort(stock.begin(), stock.end(),
            [](const StockResult& a, const StockResult& b) { return a.total_s < b.total_s; });
  return stock[stock.size() / 2];
}

// The whole processes timed: the stock pipeline, calibrate's start-up, and
// calibrate in several configurations. The first two do the stock
// pipeline's own work: its corners (cornerSubPix), OpenCV's 7 methods, no
// held-out folds.
std::vector<Config> Configs(const std::string& self, const std::string& calibrate,
                            const std::string& dataset_path) {
  const std::string opencv7 =
      "opencv.tsai,opencv.park,opencv.horaud,opencv.andreff,opencv.daniilidis,opencv.shah,"
      "opencv.li";
  return {
      {"stock OpenCV (whole process)", {self, "--stock-only", "--dataset", dataset_path}, false},
      {"calibrate start-up (--version)", {calibrate, "--version"}, false},
      {"calibrate OpenCV's 7 cornersubpix --no-holdout",
       {"--methods", opencv7, "--corner-refine", "cornersubpix", "--no-holdout"}},
      {"calibrate all", {"--methods", "all"}},
      {"calibrate all --no-holdout", {"--methods", "all", "--no-holdout"}},
      {"calibrate all cornersubpix", {"--methods", "all", "--corner-refine", "cornersubpix"}},
      {"calibrate all cornersubpix --no-holdout",
       {"--methods", "all", "--corner-refine", "cornersubpix", "--no-holdout"}},
      {"calibrate study", {"--methods", "study"}},
  };
}

// Every configuration `f.repeat` times, interleaved; calibrate's JSON read back.
void RunConfigs(const Flags& f, const std::string& calibrate, const TempDir& tmp,
                std::vector<Config>* configs) {
  for (int k = 0; k < f.repeat; ++k) {
    for (size_t c = 0; c < configs->size(); ++c) {
      Config& config = (*configs)[c];
      const std::string base = "run" + std::to_string(c) + "_" + std::to_string(k);
      const fs::path json_path = tmp.path() / (base + ".json");
      std::vector<std::string> args = config.args;
      if (config.calibrate) {
        args.insert(args.begin(), {calibrate, "--dataset", f.dataset_path});
        args.insert(args.end(), {"--quiet", "--timings", "--json", json_path.string()});
      }
      std::fprintf(stderr, "bench_pipeline: run %d/%d: %s\n", k + 1, f.repeat, config.name.c_str());
      config.runs.push_back(
          RunChild(args, tmp.path() / (base + ".out"), tmp.path() / (base + ".err")));
      if (config.calibrate) {
        std::ifstream in(json_path);
        config.jsons.push_back(nlohmann::json::parse(in));
      }
    }
  }
}

void PrintHeadline(const Flags& f) {
  double load1 = 0, load5 = 0, load15 = 0;
  if (std::FILE* file = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(file, "%lf %lf %lf", &load1, &load5, &load15) != 3) {
      load1 = load5 = load15 = 0;
    }
    std::fclose(file);
  }
  std::printf(
      "bench_pipeline: %s, %d runs each (median), load average %.2f %.2f %.2f at the "
      "end, %ld cores\n\n",
      f.dataset_path.c_str(), f.repeat, load1, load5, load15, sysconf(_SC_NPROCESSORS_ONLN));
}

// Each configuration's whole process: median wall and CPU time, their ratio
// to the stock pipeline's process (configs[0]), and the peak RSS.
void PrintProcesses(const std::vector<Config>& configs) {
  std::vector<double> stock_walls, stock_cpus;
  for (const ChildRun& r : configs[0].runs) {
    stock_walls.push_back(r.wall_s);
    stock_cpus.push_back(r.cpu_s);
  }
  const double stock_wall = Median(stock_walls), stock_cpu = Median(stock_cpus);
  std::printf("  %-48s %8s %8s %8s %8s %9s\n", "configuration (whole process)", "wall s", "cpu s",
              "x wall", "x cpu", "peak MB");
  for (const Config& c : configs) {
    std::vector<double> wall, cpu, rss;
    for (const ChildRun& r : c.runs) {
      wall.push_back(r.wall_s);
      cpu.push_back(r.cpu_s);
      rss.push_back(r.rss_mb);
    }
    std::printf("  %-48s %8.2f %8.2f %8.2f %8.2f %9.1f\n", c.name.c_str(), Median(wall),
                Median(cpu), Median(wall) / stock_wall, Median(cpu) / stock_cpu, Median(rss));
  }
  std::printf("  (x wall, x cpu: to the stock pipeline's whole process)\n");
}

int Run(int argc, char** argv) {
  CLI::App app{"rwhe bench_pipeline: the stock OpenCV pipeline against rwhe's calibrate"};
  Flags f;
  AddFlags(app, &f);
  if (const int code = rwhe_tools::Parse(app, argc, argv, "bench_pipeline"); code >= 0) return code;

  if (f.stock_only) {
    PrintStock(RunStock(f.dataset_path));
    std::printf("peak RSS %.1f MB\n", rwhe_tools::PeakRssMb());
    return 0;
  }
  const std::string self = SelfPath();
  const std::string calibrate =
      f.calibrate.empty() ? (fs::path(self).parent_path() / "calibrate").string() : f.calibrate;
  if (access(calibrate.c_str(), X_OK) != 0) {
    throw rwhe::InputError(calibrate + ": no calibrate binary there (see --calibrate)");
  }
  rwhe::LoadDataset(f.dataset_path);  // bad input fails here, before any timing

  const StockResult median_stock = MedianStock(f.dataset_path, f.repeat);
  std::vector<Config> configs = Configs(self, calibrate, f.dataset_path);
  TempDir tmp;
  RunConfigs(f, calibrate, tmp, &configs);

  PrintHeadline(f);
  PrintStock(median_stock);
  std::printf("\n");
  PrintProcesses(configs);
  std::printf("\n");
  for (const Config& c : configs) PrintStages(c);
  if (!f.skip_methods) {
    std::printf("\n");
    for (const Config& c : configs) {
      if (c.name == "calibrate all") PrintMethods(c);
    }
  }
  return 0;
}

}  // namespace

// Without KeepLargeBlocksInHeap: the stock pipeline as a plain program runs.
int main(int argc, char** argv) {
  return rwhe_tools::Main("bench_pipeline", Run, argc, argv, /*keep_large_blocks=*/false);
}
