// camera_model.h: OpenCV's distortion written once, for Camera and for the
// Ceres plugin's rp1k cost.
#include "rwhe/camera_model.h"

#include <ceres/jet.h>

#include <catch2/catch.hpp>
#include <opencv2/calib3d.hpp>
#include <vector>

#include "ceres_costs.h"
#include "rwhe/camera.h"

namespace {

using rwhe::Camera;
using rwhe::Vec2;
using rwhe::Vec3;

const std::vector<Vec3>& Points() {
  static const std::vector<Vec3> points = {
      {0.0, 0.0, 1.0}, {0.1, -0.05, 0.8}, {-0.3, 0.2, 1.1}, {0.25, 0.3, 0.9}, {-0.4, -0.35, 1.3}};
  return points;
}

}  // namespace

TEST_CASE("camera_model: the distortion is cv::projectPoints' for 5 and 8 coefficients",
          "[core][camera]") {
  for (const std::vector<double>& dist :
       std::vector<std::vector<double>>{{-0.12, 0.05, 0.001, -0.002, 0.01},
                                        {0.3, -0.1, 0.0005, 0.001, 0.02, 0.25, -0.05, 0.01}}) {
    const Camera cam = Camera::Make(640, 480, 600, 610, 319.5, 241.0, dist);
    std::vector<cv::Point3d> object;
    for (const Vec3& p : Points()) object.emplace_back(p.x(), p.y(), p.z());
    std::vector<cv::Point2d> expected;
    const cv::Matx33d k(600, 0, 319.5, 0, 610, 241.0, 0, 0, 1);
    cv::projectPoints(object, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, dist, expected);
    double coefficients[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    for (size_t i = 0; i < dist.size(); ++i) coefficients[i] = dist[i];
    for (size_t i = 0; i < object.size(); ++i) {
      Vec2 xd = Vec2::Zero();
      REQUIRE(rwhe::DistortedNormalised(coefficients, dist.size() > 5, Points()[i], &xd));
      const Vec2 pixel(600 * xd.x() + 319.5, 610 * xd.y() + 241.0);
      CHECK((pixel - Vec2(expected[i].x, expected[i].y)).norm() < 1e-9);
      Vec2 via_camera = Vec2::Zero();
      REQUIRE(cam.Project(Points()[i], &via_camera));
      CHECK(via_camera == pixel);  // Camera projects through the same formula, bit for bit
    }
  }
  // At or behind the camera plane: no projection.
  const double k5[5] = {0.1, 0, 0, 0, 0};
  Vec2 xd(7, 7);
  CHECK_FALSE(rwhe::DistortedNormalised(k5, false, Vec3(0.1, 0.1, 0.0), &xd));
  CHECK(xd == Vec2(7, 7));
}

TEST_CASE("camera_model: Jacobians by the point and by the coefficients match differences",
          "[core][camera]") {
  const double k8[8] = {0.3, -0.1, 0.0005, 0.001, 0.02, 0.25, -0.05, 0.01};
  const double h = 1e-7;
  for (bool rational : {false, true}) {
    for (const Vec3& p : Points()) {
      const Vec2 xy = p.head<2>() / p.z();
      Eigen::Matrix2d jac;
      const Vec2 d = rwhe::Distortion(k8, rational, xy, &jac);
      CHECK(d == rwhe::Distortion(k8, rational, xy));  // the Jacobian does not move the value
      for (int c = 0; c < 2; ++c) {
        Vec2 plus = xy, minus = xy;
        plus(c) += h;
        minus(c) -= h;
        const Vec2 numeric =
            (rwhe::Distortion(k8, rational, plus) - rwhe::Distortion(k8, rational, minus)) /
            (2 * h);
        CHECK((jac.col(c) - numeric).norm() < 1e-7);
      }
    }
  }
  // By k1 k2 p1 p2 k3, for the 5-term model (rp1k's camera block), also
  // through Jets.
  using Jet = ceres::Jet<double, 5>;
  for (const Vec3& p : Points()) {
    const Vec2 xy = p.head<2>() / p.z();
    const Eigen::Matrix<double, 2, 5> by = rwhe::DistortionByCoefficients<double>(xy);
    Jet k[5];
    for (int i = 0; i < 5; ++i) k[i] = Jet(k8[i], i);
    const Eigen::Matrix<Jet, 2, 1> jet_xy(Jet(xy.x()), Jet(xy.y()));
    const Eigen::Matrix<Jet, 2, 1> d = rwhe::Distortion(k, false, jet_xy);
    for (int r = 0; r < 2; ++r) {
      CHECK(d(r).a == rwhe::Distortion(k8, false, xy)(r));
      CHECK((d(r).v.transpose() - by.row(r)).norm() < 1e-12);
    }
  }
}

TEST_CASE("camera_model: the Ceres rp1k camera projects as Camera does", "[solver][ceres]") {
  // With f0 = 1 and no skew, CameraModel's pixel is Camera's, bit for bit:
  // the same distortion, then fx xd + cx.
  const std::vector<double> dist = {-0.12, 0.05, 0.001, -0.002, 0.01};
  const Camera cam = Camera::Make(640, 480, 600, 610, 319.5, 241.0, dist);
  const rwhe::ceres_costs::CameraModel model;  // f0 1, skew 0
  const double intrinsics[4] = {600, 610, 319.5, 241.0};
  for (const Vec3& p : Points()) {
    double uv[2] = {0, 0};
    REQUIRE(model.Project(intrinsics, dist.data(), p, uv));
    Vec2 pixel = Vec2::Zero();
    REQUIRE(cam.Project(p, &pixel));
    CHECK(uv[0] == pixel.x());
    CHECK(uv[1] == pixel.y());
    // ProjectWithJacobian keeps Project's values and differentiates them.
    double uv_j[2] = {0, 0};
    Eigen::Matrix<double, 2, 3> duv_dp;
    Eigen::Matrix<double, 2, 9> duv_dcamera;
    REQUIRE(model.ProjectWithJacobian(intrinsics, dist.data(), p, uv_j, &duv_dp, &duv_dcamera));
    CHECK(uv_j[0] == uv[0]);
    CHECK(uv_j[1] == uv[1]);
    for (int c = 0; c < 3; ++c) {
      const double h = 1e-7;
      Vec3 plus = p, minus = p;
      plus(c) += h;
      minus(c) -= h;
      double up[2] = {0, 0}, um[2] = {0, 0};
      REQUIRE(model.Project(intrinsics, dist.data(), plus, up));
      REQUIRE(model.Project(intrinsics, dist.data(), minus, um));
      CHECK(std::abs(duv_dp(0, c) - (up[0] - um[0]) / (2 * h)) < 1e-4);
      CHECK(std::abs(duv_dp(1, c) - (up[1] - um[1]) / (2 * h)) < 1e-4);
    }
  }
}
