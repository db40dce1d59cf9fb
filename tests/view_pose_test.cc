// From a view's corners to its board pose (rwhe/view_pose.h) on generated
// views with a known pose: PnP on exact pixels, the raw corners undistorted
// through a camera with lens distortion, the corner order reversed, and the
// views undistorted again by another camera. (prepare_test.cc runs the far
// corners' rejection through PrepareProblem.)
#include "rwhe/view_pose.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <vector>

#include "rwhe/sim/synthetic.h"
#include "test_util.h"

using namespace rwhe;
using rwhe_test::RigidNear;

namespace {

// A lens with some distortion (pixels moved by up to a few px), on the
// generated scene's K.
Camera Distorted(const Problem& p) {
  const Mat3& K = p.camera->K;
  return Camera::Make(p.camera->width, p.camera->height, K(0, 0), K(1, 1), K(0, 2), K(1, 2),
                      {-0.05, 0.01, 0.0005, -0.0005, 0.0});
}

// View v's corners as a detector on the distorted camera sees them.
BoardView Detected(const View& v, const Camera& camera) {
  BoardView bv;
  bv.ids = v.corner_ids;
  bv.target_points = v.target_points;
  for (const Vec3& w : v.target_points) {
    Vec2 px;
    REQUIRE(camera.Project(v.cam_from_target * w, &px));
    bv.raw_pixels.push_back(px);
  }
  return bv;
}

}  // namespace

TEST_CASE("PoseFromPixels: exact pixels give the view's pose, too few or unpaired points fail",
          "[view_pose]") {
  SceneSpec spec;
  spec.num_views = 4;
  const Problem p = MakeSyntheticProblem(spec);
  for (const View& v : p.views) {
    INFO(v.name);
    Rigid pose = Rigid::Identity();
    REQUIRE(PoseFromPixels(v.target_points, v.pixels, p.camera->K, &pose));
    // OpenCV's LM stops at FLT_EPSILON steps: up to ~2.5e-7 rad and 3e-8 m
    // off along the pose's flattest direction (measured here).
    CHECK_THAT(pose, RigidNear(v.cam_from_target, 1e-6, 1e-7));
  }
  const View& v = p.views[0];
  const Rigid untouched = MakeRigid(Mat3::Identity(), Vec3(1, 2, 3));
  Rigid pose = untouched;
  const std::vector<Vec3> three(v.target_points.begin(), v.target_points.begin() + 3);
  const std::vector<Vec2> three_px(v.pixels.begin(), v.pixels.begin() + 3);
  CHECK_FALSE(PoseFromPixels(three, three_px, p.camera->K, &pose));
  const std::vector<Vec2> one_short(v.pixels.begin(), v.pixels.end() - 1);
  CHECK_FALSE(PoseFromPixels(v.target_points, one_short, p.camera->K, &pose));
  CHECK(pose.isApprox(untouched));
}

TEST_CASE("ViewPose undistorts the raw corners, WithCamera again by another camera",
          "[view_pose]") {
  SceneSpec spec;
  spec.num_views = 3;
  const Problem p = MakeSyntheticProblem(spec);
  const Camera camera = Distorted(p);
  Problem detected = p;
  for (size_t i = 0; i < p.views.size(); ++i) {
    INFO(p.views[i].name);
    const BoardView bv = Detected(p.views[i], camera);
    View view;
    REQUIRE(ViewPose(bv, camera, &view));
    // The pose, and the pinhole pixels of the undistorted corners.
    CHECK_THAT(view.cam_from_target, RigidNear(p.views[i].cam_from_target, 1e-5, 1e-5));
    CHECK(view.corner_ids == bv.ids);
    CHECK(view.raw_pixels == bv.raw_pixels);
    REQUIRE(view.pixels.size() == p.views[i].pixels.size());
    double worst = 0, moved = 0;
    for (size_t k = 0; k < view.pixels.size(); ++k) {
      worst = std::max(worst, (view.pixels[k] - p.views[i].pixels[k]).norm());
      moved = std::max(moved, (bv.raw_pixels[k] - p.views[i].pixels[k]).norm());
    }
    INFO("distortion moved corners by up to " << moved << " px");
    CHECK(moved > 1.0);
    CHECK(worst < 1e-2);  // cv::undistortPoints' few iterations, in float
    view.base_from_tool = p.views[i].base_from_tool;
    detected.views[i] = view;
  }
  detected.camera = camera;

  // Undistorted again by a camera without distortion: the raw pixels kept,
  // the pixels now the raw ones (nothing to undo), the poses unchanged.
  const Camera pinhole = camera.Pinhole();
  const Problem again = WithCamera(detected, pinhole);
  REQUIRE(again.camera.has_value());
  CHECK(again.camera->dist == pinhole.dist);
  for (size_t i = 0; i < again.views.size(); ++i) {
    const View& v = again.views[i];
    CHECK(v.raw_pixels == detected.views[i].raw_pixels);
    CHECK(v.cam_from_target.isApprox(detected.views[i].cam_from_target));
    for (size_t k = 0; k < v.pixels.size(); ++k) {
      CHECK((v.pixels[k] - v.raw_pixels[k]).norm() < 1e-3);
    }
  }
  // A pose-only view (no raw pixels) is left as it is.
  Problem pose_only = detected;
  pose_only.views[0].raw_pixels.clear();
  pose_only.views[0].pixels.clear();
  CHECK(WithCamera(pose_only, camera).views[0].pixels.empty());
}

TEST_CASE("ReverseCornerOrder: the pixels reversed, ids and target points kept", "[view_pose]") {
  SceneSpec spec;
  spec.num_views = 2;
  const Problem p = MakeSyntheticProblem(spec);
  const BoardView bv = Detected(p.views[1], Distorted(p));
  const BoardView flipped = ReverseCornerOrder(bv);
  CHECK(flipped.ids == bv.ids);
  CHECK(flipped.target_points == bv.target_points);
  REQUIRE(flipped.raw_pixels.size() == bv.raw_pixels.size());
  const size_t n = bv.raw_pixels.size();
  for (size_t k = 0; k < n; ++k) CHECK(flipped.raw_pixels[k] == bv.raw_pixels[n - 1 - k]);
  CHECK(ReverseCornerOrder(flipped).raw_pixels == bv.raw_pixels);
}
