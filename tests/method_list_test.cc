// Method lists of the front doors (rwhe/method_list.h) and the settings
// both front doors map to CalibrationOptions (rwhe/calibration_settings.h).
#include "rwhe/method_list.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "rwhe/calibration_settings.h"
#include "rwhe/solver.h"
#include "rwhe/study.h"

using namespace rwhe;

TEST_CASE("ExpandMethods: names, all and study in order, each once, unknown names throw",
          "[method_list]") {
  CHECK(SplitMethodList("a,,b,") == std::vector<std::string>{"a", "b"});
  const std::vector<std::string> all = SolverRegistry().Names();
  const std::vector<std::string> m = ExpandMethods({"rwhe.li", "all", "rwhe.li"});
  REQUIRE(m.size() == all.size());
  CHECK(m[0] == "rwhe.li");
  for (const std::string& name : all) CHECK(std::count(m.begin(), m.end(), name) == 1);
  CHECK(ExpandMethods({"study"}) == StudyMethods());
  CHECK(ExpandMethods({}).empty());
  CHECK_THROWS_AS(ExpandMethods({"opencv.park", "no.such"}), std::invalid_argument);
  CHECK(IsAllMethods({"all"}));
  CHECK_FALSE(IsAllMethods({"all", "study"}));
  CHECK_FALSE(IsAllMethods({"opencv.park"}));
}

TEST_CASE("LeaveOutOfAll: visp.handeye's max_views_in_all (60) leaves it out above 60 views",
          "[method_list]") {
  REQUIRE(SolverRegistry().Has("visp.handeye"));
  const SolverTraits visp = SolverRegistry().Create("visp.handeye")->Traits();
  CHECK(visp.max_views_in_all == 60);
  CHECK(SolverRegistry().Create("opencv.park")->Traits().max_views_in_all == 0);
  std::vector<std::string> methods = ExpandMethods({"all"});
  const size_t n = methods.size();
  CHECK(LeaveOutOfAll(60, &methods).empty());
  CHECK(methods.size() == n);
  const std::vector<Warning> w = LeaveOutOfAll(61, &methods);
  REQUIRE(w.size() == 1);
  CHECK(w[0].code == "method_left_out");
  CHECK(w[0].message ==
        "visp.handeye left out of --methods all with 61 views (more than 60): ViSP's solve "
        "time grows as the 4th power of the views (minutes at 300); name it in --methods to "
        "run it");
  CHECK(methods.size() == n - 1);
  CHECK(std::find(methods.begin(), methods.end(), "visp.handeye") == methods.end());
}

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
