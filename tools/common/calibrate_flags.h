// calibrate's flags for the calibration itself (--methods, --detector,
// --init, --folds, ...) bound to one rwhe::CalibrationSettings
// (rwhe/calibration_settings.h), the structure the Python module fills from
// its arguments: the mapping to CalibrationOptions is core's.
//
//   rwhe_tools::CalibrateFlags flags;
//   flags.Add(app);
//   ... Parse ...
//   const rwhe::CalibrationSettings s = flags.Settings();   // throws on bad values
#pragma once

#include <CLI/CLI.hpp>
#include <algorithm>
#include <string>
#include <thread>

#include "rwhe/calibration_settings.h"
#include "rwhe/method_list.h"
#include "tool_main.h"

namespace rwhe_tools {

struct CalibrateFlags {
  rwhe::CalibrationSettings settings = DefaultSettings();
  std::string methods = "all";
  std::string corner_refine = "model";
  bool no_holdout = false;

  static rwhe::CalibrationSettings DefaultSettings() {
    rwhe::CalibrationSettings s;
    s.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    return s;
  }

  void Add(CLI::App& app) {
    AddMethodFlags(app);
    AddDetectionFlags(app);
    AddCheckFlags(app);
    AddRunFlags(app);
  }

  // The settings as given (the method names not expanded yet: --plugin may
  // add some); InputError on 1 or 2 folds.
  rwhe::CalibrationSettings Settings() const {
    if (settings.folds == 1 || settings.folds == 2) {
      throw rwhe::InputError("--folds must be 0 (one view left out at a time) or at least 3, got " +
                             std::to_string(settings.folds));
    }
    rwhe::CalibrationSettings s = settings;
    s.methods = rwhe::SplitMethodList(methods);
    s.detector_options.corner_refinement =
        corner_refine == "model" ? rwhe::DetectorOptions::CornerRefinement::kModel
                                 : rwhe::DetectorOptions::CornerRefinement::kCornerSubPix;
    s.holdout = !no_holdout;
    return s;
  }

 private:
  void AddMethodFlags(CLI::App& app) {
    app.add_option("--methods", methods, "all, or a comma-separated list of method names");
    app.add_option("--init", settings.init,
                   "closed-form method at the root of the iterative methods' initialisation "
                   "chain (default rwhe.shah; the study used opencv.li)");
    app.add_option("--max-iterations", settings.max_iterations,
                   "iterative methods: iteration limit")
        ->check(CLI::Range(1, 1000000));
  }

  void AddDetectionFlags(CLI::App& app) {
    app.add_option("--detector", settings.detector,
                   "board detector, or auto (default): the one named by board.type");
    app.add_flag("--sb", settings.detector_options.chessboard.use_sb,
                 "chessboard: use OpenCV's SB detector (slower)");
    app.add_option("--subpix-fraction", settings.detector_options.chessboard.subpix_window_fraction,
                   "chessboard: cornerSubPix half-window as a fraction of the imaged square "
                   "(capped below half a square)")
        ->check(CLI::Range(0.01, 0.5));
    app.add_option("--corner-refine", corner_refine,
                   "chessboard: final sub-pixel step, model (a blurred X-junction fitted to each "
                   "corner, default) or cornersubpix (cv::cornerSubPix alone)")
        ->check(CLI::IsMember({"model", "cornersubpix"}));
  }

  void AddCheckFlags(CLI::App& app) {
    app.add_option("--consistency-tol", settings.consistency_tol_deg,
                   "motion-consistency tolerance, degrees")
        ->check(PositiveFinite());
    app.add_flag("--fit-board-scale", settings.fit_board_scale,
                 "fit the board's scale s (true size = s x the manifest's; a board printed at "
                 "another scale, a square size measured wrongly) with the iterative methods, "
                 "reported with its 1-sigma; the same as board.fit_scale: true in the manifest");
    app.add_flag(
        "--keep-all-views", settings.keep_all_views,
        "do not drop the views that do not fit the others (outlier screening: each view "
        "predicted by rwhe.li from the rest, dropped above median + 5 MAD and 3x the median)");
    app.add_flag("--accept-inconsistent", settings.accept_inconsistent,
                 "run although the motion diagnosis refuses the data (motions that disagree, a "
                 "board size off, swapped or repeated views, a known camera the views "
                 "contradict): its finding becomes a warning in the table, the JSON and the "
                 "report; inconsistent data are then solved with no view dropped for it");
  }

  void AddRunFlags(CLI::App& app) {
    app.add_flag(
        "--no-holdout", no_holdout,
        "skip the held-out solves (held-out error, jackknife error bars; one solve per fold "
        "and method): the recommendation then uses the in-sample error and the error bars are "
        "the Jacobian's, where a method has them");
    app.add_option("--folds", settings.folds,
                   "held-out folds per method (default 10; 0: one per view, leave-one-view-out); "
                   "view i is left out in fold i % N")
        ->check(CLI::Range(0, 1000000));
    app.add_option("--threads", settings.threads,
                   "threads for the image detection, the solves and the held-out folds (default: "
                   "all cores)")
        ->check(CLI::Range(1, 1024));
  }
};

}  // namespace rwhe_tools
