// Ray-cast rendering of a planar chessboard through a pinhole camera with
// OpenCV's lens distortion, for datasets whose answer is known exactly.
//
// Board convention (the one of rwhe::BoardSpec): inner corner id r * cols + c
// sits at target (c * s, r * s, 0); the board has (cols + 1) x (rows + 1)
// squares, the square touching the target origin on its -x,-y side is black,
// and a white margin surrounds the squares. Beyond it the background is grey.
//
// Example:
//   rwhe::LensCamera cam = rwhe::LensCamera::Make(1024, 768, 900, 900, 512, 384,
//                                                 {-0.15, 0.05, 0.001, -0.0005, 0});
//   rwhe::RenderOptions options;
//   options.noise_sigma = 1.5;
//   cv::Mat gray = rwhe::RenderChessboard(cam, board, cam_from_target, options);
//   // a corner P then appears at cam.Project(cam_from_target * P), which is
//   // what cv::projectPoints(P, rvec, tvec, K, dist) returns.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <string>

#include "rwhe/dataset.h"
#include "rwhe/rigid.h"

namespace rwhe {

// Pinhole camera with OpenCV's 5-parameter distortion (k1, k2, p1, p2, k3),
// no skew. Pixel centres are at integer coordinates, as in OpenCV.
struct LensCamera {
  Mat3 K = Mat3::Identity();
  std::array<double, 5> dist{};  // k1, k2, p1, p2, k3
  int width = 0;
  int height = 0;

  static LensCamera Make(int width, int height, double fx, double fy, double cx, double cy,
                         const std::array<double, 5>& dist);
  // Option check: positive size and focal lengths, finite coefficients, and a
  // distortion that stays invertible over the whole image. Returns "" if valid.
  std::string Check() const;

  // Undistorted normalised (x/z, y/z) -> distorted normalised coordinates.
  Vec2 Distort(const Vec2& xy) const;
  // Inverse of Distort by Newton's method (|residual| < 1e-12). Returns false
  // where it does not converge (far outside the invertible region).
  bool Undistort(const Vec2& xy_distorted, Vec2* xy) const;
  // Camera-frame point -> distorted pixel, exactly cv::projectPoints. Returns
  // false for points at or behind the camera plane.
  bool Project(const Vec3& p_cam, Vec2* pixel) const;
  // Distorted pixel -> normalised undistorted ray (x, y, 1).
  bool PixelRay(const Vec2& pixel, Vec3* ray) const;
};

struct RenderOptions {
  int supersample = 16;         // n x n rays per pixel on edges, box-filtered (anti-aliasing)
  double margin_squares = 1.0;  // white border beyond the outer squares, in squares
  double black = 30.0;          // grey levels
  double white = 220.0;
  double background = 128.0;
  double blur_sigma = 0.0;      // Gaussian blur in pixels (optics), before noise; 0 = none
  double noise_sigma = 0.0;     // Gaussian sensor noise in grey levels; 0 = none
  // Noise seed. Deviates come from std::mt19937_64 by Box-Muller, not from a
  // library distribution, so a seed gives the same pixels with any standard
  // library (up to last-bit differences of std::log/sin/cos between libms).
  uint64_t noise_seed = 1;
};

// Renders one 8-bit grayscale view (CV_8UC1, camera.height x camera.width).
// Each pixel is the box-filtered coverage of its footprint: pixels whose four
// corner rays hit one uniform region are filled directly, the others average
// supersample^2 rays (R2 low-discrepancy positions). Deterministic.
cv::Mat RenderChessboard(const LensCamera& camera, const BoardSpec& board,
                         const Rigid& cam_from_target, const RenderOptions& options);

// True when every inner corner projects (with distortion) at least margin_px
// inside the image and the outer edge of the squares is inside the image too
// (so that a detector sees whole outer squares). Samples the outer edge.
bool BoardFullyVisible(const LensCamera& camera, const BoardSpec& board,
                       const Rigid& cam_from_target, double margin_px);

}  // namespace rwhe
