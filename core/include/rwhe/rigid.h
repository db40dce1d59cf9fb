// Rigid transforms with a_from_b naming.
//
// A `Rigid` named `a_from_b` maps coordinates in frame b to frame a:
//   x_in_a = a_from_b * x_in_b
// so compositions cancel by eye:
//   base_from_target = base_from_tool * tool_from_cam * cam_from_target;
// Metres and radians inside; degrees and millimetres only in reports.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <string>
#include <vector>

namespace rwhe {

using Rigid = Eigen::Isometry3d;
using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kPi = 3.14159265358979323846;
inline double Deg(double rad) { return rad * 180.0 / kPi; }
inline double Rad(double deg) { return deg * kPi / 180.0; }

// Builds a transform from a rotation matrix and a translation (no checks).
Rigid MakeRigid(const Mat3& rotation, const Vec3& translation);
// Builds a transform from a unit quaternion (normalised here) and a translation.
Rigid MakeRigid(const Eigen::Quaterniond& rotation, const Vec3& translation);
// Axis-angle vector (axis * angle, radians) to rotation and back; the inverse
// returns an angle in [0, pi].
Mat3 RotationFromAxisAngle(const Vec3& axis_angle);
Vec3 AxisAngleFromRotation(const Mat3& rotation);
// Unit quaternion with a non-negative scalar part (the canonical sign).
Eigen::Quaterniond CanonicalQuaternion(const Mat3& rotation);

// Checks that a 4x4 matrix is a rigid transform: finite, last row 0 0 0 1,
// rotation block orthonormal (|R^T R - I| <= tol) with det +1. On failure
// returns false and says why in *why (when given).
bool IsRigidMatrix(const Mat4& m, double tol, std::string* why);
// Converts a checked 4x4 matrix; the rotation block is re-orthonormalised
// (nearest rotation) so that rounding in files does not accumulate.
Rigid RigidFromMatrix(const Mat4& m);
// Nearest rotation matrix (Frobenius) to an arbitrary 3x3 matrix, det +1.
Mat3 NearestRotation(const Mat3& m);
// The cross-product matrix of v: Skew(v) * w = v.cross(w).
inline Mat3 Skew(const Vec3& v) {
  Mat3 s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

// Rotation Rz(yaw) Ry(pitch) Rx(roll) (ZYX Euler angles, radians;
// URDF and ROS call the same rotation rpy = (roll, pitch, yaw)) and back;
// the inverse returns pitch in [-pi/2, pi/2].
Mat3 RotationFromYawPitchRoll(const Vec3& yaw_pitch_roll);
Vec3 YawPitchRollFromRotation(const Mat3& rotation);

// Geodesic angle between two rotations, radians in [0, pi].
double RotationAngle(const Mat3& rotation);
double GeodesicAngle(const Mat3& a, const Mat3& b);
// Chordal L2 mean of rotations: the rotation nearest to their arithmetic mean.
Mat3 ChordalMeanRotation(const std::vector<Mat3>& rotations);
// Chordal mean rotation with the arithmetic mean translation.
Rigid AverageRigid(const std::vector<Rigid>& transforms);

}  // namespace rwhe
