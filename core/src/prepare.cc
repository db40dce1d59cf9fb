// PrepareProblem (prepare.h): the dataset's views, from its camera poses or
// from its images through the camera stages, screened for motion
// consistency, and the camera's warnings.
#include "rwhe/prepare.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

#include "rwhe/board_check.h"
#include "rwhe/cancel.h"
#include "rwhe/motion_check.h"
#include "rwhe/solve.h"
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

// What the stages know of each view besides the problem: the detected
// corners of the views kept (image datasets), and by dataset index each
// view's board pose and its corner count, for the view records.
struct ViewBook {
  std::vector<BoardView> views;  // in the order of problem.views (image datasets)
  std::map<int, Rigid> poses;    // cam_from_target of every view that has one
  std::map<int, int> corners;
};

// Pose-only data: every view with its given camera pose. `robot`: the
// robot poses in the solvers' form.
void ViewsFromPoses(const Dataset& dataset, const std::vector<Rigid>& robot, PreparedData* out,
                    ViewBook* book) {
  for (size_t i = 0; i < dataset.NumViews(); ++i) {
    View v;
    v.name = dataset.ViewName(i);
    v.dataset_index = static_cast<int>(i);
    v.base_from_tool = robot[i];
    v.cam_from_target = dataset.cam_from_target[i];
    book->poses[v.dataset_index] = v.cam_from_target;
    out->problem.views.push_back(v);
  }
}

// Image data: the boards detected, the board's layout checked, the camera
// (known or estimated, far corners removed) and each view's pose by PnP
// (the views where it fails dropped).
void ViewsFromImages(const Dataset& dataset, const PrepareOptions& options,
                     const std::vector<Rigid>& robot, PreparedData* out, ViewBook* book) {
  DetectOptions detect;
  detect.detector = options.detector;
  detect.detector_options = options.detector_options;
  detect.progress = options.progress;
  detect.threads = options.threads;
  DetectionResult det = DetectBoards(dataset, detect);
  ThrowIfCancelled();
  std::vector<BoardView> views = std::move(det.views);
  out->dropped = std::move(det.dropped);
  // A board given transposed is refused before the camera is fitted to it.
  for (std::string& note : CheckBoardLayout(dataset, views, detect)) {
    out->warnings.push_back({"board_frame", std::move(note)});
  }
  CameraCalibration cal = PrepareCamera(dataset, &views, out, options.progress);
  ThrowIfCancelled();
  out->problem.camera = cal.camera;
  if (dataset.camera) CheckKnownCamera(views, options.accept_inconsistent, &cal);
  for (const BoardView& bv : views) {
    View v;
    v.name = dataset.ViewName(bv.index);
    v.dataset_index = static_cast<int>(bv.index);
    v.base_from_tool = robot[bv.index];
    book->corners[v.dataset_index] = static_cast<int>(bv.ids.size());
    if (!ViewPose(bv, cal.camera, &v)) {
      out->dropped.push_back({v.name, "PnP failed on the detected corners"});
      continue;
    }
    book->poses[v.dataset_index] = v.cam_from_target;
    out->problem.views.push_back(std::move(v));
    book->views.push_back(bv);
  }
  out->intrinsics = std::move(cal);
}

// A view corrected (flipped) and then dropped by the loop rule is listed as
// dropped only, its reason saying it was corrected first.
void MergeCorrectedIntoDropped(PreparedData* out) {
  for (DroppedView& d : out->dropped) {
    for (auto it = out->corrected.begin(); it != out->corrected.end(); ++it) {
      if (it->image != d.image) continue;
      d.reason += " (after its correction: " + it->what + ")";
      out->corrected.erase(it);
      break;
    }
  }
}

