// What a calibration is asked with at a front door, in one place: the flags
// of tools/calibrate (bound by tools/common/calibrate_flags.h) and the
// arguments of the Python module's calibrate() and calibrate_poses() fill a
// CalibrationSettings, and both get their CalibrationOptions from it.
//
//   rwhe::CalibrationSettings s;
//   s.methods = rwhe::SplitMethodList("opencv.park,ceres.rp1");
//   const rwhe::Dataset d = rwhe::LoadForCalibration("dataset.yaml", "", s);
//   const rwhe::Calibration c = rwhe::CalibrateDataset(d, rwhe::MakeCalibrationOptions(s));
#pragma once

#include <string>
#include <vector>

#include "rwhe/calibration.h"

namespace rwhe {

struct CalibrationSettings {
  // Names, "all" or "study" (rwhe/method_list.h); "all" alone leaves out
  // the methods too slow for the problem's size (LeaveOutOfAll).
  std::vector<std::string> methods = {"all"};
  std::string detector = "auto";  // or a registered detector's name
  DetectorOptions detector_options;
  double consistency_tol_deg = PrepareOptions().consistency_tol_deg;
  bool accept_inconsistent = false;
  bool keep_all_views = false;   // no outlier screening
  bool fit_board_scale = false;  // as the manifest's board.fit_scale: true
  std::string init = RunOptions().init;
  int max_iterations = SolverOptions().max_iterations;
  bool holdout = true;
  int folds = 10;  // RunOptions::max_folds
  int threads = 1;
};

// The options CalibrateDataset takes (the methods expanded: throws the
// registry's std::invalid_argument on an unknown name); progress may be
// empty.
CalibrationOptions MakeCalibrationOptions(const CalibrationSettings& settings,
                                          const ProgressFn& progress = ProgressFn());

// LoadDataset(manifest), the camera file `intrinsics` (none when empty) as
// its known camera, and the settings' fit_board_scale.
Dataset LoadForCalibration(const std::string& manifest, const std::string& intrinsics,
                           const CalibrationSettings& settings);

}  // namespace rwhe
