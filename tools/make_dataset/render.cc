#include "render.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace rwhe {

namespace {

// Distortion map D(x, y) and its Jacobian, OpenCV's formula:
//   r2 = x^2 + y^2,  radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3
//   xd = x radial + 2 p1 x y + p2 (r2 + 2 x^2)
//   yd = y radial + p1 (r2 + 2 y^2) + 2 p2 x y
Vec2 DistortWithJacobian(const std::array<double, 5>& d, const Vec2& p, Eigen::Matrix2d* jac) {
  const double k1 = d[0], k2 = d[1], p1 = d[2], p2 = d[3], k3 = d[4];
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const Vec2 out(x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
                 y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y);
  if (jac) {
    const double dradial = k1 + r2 * (2 * k2 + 3 * k3 * r2);  // d radial / d r2
    (*jac)(0, 0) = radial + 2 * x * x * dradial + 2 * p1 * y + 6 * p2 * x;
    (*jac)(0, 1) = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y;
    (*jac)(1, 0) = (*jac)(0, 1);
    (*jac)(1, 1) = radial + 2 * y * y * dradial + 6 * p1 * y + 2 * p2 * x;
  }
  return out;
}

// Standard normal deviates from mt19937_64 (whose sequence the standard fixes)
// by Box-Muller, so that noise does not depend on the library's distributions.
class GaussianSource {
 public:
  explicit GaussianSource(uint64_t seed) : rng_(seed) {}
  double Next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = (static_cast<double>(rng_() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
    const double u2 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;          // [0, 1)
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2 * kPi * u2);
    has_spare_ = true;
    return r * std::cos(2 * kPi * u2);
  }

