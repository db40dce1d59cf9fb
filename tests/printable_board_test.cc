// rwhe/sim/printable_board.h: a board to print. Its size is the pattern's
// extent plus the margin at the dots per inch asked for, a chessboard's
// squares sit where the board puts them, bad dpi is refused, and the PNG
// carries its resolution in a pHYs chunk.
#include "rwhe/sim/printable_board.h"

#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "rwhe/sim/render.h"
#include "test_util.h"

TEST_CASE("printable board: the pattern and its margin at the asked dpi", "[simulator]") {
  const rwhe::BoardSpec board = rwhe_test::TestBoard("chessboard");  // 9 x 6 inner, 30 mm
  const double dpi = 254;                                            // 10 dots per mm
  const double margin = 0.01;
  const cv::Mat image = rwhe::RenderPrintableBoard(board, dpi, margin);
  const std::array<double, 4> e = rwhe::PatternExtent(board);
  REQUIRE(image.type() == CV_8UC1);
  CHECK(image.cols == std::ceil((e[2] - e[0] + 2 * margin) * 10000 - 1e-9));
  CHECK(image.rows == std::ceil((e[3] - e[1] + 2 * margin) * 10000 - 1e-9));
  // Only black and white, the margin white.
  cv::Mat grey = (image != 0) & (image != 255);
  CHECK(cv::countNonZero(grey) == 0);
  CHECK(cv::countNonZero(image.row(0) != 255) == 0);
  CHECK(cv::countNonZero(image.col(image.cols - 1) != 255) == 0);
  // The centre of each square of the first row alternates black and white,
  // and the two diagonal neighbours of an inner corner have one colour.
  const auto at = [&](double x, double y) {  // target metres -> the dot there
    const int c = static_cast<int>(std::floor((x - e[0] + margin) * 10000));
    const int r = static_cast<int>(std::floor((y - e[1] + margin) * 10000));
    return image.at<uchar>(r, c);
  };
  const double s = board.square_size;
  const rwhe::Vec3 corner = board.CornerPoint(0);
  CHECK(at(corner.x() - s / 2, corner.y() - s / 2) == at(corner.x() + s / 2, corner.y() + s / 2));
  CHECK(at(corner.x() - s / 2, corner.y() - s / 2) != at(corner.x() + s / 2, corner.y() - s / 2));

  CHECK_THROWS_AS(rwhe::RenderPrintableBoard(board, 10, margin), std::invalid_argument);
  CHECK_THROWS_AS(rwhe::RenderPrintableBoard(board, 5000, margin), std::invalid_argument);
}

TEST_CASE("printable board: the PNG says its dots per metre and decodes to the image",
          "[simulator]") {
  const cv::Mat image = rwhe::RenderPrintableBoard(rwhe_test::TestBoard("apriltag"), 300, 0.005);
  const std::string png = rwhe::EncodePngWithDpi(image, 300);
  REQUIRE(png.substr(1, 3) == "PNG");
  const size_t phys = png.find("pHYs");
  REQUIRE(phys != std::string::npos);
  const auto u32 = [&](size_t at) {
    return (static_cast<uint32_t>(static_cast<unsigned char>(png[at])) << 24) |
           (static_cast<uint32_t>(static_cast<unsigned char>(png[at + 1])) << 16) |
           (static_cast<uint32_t>(static_cast<unsigned char>(png[at + 2])) << 8) |
           static_cast<uint32_t>(static_cast<unsigned char>(png[at + 3]));
  };
  CHECK(u32(phys + 4) == 11811u);  // 300 / 0.0254, rounded
  CHECK(u32(phys + 8) == 11811u);
  CHECK(png[phys + 12] == 1);  // the unit: metres
  const cv::Mat back =
      cv::imdecode(std::vector<uchar>(png.begin(), png.end()), cv::IMREAD_UNCHANGED);
  REQUIRE(back.size() == image.size());
  CHECK(cv::countNonZero(back != image) == 0);
}
