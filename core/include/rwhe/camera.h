// The one camera model of rwhe: a pinhole camera with OpenCV's lens
// distortion, used by the manifest's `camera:` block, Zhang calibration, the
// solvers' reprojection costs, the metrics and the renderer alike.
//
//   Camera cam = Camera::Make(640, 480, 600, 600, 319.5, 239.5, {-0.1, 0.02, 0, 0, 0});
//   Vec2 px;
//   cam.Project(Vec3(0.01, 0.02, 0.5), &px);  // == cv::projectPoints with K, dist
//
// Pixel centres are at integer coordinates, as in OpenCV; no skew (CheckModel
// refuses one: OpenCV's projection ignores K(0, 1)).
#pragma once

#include <string>
#include <vector>

#include "rwhe/camera_model.h"
#include "rwhe/rigid.h"

namespace rwhe {

struct Camera {
  Mat3 K = Mat3::Identity();
  // OpenCV order: k1 k2 p1 p2 [k3 [k4 k5 k6]]; 0, 4, 5 or 8 numbers (absent
  // terms are zero). With 8 the radial part is the rational model
  // (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6).
  std::vector<double> dist;
  int width = 0;
  int height = 0;

  static Camera Make(int width, int height, double fx, double fy, double cx, double cy,
                     const std::vector<double>& dist = {});

  double fx() const { return K(0, 0); }
  double fy() const { return K(1, 1); }
  double cx() const { return K(0, 2); }
  double cy() const { return K(1, 2); }
  bool HasDistortion() const;
  // dist padded with zeros to 8 numbers.
  std::vector<double> Coefficients8() const;

  // "" when the camera is usable: positive size (CheckSize) and focal
  // lengths, K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], finite numbers and 0, 4,
  // 5 or 8 distortion coefficients. Otherwise the reason.
  std::string CheckModel() const;
  // CheckModel, and a distortion that is one-to-one over the whole image
  // (the renderer needs one ray per pixel).
  std::string Check() const;
  // CheckModel, and a camera that can have taken images of its width x
  // height (what a known camera must pass before it is used):
  //  - the principal point inside the image and off its border (within 45%
  //    of the width and height from the centre); a K that would fit a
  //    multiple of the size (a K of 1280x960 on 640x480 images) is named;
  //  - focal lengths of a real lens: a horizontal and a vertical field of
  //    view between 0.5 and 170 deg, and fx / fy between 0.4 and 2.5;
  //  - a radial distortion map r -> r_d (normalised, undistorted to
  //    distorted radius) strictly increasing out to the farthest image
  //    corner, sampled numerically (a map that folds over gives two rays
  //    for some pixels of the image and none for others).
  // "" when it can; otherwise the reason and the fix, and *distortion tells
  // whether the distortion coefficients (rather than K) are at fault.
  std::string CheckImage(bool* distortion = nullptr) const;

  // Undistorted normalised (x/z, y/z) -> distorted normalised coordinates
  // (Distortion of camera_model.h, with the coefficients padded to 8).
  Vec2 Distort(const Vec2& xy) const;
  // Inverse of Distort by Newton's method (|residual| < 1e-12). Returns false
  // where it does not converge (far outside the invertible region).
  bool Undistort(const Vec2& xy_distorted, Vec2* xy) const;
  // Camera-frame point -> distorted pixel, exactly cv::projectPoints. Returns
  // false for points at or behind the camera plane.
  bool Project(const Vec3& p_cam, Vec2* pixel) const;
  // Camera-frame point -> pixel of the pinhole K alone (no distortion).
  bool ProjectPinhole(const Vec3& p_cam, Vec2* pixel) const;
  // Distorted pixel -> normalised undistorted ray (x, y, 1).
  bool PixelRay(const Vec2& pixel, Vec3* ray) const;
  // The same camera without distortion (what undistorted pixels follow).
  Camera Pinhole() const;
};

}  // namespace rwhe