 private:
  std::mt19937_64 rng_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace

LensCamera LensCamera::Make(int width, int height, double fx, double fy, double cx, double cy,
                            const std::array<double, 5>& dist) {
  LensCamera cam;
  cam.K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  cam.dist = dist;
  cam.width = width;
  cam.height = height;
  return cam;
}

std::string LensCamera::Check() const {
  if (width <= 0 || height <= 0) return "image size must be positive";
  if (!(K(0, 0) > 0) || !(K(1, 1) > 0)) return "focal lengths must be positive";
  if (!K.allFinite()) return "camera matrix must be finite";
  for (double c : dist) {
    if (!std::isfinite(c)) return "distortion coefficients must be finite";
  }
  // Every pixel must have exactly one ray: walk a grid over the image (border
  // included), undistort, and require a positive Jacobian determinant along
  // the segment from the optical axis to the ray (no fold of the lens model).
  const int n = 32;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      const Vec2 px(-0.5 + (width) * i / double(n), -0.5 + (height) * j / double(n));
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

Vec2 LensCamera::Distort(const Vec2& xy) const { return DistortWithJacobian(dist, xy, nullptr); }

bool LensCamera::Undistort(const Vec2& xy_distorted, Vec2* xy) const {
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

bool LensCamera::Project(const Vec3& p_cam, Vec2* pixel) const {
  if (!(p_cam.z() > 1e-9)) return false;
  const Vec2 d = Distort(p_cam.head<2>() / p_cam.z());
  *pixel = Vec2(K(0, 0) * d.x() + K(0, 2), K(1, 1) * d.y() + K(1, 2));
  return true;
}

bool LensCamera::PixelRay(const Vec2& pixel, Vec3* ray) const {
  const Vec2 d((pixel.x() - K(0, 2)) / K(0, 0), (pixel.y() - K(1, 2)) / K(1, 1));
  Vec2 u;
  if (!Undistort(d, &u)) return false;
  *ray = Vec3(u.x(), u.y(), 1.0);
  return true;
}

cv::Mat RenderChessboard(const LensCamera& camera, const BoardSpec& board,
                         const Rigid& cam_from_target, const RenderOptions& options) {
  const int n = std::max(1, options.supersample);
  const Rigid target_from_cam = cam_from_target.inverse();
  const Mat3 rot = target_from_cam.rotation();
  const Vec3 origin = target_from_cam.translation();
  const double s = board.square_size;
  const double m = std::max(0.0, options.margin_squares);

  // The target plane in square units (u, v) = (x, y) / s is cut into
  // rectangles of one colour: the squares cover [-1, cols) x [-1, rows), the
  // margin reaches m further, the background lies beyond. Along each axis an
  // interval index: -3 background, -2 margin, -1 .. count - 1 squares,
  // count margin, count + 1 background.
  auto interval = [m](double u, int count) -> int {
    if (u < -1.0 - m) return -3;
    if (u < -1.0) return -2;
    if (u < count) return static_cast<int>(std::floor(u));
    if (u < count + m) return count;
    return count + 1;
  };
  constexpr int64_t kNoHit = std::numeric_limits<int64_t>::min();
  // Rectangle hit by a ray (camera frame, not normalised), kNoHit if none.
  auto region = [&](const Vec2& ray) -> int64_t {
    const Vec3 dir = rot * Vec3(ray.x(), ray.y(), 1.0);
    const double lambda = -origin.z() / dir.z();
    if (!(lambda > 0) || !std::isfinite(lambda)) return kNoHit;
    const double u = (origin.x() + lambda * dir.x()) / s;
    const double v = (origin.y() + lambda * dir.y()) / s;
    if (!std::isfinite(u) || !std::isfinite(v)) return kNoHit;
    return (static_cast<int64_t>(interval(u, board.cols) + 4) << 32) |
           static_cast<int64_t>(interval(v, board.rows) + 4);
  };
  auto colour = [&](int64_t key) -> double {
    if (key == kNoHit) return options.background;
    const int i = static_cast<int>(key >> 32) - 4;
    const int j = static_cast<int>(key & 0xffffffff) - 4;
    if (i == -3 || j == -3 || i == board.cols + 1 || j == board.rows + 1) return options.background;
    if (i == -2 || j == -2 || i == board.cols || j == board.rows) return options.white;
    return (i + j) % 2 == 0 ? options.black : options.white;  // square (-1, -1) is black
  };

  // Exact rays through the pixel corners (x +- 0.5, y +- 0.5) and the
  // rectangles they hit; rays inside a pixel are bilinear between its corner
  // rays (the lens model is smooth: the error is far below 1e-3 px).
  const int gw = camera.width + 1, gh = camera.height + 1;
  std::vector<Vec2> corner_rays(static_cast<size_t>(gw) * gh);
  std::vector<int64_t> corner_region(corner_rays.size(), kNoHit);
  std::vector<char> corner_ok(corner_rays.size(), 0);
  cv::parallel_for_(cv::Range(0, gh), [&](const cv::Range& range) {
    for (int y = range.start; y < range.end; ++y) {
      for (int x = 0; x < gw; ++x) {
        Vec3 ray;
        const size_t k = static_cast<size_t>(y) * gw + x;
        corner_ok[k] = camera.PixelRay(Vec2(x - 0.5, y - 0.5), &ray);
        if (corner_ok[k]) {
          corner_rays[k] = ray.head<2>();
          corner_region[k] = region(corner_rays[k]);
        }
      }
    }
  });

  // Sample positions inside a pixel (0..1 from its top-left corner): the R2
  // low-discrepancy sequence (Roberts 2018). Unlike a regular n x n grid, its
  // projections onto any edge normal are nearly uniform, so an edge's coverage
  // (and its apparent position) is not quantised to 1/n pixel.
  std::vector<Vec2> offsets(static_cast<size_t>(n) * n);
  const double g = 1.32471795724474602596;  // plastic number, g^3 = g + 1
  for (size_t k = 0; k < offsets.size(); ++k) {
    offsets[k] = Vec2(std::fmod(0.5 + (k + 1) / g, 1.0), std::fmod(0.5 + (k + 1) / (g * g), 1.0));
  }

  cv::Mat image(camera.height, camera.width, CV_64F);
  cv::parallel_for_(cv::Range(0, camera.height), [&](const cv::Range& range) {
    for (int y = range.start; y < range.end; ++y) {
      double* row = image.ptr<double>(y);
      for (int x = 0; x < camera.width; ++x) {
        const size_t k00 = static_cast<size_t>(y) * gw + x, k10 = k00 + 1;
        const size_t k01 = k00 + gw, k11 = k01 + 1;
        if (!(corner_ok[k00] && corner_ok[k10] && corner_ok[k01] && corner_ok[k11])) {
          row[x] = options.background;  // outside the invertible lens model
          continue;
        }
        // A pixel whose four corners hit the same rectangle lies inside it:
        // the footprint of a pixel is convex (rays in front of the plane map
        // projectively) and so is the rectangle. Only the others are sampled.
        const int64_t r = corner_region[k00];
        if (r != kNoHit && r == corner_region[k10] && r == corner_region[k01] &&
            r == corner_region[k11]) {
          row[x] = colour(r);
          continue;
        }
        const Vec2 &r00 = corner_rays[k00], &r10 = corner_rays[k10];
        const Vec2 &r01 = corner_rays[k01], &r11 = corner_rays[k11];
        double sum = 0.0;
        for (const Vec2& ab : offsets) {
          const Vec2 left = (1 - ab.y()) * r00 + ab.y() * r01;
          const Vec2 right = (1 - ab.y()) * r10 + ab.y() * r11;
          sum += colour(region((1 - ab.x()) * left + ab.x() * right));
        }
        row[x] = sum / offsets.size();
      }
    }
  });

  if (options.blur_sigma > 0) {
    cv::GaussianBlur(image, image, cv::Size(0, 0), options.blur_sigma, options.blur_sigma,
                     cv::BORDER_REFLECT);
  }
  if (options.noise_sigma > 0) {
    GaussianSource gauss(options.noise_seed);
    for (int y = 0; y < image.rows; ++y) {
      double* row = image.ptr<double>(y);
      for (int x = 0; x < image.cols; ++x) row[x] += options.noise_sigma * gauss.Next();
    }
  }
  cv::Mat out(image.size(), CV_8UC1);
  for (int y = 0; y < image.rows; ++y) {
    const double* in = image.ptr<double>(y);
    uint8_t* o = out.ptr<uint8_t>(y);
    for (int x = 0; x < image.cols; ++x) {
      o[x] = static_cast<uint8_t>(std::lround(std::clamp(in[x], 0.0, 255.0)));
    }
  }
  return out;
}

bool BoardFullyVisible(const LensCamera& camera, const BoardSpec& board,
                       const Rigid& cam_from_target, double margin_px) {
  auto inside = [&](const Vec3& p_target, double margin) {
    Vec2 px;
    if (!camera.Project(cam_from_target * p_target, &px)) return false;
    return px.x() >= margin - 0.5 && px.y() >= margin - 0.5 &&
           px.x() <= camera.width - 0.5 - margin && px.y() <= camera.height - 0.5 - margin;
  };
  for (int id = 0; id < board.NumCorners(); ++id) {
    if (!inside(board.CornerPoint(id), margin_px)) return false;
  }
  // Outer edge of the squares, sampled densely (distortion bends it).
  const double s = board.square_size;
  const int samples = 16 * (board.cols + board.rows + 2);
  for (int k = 0; k <= samples; ++k) {
    const double t = k / double(samples);
    const double x0 = -s, x1 = board.cols * s, y0 = -s, y1 = board.rows * s;
    const double x = x0 + t * (x1 - x0), y = y0 + t * (y1 - y0);
    if (!inside(Vec3(x, y0, 0), 2) || !inside(Vec3(x, y1, 0), 2) || !inside(Vec3(x0, y, 0), 2) ||
        !inside(Vec3(x1, y, 0), 2)) {
      return false;
    }
  }
  return true;
}

}  // namespace rwhe
