// rwhe/sim/synthetic.h: the scenes with a known answer the other tests build
// on. Every view closes the loop A_i X B_i = Z exactly (and A_ij X = X B_ij),
// its pixels are the pinhole projections of its corners inside the image,
// pixel noise has its sigma, and the scene is the same for the same seed.
#include "rwhe/sim/synthetic.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "rwhe/problem.h"
#include "rwhe/rigid.h"
#include "test_util.h"

using namespace rwhe;
using rwhe_test::RigidNear;

TEST_CASE("synthetic scene closes the loop A X B = Z", "[core][synthetic]") {
  SceneSpec spec;
  spec.num_views = 10;
  const Problem p = MakeSyntheticProblem(spec);
  REQUIRE(p.views.size() == 10);
  for (const View& v : p.views) {
    const Rigid z = v.base_from_tool * spec.tool_from_cam * v.cam_from_target;
    CHECK_THAT(z, RigidNear(spec.base_from_target, 1e-12, 1e-12));
    CHECK(v.pixels.size() == static_cast<size_t>(spec.board.NumCorners()));
  }
  // Relative motions satisfy A_ij X = X B_ij.
  for (const Motion& m : ConsecutiveMotions(p)) {
    const Rigid lhs = m.tool_j_from_tool_i * spec.tool_from_cam;
    const Rigid rhs = spec.tool_from_cam * m.cam_j_from_cam_i;
    CHECK_THAT(lhs, RigidNear(rhs, 1e-12, 1e-12));
  }
  CHECK_THAT(AverageBaseFromTarget(p, spec.tool_from_cam),
             RigidNear(spec.base_from_target, 1e-12, 1e-12));
}

TEST_CASE("synthetic scene: every view closes the loop and projects its corners", "[simulator]") {
  SceneSpec spec;
  spec.num_views = 15;
  const Problem p = MakeSyntheticProblem(spec);
  REQUIRE(p.views.size() == 15u);
  REQUIRE(p.camera);
  const Mat3 K = p.camera->K;
  for (const View& v : p.views) {
    INFO(v.name);
    CHECK_THAT(Rigid(v.base_from_tool * spec.tool_from_cam * v.cam_from_target),
               RigidNear(spec.base_from_target, 1e-12, 1e-12));
    REQUIRE(static_cast<int>(v.corner_ids.size()) == spec.board.NumCorners());
    REQUIRE(v.pixels.size() == v.corner_ids.size());
    const Vec3 centre =
        v.cam_from_target * Vec3(0.5 * (spec.board.cols - 1) * spec.board.square_size,
                                 0.5 * (spec.board.rows - 1) * spec.board.square_size, 0);
    CHECK(centre.norm() >= spec.min_distance - 1e-12);
    CHECK(centre.norm() <= spec.max_distance + 1e-12);
    for (size_t k = 0; k < v.pixels.size(); ++k) {
      CHECK((v.target_points[k] - spec.board.CornerPoint(v.corner_ids[k])).norm() == 0);
      const Vec3 c = v.cam_from_target * v.target_points[k];
      REQUIRE(c.z() > 0);
      const Vec3 h = K * c;
      CHECK((v.pixels[k] - Vec2(h.x() / h.z(), h.y() / h.z())).norm() < 1e-9);
      CHECK(v.pixels[k].x() >= 0);
      CHECK(v.pixels[k].y() >= 0);
      CHECK(v.pixels[k].x() < spec.camera.width);
      CHECK(v.pixels[k].y() < spec.camera.height);
    }
  }
}

TEST_CASE("synthetic scene: the seed fixes it, pixel noise has its sigma", "[simulator]") {
  SceneSpec spec;
  const Problem a = MakeSyntheticProblem(spec), b = MakeSyntheticProblem(spec);
  REQUIRE(a.views.size() == b.views.size());
  for (size_t i = 0; i < a.views.size(); ++i) {
    CHECK(a.views[i].base_from_tool.isApprox(b.views[i].base_from_tool, 0));
    CHECK(a.views[i].pixels == b.views[i].pixels);
  }
  SceneSpec other = spec;
  other.seed = 2;
  CHECK_FALSE(MakeSyntheticProblem(other).views[0].cam_from_target.isApprox(
      a.views[0].cam_from_target, 1e-6));

  SceneSpec noisy = spec;
  noisy.pixel_noise = 0.5;
  const Problem n = MakeSyntheticProblem(noisy);
  REQUIRE(n.views.size() == a.views.size());
  const Mat3 K = n.camera->K;
  double sum_squares = 0;
  int count = 0;
  for (const View& v : n.views) {
    // The poses stay exact; the pixels move off their projections.
    CHECK_THAT(Rigid(v.base_from_tool * noisy.tool_from_cam * v.cam_from_target),
               RigidNear(noisy.base_from_target, 1e-12, 1e-12));
    for (size_t k = 0; k < v.pixels.size(); ++k) {
      const Vec3 h = K * (v.cam_from_target * v.target_points[k]);
      sum_squares += (v.pixels[k] - Vec2(h.x() / h.z(), h.y() / h.z())).squaredNorm();
      count += 2;
    }
  }
  // 12 views of 54 corners, 1296 coordinates: the sample sigma is within 10%
  // of 0.5 px (its standard error is 2%).
  CHECK(std::sqrt(sum_squares / count) == Approx(0.5).epsilon(0.1));
}

TEST_CASE("synthetic scene: a camera looking at a point from an eye", "[simulator]") {
  const Vec3 eye(0.1, -0.2, -0.5), point(0.12, 0.08, 0);
  for (double roll : {0.0, 0.7, -2.0}) {
    const Rigid target_from_cam = TargetFromCamLookAt(eye, point, roll);
    CHECK((target_from_cam.translation() - eye).norm() < 1e-15);
    const Vec3 axis = target_from_cam.linear().col(2);  // the optical axis in the target frame
    CHECK((axis - (point - eye).normalized()).norm() < 1e-12);
    CHECK(target_from_cam.linear().determinant() == Approx(1.0));
    // The point is on the optical axis: straight ahead of the camera.
    const Vec3 in_cam = target_from_cam.inverse() * point;
    CHECK(std::hypot(in_cam.x(), in_cam.y()) < 1e-12);
    CHECK(in_cam.z() == Approx((point - eye).norm()));
  }
  // The roll turns the camera about that axis.
  const Rigid a = TargetFromCamLookAt(eye, point, 0.0), b = TargetFromCamLookAt(eye, point, 0.7);
  CHECK(std::acos(a.linear().col(0).dot(b.linear().col(0))) == Approx(0.7));
}
