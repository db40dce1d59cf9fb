// OpenCV's camera formula, written once over a scalar type T (double, or a
// ceres::Jet for automatic differentiation): a camera-frame point to
// distorted normalised coordinates. `Camera` (camera.h) and the Ceres
// plugin's rp1k cost (which fits the coefficients) both project through it.
//
//   const double k[5] = {-0.1, 0.02, 0, 0, 0};  // k1 k2 p1 p2 k3
//   Eigen::Vector2d xd;
//   DistortedNormalised(k, false, Eigen::Vector3d(0.01, 0.02, 0.5), &xd);
//   // pixel = (fx xd.x() + cx, fy xd.y() + cy), as cv::projectPoints
#pragma once

#include <Eigen/Core>

namespace rwhe {

// The radial factor's numerator and denominator at r2 = x^2 + y^2:
//   num = 1 + k1 r2 + k2 r2^2 + k3 r2^3,  den = 1 + k4 r2 + k5 r2^2 + k6 r2^3
// `k` holds OpenCV's k1 k2 p1 p2 k3, and k4 k5 k6 after them when
// `rational`; without them den is 1 and not computed (5-term cameras get
// the bits they had before the rational model existed).
template <typename T>
void RadialTerms(const T* k, bool rational, const T& r2, T* num, T* den) {
  *num = T(1.0) + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
  *den = rational ? T(1.0) + r2 * (k[5] + r2 * (k[6] + r2 * k[7])) : T(1.0);
}

// OpenCV's distortion D of undistorted normalised coordinates xy = (x, y):
//   radial = num / den (RadialTerms)
//   xd = x radial + 2 p1 x y + p2 (r2 + 2 x^2)
//   yd = y radial + p1 (r2 + 2 y^2) + 2 p2 x y
// and, when jac is given, its Jacobian d(xd, yd) / d(x, y).
template <typename T>
Eigen::Matrix<T, 2, 1> Distortion(const T* k, bool rational, const Eigen::Matrix<T, 2, 1>& xy,
                                  Eigen::Matrix<T, 2, 2>* jac = nullptr) {
  const T k1 = k[0], k2 = k[1], p1 = k[2], p2 = k[3], k3 = k[4];
  const T x = xy.x(), y = xy.y();
  const T r2 = x * x + y * y;
  T radial, den;
  RadialTerms(k, rational, r2, &radial, &den);
  T dradial(0.0);  // d radial / d r2, for the Jacobian
  if (jac) {
    dradial = k1 + r2 * (T(2.0) * k2 + T(3.0) * k3 * r2);
    if (rational) {
      const T dden = k[5] + r2 * (T(2.0) * k[6] + T(3.0) * k[7] * r2);
      dradial = (dradial * den - radial * dden) / (den * den);
    }
  }
  if (rational) radial /= den;
  const Eigen::Matrix<T, 2, 1> out(x * radial + T(2.0) * p1 * x * y + p2 * (r2 + T(2.0) * x * x),
                                   y * radial + p1 * (r2 + T(2.0) * y * y) + T(2.0) * p2 * x * y);
  if (jac) {
    (*jac)(0, 0) = radial + T(2.0) * x * x * dradial + T(2.0) * p1 * y + T(6.0) * p2 * x;
    (*jac)(0, 1) = T(2.0) * x * y * dradial + T(2.0) * p1 * x + T(2.0) * p2 * y;
    (*jac)(1, 0) = (*jac)(0, 1);
    (*jac)(1, 1) = radial + T(2.0) * y * y * dradial + T(6.0) * p1 * y + T(2.0) * p2 * x;
  }
  return out;
}

// The derivative of the 5-term distortion (k1 k2 p1 p2 k3, no rational
// part) by its coefficients at xy.
template <typename T>
Eigen::Matrix<T, 2, 5> DistortionByCoefficients(const Eigen::Matrix<T, 2, 1>& xy) {
  const T x = xy.x(), y = xy.y();
  const T r2 = x * x + y * y;
  Eigen::Matrix<T, 2, 5> d;
  d << x * r2, x * r2 * r2, T(2.0) * x * y, r2 + T(2.0) * x * x, x * r2 * r2 * r2,  //
      y * r2, y * r2 * r2, r2 + T(2.0) * y * y, T(2.0) * x * y, y * r2 * r2 * r2;
  return d;
}

// A camera-frame point -> distorted normalised coordinates D(x / z, y / z).
// False (and *xd untouched) for a point at or behind the camera plane.
template <typename T>
bool DistortedNormalised(const T* k, bool rational, const Eigen::Matrix<T, 3, 1>& p_cam,
                         Eigen::Matrix<T, 2, 1>* xd) {
  if (!(p_cam.z() > T(1e-9))) return false;
  *xd =
      Distortion(k, rational, Eigen::Matrix<T, 2, 1>(p_cam.x() / p_cam.z(), p_cam.y() / p_cam.z()));
  return true;
}

}  // namespace rwhe
