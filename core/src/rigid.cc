#include "rwhe/rigid.h"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace rwhe {

Rigid MakeRigid(const Mat3& rotation, const Vec3& translation) {
  Rigid t = Rigid::Identity();
  t.linear() = rotation;
  t.translation() = translation;
  return t;
}

Rigid MakeRigid(const Eigen::Quaterniond& rotation, const Vec3& translation) {
  return MakeRigid(rotation.normalized().toRotationMatrix(), translation);
}

Mat3 RotationFromAxisAngle(const Vec3& axis_angle) {
  const double angle = axis_angle.norm();
  if (angle < 1e-300) return Mat3::Identity();
  return Eigen::AngleAxisd(angle, axis_angle / angle).toRotationMatrix();
}

Vec3 AxisAngleFromRotation(const Mat3& rotation) {
  const Eigen::AngleAxisd aa(CanonicalQuaternion(rotation));
  return aa.axis() * aa.angle();
}

Eigen::Quaterniond CanonicalQuaternion(const Mat3& rotation) {
  Eigen::Quaterniond q(rotation);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;
  return q;
}

bool IsRigidMatrix(const Mat4& m, double tol, std::string* why) {
  auto fail = [&](const std::string& msg) {
    if (why) *why = msg;
    return false;
  };
  if (!m.allFinite()) return fail("matrix has a NaN or infinite entry");
  if (std::abs(m(3, 0)) > tol || std::abs(m(3, 1)) > tol ||
      std::abs(m(3, 2)) > tol || std::abs(m(3, 3) - 1.0) > tol) {
    return fail("last row is not [0 0 0 1]");
  }
  const Mat3 r = m.topLeftCorner<3, 3>();
  const double ortho = (r.transpose() * r - Mat3::Identity()).cwiseAbs().maxCoeff();
  if (ortho > tol) {
    std::ostringstream s;
    s << "rotation block is not orthonormal (max |R^T R - I| = " << ortho
      << ", tolerance " << tol << ")";
    return fail(s.str());
  }
  if (r.determinant() < 0) return fail("rotation block has determinant -1 (a reflection)");
  return true;
}

Mat3 NearestRotation(const Mat3& m) {
  Eigen::JacobiSVD<Mat3> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 d = Mat3::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

Rigid RigidFromMatrix(const Mat4& m) {
  return MakeRigid(NearestRotation(m.topLeftCorner<3, 3>()), m.topRightCorner<3, 1>());
}

double RotationAngle(const Mat3& rotation) {
  // atan2 of (|axis part|, trace part) stays accurate near 0 and near pi.
  const Vec3 v(rotation(2, 1) - rotation(1, 2), rotation(0, 2) - rotation(2, 0),
               rotation(1, 0) - rotation(0, 1));
  const double s = 0.5 * v.norm();
  const double c = 0.5 * (rotation.trace() - 1.0);
  return std::atan2(s, c);
}

double GeodesicAngle(const Mat3& a, const Mat3& b) {
  return RotationAngle(a.transpose() * b);
}

Mat3 ChordalMeanRotation(const std::vector<Mat3>& rotations) {
  Mat3 sum = Mat3::Zero();
  for (const Mat3& r : rotations) sum += r;
  return NearestRotation(sum);
}

Rigid AverageRigid(const std::vector<Rigid>& transforms) {
  std::vector<Mat3> rotations;
  Vec3 t = Vec3::Zero();
  for (const Rigid& x : transforms) {
    rotations.push_back(x.linear());
    t += x.translation();
  }
  if (!transforms.empty()) t /= static_cast<double>(transforms.size());
  return MakeRigid(ChordalMeanRotation(rotations), t);
}

Mat3 RotationFromYawPitchRoll(const Vec3& ypr) {
  return (Eigen::AngleAxisd(ypr[0], Vec3::UnitZ()) * Eigen::AngleAxisd(ypr[1], Vec3::UnitY()) *
          Eigen::AngleAxisd(ypr[2], Vec3::UnitX()))
      .toRotationMatrix();
}

Vec3 YawPitchRollFromRotation(const Mat3& r) {
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  const double pitch = std::atan2(-r(2, 0), std::hypot(r(2, 1), r(2, 2)));
  const double roll = std::atan2(r(2, 1), r(2, 2));
  return Vec3(yaw, pitch, roll);
}

}  // namespace rwhe
