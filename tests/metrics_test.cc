// The metrics (rwhe/metrics.h) on generated scenes with a known answer: the
// AX = XB and AX = ZB errors, reprojection and the absolute errors against
// the truth; each view's reprojection rms in both forms, the rotation error
// of a known turn of X, what a problem too small to score gives, and the
// table of fields every output reads.
#include "rwhe/metrics.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "rwhe/problem.h"
#include "rwhe/rigid.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

using namespace rwhe;

TEST_CASE("metrics vanish at the truth and grow with a known error", "[core][metrics]") {
  SceneSpec spec;
  const Problem p = MakeSyntheticProblem(spec);
  const Rigid& X = spec.tool_from_cam;
  const Rigid& Z = spec.base_from_target;
  const Metrics axxb = MetricsAXXB(p, X);
  const Metrics axzb = MetricsAXZB(p, X, Z);
  CHECK(axxb.e_rR_deg < 1e-9);
  CHECK(axxb.e_rt_mm < 1e-9);
  CHECK(axxb.rrmse_px < 1e-8);
  CHECK(axzb.e_rR_deg < 1e-9);
  CHECK(axzb.e_rt_mm < 1e-9);
  CHECK(axzb.rrmse_px < 1e-8);

  // X shifted by 1 mm along the camera axis: AXZB e_rt is exactly 1 mm per view.
  const Rigid shifted = X * MakeRigid(Mat3::Identity(), Vec3(0, 0, 0.001));
  CHECK(MetricsAXZB(p, shifted, Z).e_rt_mm == Approx(1.0).epsilon(1e-9));
  CHECK(MetricsAXZB(p, shifted, Z).rrmse_px > 0.1);
  GroundTruth truth{X, Z};
  Metrics abs;
  AddAbsoluteErrors(shifted, truth, &abs);
  CHECK(abs.e_at_mm == Approx(1.0).epsilon(1e-9));
  CHECK(abs.e_aR_deg < 1e-9);
  const Rigid turned = X * MakeRigid(RotationFromAxisAngle(Vec3(Rad(0.5), 0, 0)), Vec3::Zero());
  AddAbsoluteErrors(turned, truth, &abs);
  CHECK(abs.e_aR_deg == Approx(0.5).epsilon(1e-9));
}

