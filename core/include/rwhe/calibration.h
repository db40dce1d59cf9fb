// One calibration of a dataset from its loaded manifest to the recommended
// method: what tools/calibrate, the Python module (core/python) and the
// report (rwhe/report/calibration_report.h) share.
//
//   rwhe::CalibrationOptions options;
//   options.methods = {"opencv.park", "ceres.rp1"};
//   const rwhe::Calibration c = rwhe::CalibrateDataset(dataset, options);
//   if (c.recommendation.index >= 0) use(c.results[c.recommendation.index]);
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/outliers.h"
#include "rwhe/pipeline.h"
#include "rwhe/pose_advice.h"
#include "rwhe/recommend.h"

namespace rwhe {

struct Calibration {
  PreparedData data;                   // the problem and what preparing it found
  std::optional<ScreenResult> screen;  // absent with screen_outliers off
  PoseSetAdvice advice;
  std::vector<std::string> methods;   // those run, in order (after the leave-outs)
  std::vector<MethodResult> results;  // one per method run
  Recommendation recommendation;
};

struct CalibrationOptions {
  PrepareOptions prepare;
  // Outlier screening (rwhe/outliers.h): views that do not fit the others
  // leave the problem before the solves. Its threads follow prepare.threads.
  bool screen_outliers = true;
  // The methods to run; RunOptions as RunMethods takes them (its
  // solver.robot_noise_inverse is set from the dataset's setup, and its
  // solver.fit_board_scale from Dataset::fit_board_scale: the manifest's
  // board.fit_scale or calibrate --fit-board-scale).
  std::vector<std::string> methods;
  RunOptions run;
  // The methods are "all" registered ones: those whose
  // SolverTraits::max_views_in_all the problem's views exceed are left out
  // (rwhe/method_list.h, LeaveOutOfAll; a warning in data.warnings).
  bool methods_are_all = false;
  // Called once the problem is prepared and screened, before the solves
  // (calibrate prints its warnings there); may be empty.
  std::function<void(const Calibration&)> before_solving;
};

// PrepareProblem, the outlier screening, the pose-set advice, RunMethods
// and Recommend. Throws InputError as PrepareProblem does.
Calibration CalibrateDataset(const Dataset& dataset, const CalibrationOptions& options);

}  // namespace rwhe
