// The chessboard frontend's grid count (plugins/detectors/chessboard/
// chessboard_grid.cc, FindChessboardGrid): on a drawn board of 10 x 7
// squares it finds the 9 x 6 inner corners at their places, a board cut by
// the image's edge is clipped, and a blank image has no grid.
#include "../plugins/detectors/chessboard/chessboard_grid.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace {

// A chessboard of cols x rows squares of `square` px, its top-left square
// black at `origin`, on a white 800 x 600 image, slightly blurred.
cv::Mat DrawBoard(int cols, int rows, int square, cv::Point origin) {
  cv::Mat image(600, 800, CV_8UC1, cv::Scalar(230));
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      if ((r + c) % 2 == 0) {
        const cv::Point p0 = origin + cv::Point(c * square, r * square);
        cv::rectangle(image, p0, p0 + cv::Point(square - 1, square - 1), cv::Scalar(25),
                      cv::FILLED);
      }
    }
  }
  cv::GaussianBlur(image, image, cv::Size(0, 0), 1.0);
  return image;
}

}  // namespace

TEST_CASE("chessboard grid: a drawn 10 x 7 squares board has 9 x 6 inner corners in place",
          "[detector][chessboard]") {
  const int square = 50;
  const cv::Point origin(120, 100);
  const rwhe::ChessboardGrid g = rwhe::FindChessboardGrid(DrawBoard(10, 7, square, origin));
  CHECK(g.across == 9);
  CHECK(g.down == 6);
  CHECK(g.corners == 54);
  CHECK(g.Complete());
  CHECK(g.patterned_cells == 0);
  CHECK_FALSE(g.clipped);
  REQUIRE(g.pixels.size() == 54u);
  for (const cv::Point2f& p : g.pixels) {
    // Each at an inner corner: (origin + k * square) - 0.5 px (pixel centres).
    const double kx = (p.x + 0.5 - origin.x) / square, ky = (p.y + 0.5 - origin.y) / square;
    INFO(p);
    CHECK(std::abs(kx - std::round(kx)) * square < 1.5);
    CHECK(std::abs(ky - std::round(ky)) * square < 1.5);
    CHECK(std::round(kx) >= 1);
    CHECK(std::round(kx) <= 9);
    CHECK(std::round(ky) >= 1);
    CHECK(std::round(ky) <= 6);
  }
}

TEST_CASE("chessboard grid: a board cut by the image's edge is clipped, a blank image has none",
          "[detector][chessboard]") {
  const rwhe::ChessboardGrid cut = rwhe::FindChessboardGrid(DrawBoard(10, 7, 60, {-150, 120}));
  CHECK(cut.corners > 0);
  CHECK(cut.clipped);
  CHECK(cut.across < 9);
  const rwhe::ChessboardGrid blank =
      rwhe::FindChessboardGrid(cv::Mat(600, 800, CV_8UC1, cv::Scalar(128)));
  CHECK(blank.corners == 0);
  CHECK_FALSE(blank.Complete());
  CHECK(blank.pixels.empty());
}
