// Rigid helpers, frame round trips, synthetic scenes and metrics.
#include <catch2/catch.hpp>

#include <random>

#include "rwhe/metrics.h"
#include "rwhe/problem.h"
#include "rwhe/rigid.h"
#include "rwhe/sim/synthetic.h"

using namespace rwhe;

namespace {
Rigid RandomRigid(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  return MakeRigid(RotationFromAxisAngle(Vec3(g(rng), g(rng), g(rng))), Vec3(g(rng), g(rng), g(rng)));
}
}  // namespace

TEST_CASE("axis-angle, quaternion and 4x4 round trips", "[core][rigid]") {
  std::mt19937_64 rng(7);
  for (int k = 0; k < 200; ++k) {
    const Rigid t = RandomRigid(rng);
    const Mat3 r = t.linear();
    CHECK(GeodesicAngle(RotationFromAxisAngle(AxisAngleFromRotation(r)), r) < 1e-12);
    const Eigen::Quaterniond q = CanonicalQuaternion(r);
    CHECK(q.w() >= 0);
    CHECK((q.toRotationMatrix() - r).norm() < 1e-12);
    const Rigid back = RigidFromMatrix(t.matrix());
    CHECK((back.matrix() - t.matrix()).norm() < 1e-12);
    // a_from_b * b_from_a is the identity; composition cancels left to right.
    CHECK((t * t.inverse()).matrix().isIdentity(1e-12));
  }
}

TEST_CASE("rotation angle is accurate near 0 and near 180 degrees", "[core][rigid]") {
  for (double deg : {1e-7, 0.01, 30.0, 90.0, 179.0, 179.9999, 180.0}) {
    const Mat3 r = RotationFromAxisAngle(Rad(deg) * Vec3(1, 2, -0.5).normalized());
    CHECK(Deg(RotationAngle(r)) == Approx(deg).epsilon(1e-6).margin(1e-9));
  }
  // The datasets' 180-degree X: diag(1, -1, -1).
  Mat3 flip = Vec3(1, -1, -1).asDiagonal();
  CHECK(Deg(RotationAngle(flip)) == Approx(180.0));
  CHECK(CanonicalQuaternion(flip).toRotationMatrix().isApprox(flip, 1e-12));
}

TEST_CASE("rigid-matrix check names what is wrong", "[core][rigid]") {
  std::string why;
  Mat4 m = Mat4::Identity();
  CHECK(IsRigidMatrix(m, 1e-6, &why));
  m(0, 0) = 1.1;
  CHECK_FALSE(IsRigidMatrix(m, 1e-6, &why));
  CHECK_THAT(why, Catch::Contains("not orthonormal"));
  m = Mat4::Identity();
  m(2, 2) = -1;
  CHECK_FALSE(IsRigidMatrix(m, 1e-6, &why));
  CHECK_THAT(why, Catch::Contains("reflection"));
  m = Mat4::Identity();
  m(1, 3) = std::nan("");
  CHECK_FALSE(IsRigidMatrix(m, 1e-6, &why));
  CHECK_THAT(why, Catch::Contains("NaN"));
  m = Mat4::Identity();
  m(3, 0) = 0.5;
  CHECK_FALSE(IsRigidMatrix(m, 1e-6, &why));
  CHECK_THAT(why, Catch::Contains("last row"));
}

TEST_CASE("chordal mean of rotations", "[core][rigid]") {
  const Mat3 center = RotationFromAxisAngle(Vec3(0.3, -1.0, 2.0));
  std::vector<Mat3> rs;
  for (int k = 0; k < 6; ++k) {
    const Vec3 d = 0.05 * Vec3(k % 2 ? 1 : -1, k % 3 == 0 ? 1 : -1, 0);  // symmetric pairs
    rs.push_back(center * RotationFromAxisAngle(d));
    rs.push_back(center * RotationFromAxisAngle(-d));
  }
  CHECK(GeodesicAngle(ChordalMeanRotation(rs), center) < 1e-12);
  const Rigid avg = AverageRigid({MakeRigid(center, Vec3(1, 0, 0)), MakeRigid(center, Vec3(0, 1, 0))});
  CHECK((avg.translation() - Vec3(0.5, 0.5, 0)).norm() < 1e-15);
}

TEST_CASE("synthetic scene closes the loop A X B = Z", "[core][synthetic]") {
  SceneSpec spec;
  spec.num_views = 10;
  const Problem p = MakeSyntheticProblem(spec);
  REQUIRE(p.views.size() == 10);
  for (const View& v : p.views) {
    const Rigid z = v.base_from_tool * spec.tool_from_cam * v.cam_from_target;
    CHECK((z.matrix() - spec.base_from_target.matrix()).norm() < 1e-12);
    CHECK(v.pixels.size() == static_cast<size_t>(spec.board.NumCorners()));
  }
  // Relative motions satisfy A_ij X = X B_ij.
  for (const Motion& m : ConsecutiveMotions(p)) {
    const Rigid lhs = m.tool_j_from_tool_i * spec.tool_from_cam;
    const Rigid rhs = spec.tool_from_cam * m.cam_j_from_cam_i;
    CHECK((lhs.matrix() - rhs.matrix()).norm() < 1e-12);
  }
  CHECK((AverageBaseFromTarget(p, spec.tool_from_cam).matrix() - spec.base_from_target.matrix())
            .norm() < 1e-12);
}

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