TEST_CASE("reprojection pairs corners by id, not by list position", "[core][metrics]") {
  SceneSpec spec;
  Problem p = MakeSyntheticProblem(spec);
  // Shuffle one view's corner list and drop some corners: metrics unchanged.
  View& v = p.views[3];
  std::vector<size_t> order(v.corner_ids.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = (k * 7) % order.size();
  View shuffled = v;
  shuffled.corner_ids.clear();
  shuffled.pixels.clear();
  shuffled.target_points.clear();
  for (size_t k = 0; k + 5 < order.size(); ++k) {
    shuffled.corner_ids.push_back(v.corner_ids[order[k]]);
    shuffled.pixels.push_back(v.pixels[order[k]]);
    shuffled.target_points.push_back(v.target_points[order[k]]);
  }
  v = shuffled;
  CHECK(MetricsAXXB(p, spec.tool_from_cam).rrmse_px < 1e-8);
  CHECK(MetricsAXZB(p, spec.tool_from_cam, spec.base_from_target).rrmse_px < 1e-8);
}

using namespace rwhe;

TEST_CASE("metrics: each view's reprojection rms, zero at the truth, a shifted view's own",
          "[metrics]") {
  SceneSpec spec;
  spec.num_views = 6;
  Problem p = MakeSyntheticProblem(spec);
  const Rigid& X = spec.tool_from_cam;
  const Rigid& Z = spec.base_from_target;
  const std::vector<double> axzb = PerViewRrmse(p, Formulation::kAXZB, X, Z);
  const std::vector<double> axxb = PerViewRrmse(p, Formulation::kAXXB, X, Z);
  REQUIRE(axzb.size() == 6);
  REQUIRE(axxb.size() == 6);
  CHECK(std::isnan(axxb[0]));  // AXXB predicts view j from view j - 1: none for the first
  for (size_t j = 0; j < 6; ++j) {
    INFO("view " << j);
    CHECK(axzb[j] < 1e-8);
    if (j > 0) CHECK(axxb[j] < 1e-8);
  }

  // Every pixel of view 2 moved by (3, 4) px, its pose kept: 5 px in that
  // view alone (AXXB's view 3 is predicted from view 2's pose, not its pixels).
  for (Vec2& px : p.views[2].pixels) px += Vec2(3.0, 4.0);
  const std::vector<double> shifted_axzb = PerViewRrmse(p, Formulation::kAXZB, X, Z);
  const std::vector<double> shifted_axxb = PerViewRrmse(p, Formulation::kAXXB, X, Z);
  for (size_t j = 0; j < 6; ++j) {
    INFO("view " << j);
    CHECK(shifted_axzb[j] == Approx(j == 2 ? 5.0 : 0.0).margin(1e-7));
    if (j > 0) CHECK(shifted_axxb[j] == Approx(j == 2 ? 5.0 : 0.0).margin(1e-7));
  }
  // The whole problem's rms over the corners, every view with all of them.
  CHECK(MetricsAXZB(p, X, Z).rrmse_px == Approx(std::sqrt(25.0 / 6)).epsilon(1e-7));
  CHECK(MetricsAXXB(p, X).rrmse_px == Approx(std::sqrt(25.0 / 5)).epsilon(1e-7));

  // Without pixels (a pose-only problem) every view's is NaN, as is the rms.
  p.camera.reset();
  for (double e : PerViewRrmse(p, Formulation::kAXZB, X, Z)) CHECK(std::isnan(e));
  for (double e : PerViewRrmse(p, Formulation::kAXXB, X, Z)) CHECK(std::isnan(e));
  CHECK(std::isnan(MetricsAXZB(p, X, Z).rrmse_px));
  CHECK(MetricsAXZB(p, X, Z).e_rt_mm < 1e-9);
}

TEST_CASE("metrics: a turn of X is AXZB's rotation error, too few views give NaN", "[metrics]") {
  SceneSpec spec;
  spec.num_views = 8;
  const Problem p = MakeSyntheticProblem(spec);
  const Rigid& X = spec.tool_from_cam;
  const Rigid& Z = spec.base_from_target;
  // X turned by 0.5 deg about its own axis (0.6, 0, 0.8): AXZB compares X B_i
  // with inv(A_i) Z = X B_i, so every view is off by exactly that turn; AXXB
  // compares X B_ij with A_ij X, off by at most twice the turn.
  const Rigid turned =
      X * MakeRigid(RotationFromAxisAngle(Rad(0.5) * Vec3(0.6, 0.0, 0.8)), Vec3::Zero());
  CHECK(MetricsAXZB(p, turned, Z).e_rR_deg == Approx(0.5).epsilon(1e-9));
  const double axxb_deg = MetricsAXXB(p, turned).e_rR_deg;
  CHECK(axxb_deg > 0.01);
  CHECK(axxb_deg <= 1.0 + 1e-9);
  // The absolute errors stay NaN until the truth is added.
  CHECK(std::isnan(MetricsAXZB(p, turned, Z).e_aR_deg));
  CHECK(std::isnan(MetricsAXZB(p, turned, Z).e_at_mm));

  // One view has no motion: AXXB is NaN throughout; no view: AXZB too.
  Problem one = p;
  one.views.resize(1);
  const Metrics m1 = MetricsAXXB(one, X);
  CHECK(std::isnan(m1.e_rR_deg));
  CHECK(std::isnan(m1.e_rt_mm));
  CHECK(std::isnan(m1.rrmse_px));
  CHECK(MetricsAXZB(one, X, Z).e_rt_mm < 1e-9);
  Problem none = p;
  none.views.clear();
  CHECK(std::isnan(MetricsAXZB(none, X, Z).e_rR_deg));
  CHECK(PerViewRrmse(none, Formulation::kAXZB, X, Z).empty());
}

TEST_CASE("metrics: the field table names every metric once, in the study's order", "[metrics]") {
  const std::vector<MetricField>& fields = MetricFields();
  REQUIRE(fields.size() == 5);
  const std::vector<std::string> keys = {"e_rR_deg", "e_rt_mm", "rrmse_px", "e_aR_deg", "e_at_mm"};
  Metrics m;
  m.e_rR_deg = 1;
  m.e_rt_mm = 2;
  m.rrmse_px = 3;
  m.e_aR_deg = 4;
  m.e_at_mm = 5;
  std::set<std::string> headers, markdown;
  for (size_t k = 0; k < fields.size(); ++k) {
    const MetricField& f = fields[k];
    INFO(f.key);
    CHECK(f.key == keys[k]);
    CHECK(m.*f.value == static_cast<double>(k + 1));  // each member, in order
    CHECK(f.needs_truth == (k >= 3));                 // e_aR, e_at: against ground truth
    CHECK(f.digits >= 4);
    headers.insert(f.header);
    markdown.insert(f.markdown);
  }
  CHECK(headers.size() == 5);
  CHECK(markdown.size() == 5);
  CHECK(std::string(fields[0].markdown) == "e_rR (deg)");
  CHECK(std::string(fields[2].header) == "rrmse px");
}
