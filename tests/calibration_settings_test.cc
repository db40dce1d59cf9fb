// The settings both front doors (calibrate, the Python module) map to
// CalibrationOptions (rwhe/calibration_settings.h).
#include "rwhe/calibration_settings.h"

#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "rwhe/method_list.h"
#include "rwhe/solver.h"

using namespace rwhe;

TEST_CASE("MakeCalibrationOptions maps every setting", "[method_list]") {
  CalibrationSettings s;
  s.methods = {"opencv.park", "study"};
  s.detector = "chessboard";
  s.detector_options.chessboard.use_sb = true;
  s.consistency_tol_deg = 2.5;
  s.accept_inconsistent = true;
  s.keep_all_views = true;
  s.init = "opencv.li";
  s.max_iterations = 77;
  s.holdout = false;
  s.folds = 0;
  s.threads = 3;
  const CalibrationOptions o = MakeCalibrationOptions(s);
  CHECK(o.methods == ExpandMethods(s.methods));
  CHECK_FALSE(o.methods_are_all);
  CHECK(o.prepare.detector == "chessboard");
  CHECK(o.prepare.detector_options.chessboard.use_sb);
  CHECK(o.prepare.consistency_tol_deg == 2.5);
  CHECK(o.prepare.accept_inconsistent);
  CHECK(o.prepare.threads == 3);
  CHECK_FALSE(o.screen_outliers);
  CHECK(o.run.init == "opencv.li");
  CHECK(o.run.solver.max_iterations == 77);
  CHECK(o.run.holdout == RunOptions::Holdout::kOff);
  CHECK(o.run.max_folds == 0);
  CHECK(o.run.threads == 3);
  // The defaults are the library's own: an unset front door changes nothing.
  const CalibrationOptions d = MakeCalibrationOptions(CalibrationSettings());
  CHECK(d.methods_are_all);
  CHECK(d.methods == SolverRegistry().Names());
  CHECK(d.prepare.consistency_tol_deg == PrepareOptions().consistency_tol_deg);
  CHECK(d.run.holdout == RunOptions::Holdout::kAll);
  CHECK(d.run.max_folds == 10);
  CHECK(d.screen_outliers);
}
