// RefinePoseFromPixels (rwhe/pose_refine.h): Gauss-Newton PnP from a nearby
// pose, on generated views with a known pose. (study_test.cc compares it
// with OpenCV's IPPE + LM on noisy pixels.)
#include "rwhe/pose_refine.h"

#include <catch2/catch.hpp>
#include <vector>

#include "rwhe/sim/synthetic.h"
#include "test_util.h"

using namespace rwhe;
using rwhe_test::RigidNear;

TEST_CASE("RefinePoseFromPixels: from 1 deg and 1 cm off, the pose of exact pixels",
          "[pose_refine]") {
  SceneSpec spec;
  spec.num_views = 6;
  const Problem p = MakeSyntheticProblem(spec);
  for (const View& v : p.views) {
    INFO(v.name);
    const Rigid off = MakeRigid(RotationFromAxisAngle(Rad(1.0) * Vec3(0.6, -0.8, 0.0)),
                                Vec3(0.01, -0.005, 0.008));
    Rigid pose = v.cam_from_target * off;
    REQUIRE(RefinePoseFromPixels(v.target_points, v.pixels, p.camera->K, &pose));
    CHECK_THAT(pose, RigidNear(v.cam_from_target, 1e-9, 1e-9));
    // A rotation, to rounding.
    CHECK((pose.linear().transpose() * pose.linear() - Mat3::Identity()).norm() < 1e-14);
  }
}

TEST_CASE("RefinePoseFromPixels: too few or unpaired points, or the board behind the camera, fail",
          "[pose_refine]") {
  SceneSpec spec;
  spec.num_views = 2;
  const Problem p = MakeSyntheticProblem(spec);
  const View& v = p.views[0];
  const Mat3& K = p.camera->K;
  const Rigid start = v.cam_from_target;
  Rigid pose = start;
  const std::vector<Vec3> three(v.target_points.begin(), v.target_points.begin() + 3);
  const std::vector<Vec2> three_px(v.pixels.begin(), v.pixels.begin() + 3);
  CHECK_FALSE(RefinePoseFromPixels(three, three_px, K, &pose));
  const std::vector<Vec2> one_short(v.pixels.begin(), v.pixels.end() - 1);
  CHECK_FALSE(RefinePoseFromPixels(v.target_points, one_short, K, &pose));
  // A start with the board behind the camera: no step is taken from there.
  Rigid behind = start;
  behind.translation().z() = -behind.translation().z();
  pose = behind;
  CHECK_FALSE(RefinePoseFromPixels(v.target_points, v.pixels, K, &pose));
  CHECK(pose.isApprox(behind));
  // What fails leaves the pose as it was.
  pose = start;
  CHECK_FALSE(RefinePoseFromPixels(three, three_px, K, &pose));
  CHECK(pose.isApprox(start));
}
