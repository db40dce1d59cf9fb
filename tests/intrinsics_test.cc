// The camera stage (rwhe/intrinsics.h), made linear in the views (issue
// 23): CalibrateFromViews' Zhang fit (calibrateCamera's Levenberg-Marquardt
// with its normal equations solved through the Schur complement of the
// views' poses, zhang_fit.cc) against cv::calibrateCamera on the same
// corners, and on the shipped datasets/sim_chessboard's detections with its
// covariance, standard deviations and weaknesses. (The refit of a known
// camera: known_camera_test.cc; the outlier screening's leave-one-out:
// outliers_test.cc.)
#include "rwhe/intrinsics.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/detect_views.h"
#include "rwhe/pipeline.h"
#include "rwhe/prepare.h"
#include "test_util.h"

namespace {

using rwhe::BoardView;
using rwhe::Camera;
using rwhe::Problem;
using rwhe_test::CameraDifference;
using rwhe_test::CompareCameras;
using rwhe_test::CvFit;
using rwhe_test::DistortedViews;
using rwhe_test::OpenCvFit;

const Camera kCamera = rwhe_test::DistortedCamera();

// BoardViews of a prepared problem's views (their detected corners).
std::vector<BoardView> ViewsOf(const Problem& p) {
  std::vector<BoardView> views;
  for (size_t i = 0; i < p.views.size(); ++i) {
    views.push_back({i, p.views[i].corner_ids, p.views[i].raw_pixels, p.views[i].target_points});
  }
  return views;
}

void CheckSameFit(const std::string& what, const std::vector<BoardView>& views, int width,
                  int height) {
  const rwhe::CameraCalibration cal = rwhe::CalibrateFromViews(views, width, height, what);
  const CvFit cv_fit = OpenCvFit(views, width, height, 0);
  const CameraDifference d = CompareCameras(cal.camera, cv_fit.camera);
  INFO(what << ": " << views.size() << " views; fx " << cal.camera.fx() << " (OpenCV "
            << cv_fit.camera.fx() << "), K relative difference " << d.k_rel
            << ", distortion difference " << d.dist_abs << ", rms " << cal.rms_px << " (OpenCV "
            << cv_fit.rms << ")");
  CHECK(d.k_rel < 1e-8);
  CHECK(d.dist_abs < 1e-7);
  CHECK(std::abs(cal.rms_px / cv_fit.rms - 1) < 1e-9);
  if (cal.reduced) {
    const CvFit cv_reduced = OpenCvFit(views, width, height, cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3);
    const CameraDifference r = CompareCameras(*cal.reduced, cv_reduced.camera);
    INFO("reduced model (k2 = k3 = 0): K relative difference " << r.k_rel);
    CHECK(r.k_rel < 1e-8);
    CHECK(r.dist_abs < 1e-7);
  }
}

}  // namespace

TEST_CASE("camera stage: the Schur-complement Zhang fit gives cv::calibrateCamera's camera",
          "[camera_scaling]") {
  SECTION("40 views of a known camera, 0.2 px noise") {
    const std::vector<BoardView> views = DistortedViews(40, 3, kCamera, 0.2);
    CheckSameFit("known K", views, kCamera.width, kCamera.height);
    // And the camera it recovers is the one that made the corners.
    const rwhe::CameraCalibration cal =
        rwhe::CalibrateFromViews(views, kCamera.width, kCamera.height, "known K");
    CHECK(std::abs(cal.camera.fx() - kCamera.fx()) < 3 * cal.stddev[0] + 0.5);
    CHECK(std::abs(cal.camera.cx() - kCamera.cx()) < 3 * cal.stddev[2] + 0.5);
    CHECK(std::abs(cal.camera.dist[0] - kCamera.dist[0]) < 3 * cal.stddev[4] + 0.01);
    CHECK(cal.rms_px > 0.15);
    CHECK(cal.rms_px < 0.3);
  }
  SECTION("8 views: weak, so the reduced model is fitted too") {
    const std::vector<BoardView> views = DistortedViews(8, 5, kCamera, 0.3);
    const rwhe::CameraCalibration cal =
        rwhe::CalibrateFromViews(views, kCamera.width, kCamera.height, "weak");
    REQUIRE(cal.reduced);
    CHECK(cal.reduced->dist[1] == 0.0);
    CHECK(cal.reduced->dist[4] == 0.0);
    CheckSameFit("weak", views, kCamera.width, kCamera.height);
  }
  SECTION("the shipped sim_chessboard's detections") {
    const std::string manifest =
        std::string(RWHE_SOURCE_DIR) + "/datasets/sim_chessboard/dataset.yaml";
    const rwhe::Dataset d = rwhe::LoadDataset(manifest);
    CheckSameFit("sim_chessboard", ViewsOf(rwhe_test::UncheckedProblem(manifest)), d.image_width,
                 d.image_height);
  }
}

