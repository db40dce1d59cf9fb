// CalibrateFromViews (rwhe/intrinsics.h): Zhang's method on the shipped
// datasets/sim_chessboard's detections, with its covariance, standard
// deviations and weaknesses.
#include "rwhe/intrinsics.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/calib3d.hpp>

#include "rwhe/detect_views.h"
#include "test_util.h"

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
