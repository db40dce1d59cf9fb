// The outlier screening (rwhe/outliers.h): rwhe.li's leave-one-out sums
// (its normal equations less each view's terms) against a solve per fold;
// views whose robot pose or detection does not fit the others, named and
// dropped, on generated scenes with a known answer, with and without pixels.
#include "rwhe/outliers.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "rwhe/holdout.h"
#include "rwhe/noise.h"
#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/study.h"
#include "test_util.h"

using rwhe::Problem;
using rwhe::Vec3;

namespace {

Problem Scene(int views, uint64_t seed, double noise_px) {
  rwhe::SceneSpec spec;
  spec.num_views = views;
  spec.seed = seed;
  rwhe::StudyOptions o;
  rwhe::NoiseRng rng(99, 0, seed);
  return rwhe::NoisyProblem(rwhe::MakeSyntheticProblem(spec), noise_px, o, &rng);
}

Problem PoseOnly(Problem p) {
  p.camera.reset();
  for (rwhe::View& v : p.views) {
    v.corner_ids.clear();
    v.target_points.clear();
    v.pixels.clear();
    v.raw_pixels.clear();
  }
  return p;
}

// The first round's scores as a solve per fold gives them (LeaveOneViewOut
// of rwhe.li; outliers.cc's Score).
std::vector<double> ScoresBySolves(const Problem& p) {
  const rwhe::MethodResult full = rwhe::RunMethod("rwhe.li", p, std::nullopt);
  REQUIRE(full.status == rwhe::MethodStatus::kOk);
  const rwhe::HoldoutResult h = rwhe::LeaveOneViewOut("rwhe.li", p, *full.estimate);
  std::vector<double> scores;
  for (const rwhe::HeldOutView& v : h.views) {
    if (!v.solved) {
      scores.push_back(rwhe::kNaN);
    } else if (p.HasPixels() && v.axzb.corners > 0) {
      scores.push_back(v.axzb.rrmse_px);
    } else {
      const double distance_mm = 1e3 * p.views[v.view].cam_from_target.translation().norm();
      scores.push_back(std::hypot(v.axzb.mm, rwhe::Rad(v.axzb.deg) * distance_mm));
    }
  }
  return scores;
}

// ScreenViews' rule with a solve per fold (as it was before the sums): the
// names of the views dropped, in order.
std::vector<std::string> DroppedBySolves(Problem p) {
  const rwhe::ScreenOptions o;
  const size_t max_drop = static_cast<size_t>(std::floor(o.max_fraction * p.views.size()));
  std::vector<std::string> dropped;
  while (true) {
    const std::vector<double> scores = ScoresBySolves(p);
    std::vector<double> finite;
    for (double v : scores)
      if (std::isfinite(v)) finite.push_back(v);
    std::vector<double> sorted = finite, dev;
    std::sort(sorted.begin(), sorted.end());
    const size_t m = sorted.size() / 2;
    const double median = sorted.size() % 2 ? sorted[m] : 0.5 * (sorted[m - 1] + sorted[m]);
    for (double v : finite) dev.push_back(std::abs(v - median));
    std::sort(dev.begin(), dev.end());
    const double mad = dev.size() % 2 ? dev[m] : 0.5 * (dev[m - 1] + dev[m]);
    const double threshold =
        std::max(std::max(o.floor, median + o.k_mad * 1.4826 * mad), o.ratio * median);
    size_t worst = 0;
    for (size_t i = 1; i < scores.size(); ++i)
      if (!(scores[i] <= scores[worst])) worst = i;
    if (!(scores[worst] > threshold) || dropped.size() >= max_drop ||
        static_cast<int>(p.views.size()) <= o.min_views) {
      return dropped;
    }
    dropped.push_back(p.views[worst].name);
    p = rwhe::WithoutView(p, worst);
  }
}

}  // namespace

TEST_CASE("screening: rwhe.li's leave-one-out sums give a solve per fold's scores",
          "[camera_scaling][outliers]") {
  for (const bool pose_only : {false, true}) {
    Problem p = Scene(40, 21, 0.3);
    p.views[7].base_from_tool.pretranslate(Vec3(0.01, 0.0, 0.0));
    if (pose_only) p = PoseOnly(p);
    const std::vector<double> expected = ScoresBySolves(p);
    const rwhe::ScreenResult s = rwhe::ScreenViews(p);
    REQUIRE(s.scores.size() == expected.size());
    double worst = 0;
    for (size_t i = 0; i < expected.size(); ++i) {
      worst = std::max(worst, std::abs(s.scores[i] / expected[i] - 1));
    }
    INFO((pose_only ? "pose-only" : "pixels") << ": largest relative score difference " << worst);
    CHECK(worst < 1e-8);
    REQUIRE(s.outliers.size() == 1);
    CHECK(s.outliers[0].name == p.views[7].name);
  }
}

TEST_CASE("screening: 200 views lose the views a solve per fold drops, the planted ones among them",
          "[camera_scaling][outliers]") {
  for (const bool pose_only : {false, true}) {
    Problem p = Scene(200, 33, 0.3);
    const std::vector<size_t> planted = {11, 57, 140};
    p.views[11].base_from_tool.pretranslate(Vec3(0.0, 0.012, 0.0));
    p.views[57].base_from_tool.rotate(Eigen::AngleAxisd(rwhe::Rad(1.0), Vec3::UnitX()));
    p.views[140].base_from_tool.pretranslate(Vec3(0.008, 0.0, 0.006));
    if (pose_only) p = PoseOnly(p);
    const rwhe::ScreenResult s = rwhe::ScreenViews(p);
    std::vector<std::string> dropped;
    for (const rwhe::OutlierView& o : s.outliers) dropped.push_back(o.name);
    INFO((pose_only ? "pose-only" : "pixels") << ", note: " << s.note);
    // The same views, in the same order, as a solve per fold drops.
    CHECK(dropped == DroppedBySolves(p));
    CHECK(s.kept.views.size() == p.views.size() - dropped.size());
    // Among them the planted ones.
    for (size_t i : planted) {
      INFO("planted " << p.views[i].name);
      CHECK(std::count(dropped.begin(), dropped.end(), p.views[i].name) == 1);
    }
  }
}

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
  p = PoseOnly(p);
  const rwhe::ScreenResult s = rwhe::ScreenViews(p);
  CHECK(s.unit == "mm");
  REQUIRE(s.outliers.size() == 1);
  CHECK(s.outliers[0].name == p.views[6].name);
}
