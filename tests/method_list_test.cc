// Method lists of the front doors (rwhe/method_list.h). (The settings both
// front doors map to CalibrationOptions: calibration_settings_test.cc.)
#include "rwhe/method_list.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <stdexcept>
#include <string>
#include <vector>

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
