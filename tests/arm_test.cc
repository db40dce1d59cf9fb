// The DH arm (forward and inverse kinematics of the KUKA KR5) and the section
// 3.3 derivation of the robot orientation noise from it.
#include "rwhe/arm.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "rwhe/noise.h"
#include "test_util.h"

using namespace rwhe;

namespace {

using rwhe_test::RigidNear;

bool SameJointsModulo2Pi(const std::vector<double>& a, const std::vector<double>& b, double tol) {
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::abs(WrapAngle(a[i] - b[i])) > tol) return false;
  }
  return true;
}

}  // namespace

TEST_CASE("KR5 forward kinematics at zero joints matches the hand computation", "[arm]") {
  // At q = 0: frame 1 at (0.18, 0, 0.4) with z1 = -y; d2 along z1 and d3 along
  // z2 = -z1 cancel, so frame 3 sits at (0.18 + 0.6 + 0.12, 0, 0.4) with
  // z3 = -z (the forearm hangs down); the wrist centre is 0.62 below it and
  // the TCP another 0.115 along z6 = -z. Flange axes x = x, y = -y, z = -z.
  const Arm arm = Arm::KukaKr5();
  const Rigid base_from_tcp = arm.BaseFromTcp(std::vector<double>(6, 0.0));
  CHECK((base_from_tcp.translation() - Vec3(0.9, 0.0, 0.4 - 0.62 - 0.115)).norm() < 1e-12);
  CHECK((base_from_tcp.linear() - Vec3(1, -1, -1).asDiagonal().toDenseMatrix()).norm() < 1e-12);
  const Rigid base_from_flange = arm.BaseFromFlange(std::vector<double>(6, 0.0));
  CHECK((base_from_flange.translation() - Vec3(0.9, 0.0, -0.22)).norm() < 1e-12);
  CHECK_THROWS_AS(arm.BaseFromTcp({0.0, 0.0}), std::invalid_argument);
}

TEST_CASE("the KR5 has a spherical wrist and a closed form", "[arm]") {
  std::string why;
  CHECK(Arm::KukaKr5().HasClosedForm(&why));
  CHECK(why.empty());
  Arm offset_wrist = Arm::KukaKr5();
  offset_wrist.joints[4].d = 0.01;
  CHECK_FALSE(offset_wrist.HasClosedForm(&why));
  CHECK_THAT(why, Catch::Contains("spherical"));
}

TEST_CASE("every IK solution reproduces its target, and the study's targets have 8", "[arm]") {
  const Arm arm = Arm::KukaKr5();
  const DeriveNoiseOptions study;
  REQUIRE(study.targets.size() == 2);
  IkOptions numeric;
  numeric.method = IkOptions::Method::kNumeric;
  numeric.numeric_starts = 200;
  for (const Rigid& target : study.targets) {
    const std::vector<std::vector<double>> closed = arm.Solve(target);
    // Shoulder front/back x elbow up/down x wrist flipped or not; the
    // released code used seven of them.
    CHECK(closed.size() == 8);
    for (const std::vector<double>& q : closed) {
      CHECK_THAT(arm.BaseFromTcp(q), RigidNear(target, 1e-9, 1e-9));
      for (double qi : q) CHECK((qi > -kPi && qi <= kPi));
    }
    // A numeric solve from many random starts finds the same set, no more.
    const std::vector<std::vector<double>> found = arm.Solve(target, numeric);
    REQUIRE(found.size() == closed.size());
    for (size_t k = 0; k < found.size(); ++k) {
      bool matched = false;
      for (const std::vector<double>& q : closed) matched |= SameJointsModulo2Pi(found[k], q, 1e-6);
      CHECK(matched);
    }
  }
}

TEST_CASE("IK recovers the joints of random reachable poses", "[arm]") {
  const Arm arm = Arm::KukaKr5();
  NoiseRng rng(42);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> q(6);
    for (double& qi : q) qi = kPi * (2.0 * rng.Uniform() - 1.0);
    const Rigid target = arm.BaseFromTcp(q);
    const std::vector<std::vector<double>> solutions = arm.Solve(target);
    CHECK(!solutions.empty());
    CHECK(solutions.size() <= 8);
    bool has_original = false;
    for (const std::vector<double>& s : solutions) {
      CHECK_THAT(arm.BaseFromTcp(s), RigidNear(target, 1e-9, 1e-9));
      has_original |= SameJointsModulo2Pi(s, q, 1e-6);
    }
    CHECK(has_original);
  }
}

TEST_CASE("a pose out of reach has no IK solution", "[arm]") {
  Rigid far = Rigid::Identity();
  far.translation() = Vec3(3.0, 0.0, 0.5);
  CHECK(Arm::KukaKr5().Solve(far).empty());
  DeriveNoiseOptions options;
  options.targets.push_back(far);
  const DerivedNoise derived = DeriveRobotPoseNoise(options);
  CHECK_THAT(derived.error, Catch::Contains("out of the arm's reach"));
}

TEST_CASE("the noise derivation is deterministic in its seed", "[arm]") {
  DeriveNoiseOptions options;
  const DerivedNoise a = DeriveRobotPoseNoise(options);
  const DerivedNoise b = DeriveRobotPoseNoise(options);
  REQUIRE(a.error.empty());
  CHECK(a.kept == b.kept);
  CHECK(a.drawn == 2 * 8 * 100);
  CHECK(a.configs.size() == 16);
  CHECK(a.model.rot_mean_deg == b.model.rot_mean_deg);
  CHECK(a.model.rot_sigma_deg == b.model.rot_sigma_deg);
  options.seed = 2;
  const DerivedNoise c = DeriveRobotPoseNoise(options);
  CHECK(c.model.rot_sigma_deg != a.model.rot_sigma_deg);
  options.samples_per_config = 0;
  CHECK_FALSE(DeriveRobotPoseNoise(options).error.empty());
}

TEST_CASE("the derived orientation sigma is within 30% of the published", "[arm]") {
  // 100 samples per configuration (the study's n) puts ~1150 samples in the
  // window: the sigma's own sampling error is ~2%, and roll sits 26% below the
  // published value even when converged (see the measurement in the commit),
  // 4% from the bound. So the check runs with 5000 per configuration, where
  // the sampling error is ~0.3%.
  const RobotPoseNoise published = RobotPoseNoise::Study();
  DeriveNoiseOptions options;
  options.samples_per_config = 5000;
  const DerivedNoise derived = DeriveRobotPoseNoise(options);
  REQUIRE(derived.error.empty());
  CHECK(derived.drawn == 16 * 5000);
  CHECK(derived.kept > derived.drawn / 2);
  for (int axis = 0; axis < 3; ++axis) {
    INFO("axis " << axis << ": derived " << derived.model.rot_sigma_deg[axis] << " deg, published "
                 << published.rot_sigma_deg[axis] << " deg");
    CHECK(derived.model.rot_sigma_deg[axis] == Approx(published.rot_sigma_deg[axis]).epsilon(0.30));
    // The mean is a small fraction of the sigma, as published.
    CHECK(std::abs(derived.model.rot_mean_deg[axis]) < 0.2 * published.rot_sigma_deg[axis]);
  }
  // The translation part is the measured one.
  CHECK(derived.model.trans_mean_m == published.trans_mean_m);
  CHECK(derived.model.trans_sigma_m == published.trans_sigma_m);
  CHECK(derived.model.Check().empty());
}
