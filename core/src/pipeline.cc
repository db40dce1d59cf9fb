#include "rwhe/pipeline.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

namespace rwhe {

namespace {

std::vector<cv::Point3f> ToCv(const std::vector<Vec3>& pts) {
  std::vector<cv::Point3f> out;
  for (const Vec3& p : pts) out.emplace_back(p.x(), p.y(), p.z());
  return out;
}

std::vector<cv::Point2f> ToCv(const std::vector<Vec2>& pts) {
  std::vector<cv::Point2f> out;
  for (const Vec2& p : pts) out.emplace_back(p.x(), p.y());
  return out;
}

cv::Matx33d ToCv(const Mat3& k) {
  cv::Matx33d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = k(r, c);
  return m;
}

// A view's corners as detected, before undistortion.
struct RawView {
  size_t index = 0;  // into the dataset
  std::vector<int> ids;
  std::vector<Vec2> raw_pixels;
  std::vector<Vec3> target_points;
};

// Undistorted pixels (pinhole K) and cam_from_target by PnP on them.
bool UndistortAndPnP(const RawView& raw, const Intrinsics& in, View* view) {
  std::vector<cv::Point2f> undist;
  cv::undistortPoints(ToCv(raw.raw_pixels), undist, ToCv(in.K), in.dist, cv::noArray(),
                      ToCv(in.K));
  const std::vector<cv::Point3f> object = ToCv(raw.target_points);
  cv::Mat rvec, tvec;
  const cv::Mat no_dist;
  if (!cv::solvePnP(object, undist, ToCv(in.K), no_dist, rvec, tvec, false, cv::SOLVEPNP_IPPE)) {
    return false;
  }
  cv::solvePnPRefineLM(object, undist, ToCv(in.K), no_dist, rvec, tvec);
  const Vec3 aa(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  const Vec3 t(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  if (!aa.allFinite() || !t.allFinite()) return false;
  view->cam_from_target = MakeRigid(RotationFromAxisAngle(aa), t);
  view->corner_ids = raw.ids;
  view->target_points = raw.target_points;
  view->pixels.clear();
  for (const cv::Point2f& p : undist) view->pixels.emplace_back(p.x, p.y);
  view->raw_pixels = raw.raw_pixels;
  return true;
}

// The same corners with the board's corner order reversed (id k <-> N-1-k):
// what a detector returns when it starts from the opposite corner.
RawView ReverseCornerOrder(const RawView& raw) {
  RawView flipped = raw;
  std::reverse(flipped.raw_pixels.begin(), flipped.raw_pixels.end());
  return flipped;
}

// Share of the other kept views with which view v breaks the invariant
// angle(A_vj) == angle(B_vj).
double BrokenFraction(const Problem& p, const std::vector<bool>& kept, size_t v, double tol) {
  int broken = 0, total = 0;
  for (size_t j = 0; j < p.views.size(); ++j) {
    if (j == v || !kept[j]) continue;
    const double a = RotationAngle((p.views[j].base_from_tool.inverse() *
                                    p.views[v].base_from_tool).linear());
    const double b = RotationAngle((p.views[j].cam_from_target *
                                    p.views[v].cam_from_target.inverse()).linear());
    ++total;
    if (std::abs(a - b) > tol) ++broken;
  }
  return total ? static_cast<double>(broken) / total : 0.0;
}

// Throws when the robot's rotations cannot determine X: fewer than two
// motions rotating about non-parallel axes.
void CheckMotionNotDegenerate(const Problem& p, const std::string& source) {
  std::vector<Vec3> axes;
  for (size_t i = 0; i < p.views.size(); ++i) {
    for (size_t j = i + 1; j < p.views.size(); ++j) {
      const Vec3 aa = AxisAngleFromRotation(
          (p.views[j].base_from_tool.inverse() * p.views[i].base_from_tool).linear());
      if (aa.norm() > Rad(2.0)) axes.push_back(aa.normalized());
    }
  }
  double best = 0;
  for (size_t a = 0; a < axes.size(); ++a)
    for (size_t b = a + 1; b < axes.size(); ++b)
      best = std::max(best, axes[a].cross(axes[b]).norm());
  if (best < std::sin(Rad(5.0))) {
    throw InputError(source + ": degenerate robot motion: the tool poses need rotations of more "
                     "than 2 degrees about at least two non-parallel axes to determine "
                     "tool_from_cam (add poses that tilt the tool about different axes)");
  }
}

// Zhang's method (cv::calibrateCamera, k1 k2 p1 p2 k3) over the views'
// corners; returns the rms reprojection error. rvecs/tvecs: per view.
double CalibrateCamera(const std::vector<RawView>& raws, const cv::Size& image_size, cv::Mat* K,
                       cv::Mat* dist, std::vector<cv::Mat>* rvecs = nullptr,
                       std::vector<cv::Mat>* tvecs = nullptr) {
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  for (const RawView& raw : raws) {
    object_points.push_back(ToCv(raw.target_points));
    image_points.push_back(ToCv(raw.raw_pixels));
  }
  std::vector<cv::Mat> r, t;
  return cv::calibrateCamera(object_points, image_points, image_size, *K, *dist,
                             rvecs ? *rvecs : r, tvecs ? *tvecs : t);
}

// A corner far from the calibrated camera (a detector caught by an
// occluder's edge or a reflection) would bias every number after it without
// a word. Such corners are removed, with a note on their view; a view left
// with fewer than 4 corners drops out with its pose. Far: more than
// max(1 px, 10 robust sigmas), the sigma from the median residual so that
// the bad corners do not widen it. Returns whether anything was removed;
// then the camera must be calibrated again.
bool RejectFarCorners(const Dataset& dataset, const cv::Mat& K, const cv::Mat& dist,
                      const std::vector<cv::Mat>& rvecs, const std::vector<cv::Mat>& tvecs,
                      std::vector<RawView>* raws, PreparedData* out) {
  std::vector<std::vector<double>> errors(raws->size());
  std::vector<double> all;
  for (size_t v = 0; v < raws->size(); ++v) {
    const RawView& raw = (*raws)[v];
    std::vector<cv::Point2f> projected;
    cv::projectPoints(ToCv(raw.target_points), rvecs[v], tvecs[v], K, dist, projected);
    for (size_t k = 0; k < projected.size(); ++k) {
      errors[v].push_back(cv::norm(projected[k] - cv::Point2f(raw.raw_pixels[k].x(),
                                                             raw.raw_pixels[k].y())));
    }
    all.insert(all.end(), errors[v].begin(), errors[v].end());
  }
  std::nth_element(all.begin(), all.begin() + all.size() / 2, all.end());
  const double sigma = 1.4826 * all[all.size() / 2] / std::sqrt(2.0);  // per axis
  const double limit_px = std::max(1.0, 10.0 * sigma);
  bool removed = false;
  std::vector<RawView> kept_views;
  for (size_t v = 0; v < raws->size(); ++v) {
    const RawView& raw = (*raws)[v];
    RawView kept{raw.index, {}, {}, {}};
    double worst = 0;
    for (size_t k = 0; k < errors[v].size(); ++k) {
      if (errors[v][k] > limit_px) {
        worst = std::max(worst, errors[v][k]);
        continue;
      }
      kept.ids.push_back(raw.ids[k]);
      kept.raw_pixels.push_back(raw.raw_pixels[k]);
      kept.target_points.push_back(raw.target_points[k]);
    }
    if (kept.ids.size() < raw.ids.size()) {
      removed = true;
      std::ostringstream what;
      what << (raw.ids.size() - kept.ids.size()) << " corner(s) rejected: up to " << std::fixed
           << std::setprecision(1) << worst << " px from the calibrated camera's reprojection "
           << "(limit " << std::setprecision(2) << limit_px << " px)";
      if (kept.ids.size() < 4) {
        out->dropped.push_back({dataset.ViewName(raw.index), what.str() + "; fewer than 4 left"});
        continue;
      }
      out->corrected.push_back({dataset.ViewName(raw.index), what.str()});
    }
    kept_views.push_back(std::move(kept));
  }
  *raws = std::move(kept_views);
  return removed;
}

}  // namespace

ConsistencyReport CheckMotionConsistency(const Problem& problem, double tol_deg) {
  ConsistencyReport report;
  const std::vector<bool> kept(problem.views.size(), true);
  for (size_t v = 0; v < problem.views.size(); ++v) {
    const double f = BrokenFraction(problem, kept, v, Rad(tol_deg));
    if (f > 0.5) {
      report.bad_views.push_back(static_cast<int>(v));
      report.bad_fraction.push_back(f);
    }
  }
  return report;
}

PreparedData PrepareProblem(const Dataset& dataset, const PrepareOptions& options) {
  PreparedData out;
  out.total_views = dataset.NumViews();
  std::vector<RawView> raws;  // only for image datasets, parallel to problem.views
  // The one place where the setup is translated: solvers always see the
  // eye-in-hand form A_i X B_i = Z. Eye-to-hand (camera fixed, board on the
  // tool) becomes it with A_i = tool_from_base_i, X = base_from_cam and
  // Z = tool_from_target; nothing needs undoing on the result.
  std::vector<Rigid> robot = dataset.base_from_tool;
  if (dataset.setup == Setup::kEyeToHand) {
    for (Rigid& a : robot) a = a.inverse();
  }

  if (!dataset.HasImages()) {
    for (size_t i = 0; i < dataset.NumViews(); ++i) {
      View v;
      v.name = dataset.ViewName(i);
      v.base_from_tool = robot[i];
      v.cam_from_target = dataset.cam_from_target[i];
      out.problem.views.push_back(v);
    }
  } else {
    const std::unique_ptr<Detector> detector = DetectorRegistry().Create(
        ResolveDetectorName(options.detector, *dataset.board, dataset.manifest_path));
    for (size_t i = 0; i < dataset.NumViews(); ++i) {
      const std::string& file = dataset.image_files[i];
      const cv::Mat gray = cv::imread(file, cv::IMREAD_GRAYSCALE);
      if (gray.empty()) {
        throw InputError(file + ": cannot read the image (not an image file, or unreadable; "
                         "replace it or remove it from 'images' in " + dataset.manifest_path +
                         " together with its line in the pose file)");
      }
      if (gray.cols != dataset.image_width || gray.rows != dataset.image_height) {
        throw InputError(file + ": image is " + std::to_string(gray.cols) + "x" +
                         std::to_string(gray.rows) + " but image_size in " +
                         dataset.manifest_path + " says " + std::to_string(dataset.image_width) +
                         "x" + std::to_string(dataset.image_height));
      }
      const Detection det = detector->Detect(gray, *dataset.board, options.detector_options);
      if (!det.found || det.pixels.size() < 4) {
        out.dropped.push_back({dataset.ViewName(i), det.found ? "fewer than 4 corners" : det.reason});
        continue;
      }
      raws.push_back(RawView{i, det.ids, det.pixels, det.target_points});
    }
    if (raws.size() < 3) {
      throw InputError(dataset.manifest_path + ": the board was found in only " +
                       std::to_string(raws.size()) + " of " + std::to_string(dataset.NumViews()) +
                       " images; at least 3 are needed (check the board, " +
                       dataset.board->Describe() +
                       (dataset.board->type == "chessboard"
                            ? ": board.inner_corners = [cols, rows] counts INNER corners"
                            : "") +
                       ", and --detector)");
    }
    // Zhang's method over every view where the board is found.
    Intrinsics in;
    in.width = dataset.image_width;
    in.height = dataset.image_height;
    cv::Mat K, dist;
    std::vector<cv::Mat> rvecs, tvecs;
    const cv::Size image_size(in.width, in.height);
    in.rms_px = CalibrateCamera(raws, image_size, &K, &dist, &rvecs, &tvecs);
    // Corners far from the fit are removed and the camera calibrated again.
    if (RejectFarCorners(dataset, K, dist, rvecs, tvecs, &raws, &out)) {
      if (raws.size() < 3) {
        throw InputError(dataset.manifest_path + ": only " + std::to_string(raws.size()) +
                         " views keep 4 or more corners that fit the calibrated camera; at "
                         "least 3 are needed (see the dropped views)");
      }
      in.rms_px = CalibrateCamera(raws, image_size, &K, &dist);
    }
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) in.K(r, c) = K.at<double>(r, c);
    in.dist.assign(dist.begin<double>(), dist.end<double>());
    if (!in.K.allFinite() || !std::isfinite(in.rms_px)) {
      throw InputError(dataset.manifest_path + ": camera calibration failed (non-finite result)");
    }
    out.intrinsics = in;
    out.problem.camera = PinholeCamera{in.K, in.width, in.height, in.dist};
    std::vector<RawView> kept_raws;
    for (RawView& raw : raws) {
      View v;
      v.name = dataset.ViewName(raw.index);
      v.base_from_tool = robot[raw.index];
      if (!UndistortAndPnP(raw, in, &v)) {
        out.dropped.push_back({v.name, "PnP failed on the detected corners"});
        continue;
      }
      out.problem.views.push_back(std::move(v));
      kept_raws.push_back(std::move(raw));
    }
    raws = std::move(kept_raws);
  }

  if (options.check_consistency && out.problem.views.size() >= 3) {
    // Repeatedly take the worst view; fix it by reversing the corner order
    // when that restores consistency, otherwise drop it with its pose.
    const double tol = Rad(options.consistency_tol_deg);
    Problem& p = out.problem;
    std::vector<bool> kept(p.views.size(), true);
    for (;;) {
      size_t worst = 0;
      double worst_f = 0;
      for (size_t v = 0; v < p.views.size(); ++v) {
        if (!kept[v]) continue;
        const double f = BrokenFraction(p, kept, v, tol);
        if (f > worst_f) worst_f = f, worst = v;
      }
      if (worst_f <= 0.5) break;
      bool fixed = false;
      // Only a full chessboard can be detected from the opposite corner; boards
      // with coded ids (ChArUco, AprilTag) cannot flip.
      const bool can_flip = !raws.empty() && out.intrinsics && dataset.board &&
                            dataset.board->type == "chessboard" &&
                            static_cast<int>(raws[worst].ids.size()) == dataset.board->NumCorners();
      if (can_flip) {
        View flipped = p.views[worst];
        if (UndistortAndPnP(ReverseCornerOrder(raws[worst]), *out.intrinsics, &flipped)) {
          std::swap(p.views[worst], flipped);
          if (BrokenFraction(p, kept, worst, tol) <= 0.5) {
            fixed = true;
            out.corrected.push_back({p.views[worst].name,
                                     "corner order reversed: the board was detected from the "
                                     "opposite corner (flipped), which broke motion consistency"});
          } else {
            std::swap(p.views[worst], flipped);
          }
        }
      }
      if (!fixed) {
        kept[worst] = false;
        std::ostringstream why;
        why << "breaks motion consistency: the tool and camera rotation angles differ by more "
            << options.consistency_tol_deg << " deg for " << static_cast<int>(100 * worst_f + 0.5)
            << "% of its pairs (robot pose not matching the image, or images out of order)";
        out.dropped.push_back({p.views[worst].name, why.str()});
      }
    }
    Problem filtered;
    filtered.camera = p.camera;
    for (size_t v = 0; v < p.views.size(); ++v)
      if (kept[v]) filtered.views.push_back(std::move(p.views[v]));
    out.problem = std::move(filtered);
  }

  if (out.problem.views.size() < 3) {
    throw InputError(dataset.manifest_path + ": only " + std::to_string(out.problem.views.size()) +
                     " usable views remain of " + std::to_string(out.total_views) +
                     "; at least 3 are needed (see the dropped views)");
  }
  CheckMotionNotDegenerate(out.problem, dataset.robot_pose_file);
  return out;
}

namespace {

// The problem's views with pixels undistorted by another camera model.
Problem WithCamera(const Problem& problem, const PinholeCamera& camera) {
  Problem out = problem;
  out.camera = camera;
  for (View& v : out.views) {
    if (v.raw_pixels.empty()) continue;
    std::vector<cv::Point2f> undist;
    cv::undistortPoints(ToCv(v.raw_pixels), undist, ToCv(camera.K), camera.dist, cv::noArray(),
                        ToCv(camera.K));
    for (size_t k = 0; k < undist.size(); ++k) v.pixels[k] = Vec2(undist[k].x, undist[k].y);
  }
  return out;
}

bool IsUsableTransform(const Rigid& t) {
  std::string why;
  return IsRigidMatrix(t.matrix(), 1e-6, &why);
}
}  // namespace

MethodResult RunMethod(const std::string& name, const Problem& problem,
                       const std::optional<GroundTruth>& truth, const SolverOptions& options) {
  MethodResult r;
  r.method = name;
  const std::unique_ptr<Solver> solver = SolverRegistry().Create(name);
  const SolverTraits traits = solver->Traits();
  r.form = traits.formulation;
  if (traits.needs_pixels && !problem.HasPixels()) {
    r.status = "skipped";
    r.message = "needs board corners and intrinsics; this dataset gives camera poses only";
    return r;
  }
  if (static_cast<int>(problem.views.size()) < traits.min_views) {
    r.status = "failed";
    r.message = "needs at least " + std::to_string(traits.min_views) + " views";
    return r;
  }
  std::string error;
  if (!options.IsValid(&error)) {
    r.message = "invalid options: " + error;
    return r;
  }
  Estimate estimate;
  const auto start = std::chrono::steady_clock::now();
  solver->Solve(options, problem, &estimate, &r.summary);
  r.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                  .count();
  r.message = r.summary.message;
  if (!r.summary.IsSolutionUsable()) {
    r.status = "failed";
    return r;
  }
  if (!IsUsableTransform(estimate.tool_from_cam) ||
      (estimate.base_from_target && !IsUsableTransform(*estimate.base_from_target))) {
    r.status = "failed";
    r.message = "solver returned a non-rigid or non-finite transform";
    return r;
  }
  r.base_from_target_estimated = traits.estimates_base_from_target && estimate.base_from_target;
  if (!estimate.base_from_target) {
    estimate.base_from_target = AverageBaseFromTarget(problem, estimate.tool_from_cam);
  }
  // A method that refined the camera is scored with its own camera: the raw
  // corners undistorted again by it (pose metrics use the same B_i as all).
  const Problem scored = estimate.refined_camera
                             ? WithCamera(problem, *estimate.refined_camera) : Problem();
  const Problem& p = estimate.refined_camera ? scored : problem;
  r.metrics_axxb = MetricsAXXB(p, estimate.tool_from_cam);
  r.metrics_axzb = MetricsAXZB(p, estimate.tool_from_cam, *estimate.base_from_target);
  if (truth) {
    AddAbsoluteErrors(estimate.tool_from_cam, *truth, &r.metrics_axxb);
    AddAbsoluteErrors(estimate.tool_from_cam, *truth, &r.metrics_axzb);
  }
  r.estimate = estimate;
  r.status = "ok";
  return r;
}

namespace {

// Memoised runs along the initialisation chain.
class ChainRunner {
 public:
  ChainRunner(const Problem& problem, const std::optional<GroundTruth>& truth,
              const RunOptions& options)
      : problem_(problem), truth_(truth), options_(options) {}

