// From a dataset to a Problem, the stages in order, each usable and tested
// alone from its own header:
//
//   DetectBoards        images -> each view's corners (detect_views.h)
//   CalibrateFromViews  corners -> the camera by Zhang's method, with its
//                       standard deviations and the warnings of a weak fit
//                       (intrinsics.h)
//   UseKnownCamera      a camera the user gave (the manifest's camera:)
//   CheckKnownCamera    ... refused when the views' own Zhang fit contradicts
//                       it (known_camera.h)
//   RejectFarCorners    corners far from the camera's reprojection removed
//   ViewPose            corners -> undistorted pixels and cam_from_target
//                       (PnP) (view_pose.h)
//   CheckMotions        the motions read wrongly, the board's scale, views
//                       swapped or given twice (diagnosis.h)
//   EnforceConsistency  views whose robot and camera motions disagree
//                       (consistency.h)
//
//   rwhe::PreparedData data = rwhe::PrepareProblem(dataset, rwhe::PrepareOptions());
//   for (const rwhe::Warning& w : data.warnings) std::cerr << w.message << "\n";
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rwhe/camera.h"
#include "rwhe/camera_file.h"
#include "rwhe/consistency.h"
#include "rwhe/dataset.h"
#include "rwhe/detect_views.h"
#include "rwhe/detector.h"
#include "rwhe/intrinsics.h"
#include "rwhe/known_camera.h"
#include "rwhe/pose_refine.h"
#include "rwhe/problem.h"
#include "rwhe/view_pose.h"
#include "rwhe/warning.h"

namespace rwhe {

// What PrepareProblem did with each view of the dataset, in dataset order.
struct ViewRecord {
  std::string image;  // Dataset::ViewName
  bool used = false;
  std::string reason;                    // why not used
  Rigid base_from_tool;                  // the robot's pose as the manifest gives it (metres)
  std::optional<Rigid> cam_from_target;  // PnP (or the given camera pose), when there is one
  int corners = 0;                       // board corners detected (0 for pose-only data)
};

struct PrepareOptions {
  std::string detector = "auto";  // a registered name, or auto: the one named by board.type
  DetectorOptions detector_options;
  // Motion-consistency tolerance: |angle(A_ij) - angle(B_ij)| above this
  // counts as a broken pair.
  double consistency_tol_deg = 1.0;
  bool check_consistency = true;
  // A user who knows better (calibrate --accept-inconsistent): what the
  // diagnosis would refuse (motions that disagree, a board scale or a known
  // camera that the views contradict) becomes a warning, and the run goes on.
  bool accept_inconsistent = false;
  // Estimated intrinsics: how far X moves with their 1-sigma (opencv.park,
  // 9 extra PnP and solve rounds, a few ms each).
  bool intrinsics_sensitivity = true;
  int threads = 0;      // images detected in parallel (DetectOptions::threads)
  ProgressFn progress;  // may be empty; called from one thread at a time
};

struct PreparedData {
  Problem problem;
  // The camera and its provenance; absent for pose-only data.
  std::optional<CameraCalibration> intrinsics;
  size_t total_views = 0;
  std::vector<DroppedView> dropped;
  std::vector<CorrectedView> corrected;
  std::vector<ViewRecord> views;  // every view of the dataset
  // The board's scale as the robot and camera motions see it (CheckMotions):
  // factor 1 within its sigma when the board's size is right. Invalid
  // without the consistency check or with too few rotating pairs.
  ScaleFit board_scale;
  // Things the user should know before trusting the result (a weak camera
  // estimate, a known camera that does not fit), one line each, with their
  // codes (Warning).
  std::vector<Warning> warnings;
};

// The stages above in order: the views from the camera poses (pose-only
// data) or from the images (detection, the camera, known or by Zhang's
// method with far corners rejected, PnP); the screening (CheckMotions, then
// flips fixed and misfits dropped); the degeneracy check; the camera's
// warnings. Throws InputError for unusable input (missing images, too few
// usable views, ...).
PreparedData PrepareProblem(const Dataset& dataset, const PrepareOptions& options);

}  // namespace rwhe
