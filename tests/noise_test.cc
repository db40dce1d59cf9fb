// The study's noise models: draws of RobotPoseNoise have the model's moments.
#include "rwhe/noise.h"

#include <catch2/catch.hpp>
#include <cmath>

using namespace rwhe;

TEST_CASE("RobotPoseNoise::Study draws have the model's mean and sigma per axis", "[noise]") {
  const RobotPoseNoise model = RobotPoseNoise::Study();
  NoiseRng rng(7, 3, 1);
  const int n = 200000;
  Vec3 rot_sum = Vec3::Zero(), rot_sq = Vec3::Zero(), t_sum = Vec3::Zero(), t_sq = Vec3::Zero();
  for (int k = 0; k < n; ++k) {
    const Rigid noise = model.Draw(&rng);
    const Vec3 ypr_deg = YawPitchRollFromRotation(noise.linear()) * (180.0 / kPi);
    rot_sum += ypr_deg;
    rot_sq += ypr_deg.cwiseProduct(ypr_deg);
    t_sum += noise.translation();
    t_sq += noise.translation().cwiseProduct(noise.translation());
  }
  auto check_axis = [n](double sum, double sq, double mean, double sigma, const char* what) {
    const double m = sum / n;
    const double s = std::sqrt((sq - n * m * m) / (n - 1));
    INFO(what << ": mean " << m << " (model " << mean << "), sigma " << s << " (model " << sigma
              << ")");
    // Five standard errors: sigma / sqrt(n) for the mean, sigma / sqrt(2n)
    // for the standard deviation of a Gaussian.
    CHECK(std::abs(m - mean) < 5.0 * sigma / std::sqrt(n));
    CHECK(std::abs(s - sigma) < 5.0 * sigma / std::sqrt(2.0 * n));
  };
  const char* rot_names[] = {"yaw", "pitch", "roll"};
  const char* t_names[] = {"x", "y", "z"};
  for (int axis = 0; axis < 3; ++axis) {
    check_axis(rot_sum[axis], rot_sq[axis], model.rot_mean_deg[axis], model.rot_sigma_deg[axis],
               rot_names[axis]);
    check_axis(t_sum[axis], t_sq[axis], model.trans_mean_m[axis], model.trans_sigma_m[axis],
               t_names[axis]);
  }
}

TEST_CASE("NoiseRng is deterministic in its seed tuple", "[noise]") {
  NoiseRng a(1, 2, 3), b(1, 2, 3), c(1, 2, 4);
  for (int k = 0; k < 10; ++k) {
    const double x = a.Normal();
    CHECK(x == b.Normal());
    CHECK(x != c.Normal());
  }
}
