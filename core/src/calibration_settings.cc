#include "rwhe/calibration_settings.h"

#include "rwhe/camera_file.h"
#include "rwhe/method_list.h"

namespace rwhe {

CalibrationOptions MakeCalibrationOptions(const CalibrationSettings& s,
                                          const ProgressFn& progress) {
  CalibrationOptions options;
  PrepareOptions& prep = options.prepare;
  prep.detector = s.detector;
  prep.detector_options = s.detector_options;
  prep.consistency_tol_deg = s.consistency_tol_deg;
  prep.accept_inconsistent = s.accept_inconsistent;
  prep.threads = s.threads;
  prep.progress = progress;
  options.screen_outliers = !s.keep_all_views;
  options.methods = ExpandMethods(s.methods);
  options.methods_are_all = IsAllMethods(s.methods);
  options.run.init = s.init;
  options.run.solver.max_iterations = s.max_iterations;
  options.run.holdout = s.holdout ? RunOptions::Holdout::kAll : RunOptions::Holdout::kOff;
  options.run.threads = s.threads;
  options.run.max_folds = s.folds;
  return options;
}

Dataset LoadForCalibration(const std::string& manifest, const std::string& intrinsics,
                           const CalibrationSettings& settings) {
  Dataset dataset = LoadDataset(manifest);
  if (!intrinsics.empty()) SetKnownCamera(&dataset, ReadCameraFile(intrinsics));
  if (settings.fit_board_scale) dataset.fit_board_scale = true;
  return dataset;
}

}  // namespace rwhe
