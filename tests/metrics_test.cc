// The metrics (rwhe/metrics.h): AX = XB and AX = ZB errors, reprojection
// and the absolute errors against the truth, on synthetic scenes.
#include "rwhe/metrics.h"

#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "rwhe/problem.h"
#include "rwhe/rigid.h"
#include "rwhe/sim/synthetic.h"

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
