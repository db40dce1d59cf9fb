#include "rwhe/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <functional>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

#include "rwhe/board_check.h"
#include "rwhe/cancel.h"
#include "rwhe/diagnosis.h"
#include "text.h"

namespace rwhe {

namespace {

// The camera stage: a known camera, or Zhang's method over the detected
// views; far corners are removed (and an estimated camera fitted again).
CameraCalibration PrepareCamera(const Dataset& dataset, std::vector<BoardView>* views,
                                PreparedData* out, const ProgressFn& progress) {
  const char* stage = dataset.camera ? "checking the known camera" : "calibrating the camera";
  if (progress) progress(stage, 0, 1);
  auto fit = [&]() {
    return dataset.camera ? UseKnownCamera(*dataset.camera, *views)
                          : CalibrateFromViews(*views, dataset.image_width, dataset.image_height,
                                               dataset.manifest_path);
  };
  CameraCalibration cal = fit();
  if (RejectFarCorners(dataset, cal.camera, views, &out->dropped, &out->corrected)) {
    if (views->size() < 3) {
      throw InputError(dataset.manifest_path + ": only " + std::to_string(views->size()) +
                       " views keep 4 or more corners that fit the camera; at least 3 are "
                       "needed (see the dropped views)");
    }
    cal = fit();
  }
  if (progress) progress(stage, 1, 1);
  return cal;
}

// X by rwhe.park (Park-Martin in Eigen: OpenCV's Park to 1e-14, a hundredth
// of its time) with every view's pose recomputed through `camera`, a camera
// near the problem's: each pose refined from the problem's by Gauss-Newton
// (RefinePoseFromPixels; IPPE + LM where that fails). False when the method
// is not registered or fails.
bool SolveThrough(const Problem& problem, const Camera& camera, Rigid* x) {
  const std::string method = "rwhe.park";
  if (!SolverRegistry().Has(method)) return false;
  Problem p = WithCamera(problem, camera);
  for (View& v : p.views) {
    if (v.raw_pixels.empty()) return false;
    if (!RefinePoseFromPixels(v.target_points, v.pixels, camera.K, &v.cam_from_target) &&
        !PoseFromPixels(v.target_points, v.pixels, camera.K, &v.cam_from_target)) {
      return false;
    }
  }
  // Only X is wanted: SolveMethod, not RunMethod, whose scoring of the
  // result (the AX=XB and AX=ZB metrics and each view's error) was half of
  // this function's CPU.
  const MethodResult r = SolveMethod(method, p, SolverOptions());
  if (r.status != MethodStatus::kOk) return false;
  *x = r.estimate->tool_from_cam;
  return true;
}

// How far X (rwhe.park) may move with the intrinsics' uncertainty: the
// Jacobian of X (rotation vector, translation) with respect to the 9
// intrinsics by central differences at a tenth of their sigma, the views'
// poses recomputed through each perturbed camera, and the covariance
// propagated through it. The 18 perturbed solves run on `threads`.
void IntrinsicsSensitivity(const Problem& problem, int threads, CameraCalibration* cal) {
  const auto solve = [&](const Camera& camera, Rigid* x) {
    return SolveThrough(problem, camera, x);
  };
  Rigid x0;
  if (!solve(cal->camera, &x0)) return;
  if (cal->reduced) {
    Rigid xr;
    if (solve(*cal->reduced, &xr)) {
      cal->model_shift_deg = Deg(GeodesicAngle(xr.linear(), x0.linear()));
      cal->model_shift_mm = 1e3 * (xr.translation() - x0.translation()).norm();
    }
  }
  if (cal->stddev.size() < 9 || cal->covariance.size() != 81) return;
  // X moved by intrinsic j / 2 (+h for even j, -h for odd), or unset on
  // failure.
  using Delta = std::optional<Eigen::Matrix<double, 6, 1>>;
  const auto perturbed = [&](int j) -> Delta {
    const int k = j / 2;
    const double h = 0.1 * cal->stddev[k];
    if (!(h > 0)) return std::nullopt;
    Camera c = cal->camera;
    const double step = j % 2 == 0 ? h : -h;
    if (k < 4) {
      const int r = k == 1 || k == 3, col = k < 2 ? r : 2;
      c.K(r, col) += step;
    } else {
      c.dist.resize(std::max<size_t>(c.dist.size(), 5), 0.0);
      c.dist[k - 4] += step;
    }
    Rigid x;
    if (!solve(c, &x)) return std::nullopt;
    Eigen::Matrix<double, 6, 1> d;
    d.head<3>() = AxisAngleFromRotation(x0.linear().transpose() * x.linear());
    d.tail<3>() = x.translation() - x0.translation();
    return d;
  };
  std::vector<Delta> delta(18);
  std::exception_ptr failure;  // rethrown after the loop, which must not throw
  const std::atomic<bool>* cancel = CancelFlag();
#pragma omp parallel for schedule(dynamic) num_threads(threads > 0 ? threads : 1)
  for (int j = 0; j < 18; ++j) {
    try {
      const CancelScope scope(cancel);
      ThrowIfCancelled();
      delta[j] = perturbed(j);
    } catch (...) {
#pragma omp critical(rwhe_sensitivity_failure)
      if (!failure) failure = std::current_exception();
    }
  }
  if (failure) std::rethrow_exception(failure);
  Eigen::Matrix<double, 6, 9> jac;
  for (int k = 0; k < 9; ++k) {
    const double h = 0.1 * cal->stddev[k];
    if (!(h > 0)) {
      jac.col(k).setZero();
      continue;
    }
    if (!delta[2 * k] || !delta[2 * k + 1]) return;
    jac.col(k) = (*delta[2 * k] - *delta[2 * k + 1]) / (2 * h);
  }
  const Eigen::Map<const Eigen::Matrix<double, 9, 9, Eigen::RowMajor>> cov(cal->covariance.data());
  const Eigen::Matrix<double, 6, 6> cov_x = jac * cov * jac.transpose();
  if (!cov_x.allFinite()) return;
  cal->x_sensitivity_deg = Deg(std::sqrt(std::max(0.0, cov_x.topLeftCorner<3, 3>().trace())));
  cal->x_sensitivity_mm = 1e3 * std::sqrt(std::max(0.0, cov_x.bottomRightCorner<3, 3>().trace()));
}

// One warning out of an estimate's weaknesses.
std::string WeakIntrinsicsWarning(const Dataset& dataset, const CameraCalibration& cal) {
  std::string what;
  for (size_t i = 0; i < cal.weaknesses.size(); ++i) {
    what += (i == 0 ? "" : i + 1 == cal.weaknesses.size() ? " and " : ", ") + cal.weaknesses[i];
  }
  std::string out = "the intrinsics estimated from the hand-eye views are weak (" + what + ")";
  if (std::isfinite(cal.x_sensitivity_deg)) {
    out += "; with their uncertainty the result may move by about " +
           FixedText(cal.x_sensitivity_deg, 3) + " deg / " + FixedText(cal.x_sensitivity_mm, 2) +
           " mm (1 sigma), more if the lens model itself does not fit";
  } else {
    out += "; how far that moves the result cannot be bounded from their covariance";
  }
  if (std::isfinite(cal.model_shift_deg)) {
    out += "; fitting only k1 p1 p2 of the distortion moves it by " +
           FixedText(cal.model_shift_deg, 3) + " deg / " + FixedText(cal.model_shift_mm, 2) + " mm";
  }
  out += ": supply the camera's calibrated intrinsics with a 'camera:' block in " +
         dataset.manifest_path + " or calibrate --intrinsics FILE";
  return out;
}

std::vector<ViewRecord> RecordViews(const Dataset& dataset, const PreparedData& out,
                                    const std::map<int, Rigid>& poses,
                                    const std::map<int, int>& corners) {
  std::map<std::string, std::string> reasons;
  for (const DroppedView& d : out.dropped) reasons[d.image] = d.reason;
  std::set<int> used;
  for (const View& v : out.problem.views) used.insert(v.dataset_index);
  std::vector<ViewRecord> records;
  for (size_t i = 0; i < dataset.NumViews(); ++i) {
    ViewRecord r;
    r.image = dataset.ViewName(i);
    r.used = used.count(static_cast<int>(i)) > 0;
    if (!r.used) {
      auto it = reasons.find(r.image);
      r.reason = it != reasons.end() ? it->second : "not used";
    }
    r.base_from_tool = dataset.base_from_tool[i];
    if (auto it = poses.find(static_cast<int>(i)); it != poses.end())
      r.cam_from_target = it->second;
    if (auto it = corners.find(static_cast<int>(i)); it != corners.end()) r.corners = it->second;
    records.push_back(std::move(r));
  }
  return records;
}

}  // namespace

namespace {

// No robot reaches, and no camera sees a board at, 100 m: a translation
// beyond it is a units or format mistake, refused before any solver meets
// numbers of a magnitude it was not built for (ViSP's GSL SVD aborts the
// process on 1e100).
constexpr double kMaxTranslationM = 100.0;

void CheckMagnitudes(const std::vector<Rigid>& poses, const std::string& file,
                     const std::string& what, const Dataset& dataset) {
  for (size_t i = 0; i < poses.size(); ++i) {
    const double t = poses[i].translation().norm();
    if (!(t <= kMaxTranslationM)) {
      std::ostringstream s;
      s << (file.empty() ? dataset.manifest_path : file) << ": " << what << " of "
        << dataset.ViewName(i) << " is " << std::setprecision(3) << t
        << " m from the origin, more than " << kMaxTranslationM << " m: "
        << (t <= 1e3 * kMaxTranslationM ? "the numbers look like millimetres: set units: mm in "
                                          "the manifest's pose block"
                                        : "check the pose file's units and format");
      throw InputError(s.str());
    }
  }
}

}  // namespace

PreparedData PrepareProblem(const Dataset& dataset, const PrepareOptions& options) {
  PreparedData out;
  out.total_views = dataset.NumViews();
  CheckMagnitudes(dataset.base_from_tool, dataset.robot_pose_file, "the robot pose", dataset);
  CheckMagnitudes(dataset.cam_from_target, dataset.camera_pose_file, "the camera pose", dataset);
  // Solvers always see the eye-in-hand form A_i X B_i = Z (eye-to-hand with
  // A_i = tool_from_base_i, X = base_from_cam, Z = tool_from_target);
  // nothing needs undoing on the result.
  const std::vector<Rigid> robot = dataset.SolverRobotPoses();
  std::vector<BoardView> views;  // image datasets: the detected corners
  std::map<int, Rigid> poses;    // cam_from_target of every view that has one
  std::map<int, int> corners;
  if (!dataset.HasImages()) {
    for (size_t i = 0; i < dataset.NumViews(); ++i) {
      View v;
      v.name = dataset.ViewName(i);
      v.dataset_index = static_cast<int>(i);
      v.base_from_tool = robot[i];
      v.cam_from_target = dataset.cam_from_target[i];
      poses[v.dataset_index] = v.cam_from_target;
      out.problem.views.push_back(v);
    }
  } else {
    DetectOptions detect;
    detect.detector = options.detector;
    detect.detector_options = options.detector_options;
    detect.progress = options.progress;
    detect.threads = options.threads;
    DetectionResult det = DetectBoards(dataset, detect);
    ThrowIfCancelled();
    views = std::move(det.views);
    out.dropped = std::move(det.dropped);
    // A board given transposed is refused before the camera is fitted to it.
    for (std::string& note : CheckBoardLayout(dataset, views, detect)) {
      out.warnings.push_back({"board_frame", std::move(note)});
    }
    CameraCalibration cal = PrepareCamera(dataset, &views, &out, options.progress);
    ThrowIfCancelled();
    out.problem.camera = cal.camera;
    if (dataset.camera) CheckKnownCamera(views, options.accept_inconsistent, &cal);
    std::vector<BoardView> posed;
    for (const BoardView& bv : views) {
      View v;
      v.name = dataset.ViewName(bv.index);
      v.dataset_index = static_cast<int>(bv.index);
      v.base_from_tool = robot[bv.index];
      corners[v.dataset_index] = static_cast<int>(bv.ids.size());
      if (!ViewPose(bv, cal.camera, &v)) {
        out.dropped.push_back({v.name, "PnP failed on the detected corners"});
        continue;
      }
      poses[v.dataset_index] = v.cam_from_target;
      out.problem.views.push_back(std::move(v));
      posed.push_back(bv);
    }
    views = std::move(posed);
    out.intrinsics = std::move(cal);
  }

  if (options.check_consistency) {
    ConsistencyOptions consistency;
    consistency.angle_tol_deg = options.consistency_tol_deg;
    // Only a full chessboard can be detected from the opposite corner;
    // boards with coded ids (ChArUco, AprilTag) cannot flip.
    const auto flip = [&](size_t v, View* other) {
      if (views.empty() || !dataset.board || dataset.board->type != BoardType::kChessboard ||
          static_cast<int>(views[v].ids.size()) != dataset.board->NumCorners()) {
        return false;
      }
      *other = out.problem.views[v];
      return ViewPose(ReverseCornerOrder(views[v]), *out.problem.camera, other);
    };
    if (options.progress) options.progress("checking motion consistency", 0, 1);
    // Most pairs broken: the data are read wrongly (frame, units, setup,
    // order, angles); say how. Then the board's scale, swaps, duplicates.
    MotionCheckOptions check_options;
    check_options.accept_inconsistent = options.accept_inconsistent;
    check_options.fit_board_scale = dataset.fit_board_scale;
    check_options.camera_contradicted =
        out.intrinsics && !out.intrinsics->estimated && !out.intrinsics->warnings.empty();
    const MotionCheck check = CheckMotions(dataset, out.problem, consistency, check_options);
    out.warnings.insert(out.warnings.end(), check.warnings.begin(), check.warnings.end());
    out.board_scale = check.scale;
    // Views are judged at the board scale the motions give, so that a size
    // a few percent off drops no good view.
    consistency.camera_scale = check.camera_scale;
    if (!check.skip_screening) {
      EnforceConsistency(&out.problem, consistency, flip,
                         "corner order reversed: the board was detected from the opposite "
                         "corner (flipped), which broke motion consistency",
                         &out.dropped, &out.corrected);
      DropLoopOutliers(&out.problem, consistency, &out.dropped);
    }
    // A view corrected (flipped) and then dropped by the loop rule is
    // listed as dropped only, its reason saying it was corrected first.
    for (DroppedView& d : out.dropped) {
      for (auto it = out.corrected.begin(); it != out.corrected.end(); ++it) {
        if (it->image != d.image) continue;
        d.reason += " (after its correction: " + it->what + ")";
        out.corrected.erase(it);
        break;
      }
    }
    if (options.progress) options.progress("checking motion consistency", 1, 1);
    for (const View& v : out.problem.views) poses[v.dataset_index] = v.cam_from_target;
  }

  if (out.problem.views.size() < 3) {
    throw InputError(dataset.manifest_path + ": only " + std::to_string(out.problem.views.size()) +
                     " usable views remain of " + std::to_string(out.total_views) +
                     "; at least 3 are needed (see the dropped views)");
  }
  CheckMotionNotDegenerate(out.problem, dataset.robot_pose_file);

  if (out.intrinsics) {
    CameraCalibration& cal = *out.intrinsics;
    if (cal.estimated && options.intrinsics_sensitivity) {
      const char* stage = "the intrinsics' sensitivity";
      if (options.progress) options.progress(stage, 0, 1);
      IntrinsicsSensitivity(out.problem, options.threads, &cal);
      if (options.progress) options.progress(stage, 1, 1);
    }
    // The uncertainty itself is a weakness when it moves X by more than the
    // closed-form methods' typical error on good data (the study's datasets
    // stay under 0.5 mm and 0.02 deg; CS_synthetic_1, 15 views, 1.9 mm).
    if (cal.x_sensitivity_mm > 1.0 || cal.x_sensitivity_deg > 0.1) {
      cal.weaknesses.push_back("an uncertainty that alone moves X by more than 1 mm or 0.1 deg");
    }
    if (!cal.weaknesses.empty()) cal.warnings.push_back(WeakIntrinsicsWarning(dataset, cal));
    // An estimate's warning says it is weak; a known camera's, that it does not fit.
    for (const std::string& w : cal.warnings)
      out.warnings.push_back({cal.estimated ? "weak_intrinsics" : "camera_mismatch", w});
  }
  out.views = RecordViews(dataset, out, poses, corners);
  return out;
}

namespace {

bool IsUsableTransform(const Rigid& t) {
  std::string why;
  return IsRigidMatrix(t.matrix(), 1e-6, &why);
}
}  // namespace

const char* MethodStatusName(MethodStatus s) {
  switch (s) {
    case MethodStatus::kOk:
      return "ok";
    case MethodStatus::kFailed:
      return "failed";
    case MethodStatus::kSkipped:
      return "skipped";
  }
  return "?";
}

namespace {

// SolveMethod's work; a throwing solver (a plugin's, or ours on an input
// its checks missed) is caught by SolveMethod.
MethodResult SolveMethodOrThrow(const std::string& name, const Problem& problem,
                                const SolverOptions& options) {
  MethodResult r;
  r.method = name;
  const std::unique_ptr<Solver> solver = SolverRegistry().Create(name);
  const SolverTraits traits = solver->Traits();
  r.form = traits.formulation;
  if (traits.needs_pixels && !problem.HasPixels()) {
    r.status = MethodStatus::kSkipped;
    r.message = "needs board corners and intrinsics; this dataset gives camera poses only";
    return r;
  }
  if (static_cast<int>(problem.views.size()) < traits.min_views) {
    r.status = MethodStatus::kFailed;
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
  r.time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  r.message = r.summary.message;
  if (!r.summary.IsSolutionUsable()) {
    r.status = MethodStatus::kFailed;
    return r;
  }
  if (!IsUsableTransform(estimate.tool_from_cam) ||
      (estimate.base_from_target && !IsUsableTransform(*estimate.base_from_target))) {
    r.status = MethodStatus::kFailed;
    r.message = "solver returned a non-rigid or non-finite transform";
    return r;
  }
  r.base_from_target_estimated = traits.estimates_base_from_target && estimate.base_from_target;
  if (estimate.refined_camera) {
    if (const std::string why = estimate.refined_camera->CheckModel(); !why.empty()) {
      r.status = MethodStatus::kFailed;
      r.message = "solver returned an unusable camera: " + why;
      return r;
    }
  }
  if (!estimate.base_from_target) {
    // With a fitted board scale, the camera poses of the board it found.
    estimate.base_from_target = AverageBaseFromTarget(
        estimate.board_scale ? ScaleBoard(problem, *estimate.board_scale) : problem,
        estimate.tool_from_cam);
  }
  r.estimate = estimate;
  r.status = MethodStatus::kOk;
  return r;
}

}  // namespace

MethodResult SolveMethod(const std::string& name, const Problem& problem,
                         const SolverOptions& options) {
  // An unknown name is the caller's mistake, not the method's: it throws.
  if (!SolverRegistry().Has(name)) SolverRegistry().Create(name);
  std::string why;
  try {
    return SolveMethodOrThrow(name, problem, options);
  } catch (const Cancelled&) {
    throw;  // not the method's failure: the caller stopped (rwhe/cancel.h)
  } catch (const std::exception& e) {
    why = std::string("the solver threw an exception: ") + e.what();
  } catch (...) {
    why = "the solver threw an exception that is not a std::exception";
  }
  MethodResult r;
  r.method = name;
  r.status = MethodStatus::kFailed;
  r.message = why;
  return r;
}

MethodResult RunMethod(const std::string& name, const Problem& problem,
                       const std::optional<GroundTruth>& truth, const SolverOptions& options) {
  MethodResult r = SolveMethod(name, problem, options);
  if (r.status != MethodStatus::kOk) return r;
  const Estimate& estimate = *r.estimate;
  // A method that refined the camera is scored with its own camera: the raw
  // corners undistorted again by it (pose metrics use the same B_i as all).
  // A method that fitted the board scale is scored on the board it found.
  const bool rescored = estimate.refined_camera || estimate.board_scale;
  Problem scored;
  if (rescored) {
    scored = estimate.refined_camera ? WithCamera(problem, *estimate.refined_camera) : problem;
    if (estimate.board_scale) scored = ScaleBoard(scored, *estimate.board_scale);
  }
  const Problem& p = rescored ? scored : problem;
  r.metrics_axxb = MetricsAXXB(p, estimate.tool_from_cam);
  r.metrics_axzb = MetricsAXZB(p, estimate.tool_from_cam, *estimate.base_from_target);
  r.view_rrmse_px = PerViewRrmse(p, r.form, estimate.tool_from_cam, *estimate.base_from_target);
  if (truth) {
    AddAbsoluteErrors(estimate.tool_from_cam, *truth, &r.metrics_axxb);
    AddAbsoluteErrors(estimate.tool_from_cam, *truth, &r.metrics_axzb);
  }
  // A rigid, finite X and Z with errors that are not finite (an input of
  // absurd magnitude): no number of such a result can be trusted.
  for (const Metrics* m : {&r.metrics_axxb, &r.metrics_axzb}) {
    const bool finite = std::isfinite(m->e_rR_deg) && std::isfinite(m->e_rt_mm) &&
                        (!p.HasPixels() || std::isfinite(m->rrmse_px)) &&
                        (!truth || (std::isfinite(m->e_aR_deg) && std::isfinite(m->e_at_mm)));
    if (!finite) {
      r.status = MethodStatus::kFailed;
      r.message = "its error metrics are not finite (check the input's magnitudes and units)";
      r.estimate.reset();
      return r;
    }
  }
  return r;
}

namespace {

// Memoised runs along the initialisation chain.
class ChainRunner {
 public:
  ChainRunner(const Problem& problem, const std::optional<GroundTruth>& truth,
              const RunOptions& options)
      : problem_(problem), truth_(truth), options_(options) {}

