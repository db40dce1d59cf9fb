// One calibration of a dataset (rwhe/calibration.h): the preparation, the
// outlier screening, the methods and the recommendation in one call.
#include "rwhe/calibration.h"

#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "rwhe/sim/synthetic.h"
#include "test_util.h"

using namespace rwhe;

namespace {

// A pose-only dataset of `views` exact views of the default synthetic scene,
// view 7's robot pose moved by 1 cm. Returns the scene's X and the dataset.
Dataset PlantedOutlierDataset(const std::string& tag, int views, Rigid* tool_from_cam) {
  SceneSpec spec;
  spec.num_views = views;
  Problem p = MakeSyntheticProblem(spec);
  p.views[7].base_from_tool.pretranslate(Vec3(0.01, 0.0, 0.0));
  *tool_from_cam = spec.tool_from_cam;
  return LoadDataset(rwhe_test::WritePoseOnlyDataset(rwhe_test::TempDir(tag), p));
}

}  // namespace

TEST_CASE("CalibrateDataset: the planted outlier screened out, then every method recovers X",
          "[calibration]") {
  Rigid truth;
  const Dataset d = PlantedOutlierDataset("calibrate_screen", 20, &truth);
  CalibrationOptions options;
  // The consistency check would drop the view before the screening sees it.
  options.prepare.check_consistency = false;
  options.methods = {"opencv.park", "rwhe.li"};
  int calls = 0;
  options.before_solving = [&](const Calibration& c) {
    ++calls;
    // Prepared and screened, not yet solved.
    CHECK(c.results.empty());
    CHECK(c.methods == options.methods);
    CHECK(c.data.problem.views.size() == 19);
  };
  const Calibration c = CalibrateDataset(d, options);
  CHECK(calls == 1);
  REQUIRE(c.screen);
  REQUIRE(c.screen->outliers.size() == 1);
  CHECK(c.screen->outliers[0].dataset_index == 7);
  CHECK(c.screen->unit == "mm");
  CHECK(c.data.problem.views.size() == 19);
  CHECK(c.methods == options.methods);
  REQUIRE(c.results.size() == 2);
  for (const MethodResult& r : c.results) {
    INFO(r.method << ": " << r.message);
    REQUIRE(r.status == MethodStatus::kOk);
    REQUIRE(r.estimate);
    CHECK_THAT(r.estimate->tool_from_cam, rwhe_test::RigidNear(truth, 1e-8, 1e-8));
  }
  REQUIRE(c.recommendation.index >= 0);
  CHECK(c.recommendation.method == c.results[c.recommendation.index].method);
}

TEST_CASE("CalibrateDataset without screening keeps every view, the outlier too", "[calibration]") {
  Rigid truth;
  const Dataset d = PlantedOutlierDataset("calibrate_noscreen", 20, &truth);
  CalibrationOptions options;
  options.prepare.check_consistency = false;
  options.methods = {"opencv.park"};
  options.screen_outliers = false;
  const Calibration c = CalibrateDataset(d, options);
  CHECK_FALSE(c.screen);
  CHECK(c.data.problem.views.size() == 20);
  REQUIRE(c.results.size() == 1);
  REQUIRE(c.results[0].estimate);
  // The 1 cm outlier pulls X off the truth by far more than rounding.
  CHECK(rwhe_test::TranslationError(c.results[0].estimate->tool_from_cam, truth) > 1e-5);
}
