// The recommendation among the methods' results and the pose report
// (rwhe/recommend.h), on a generated scene and a pose of known angles.
#include "rwhe/recommend.h"

#include <algorithm>
#include <catch2/catch.hpp>

#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

namespace {

using rwhe::Problem;
using rwhe::Rigid;
using rwhe::Vec3;

using rwhe_test::NoisyPnpScene;
using rwhe_test::SeededScene;

}  // namespace

TEST_CASE("recommend: the lowest held-out AXZB error among the methods that succeeded",
          "[recommend]") {
  const Problem p = NoisyPnpScene(SeededScene(10, 21), 0.5, 3);
  rwhe::RunOptions o;
  o.holdout = rwhe::RunOptions::Holdout::kAll;
  const std::vector<rwhe::MethodResult> results =
      rwhe::RunMethods({"opencv.tsai", "opencv.park", "rwhe.li", "ceres.rp1"}, p, std::nullopt, o);
  const rwhe::Recommendation rec = rwhe::Recommend(results, true);
  REQUIRE(rec.index >= 0);
  double lowest = 1e300;
  for (const rwhe::MethodResult& r : results) {
    REQUIRE(r.holdout);
    REQUIRE(r.uncertainty);
    lowest = std::min(lowest, r.holdout->axzb.rrmse_px);
  }
  CHECK(rec.value == lowest);
  CHECK(results[rec.index].method == rec.method);
  CHECK_THAT(rec.rule, Catch::Contains("held-out"));
  // The closed forms' error bars are the jackknife's; rp1's its Jacobian's.
  CHECK(results[1].uncertainty->source == rwhe::UncertaintySource::kJackknife);

  // Without folds the in-sample error decides, and the rule says so.
  const std::vector<rwhe::MethodResult> plain =
      rwhe::RunMethods({"opencv.tsai", "opencv.park"}, p, std::nullopt);
  const rwhe::Recommendation in_sample = rwhe::Recommend(plain, true);
  CHECK(in_sample.index >= 0);
  CHECK_THAT(in_sample.rule, Catch::Contains("in-sample"));

  std::vector<rwhe::MethodResult> failed = plain;
  for (rwhe::MethodResult& r : failed) r.status = rwhe::MethodStatus::kFailed;
  const rwhe::Recommendation none = rwhe::Recommend(failed, true);
  CHECK(none.index == -1);
  CHECK_FALSE(none.note.empty());
}

TEST_CASE("recommend: pose report in the conventions people paste", "[recommend]") {
  // roll 10, pitch -20, yaw 30 degrees: R = Rz(yaw) Ry(pitch) Rx(roll).
  const rwhe::Mat3 R =
      rwhe::RotationFromYawPitchRoll(Vec3(rwhe::Rad(30), rwhe::Rad(-20), rwhe::Rad(10)));
  const Rigid t = rwhe::MakeRigid(R, Vec3(0.1, -0.2, 0.3));
  rwhe::Mat6 c = rwhe::Mat6::Zero();
  c.diagonal() << 1e-6, 1e-6, 1e-6, 4e-6, 9e-6, 16e-6;
  const rwhe::PoseReport r = rwhe::MakePoseReport(t, c);
  CHECK(r.rpy_deg.isApprox(Vec3(10, -20, 30), 1e-9));
  CHECK(r.translation_mm.isApprox(Vec3(100, -200, 300), 1e-12));
  CHECK(r.quaternion.w() >= 0);
  CHECK(r.quaternion.toRotationMatrix().isApprox(R, 1e-12));
  REQUIRE(r.sigma_translation_mm);
  CHECK(r.sigma_translation_mm->isApprox(Vec3(2, 3, 4), 1e-9));
  REQUIRE(r.sigma_rotation_deg);
  CHECK((*r.sigma_rotation_deg)[0] == Approx(rwhe::Deg(1e-3)));
  // An isotropic rotation covariance stays isotropic-ish in rpy near this
  // attitude: each rpy sigma is within a factor 2 of the axis sigma.
  REQUIRE(r.sigma_rpy_deg);
  for (int k = 0; k < 3; ++k) {
    CHECK((*r.sigma_rpy_deg)[k] > 0.5 * rwhe::Deg(1e-3));
    CHECK((*r.sigma_rpy_deg)[k] < 2.0 * rwhe::Deg(1e-3));
  }
}
