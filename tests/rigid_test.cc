// Rigid helpers (rwhe/rigid.h): frame round trips, rotation angles, the
// rigid-matrix check, means of rotations and transforms.
#include "rwhe/rigid.h"

#include <catch2/catch.hpp>
#include <random>
#include <string>
#include <vector>

using namespace rwhe;

namespace {
Rigid RandomRigid(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  return MakeRigid(RotationFromAxisAngle(Vec3(g(rng), g(rng), g(rng))),
                   Vec3(g(rng), g(rng), g(rng)));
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
  const Rigid avg =
      AverageRigid({MakeRigid(center, Vec3(1, 0, 0)), MakeRigid(center, Vec3(0, 1, 0))});
  CHECK((avg.translation() - Vec3(0.5, 0.5, 0)).norm() < 1e-15);
}

TEST_CASE("yaw-pitch-roll is Rz Ry Rx and round trips, the nearest rotation and Skew",
          "[core][rigid]") {
  const Vec3 ypr(Rad(30), Rad(-20), Rad(10));
  const Mat3 r = RotationFromYawPitchRoll(ypr);
  const Mat3 by_hand =
      (Eigen::AngleAxisd(ypr[0], Vec3::UnitZ()) * Eigen::AngleAxisd(ypr[1], Vec3::UnitY()) *
       Eigen::AngleAxisd(ypr[2], Vec3::UnitX()))
          .toRotationMatrix();
  CHECK((r - by_hand).norm() < 1e-15);
  CHECK((YawPitchRollFromRotation(r) - ypr).norm() < 1e-12);
  std::mt19937_64 rng(11);
  for (int k = 0; k < 100; ++k) {
    const Mat3 q = RandomRigid(rng).linear();
    const Vec3 back = YawPitchRollFromRotation(q);
    CHECK(std::abs(back[1]) <= kPi / 2 + 1e-15);
    CHECK(GeodesicAngle(RotationFromYawPitchRoll(back), q) < 1e-12);
  }
  // A rotation with rounding noise and a scale comes back to the rotation.
  Mat3 noisy = 1.001 * r;
  noisy(0, 1) += 1e-4;
  const Mat3 nearest = NearestRotation(noisy);
  CHECK((nearest.transpose() * nearest - Mat3::Identity()).norm() < 1e-14);
  CHECK(nearest.determinant() == Approx(1.0).epsilon(1e-14));
  CHECK(GeodesicAngle(nearest, r) < 1e-4);
  // Skew(v) * w is v x w.
  const Vec3 v(0.3, -1.2, 2.0), w(-0.7, 0.4, 1.1);
  CHECK((Skew(v) * w - v.cross(w)).norm() < 1e-15);
}
