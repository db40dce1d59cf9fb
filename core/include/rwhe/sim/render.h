// Ray-cast rendering of a planar calibration board (chessboard, ChArUco or
// AprilTag grid) through a pinhole camera with OpenCV's lens distortion, for
// datasets whose answer is known exactly.
//
// Every board is drawn from its flat appearance, a function of the target
// frame's (x, y) (BoardPattern): the board plane is cut into axis-aligned
// rectangles of one grey each (squares, marker and tag bits, the white paper
// around them, the grey background beyond), and each pixel is the
// box-filtered coverage of its footprint on that plane. Layouts are
// rwhe::BoardSpec's (datasets/README.md "Boards"): the squares where
// BoardSpec::Squares puts them and the tags' detected squares at
// BoardSpec::TagOrigin, so that the corners appear at BoardSpec::CornerPoint.
//
//   chessboard  inner corner id r * cols + c at (c * s, r * s, 0); the
//               (cols + 1) x (rows + 1) squares start at (-s, -s), the square
//               there is black.
//   charuco     OpenCV 4.6's cv::aruco::CharucoBoard::create(cols, rows, s, m,
//               dictionary): squares from the origin, square (0, 0) black,
//               marker ids 0, 1, ... in the white squares row by row from the
//               top left (OpenCV's board object says which square holds which
//               marker; the renderer checks that the marker is centred in
//               it), each marker's bits from the dictionary's bytesList with a
//               one-bit black border (what CharucoBoard::draw prints).
//   apriltag    the AprilTag library's tag images (apriltag_to_image: the
//               family's codes at bit_x / bit_y, its borders), tag t = id -
//               first_id at column t % cols, row t / cols, its detected square
//               (width_at_border bits = tag_size) from (c * p, r * p), p =
//               tag_size + tag_spacing, upright (bit row 0 at the smallest y).
//
// A white margin of margin_squares pitches (squares; for AprilTag grids tag
// pitches) surrounds the printed pattern; beyond it the background is grey.
//
// Example:
//   rwhe::Camera cam = rwhe::Camera::Make(1024, 768, 900, 900, 512, 384,
//                                                 {-0.15, 0.05, 0.001, -0.0005, 0});
//   rwhe::RenderOptions options;
//   options.noise_sigma = 1.5;
//   cv::Mat gray = rwhe::RenderBoard(cam, board, cam_from_target, options);
//   // a corner P then appears at cam.Project(cam_from_target * P), which is
//   // what cv::projectPoints(P, rvec, tvec, K, dist) returns.
#pragma once

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "rwhe/camera.h"
#include "rwhe/dataset.h"
#include "rwhe/rigid.h"

namespace rwhe {

struct RenderOptions {
  int supersample = 16;         // n x n rays per pixel on edges, box-filtered (anti-aliasing)
  double margin_squares = 1.0;  // white border beyond the pattern, in squares (tag pitches)
  double black = 30.0;          // grey levels
  double white = 220.0;
  double background = 128.0;
  double blur_sigma = 0.0;   // Gaussian blur in pixels (optics), before noise; 0 = none
  double noise_sigma = 0.0;  // Gaussian sensor noise in grey levels; 0 = none
  // Noise seed. Deviates come from std::mt19937_64 by Box-Muller, not from a
  // library distribution, so a seed gives the same pixels with any standard
  // library (up to last-bit differences of std::log/sin/cos between libms).
  uint64_t noise_seed = 1;
  // Partial occlusion: a flat card of uniform grey lying on the board, a
  // convex polygon in target coordinates (metres, counter-clockwise or
  // clockwise); none when empty. It covers the pattern and the paper alike.
  std::vector<Vec2> occluder;
  double occluder_grey = 100.0;
};

// The flat appearance of a board. Coordinates are in `unit` metres (the
// square side; the bit size for AprilTag grids): xs and ys are the sorted
// cuts, and cell (i, j) -- i = number of cuts in xs at or below u -- is the
// rectangle [xs[i-1], xs[i]) x [ys[j-1], ys[j]) of grey Grey(i, j).
struct BoardPattern {
  double unit = 1.0;
  std::vector<double> xs, ys;
  std::vector<double> grey;  // (xs.size() + 1) x (ys.size() + 1), column i major
  double Grey(size_t i, size_t j) const { return grey[i * (ys.size() + 1) + j]; }
  size_t CellX(double u) const;
  size_t CellY(double v) const;
  // Grey at target point (x, y) in metres (for tests and previews).
  double GreyAt(double x, double y) const;

  // Builds the pattern of `board` with the grey levels and margin of
  // `options`. Throws std::invalid_argument for a board that cannot be drawn
  // (unknown dictionary or family, too few codes, tags that overlap).
  static BoardPattern Make(const BoardSpec& board, const RenderOptions& options);
};

// The printed pattern's bounding box in target coordinates (metres), paper
// margin excluded: chessboard and ChArUco squares, AprilTag tag images (the
// detected squares plus the family's outer bits). {x0, y0, x1, y1}. Throws
// std::invalid_argument for an unsupported family or a grid without tags.
std::array<double, 4> PatternExtent(const BoardSpec& board);

// The smallest tag_spacing (metres) at which neighbouring tags' images do not
// overlap: the family's bits outside the detected square, (total_width -
// width_at_border) bits of tag_size / width_at_border. Throws
// std::invalid_argument for an unsupported family.
double MinTagSpacing(const std::string& family, double tag_size);

// Renders one 8-bit grayscale view (CV_8UC1, camera.height x camera.width).
// Each pixel is the box-filtered coverage of its footprint: pixels whose four
// corner rays hit one uniform cell are filled directly, the others average
// supersample^2 rays (R2 low-discrepancy positions). Deterministic.
cv::Mat RenderBoard(const Camera& camera, const BoardSpec& board, const Rigid& cam_from_target,
                    const RenderOptions& options);
// The same, for an already built pattern (rendering many views of one board).
cv::Mat RenderPattern(const Camera& camera, const BoardPattern& pattern,
                      const Rigid& cam_from_target, const RenderOptions& options);
// RenderBoard of a chessboard (kept for existing callers).
cv::Mat RenderChessboard(const Camera& camera, const BoardSpec& board, const Rigid& cam_from_target,
                         const RenderOptions& options);

// True when every corner of the board projects (with distortion) at least
// margin_px inside the image and the outline of PatternExtent is inside the
// image too (so that a detector sees whole outer squares and tags). Samples
// the outline densely (distortion bends it).
bool BoardFullyVisible(const Camera& camera, const BoardSpec& board, const Rigid& cam_from_target,
                       double margin_px);

// True when target point (x, y) lies inside the convex polygon (either winding).
bool InsideConvexPolygon(const std::vector<Vec2>& polygon, const Vec2& p);

}  // namespace rwhe
