// The stages PrepareProblem (pipeline.h) runs, each usable and tested alone:
//
//   DetectBoards        images -> each view's corners (BoardView), misses named
//   CalibrateFromViews  corners -> the camera by Zhang's method, with its
//                       standard deviations and the warnings of a weak fit
//   UseKnownCamera      a camera the user gave (the manifest's camera:)
//   CheckKnownCamera    ... refused when the views' own Zhang fit contradicts it
//   RejectFarCorners    corners far from the camera's reprojection removed
//   ViewPoses           corners -> undistorted pixels and cam_from_target (PnP)
//   (consistency.h)     views whose robot and camera motions disagree
//
//   rwhe::DetectionResult det = rwhe::DetectBoards(dataset, options);
//   rwhe::CameraCalibration cal = rwhe::CalibrateFromViews(det.views, 1024, 768);
//   for (const std::string& w : cal.warnings) std::cerr << w << "\n";
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "rwhe/camera.h"
#include "rwhe/camera_file.h"
#include "rwhe/dataset.h"
#include "rwhe/detector.h"
#include "rwhe/problem.h"

namespace rwhe {

// Progress of a long stage: `done` of `total` steps of `stage` ("detecting
// boards", "solving"); called with done == 0 when a stage starts and done ==
// total when it ends. May be empty.
using ProgressFn = std::function<void(const std::string& stage, size_t done, size_t total)>;

// One view's board corners as detected, before undistortion.
struct BoardView {
  size_t index = 0;  // into the dataset's views
  std::vector<int> ids;
  std::vector<Vec2> raw_pixels;  // distorted, as detected
  std::vector<Vec3> target_points;
};

struct DroppedView {
  std::string image;
  std::string reason;
};

struct CorrectedView {
  std::string image;
  std::string what;  // e.g. "corner order reversed (flipped detection)"
};

struct DetectionResult {
  std::vector<BoardView> views;      // where the board was found, in dataset order
  std::vector<DroppedView> dropped;  // the others, with the detector's reason
};

// Detects the board in every image of `dataset`. Throws InputError naming
// the file for an unreadable image or one of the wrong size; when the board
// is found in fewer than `min_views` images, with the detectors' reasons
// summarised ("12 images: chessboard with 27x17 inner corners not found");
// and early, after the first `fail_fast_after` images in a row without a
// board, with the detector's hint (Detector::ExplainMiss) when it has one,
// so that a wrong board spec costs seconds, not minutes.
struct DetectOptions {
  std::string detector = "auto";  // registered name, or auto: the one named by board.type
  DetectorOptions detector_options;
  size_t min_views = 3;
  size_t fail_fast_after = 3;  // 0: never
  // Images decoded and detected in parallel (OpenMP; 0: every core), one
  // detector per thread; results in input order, the same for any count.
  int threads = 0;
  ProgressFn progress;  // called from one thread at a time
};
DetectionResult DetectBoards(const Dataset& dataset, const DetectOptions& options);

// The camera of the problem and where it came from.
struct CameraCalibration {
  Camera camera;
  bool estimated = true;  // false: given by the user (camera: block, --intrinsics)
  std::string source;     // "Zhang's method over 12 views", or the file / manifest
  int views = 0;          // views it was fitted to, or checked on
  // Reprojection rms of the raw corners, px: of Zhang's fit, or (known
  // camera) of each view's PnP pose through the given camera.
  double rms_px = kNaN;
  // Estimated only: 1-sigma of fx fy cx cy k1 k2 p1 p2 k3, px and unitless:
  // the root of the covariance's diagonal below; empty with it.
  std::vector<double> stddev;
  // Estimated only: the 9 x 9 covariance (row-major) of fx .. k3, the
  // Gauss-Newton covariance of Zhang's fit with the views' poses
  // marginalised, sigma^2 = residual sum / (2 points - parameters); empty
  // when it could not be formed.
  std::vector<double> covariance;
  // Estimated only: how far the hand-eye result may move with the
  // intrinsics' uncertainty: the 1-sigma of X's rotation (deg) and
  // translation (mm, root of the covariance's trace) of opencv.park, the
  // covariance above propagated through PnP and the solve by finite
  // differences. NaN when not computed (no solver registered).
  double x_sensitivity_deg = kNaN;
  double x_sensitivity_mm = kNaN;
  // Estimated and weak only: the same views fitted with the distortion
  // reduced to k1 p1 p2 (k2 = k3 = 0), a model few views can support, and
  // how far X (opencv.park) moves between the two fits (NaN: not computed).
  std::optional<Camera> reduced;
  double model_shift_deg = kNaN;
  double model_shift_mm = kNaN;
  // Estimated only: what makes the estimate weak, one phrase each ("only 8
  // views", "principal point 24 px from the image centre"); PrepareProblem
  // turns them into one warning with the sensitivity above.
  std::vector<std::string> weaknesses;
  // Known only (CheckKnownCamera): the views' own estimate of the camera,
  // in the given camera's model, and the 1-sigma of fx fy cx cy and its
  // distortion terms; absent / empty when not checked.
  std::optional<Camera> refit;
  std::vector<double> refit_stddev;
  std::vector<std::string> warnings;  // a weak estimate, or a known camera that does not fit
  std::vector<std::string> notes;     // conversions and assumptions (e.g. ViSP's model)
};
const std::vector<std::string>& IntrinsicNames();  // fx fy cx cy k1 k2 p1 p2 k3

// Zhang's method (cv::calibrateCamera, k1 k2 p1 p2 k3) over the views'
// corners, with the standard deviations and the warnings of a weak fit:
// few views, a principal point far from the centre or poorly determined,
// distortion the views cannot support. Throws InputError when the fit fails.
CameraCalibration CalibrateFromViews(const std::vector<BoardView>& views, int width, int height,
                                     const std::string& source_for_errors);

// A camera the user gave; checks it against the views (PnP rms) and warns
// when it does not fit them.
CameraCalibration UseKnownCamera(const KnownCamera& known, const std::vector<BoardView>& views);

// A known camera (cal from UseKnownCamera) checked against the views' own
// estimate, as the robot's motions are checked against the camera's: one
// Zhang fit (cv::calibrateCamera) of the views, started from the given
// camera and in its model, with the Gauss-Newton covariance of
// CalibrateFromViews. A focal length, the principal point or the
// distortion's shift of the outermost corners seen that differs from the
// refit by more than 4 of its sigmas and by more than a practical floor
// (1.5% of f; 2% of the image diagonal; 2 px or 0.25% of the diagonal)
// contradicts the views: InputError naming the camera's source, what it
// gives, what the views give (1-sigma) and the fix; with
// accept_inconsistent a warning in cal->warnings instead. Fewer than 3
// views or an undetermined refit: not checked (a note). Sets cal->refit.
void CheckKnownCamera(const std::vector<BoardView>& views, bool accept_inconsistent,
                      CameraCalibration* cal);

// Corners far from the camera's reprojection of their view's PnP pose (a
// detector caught by an occluder's edge or a reflection) are removed, with
// a note in `corrected`; a view left with fewer than 4 corners drops out.
// Far: more than max(1 px, 10 robust sigmas). Returns whether anything was
// removed (an estimated camera must then be calibrated again).
bool RejectFarCorners(const Dataset& dataset, const Camera& camera, std::vector<BoardView>* views,
                      std::vector<DroppedView>* dropped, std::vector<CorrectedView>* corrected);

// Undistorted pixels (pinhole K) and cam_from_target by PnP (IPPE + LM) on
// them; false when PnP fails or gives a non-finite pose.
bool ViewPose(const BoardView& board_view, const Camera& camera, View* view);
// The PnP of ViewPose alone: cam_from_target from target points and their
// undistorted pixels through the pinhole K (IPPE, then LM).
bool PoseFromPixels(const std::vector<Vec3>& target_points, const std::vector<Vec2>& pixels,
                    const Mat3& K, Rigid* cam_from_target);
// The same optimum from a nearby start (*cam_from_target, a fraction of a
// pixel off): Gauss-Newton on the 6 pose parameters, each step halved until
// the reprojection cost does not rise, at a tenth of PoseFromPixels' time
// (cv::solvePnP's Mat copies and CvLevMarq). It ends where PoseFromPixels'
// LM ends, closer: its cost is never above LM's, which stops at FLT_EPSILON
// steps, up to ~2e-7 rad away along the pose's flattest direction
// (study_test). False when it fails (then fall back to PoseFromPixels).
bool RefinePoseFromPixels(const std::vector<Vec3>& target_points, const std::vector<Vec2>& pixels,
                          const Mat3& K, Rigid* cam_from_target);

// The same corners with the board's corner order reversed (id k <-> N-1-k):
// what a chessboard detector returns when it starts from the opposite corner.
BoardView ReverseCornerOrder(const BoardView& board_view);

// The problem's views with pixels undistorted again by another camera (the
// raw corners stay).
Problem WithCamera(const Problem& problem, const Camera& camera);

}  // namespace rwhe