  // Runs `names` and their seeds, each as soon as its seed is done, on
  // `threads` (OpenMP tasks with the seed as dependency): results do not
  // depend on `threads`. An exception in a method is rethrown here.
  void Run(const std::vector<std::string>& names, int threads) {
    std::map<std::string, int> depth;
    std::map<std::string, std::string> seed_of;
    std::set<std::string> in_progress;
    const std::function<int(const std::string&)> depth_of = [&](const std::string& name) {
      const auto known = depth.find(name);
      if (known != depth.end()) return known->second;
      if (!in_progress.insert(name).second) {
        throw std::invalid_argument("initialisation chain of '" + name + "' loops back to itself");
      }
      const SolverTraits traits = SolverRegistry().Create(name)->Traits();
      int d = 0;
      if (traits.needs_initial_guess) {
        seed_of[name] = SeedOf(name, traits);
        d = depth_of(seed_of[name]) + 1;
      }
      in_progress.erase(name);
      return depth[name] = d;
    };
    for (const std::string& name : names) depth_of(name);
    // Seeds before what they seed; the slots exist before the tasks, which
    // write their own and read their seed's while the map keeps its shape.
    std::vector<std::pair<int, std::string>> order;
    for (const auto& [name, d] : depth) order.emplace_back(d, name);
    std::sort(order.begin(), order.end());
    for (const auto& item : order) results_[item.second];
    std::exception_ptr failure;
    const MethodResult no_seed;  // what a root's task "waits" for: nothing writes it
    const std::atomic<bool>* cancel = CancelFlag();  // passed on to the tasks
#pragma omp parallel num_threads(threads > 0 ? threads : 1)
#pragma omp single
    for (const auto& item : order) {
      const std::string* name = &item.second;
      MethodResult* own = &results_.at(*name);
      const auto seed = seed_of.find(*name);
      const MethodResult* after = seed == seed_of.end() ? &no_seed : &results_.at(seed->second);
      // clang-format off
#pragma omp task firstprivate(name, own, after, cancel) shared(failure) depend(in: *after) depend(out: *own)
      // clang-format on
      {
        (void)after;  // only in the dependency
        try {
          const CancelScope scope(cancel);
          ThrowIfCancelled();
          *own = Compute(*name, SolverRegistry().Create(*name)->Traits());
        } catch (...) {
#pragma omp critical(rwhe_chain_failure)
          if (!failure) failure = std::current_exception();
        }
      }
    }
    if (failure) std::rethrow_exception(failure);
  }

