#include "rwhe/camera.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace rwhe {

namespace {

// The coefficients in the form camera_model.h takes: dist padded with
// zeros to 8, and whether the rational part k4..k6 was given (without it
// the rational part is skipped, so that 5-term cameras give the same bits
// as before it existed).
struct Coefficients {
  explicit Coefficients(const std::vector<double>& d) : rational(d.size() > 5) {
    for (size_t i = 0; i < d.size() && i < 8; ++i) k[i] = d[i];
  }
  double k[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  bool rational;
};

// Distortion map D(x, y) and its Jacobian, OpenCV's formula (camera_model.h).
Vec2 DistortWithJacobian(const std::vector<double>& d, const Vec2& p, Eigen::Matrix2d* jac) {
  const Coefficients c(d);
  return Distortion(c.k, c.rational, p, jac);
}

// The radial part of the distortion as a map of the undistorted normalised
// radius: r_d = r (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6).
double RadialMap(const std::vector<double>& d, double r) {
  const Coefficients c(d);
  double num, den;
  RadialTerms(c.k, c.rational, r * r, &num, &den);
  if (!(den > 0)) return kNaN;  // the rational model's pole: no image beyond it
  return r * num / den;
}

std::string Num(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

std::string Size(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

}  // namespace

Camera Camera::Make(int width, int height, double fx, double fy, double cx, double cy,
                    const std::vector<double>& dist) {
  Camera cam;
  cam.K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  cam.dist = dist;
  cam.width = width;
  cam.height = height;
  return cam;
}

bool Camera::HasDistortion() const {
  for (double c : dist)
    if (c != 0.0) return true;
  return false;
}

std::vector<double> Camera::Coefficients8() const {
  std::vector<double> out(8, 0.0);
  for (size_t i = 0; i < dist.size() && i < 8; ++i) out[i] = dist[i];
  return out;
}

std::string Camera::CheckModel() const {
  if (width <= 0 || height <= 0) return "image size must be positive";
  if (!K.allFinite()) return "camera matrix must be finite";
  if (!(K(0, 0) > 0) || !(K(1, 1) > 0)) return "focal lengths must be positive";
  if (K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1) {
    return "the camera matrix must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]";
  }
  // OpenCV's projection and undistortion ignore K(0, 1): a skewed camera
  // would be used as an unskewed one without a word.
  if (std::abs(K(0, 1)) > 1e-9 * K(0, 0)) {
    return "the camera matrix has a skew K[0][1] = " + std::to_string(K(0, 1)) +
           ", which OpenCV's camera model (and so rwhe's) does not have; recalibrate without "
           "skew or set it to 0";
  }
  if (dist.size() != 0 && dist.size() != 4 && dist.size() != 5 && dist.size() != 8) {
    return "expected 0, 4, 5 or 8 distortion coefficients (k1 k2 p1 p2 [k3 [k4 k5 k6]]), got " +
           std::to_string(dist.size());
  }
  for (double c : dist) {
    if (!std::isfinite(c)) return "distortion coefficients must be finite";
  }
  return "";
}

std::string Camera::Check() const {
  if (std::string why = CheckModel(); !why.empty()) return why;
  // Every pixel must have exactly one ray: walk a grid over the image (border
  // included), undistort, and require a positive Jacobian determinant along
  // the segment from the optical axis to the ray (no fold of the lens model).
  const int n = 32;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      const Vec2 px(-0.5 + (width)*i / double(n), -0.5 + (height)*j / double(n));
      Vec3 ray;
      if (!PixelRay(px, &ray)) {
        return "the distortion cannot be inverted at pixel (" + std::to_string(px.x()) + ", " +
               std::to_string(px.y()) + "); use milder coefficients";
      }
      for (int t = 1; t <= 20; ++t) {
        Eigen::Matrix2d jac;
        DistortWithJacobian(dist, ray.head<2>() * (t / 20.0), &jac);
        if (jac.determinant() <= 0.05) {
          return "the distortion folds over inside the image (the lens model is not "
                 "one-to-one there); use milder coefficients";
        }
      }
    }
  }
  return "";
}

std::string Camera::CheckImage(bool* distortion) const {
  if (distortion) *distortion = false;
  if (std::string why = CheckModel(); !why.empty()) return why;
  const double w = width, h = height;
  const std::string size = Size(width, height);
  // Focal lengths: in pixels, of a real lens.
  const double fov_x = 2 * std::atan(w / (2 * fx())) * 180 / M_PI;
  const double fov_y = 2 * std::atan(h / (2 * fy())) * 180 / M_PI;
  const std::string fxfy = "fx " + Num(fx(), 1) + " fy " + Num(fy(), 1) + " px";
  if (fov_x > 170 || fov_y > 170) {
    return "the focal lengths " + fxfy + " give a field of view of " +
           Num(std::max(fov_x, fov_y), 1) + " deg on the " + size +
           " image, which a lens of OpenCV's model cannot have: focal lengths are in pixels (about "
           "the image width for a normal lens; millimetres divided by the pixel pitch in mm)";
  }
  if (fov_x < 0.5 || fov_y < 0.5) {
    return "the focal lengths " + fxfy + " give a field of view of " +
           Num(std::min(fov_x, fov_y), 3) + " deg on the " + size +
           " image, narrower than any lens a board can be calibrated with: check fx and fy "
           "(K[0][0], K[1][1]; in pixels, about the image width for a normal lens)";
  }
  if (fx() / fy() > 2.5 || fy() / fx() > 2.5) {
    return "fx " + Num(fx(), 1) + " and fy " + Num(fy(), 1) + " px differ by a factor of " +
           Num(std::max(fx() / fy(), fy() / fx()), 2) +
           ", where a camera's pixels are square to within a few percent: check fx and fy "
           "(K[0][0], K[1][1])";
  }
  // The principal point: inside the image and off its border.
  const double off_x = std::abs(cx() - 0.5 * (w - 1)) / w;
  const double off_y = std::abs(cy() - 0.5 * (h - 1)) / h;
  if (off_x > 0.45 || off_y > 0.45) {
    const bool outside = cx() < -0.5 || cx() > w - 0.5 || cy() < -0.5 || cy() > h - 0.5;
    std::string why = "the principal point (cx, cy) = (" + Num(cx(), 1) + ", " + Num(cy(), 1) +
                      ") lies " + (outside ? "outside the " : "on the border of the ") + size +
                      " image (its centre is (" + Num(0.5 * (w - 1), 1) + ", " +
                      Num(0.5 * (h - 1), 1) + ")): ";
    // A K of another resolution: one factor s that puts the principal
    // point at the centre of both axes.
    const double sx = 0.5 * w / (cx() + 0.5), sy = 0.5 * h / (cy() + 0.5);
    if (sx > 0 && sy > 0 && std::abs(sx / sy - 1) < 0.05 && (sx < 0.8 || sx > 1.25)) {
      // The principal point is near, not at, the centre: the factor is
      // taken as the nearest of the usual ratios of resolutions.
      double s = 0.5 * (sx + sy);
      for (double nice : {0.25, 1 / 3.0, 0.5, 2 / 3.0, 0.75, 1.5, 2.0, 3.0, 4.0}) {
        if (std::abs(s / nice - 1) < 0.12) s = nice;
      }
      const std::string other =
          Size(static_cast<int>(std::lround(w / s)), static_cast<int>(std::lround(h / s)));
      return why + "this K is that of " + other +
             " images (its principal point at their centre): the camera was calibrated at " +
             other + ": calibrate at " + size + " or scale K by " + Num(s, 3) +
             " (fx, fy, and cx + 0.5, cy + 0.5, times the factor)";
    }
    return why +
           "a lens's principal point lies near the image centre: check cx and cy (K[0][2], "
           "K[1][2]) and that K belongs to " +
           size + " images";
  }
  // The radial distortion: r -> r_d strictly increasing until r_d reaches
  // the farthest corner of the image (pixel borders at -0.5 and w - 0.5).
  double corner = 0;  // distorted normalised radius of the farthest corner
  for (double u : {-0.5, w - 0.5})
    for (double v : {-0.5, h - 0.5})
      corner = std::max(corner, std::hypot((u - cx()) / fx(), (v - cy()) / fy()));
  const double step = corner / 2000;
  double r = 0, rd = 0;
  while (rd < corner) {
    // Fine steps out to the corner's radius, then 0.1% of r (a strong
    // barrel distortion reaches the corner only far out).
    const double next_r = r + std::max(step, 1e-3 * r);
    const double next_rd = RadialMap(dist, next_r);
    if (!(next_rd > rd) || next_r > 100) {
      if (distortion) *distortion = true;
      std::string coeffs;
      for (size_t i = 0; i < dist.size(); ++i) {
        coeffs += (i ? ", " : "") + Num(dist[i], 6);
      }
      const std::string where =
          next_r > 100 ? ""
                       : " " + Num(rd * std::min(fx(), fy()), 0) + " px from the principal point";
      return "the distortion [" + coeffs + "] folds over inside the " + size +
             " image: its radial map r -> r_d (normalised) stops increasing at r_d = " +
             Num(rd, 3) + where + ", short of the farthest corner's " + Num(corner, 3) + " (" +
             Num(corner * std::min(fx(), fy()), 0) +
             " px), so pixels beyond have no ray or two: coefficients fitted to a board that "
             "never reached the image's edges; calibrate again with the board near the corners "
             "too, or check that these coefficients belong to this camera";
    }
    r = next_r;
    rd = next_rd;
  }
  return "";
}

Vec2 Camera::Distort(const Vec2& xy) const { return DistortWithJacobian(dist, xy, nullptr); }

bool Camera::Undistort(const Vec2& xy_distorted, Vec2* xy) const {
  Vec2 u = xy_distorted;
  for (int it = 0; it < 50; ++it) {
    Eigen::Matrix2d jac;
    const Vec2 residual = DistortWithJacobian(dist, u, &jac) - xy_distorted;
    if (residual.norm() < 1e-12) {
      *xy = u;
      return true;
    }
    const double det = jac.determinant();
    if (!(std::abs(det) > 1e-12)) return false;
    u -= jac.inverse() * residual;
    if (!u.allFinite() || u.norm() > 1e3) return false;
  }
  return false;
}

bool Camera::Project(const Vec3& p_cam, Vec2* pixel) const {
  const Coefficients c(dist);
  Vec2 d;
  if (!DistortedNormalised(c.k, c.rational, p_cam, &d)) return false;
  *pixel = Vec2(K(0, 0) * d.x() + K(0, 2), K(1, 1) * d.y() + K(1, 2));
  return true;
}

bool Camera::ProjectPinhole(const Vec3& p_cam, Vec2* pixel) const {
  if (!(p_cam.z() > 1e-9)) return false;
  const Vec3 q = K * p_cam;
  *pixel = Vec2(q.x() / q.z(), q.y() / q.z());
  return true;
}

bool Camera::PixelRay(const Vec2& pixel, Vec3* ray) const {
  const Vec2 d((pixel.x() - K(0, 2)) / K(0, 0), (pixel.y() - K(1, 2)) / K(1, 1));
  Vec2 u;
  if (!Undistort(d, &u)) return false;
  *ray = Vec3(u.x(), u.y(), 1.0);
  return true;
}

Camera Camera::Pinhole() const {
  Camera out = *this;
  out.dist.clear();
  return out;
}

}  // namespace rwhe