// The screening: the motions checked (CheckMotions: data read wrongly, the
// board's scale, views swapped or given twice), then the views that break
// motion consistency fixed (a chessboard detected flipped) or dropped.
void ScreenMotions(const Dataset& dataset, const PrepareOptions& options, PreparedData* out,
                   ViewBook* book) {
  ConsistencyOptions consistency;
  consistency.angle_tol_deg = options.consistency_tol_deg;
  // Only a full chessboard can be detected from the opposite corner;
  // boards with coded ids (ChArUco, AprilTag) cannot flip.
  const std::vector<BoardView>& views = book->views;
  const auto flip = [&](size_t v, View* other) {
    if (views.empty() || !dataset.board || dataset.board->type != BoardType::kChessboard ||
        static_cast<int>(views[v].ids.size()) != dataset.board->NumCorners()) {
      return false;
    }
    *other = out->problem.views[v];
    return ViewPose(ReverseCornerOrder(views[v]), *out->problem.camera, other);
  };
  if (options.progress) options.progress("checking motion consistency", 0, 1);
  // Most pairs broken: the data are read wrongly (frame, units, setup,
  // order, angles); say how. Then the board's scale, swaps, duplicates.
  MotionCheckOptions check_options;
  check_options.accept_inconsistent = options.accept_inconsistent;
  check_options.fit_board_scale = dataset.fit_board_scale;
  check_options.camera_contradicted =
      out->intrinsics && !out->intrinsics->estimated && !out->intrinsics->warnings.empty();
  const MotionCheck check = CheckMotions(dataset, out->problem, consistency, check_options);
  out->warnings.insert(out->warnings.end(), check.warnings.begin(), check.warnings.end());
  out->board_scale = check.scale;
  // Views are judged at the board scale the motions give, so that a size
  // a few percent off drops no good view.
  consistency.camera_scale = check.camera_scale;
  if (!check.skip_screening) {
    EnforceConsistency(&out->problem, consistency, flip,
                       "corner order reversed: the board was detected from the opposite "
                       "corner (flipped), which broke motion consistency",
                       &out->dropped, &out->corrected);
    DropLoopOutliers(&out->problem, consistency, &out->dropped);
  }
  MergeCorrectedIntoDropped(out);
  if (options.progress) options.progress("checking motion consistency", 1, 1);
  for (const View& v : out->problem.views) book->poses[v.dataset_index] = v.cam_from_target;
}

// At least 3 views left, and motions that determine X.
void CheckSolvable(const Dataset& dataset, const PreparedData& out) {
  if (out.problem.views.size() < 3) {
    throw InputError(dataset.manifest_path + ": only " + std::to_string(out.problem.views.size()) +
                     " usable views remain of " + std::to_string(out.total_views) +
                     "; at least 3 are needed (see the dropped views)");
  }
  CheckMotionNotDegenerate(out.problem, dataset.robot_pose_file);
}

// The camera's warnings: an estimate's weaknesses (with how far its
// uncertainty moves X) in one warning, a known camera's misfit.
void AddCameraWarnings(const Dataset& dataset, const PrepareOptions& options, PreparedData* out) {
  CameraCalibration& cal = *out->intrinsics;
  if (cal.estimated && options.intrinsics_sensitivity) {
    const char* stage = "the intrinsics' sensitivity";
    if (options.progress) options.progress(stage, 0, 1);
    IntrinsicsSensitivity(out->problem, options.threads, &cal);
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
    out->warnings.push_back({cal.estimated ? "weak_intrinsics" : "camera_mismatch", w});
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
  ViewBook book;
  if (dataset.HasImages()) {
    ViewsFromImages(dataset, options, robot, &out, &book);
  } else {
    ViewsFromPoses(dataset, robot, &out, &book);
  }
  if (options.check_consistency) ScreenMotions(dataset, options, &out, &book);
  CheckSolvable(dataset, out);
  if (out.intrinsics) AddCameraWarnings(dataset, options, &out);
  out.views = RecordViews(dataset, out, book.poses, book.corners);
  return out;
}

}  // namespace rwhe