  const MethodResult& Result(const std::string& name) const { return results_.at(name); }

 private:
  // One method, its seed (if any) already in results_.
  MethodResult Compute(const std::string& name, const SolverTraits& traits) const {
    SolverOptions solver_options = options_.solver;
    std::string init;
    MethodResult result;
    if (traits.needs_initial_guess) {
      init = SeedOf(name, traits);
      const MethodResult& seed = results_.at(init);
      if (seed.status != MethodStatus::kOk || !seed.estimate) {
        result.method = name;
        result.form = traits.formulation;
        result.status =
            seed.status == MethodStatus::kSkipped ? MethodStatus::kSkipped : MethodStatus::kFailed;
        result.message = "initial guess from " + init + " " + MethodStatusName(seed.status) + ": " +
                         seed.message;
      } else {
        solver_options.initial = *seed.estimate;
        solver_options.initial->refined_camera.reset();  // seeds give poses only
        solver_options.initial->uncertainty.reset();
        solver_options.initial->pixel_sigma.reset();
      }
    }
    if (result.method.empty()) result = RunMethod(name, problem_, truth_, solver_options);
    result.init = init;
    return result;
  }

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
};

}  // namespace

std::vector<MethodResult> RunMethods(const std::vector<std::string>& names, const Problem& problem,
                                     const std::optional<GroundTruth>& truth,
                                     const RunOptions& options, const ProgressFn& progress) {
  // The chain's root is needed (and must be known) only when an iterative
  // method is asked for: closed-form methods alone run without it, e.g. in a
  // program that links one solver plugin.
  const bool seeded = std::any_of(names.begin(), names.end(), [](const std::string& name) {
    return SolverRegistry().Create(name)->Traits().needs_initial_guess;
  });
  if (seeded && !options.init.empty() && !SolverRegistry().Has(options.init)) {
    SolverRegistry().Create(options.init);  // throws, listing the known names
  }
  ChainRunner runner(problem, truth, options);
  std::vector<MethodResult> results;
  if (progress) progress("solving", 0, names.size());
  runner.Run(names, options.threads);
  ThrowIfCancelled();
  for (const std::string& name : names) results.push_back(runner.Result(name));
  if (progress) progress("solving", names.size(), names.size());
  if (options.holdout != RunOptions::Holdout::kOff) {
    std::vector<HoldoutJob> jobs;
    std::vector<size_t> of_job;
    for (size_t k = 0; k < results.size(); ++k) {
      const MethodResult& r = results[k];
      const bool wanted =
          options.holdout == RunOptions::Holdout::kAll || (r.estimate && !r.estimate->uncertainty);
      if (r.status == MethodStatus::kOk && wanted) {
        jobs.push_back({r.method, *r.estimate, r.time_ms});
        of_job.push_back(k);
      }
    }
    if (progress) progress("held-out views", 0, jobs.size());
    std::vector<HoldoutResult> held_out =
        LeaveViewsOut(jobs, problem, options.solver, options.threads, options.max_folds);
    ThrowIfCancelled();
    for (size_t j = 0; j < jobs.size(); ++j) results[of_job[j]].holdout = std::move(held_out[j]);
    if (progress) progress("held-out views", jobs.size(), jobs.size());
  }
  for (MethodResult& r : results) {
    if (r.estimate) r.uncertainty_jacobian = r.estimate->uncertainty;
    r.uncertainty =
        r.holdout && r.holdout->jackknife ? r.holdout->jackknife : r.uncertainty_jacobian;
  }
  return results;
}

}  // namespace rwhe