// The study's datasets and kuka_3 (detection takes a while: run by name).
TEST_CASE("camera stage: the shared datasets' cameras are calibrateCamera's",
          "[.][camera_scaling_shared]") {
  for (const std::string name : {"kuka_1", "kuka_3", "CS_synthetic_1", "CS_synthetic_3"}) {
    if (!rwhe_test::RequireShared(name)) return;
    const std::string manifest = rwhe_test::SharedDataset(name);
    const rwhe::Dataset d = rwhe::LoadDataset(manifest);
    const std::vector<BoardView> views = ViewsOf(rwhe_test::UncheckedProblem(manifest));
    const rwhe::CameraCalibration cal =
        rwhe::CalibrateFromViews(views, d.image_width, d.image_height, name);
    const CvFit cv_fit = OpenCvFit(views, d.image_width, d.image_height, 0);
    const CameraDifference diff = CompareCameras(cal.camera, cv_fit.camera);
    WARN(name << ": " << views.size() << " views, fx " << cal.camera.fx() << " fy "
              << cal.camera.fy() << " cx " << cal.camera.cx() << " cy " << cal.camera.cy()
              << "; K relative difference to calibrateCamera " << diff.k_rel << ", distortion "
              << diff.dist_abs << ", rms " << cal.rms_px << " vs " << cv_fit.rms << " (relative "
              << std::abs(cal.rms_px / cv_fit.rms - 1) << ")");
    CHECK(diff.k_rel < 1e-6);
    CHECK(std::abs(cal.rms_px / cv_fit.rms - 1) < 1e-6);
  }
}

using namespace rwhe;

namespace {

using rwhe_test::ShippedDetections;

}  // namespace

TEST_CASE("CalibrateFromViews: covariance, standard deviations and weaknesses",
          "[pipeline][camera]") {
  const DetectionResult& det = ShippedDetections();
  REQUIRE(det.views.size() == 12);
  const CameraCalibration cal = CalibrateFromViews(det.views, 1024, 768, "test");
  CHECK(cal.estimated);
  CHECK(cal.views == 12);
  REQUIRE(cal.stddev.size() == 9);
  REQUIRE(cal.covariance.size() == 81);
  // stddev is the root of the covariance's diagonal, and cv::calibrateCamera's
  // own sigmas (which rwhe no longer asks for: they cost 3-4x the fit) are
  // the same up to its residual variance, which divides by the number of
  // points (648) less the parameters (81) where the residuals are twice as
  // many (1296).
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (const BoardView& v : det.views) {
    object.emplace_back();
    image.emplace_back();
    for (size_t k = 0; k < v.target_points.size(); ++k) {
      const Vec3& p = v.target_points[k];
      object.back().emplace_back(p.x(), p.y(), p.z());
      image.back().emplace_back(v.raw_pixels[k].x(), v.raw_pixels[k].y());
    }
  }
  cv::Mat K, dist, opencv_stddev, extrinsics_stddev, per_view;
  std::vector<cv::Mat> rvecs, tvecs;
  cv::calibrateCamera(object, image, cv::Size(1024, 768), K, dist, rvecs, tvecs, opencv_stddev,
                      extrinsics_stddev, per_view, cv::CALIB_USE_LU);
  // rwhe's fit (FitZhang: the same LM, its steps through the Schur
  // complement of the views' poses) ends where calibrateCamera does, to
  // rounding of the other linear algebra (1.4e-12 relative here).
  CHECK(K.at<double>(0, 0) == Approx(cal.camera.fx()).epsilon(1e-10));
  const double opencv_scale = std::sqrt((648.0 - 81) / (1296.0 - 81));
  for (int k = 0; k < 9; ++k) {
    INFO(IntrinsicNames()[k]);
    CHECK(std::sqrt(cal.covariance[k * 9 + k]) == Approx(cal.stddev[k]).epsilon(1e-9));
    CHECK(cal.stddev[k] == Approx(opencv_scale * opencv_stddev.at<double>(k)).epsilon(0.01));
  }
  // 12 good views of the render's camera (f 900, centre (512, 384)): nothing weak.
  CHECK(cal.camera.fx() == Approx(900).margin(0.2));
  CHECK(cal.weaknesses.empty());

  // Four of them: too few, and the uncertainty shows.
  const std::vector<BoardView> four(det.views.begin(), det.views.begin() + 4);
  const CameraCalibration weak = CalibrateFromViews(four, 1024, 768, "test");
  REQUIRE_FALSE(weak.weaknesses.empty());
  CHECK_THAT(weak.weaknesses[0], Catch::Contains("only 4 views"));
  for (int k = 0; k < 4; ++k) CHECK(weak.stddev[k] > cal.stddev[k]);
}
