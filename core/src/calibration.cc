#include "rwhe/calibration.h"

#include <utility>

#include "rwhe/cancel.h"
#include "rwhe/method_list.h"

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
  if (options.methods_are_all) {
    for (Warning& w : LeaveOutOfAll(c.data.problem.views.size(), &c.methods))
      c.data.warnings.push_back(std::move(w));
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
