// bench_xjunction: CPU time of the X-junction corner fit (RefineXJunctions,
// plugins/detectors/xjunction) on a chessboard dataset's images. The images
// are read and their corners found (cv::cornerSubPix) once; only the
// refinement is timed, as the chessboard frontend runs it.
//
//   bench_xjunction --dataset ../shared/datasets/kuka_1/dataset.yaml --repeat 5
//   bench_xjunction --dataset .../CS_synthetic_3/dataset.yaml --camera 1080,959.5,539.5
//
// Prints the median CPU time (process CPU, all threads) of refining every
// image, as ms per image and corners per second, and the fits' iterations
// at one tone curve (--gamma). --dump writes the refined corners (one line
// per corner: image, index, x, y, 17 digits); --compare reads such a file and
// prints the largest shift against it. --camera fx,cx,cy (square pixels, no
// distortion, e.g. a render's true camera): each view's board pose by PnP
// with that camera, and the rms distance of the refined corners to the
// reprojected board (the corner error against the truth on a render: on
// CS_synthetic_3 with 1080,959.5,539.5), of cornerSubPix's and of the
// --compare file's.
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "bench_util.h"
#include "rwhe/detector.h"
#include "tool_main.h"
#include "xjunction.h"

namespace {

using rwhe_bench::Median;

struct View {
  std::string name;
  cv::Mat gray;
  std::vector<cv::Point2f> corners;  // cornerSubPix's
  std::vector<rwhe::XJunctionStart> starts;
  std::vector<cv::Point3f> target;
};

// The chessboard frontend's fit starts (chessboard_detector.cc,
// RefineByModel): the row and column directions towards the next corner
// (from the previous one at the board's edge) and a disc of
// kXJunctionWindowFraction of the nearest neighbour's distance.
std::vector<rwhe::XJunctionStart> Starts(const std::vector<cv::Point2f>& corners, int cols,
                                         int rows) {
  std::vector<rwhe::XJunctionStart> starts(corners.size());
  const auto at = [&](int r, int c) { return corners[r * cols + c]; };
  for (int k = 0; k < cols * rows; ++k) {
    const int r = k / cols, c = k % cols;
    const auto direction = [&](int dr, int dc) {
      const bool forward = r + dr < rows && c + dc < cols;
      const cv::Point2f d =
          forward ? at(r + dr, c + dc) - corners[k] : corners[k] - at(r - dr, c - dc);
      return cv::Point2d(d.x, d.y);
    };
    starts[k].dir1 = direction(0, 1);
    starts[k].dir2 = direction(1, 0);
    double side = 1e300;
    for (const auto& [dr, dc] : {std::pair{0, -1}, {0, 1}, {-1, 0}, {1, 0}}) {
      if (r + dr >= 0 && r + dr < rows && c + dc >= 0 && c + dc < cols) {
        side = std::min(side, static_cast<double>(cv::norm(corners[k] - at(r + dr, c + dc))));
      }
    }
    starts[k].radius = std::min(rwhe::kXJunctionWindowFraction * side, rwhe::kXJunctionMaxRadius);
  }
  return starts;
}

struct Flags {
  std::string dataset_path, dump_path, compare_path, camera_arg;
  int repeat = 5, threads = 1;
  double gamma = 2.2;
};

void AddFlags(CLI::App& app, Flags* f) {
  app.add_option("--dataset", f->dataset_path, "chessboard dataset manifest (dataset.yaml)")
      ->required();
  app.add_option("--repeat", f->repeat, "timed repetitions")->check(CLI::Range(1, 1000));
  app.add_option("--threads", f->threads, "OpenCV threads of the refinement (1: CPU = wall)")
      ->check(CLI::Range(1, 64));
  app.add_option("--gamma", f->gamma, "tone curve of the iteration count");
  app.add_option("--dump", f->dump_path, "write the refined corners to this file");
  app.add_option("--compare", f->compare_path, "largest shift against a --dump file");
  app.add_option("--camera", f->camera_arg, "fx,cx,cy: corner error against PnP with this camera");
}

// The dataset's views where the board is found, with cornerSubPix's corners
// and the fits' starts.
std::vector<View> DetectViews(const rwhe::Dataset& dataset) {
  const rwhe::BoardSpec& board = *dataset.board;
  const std::unique_ptr<rwhe::Detector> detector = rwhe::DetectorRegistry().Create("chessboard");
  rwhe::DetectorOptions options;
  options.corner_refinement = rwhe::DetectorOptions::CornerRefinement::kCornerSubPix;
  std::vector<View> views;
  for (const std::string& file : dataset.image_files) {
    View v;
    v.name = file.substr(file.find_last_of('/') + 1);
    v.gray = cv::imread(file, cv::IMREAD_GRAYSCALE);
    const rwhe::Detection det = detector->Detect(v.gray, board, options);
    if (!det.found) continue;
    for (size_t i = 0; i < det.pixels.size(); ++i) {
      v.corners.emplace_back(static_cast<float>(det.pixels[i].x()),
                             static_cast<float>(det.pixels[i].y()));
      const rwhe::Vec3& t = det.target_points[i];
      v.target.emplace_back(static_cast<float>(t.x()), static_cast<float>(t.y()),
                            static_cast<float>(t.z()));
    }
    v.starts = Starts(v.corners, board.cols, board.rows);
    views.push_back(std::move(v));
  }
  return views;
}

// The refinement of every view, `repeat` times: the last run's corners,
// every run's CPU time.
struct Timing {
  std::vector<std::vector<cv::Point2f>> refined;
  std::vector<double> cpu_ms;
  int refined_count = 0;
};

Timing TimeRefinement(const std::vector<View>& views, int repeat) {
  Timing t;
  for (int k = 0; k < repeat; ++k) {
    t.refined.clear();
    t.refined_count = 0;
    const std::clock_t start = std::clock();
    for (const View& v : views) {
      t.refined.push_back(v.corners);
      t.refined_count += rwhe::RefineXJunctions(v.gray, v.starts, &t.refined.back());
    }
    t.cpu_ms.push_back(1e3 * static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC);
  }
  return t;
}

// Iterations of the fits at one tone curve.
void PrintIterations(const std::vector<View>& views, double gamma) {
  const rwhe::ToneCurve tone = rwhe::GammaCurve(gamma);
  std::vector<int> histogram(51, 0);
  long iterations = 0, fits = 0;
  for (const View& v : views) {
    for (size_t i = 0; i < v.corners.size(); ++i) {
      const rwhe::XJunctionFit f = rwhe::FitXJunction(v.gray, tone, v.corners[i], v.starts[i].dir1,
                                                      v.starts[i].dir2, v.starts[i].radius);
      if (!f.ok) continue;
      iterations += f.iterations;
      ++fits;
      ++histogram[std::min(f.iterations, 50)];
    }
  }
  std::printf("  gamma %.1f: %ld fits ok, %.2f iterations on average; by count:", gamma, fits,
              fits ? static_cast<double>(iterations) / fits : 0.0);
  for (int i = 0; i <= 50; ++i) {
    if (histogram[i]) std::printf(" %d:%d", i, histogram[i]);
  }
  std::printf("\n");
}

void WriteDump(const std::string& path, const std::vector<View>& views,
               const std::vector<std::vector<cv::Point2f>>& refined) {
  std::ofstream out(path);
  out.precision(17);
  for (size_t v = 0; v < views.size(); ++v) {
    for (size_t i = 0; i < refined[v].size(); ++i) {
      out << views[v].name << " " << i << " " << refined[v][i].x << " " << refined[v][i].y << "\n";
    }
  }
}

// The --compare file's corners, where it has them (the others: ours), after
// printing the shifts against them.
std::vector<std::vector<cv::Point2f>> CompareWithDump(
    const std::string& path, const std::vector<View>& views,
    const std::vector<std::vector<cv::Point2f>>& refined) {
  std::vector<std::vector<cv::Point2f>> compared = refined;
  std::ifstream in(path);
  std::string name;
  size_t i;
  double x, y, worst = 0, sum2 = 0;
  size_t v = 0, n = 0, moved = 0;
  while (in >> name >> i >> x >> y) {
    while (v < views.size() && views[v].name != name) ++v;
    if (v == views.size() || i >= refined[v].size()) {
      throw rwhe::InputError(path + ": corners of other images");
    }
    compared[v][i] = cv::Point2f(static_cast<float>(x), static_cast<float>(y));
    const double shift = std::hypot(refined[v][i].x - x, refined[v][i].y - y);
    worst = std::max(worst, shift);
    sum2 += shift * shift;
    moved += shift > 0;
    ++n;
  }
  std::printf("  against %s: %zu corners, %zu moved, largest shift %.3g px, rms %.3g px\n",
              path.c_str(), n, moved, worst, n ? std::sqrt(sum2 / n) : 0.0);
  return compared;
}

// The rms distance of one set of corners to the board reprojected with each
// view's own best pose for that set.
double RmsToPnp(const std::vector<View>& views,
                const std::vector<std::vector<cv::Point2f>>& corners, const cv::Matx33d& K) {
  double sum2 = 0;
  size_t n = 0;
  for (size_t v = 0; v < views.size(); ++v) {
    cv::Vec3d rvec, tvec;
    cv::solvePnP(views[v].target, corners[v], K, cv::noArray(), rvec, tvec);
    cv::solvePnPRefineLM(views[v].target, corners[v], K, cv::noArray(), rvec, tvec);
    std::vector<cv::Point2f> projected;
    cv::projectPoints(views[v].target, rvec, tvec, K, cv::noArray(), projected);
    for (size_t i = 0; i < projected.size(); ++i) {
      const cv::Point2f d = corners[v][i] - projected[i];
      sum2 += d.dot(d);
    }
    n += projected.size();
  }
  return std::sqrt(sum2 / n);
}

// --camera: the refined, cornerSubPix's and the --compare file's corners
// against PnP with that camera.
void PrintPnpErrors(const Flags& flags, const std::vector<View>& views,
                    const std::vector<std::vector<cv::Point2f>>& refined,
                    const std::vector<std::vector<cv::Point2f>>& compared) {
  const std::vector<std::string> f = rwhe_tools::SplitList(flags.camera_arg);
  if (f.size() != 3) throw rwhe::InputError("--camera: give fx,cx,cy");
  const cv::Matx33d K(std::stod(f[0]), 0, std::stod(f[1]), 0, std::stod(f[0]), std::stod(f[2]), 0,
                      0, 1);
  std::vector<std::vector<cv::Point2f>> subpix;
  for (const View& v : views) subpix.push_back(v.corners);
  std::printf("  corners against PnP with camera %s: rms %.6f px (cornerSubPix %.6f px",
              flags.camera_arg.c_str(), RmsToPnp(views, refined, K), RmsToPnp(views, subpix, K));
  if (!flags.compare_path.empty()) {
    std::printf(", %s %.6f px", flags.compare_path.c_str(), RmsToPnp(views, compared, K));
  }
  std::printf(")\n");
}

int Run(int argc, char** argv) {
  CLI::App app{"rwhe bench_xjunction: CPU time of the X-junction corner fit on a dataset"};
  Flags flags;
  AddFlags(app, &flags);
  if (const int code = rwhe_tools::Parse(app, argc, argv, "bench_xjunction"); code >= 0) {
    return code;
  }
  cv::setNumThreads(flags.threads);
  const rwhe::Dataset dataset = rwhe::LoadDataset(flags.dataset_path);
  if (!dataset.board || dataset.board->type != rwhe::BoardType::kChessboard) {
    throw rwhe::InputError(flags.dataset_path + ": not a chessboard dataset");
  }
  const std::vector<View> views = DetectViews(dataset);
  size_t total = 0;
  for (const View& v : views) total += v.corners.size();

  const Timing t = TimeRefinement(views, flags.repeat);
  const double ms = Median(t.cpu_ms);
  std::printf("%s: %zu images, %zu corners (%d refined), %d repetitions, %d thread(s)\n",
              dataset.name.c_str(), views.size(), total, t.refined_count, flags.repeat,
              flags.threads);
  std::printf(
      "  RefineXJunctions: %.1f ms CPU (median; min %.1f), %.2f ms per image, %.0f "
      "corners/s\n",
      ms, *std::min_element(t.cpu_ms.begin(), t.cpu_ms.end()), ms / views.size(),
      total / (ms * 1e-3));
  PrintIterations(views, flags.gamma);
  if (!flags.dump_path.empty()) WriteDump(flags.dump_path, views, t.refined);
  const std::vector<std::vector<cv::Point2f>> compared =
      flags.compare_path.empty() ? t.refined
                                 : CompareWithDump(flags.compare_path, views, t.refined);
  if (!flags.camera_arg.empty()) PrintPnpErrors(flags, views, t.refined, compared);
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return rwhe_tools::Main("bench_xjunction", Run, argc, argv); }
