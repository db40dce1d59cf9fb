// rwhe/report/view_image.h: the views' error vectors drawn over the image,
// and the scale they are drawn at.
#include "rwhe/report/view_image.h"

#include <catch2/catch.hpp>
#include <opencv2/core.hpp>
#include <vector>

TEST_CASE("report: the error vector is drawn from the detected corner, scaled", "[report]") {
  // A corner detected at (100, 80), reprojected 2 px to the right: drawn 10x
  // it reaches x = 120 in a 400 x 300 image, halved to 200 x 150.
  const cv::Mat gray(300, 400, CV_8UC1, cv::Scalar(128));
  const std::vector<rwhe::CornerPair> corners = {{rwhe::Vec2(100, 80), rwhe::Vec2(102, 80)}};
  const cv::Mat drawn = rwhe::DrawCornerErrors(gray, corners, 10.0, 200);
  REQUIRE(drawn.cols == 200);
  REQUIRE(drawn.rows == 150);
  REQUIRE(drawn.channels() == 3);
  const auto yellow = [&](int x, int y) {
    const cv::Vec3b c = drawn.at<cv::Vec3b>(y, x);  // BGR
    return c[2] > 170 && c[1] > 170 && c[0] < 110;
  };
  // Along the vector (x 50 .. 60 at y 40 in the halved image) and not beyond it.
  CHECK(yellow(54, 40));
  CHECK(yellow(57, 40));
  CHECK_FALSE(yellow(64, 40));
  CHECK_FALSE(yellow(54, 46));
  // The scale: a 1-2-5 number that draws the 95th percentile at most at the target.
  CHECK(rwhe::ErrorVectorScale({2.0, 2.0, 2.0}, 40.0) == 20.0);
  CHECK(rwhe::ErrorVectorScale({2.0, 2.0, 3.0}, 40.0) == 20.0);        // p95 of 3: the 2nd, 2.0
  CHECK(rwhe::ErrorVectorScale({0.1, 0.2, 0.3, 2.0}, 40.0) == 100.0);  // p95 of 4: the 3rd
  CHECK(rwhe::ErrorVectorScale({}, 40.0) == 1.0);
  CHECK(rwhe::ErrorVectorScale({0.01}, 40.0) == 2000.0);
  CHECK(rwhe::ErrorVectorScale({100.0}, 40.0) == 1.0);  // never shortened
}
