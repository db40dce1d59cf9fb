// Outlier views (rwhe/outliers.h): views whose robot pose or detection does
// not fit the others, named and dropped, on generated scenes with a known
// answer, with and without pixels.
#include "rwhe/outliers.h"

#include <algorithm>
#include <catch2/catch.hpp>

#include "rwhe/sim/synthetic.h"
#include "test_util.h"

namespace {

using rwhe::Problem;
using rwhe::Rigid;
using rwhe::Vec3;

using rwhe_test::NoisyPnpScene;
using rwhe_test::SeededScene;
using rwhe_test::SolveOk;

}  // namespace

TEST_CASE("outliers: a shifted and a turned robot pose are named and dropped", "[outliers]") {
  const Problem clean = NoisyPnpScene(SeededScene(12, 11), 0.3, 5);
  const Rigid truth = rwhe::DefaultToolFromCam();
  const auto x_error_mm = [&](const Problem& p) {
    return 1e3 * rwhe_test::TranslationError(SolveOk("rwhe.li", p).tool_from_cam, truth);
  };
  const double clean_mm = x_error_mm(clean);

  SECTION("a clean set keeps every view") {
    const rwhe::ScreenResult s = rwhe::ScreenViews(clean);
    CHECK(s.method == "rwhe.li");
    CHECK(s.outliers.empty());
    CHECK(s.kept.views.size() == 12);
    CHECK(s.scores.size() == 12);
  }
  SECTION("1.5 cm shift of view 4 and 0.8 deg turn of view 9") {
    Problem bad = clean;
    bad.views[4].base_from_tool.pretranslate(Vec3(0.015, 0.0, 0.0));
    bad.views[9].base_from_tool.rotate(
        Eigen::AngleAxisd(rwhe::Rad(0.8), Vec3(0.3, 1.0, 0.2).normalized()));
    const double bad_mm = x_error_mm(bad);
    const rwhe::ScreenResult s = rwhe::ScreenViews(bad);
    REQUIRE(s.outliers.size() == 2);
    std::vector<std::string> names = {s.outliers[0].name, s.outliers[1].name};
    std::sort(names.begin(), names.end());
    std::vector<std::string> expected = {clean.views[4].name, clean.views[9].name};
    std::sort(expected.begin(), expected.end());
    CHECK(names == expected);
    CHECK_THAT(s.outliers[0].reason, Catch::Contains("check its robot pose"));
    const double screened_mm = x_error_mm(s.kept);
    INFO("X error: clean " << clean_mm << " mm, with the outliers " << bad_mm << " mm, screened "
                           << screened_mm << " mm");
    CHECK(bad_mm > 2 * clean_mm);
    CHECK(screened_mm < 2 * clean_mm);
  }
  SECTION("exact data lose no view to rounding") {
    const rwhe::ScreenResult s = rwhe::ScreenViews(SeededScene(12, 11));
    CHECK(s.outliers.empty());
  }
}

TEST_CASE("outliers: pose-only data are screened in mm", "[outliers]") {
  Problem p = NoisyPnpScene(SeededScene(12, 12), 0.3, 2);
  p.views[6].base_from_tool.pretranslate(Vec3(0.0, 0.02, 0.0));
  p.camera.reset();
  for (rwhe::View& v : p.views) {
    v.corner_ids.clear();
    v.target_points.clear();
    v.pixels.clear();
    v.raw_pixels.clear();
  }
  const rwhe::ScreenResult s = rwhe::ScreenViews(p);
  CHECK(s.unit == "mm");
  REQUIRE(s.outliers.size() == 1);
  CHECK(s.outliers[0].name == p.views[6].name);
}
