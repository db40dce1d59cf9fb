#include "rwhe/calibration.h"

#include <algorithm>

#include "rwhe/cancel.h"

namespace rwhe {

Calibration CalibrateDataset(const Dataset& dataset, const CalibrationOptions& options) {
  Calibration c;
  const ProgressFn& progress = options.prepare.progress;
  c.data = PrepareProblem(dataset, options.prepare);
  ThrowIfCancelled();  // rwhe/cancel.h: the stages check it between their steps
  if (options.screen_outliers) {
    ScreenOptions screen_options;
    screen_options.threads = options.prepare.threads;
    if (progress) progress("screening the views", 0, 1);
    c.screen = DropOutlierViews(&c.data, screen_options);
    if (progress) progress("screening the views", 1, 1);
    if (!c.screen->note.empty())
      c.data.warnings.push_back({"outlier_screening", "outlier screening: " + c.screen->note});
  }
  c.methods = options.methods;
  if (options.methods_are_all && c.data.problem.views.size() > kVispAllViews) {
    const auto visp = std::find(c.methods.begin(), c.methods.end(), "visp.handeye");
    if (visp != c.methods.end()) {
      c.methods.erase(visp);
      c.data.warnings.push_back(
          {"method_left_out",
           "visp.handeye left out of --methods all with " +
               std::to_string(c.data.problem.views.size()) + " views (more than " +
               std::to_string(kVispAllViews) +
               "): ViSP's solve time grows as the 4th power of the views (minutes at 300); name "
               "it in --methods to run it"});
    }
  }
  c.advice = AdvisePoseSet(c.data.problem);
  ThrowIfCancelled();
  if (options.before_solving) options.before_solving(c);
  RunOptions run = options.run;
  // Robot noise is in the file's base_from_tool; eye-to-hand solvers see its inverse.
  run.solver.robot_noise_inverse = dataset.setup == Setup::kEyeToHand;
  // The board's scale as one more unknown (ceres.*; the closed forms solve
  // at the manifest's size and seed them). Dataset::fit_board_scale is the
  // switch PrepareProblem sees too; a caller's run.solver setting stands.
  run.solver.fit_board_scale = run.solver.fit_board_scale || dataset.fit_board_scale;
  c.results = RunMethods(c.methods, c.data.problem, dataset.ground_truth, run, progress);
  c.recommendation = Recommend(c.results, c.data.problem.HasPixels());
  return c;
}

}  // namespace rwhe