  const MethodResult& Run(const std::string& name) {
    auto done = results_.find(name);
    if (done != results_.end()) return done->second;
    if (!in_progress_.insert(name).second) {
      throw std::invalid_argument("initialisation chain of '" + name + "' loops back to itself");
    }
    const SolverTraits traits = SolverRegistry().Create(name)->Traits();
    SolverOptions solver_options = options_.solver;
    std::string init;
    MethodResult result;
    if (traits.needs_initial_guess) {
      init = SeedOf(name, traits);
      const MethodResult& seed = Run(init);
      if (seed.status != "ok" || !seed.estimate) {
        result.method = name;
        result.form = traits.formulation;
        result.status = seed.status == "skipped" ? "skipped" : "failed";
        result.message = "initial guess from " + init + " " + seed.status + ": " + seed.message;
      } else {
        solver_options.initial = *seed.estimate;
        solver_options.initial->refined_camera.reset();  // seeds give poses only
      }
    }
    if (result.method.empty()) result = RunMethod(name, problem_, truth_, solver_options);
    result.init = init;
    in_progress_.erase(name);
    return results_.emplace(name, std::move(result)).first->second;
  }

 private:
  // The method seeding `name`: its default, with a closed-form root replaced
  // by the chosen one (not for the chosen root itself).
  std::string SeedOf(const std::string& name, const SolverTraits& traits) const {
    const std::string& seed = traits.default_init;
    if (seed.empty()) {
      throw std::logic_error("iterative method '" + name + "' names no default_init");
    }
    if (options_.init.empty() || name == options_.init) return seed;
    const bool seed_is_root = !SolverRegistry().Create(seed)->Traits().needs_initial_guess;
    return seed_is_root ? options_.init : seed;
  }

  const Problem& problem_;
  const std::optional<GroundTruth>& truth_;
  const RunOptions& options_;
  std::map<std::string, MethodResult> results_;
  std::set<std::string> in_progress_;
};

}  // namespace

std::vector<MethodResult> RunMethods(const std::vector<std::string>& names,
                                     const Problem& problem,
                                     const std::optional<GroundTruth>& truth,
                                     const RunOptions& options) {
  if (!options.init.empty() && !SolverRegistry().Has(options.init)) {
    SolverRegistry().Create(options.init);  // throws, listing the known names
  }
  ChainRunner runner(problem, truth, options);
  std::vector<MethodResult> results;
  for (const std::string& name : names) results.push_back(runner.Run(name));
  return results;
}

}  // namespace rwhe
