// rwhe/report/pose_plot.h: the poses' 3-D plot, a 1200 x 620 PNG that shows
// something, with and without a board, in either setup.
#include "rwhe/report/pose_plot.h"

#include <catch2/catch.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <string>
#include <vector>

#include "rwhe/sim/synthetic.h"
#include "test_util.h"

TEST_CASE("pose plot: a 1200 x 620 PNG of the poses, with and without a board", "[report]") {
  const rwhe::SceneSpec spec;
  const rwhe::Problem problem = rwhe::MakeSyntheticProblem(spec);
  std::vector<std::string> pngs;
  for (const rwhe::Setup setup : {rwhe::Setup::kEyeInHand, rwhe::Setup::kEyeToHand}) {
    for (const std::optional<rwhe::BoardSpec>& board :
         {std::optional<rwhe::BoardSpec>(), std::optional(rwhe_test::TestBoard("chessboard"))}) {
      INFO(rwhe::SetupName(setup) << (board ? " with a board" : " without a board"));
      const std::string png = rwhe::PosePlotPng(problem, setup, board, spec.tool_from_cam,
                                                spec.base_from_target, "the poses", "the test");
      const cv::Mat image =
          cv::imdecode(std::vector<uchar>(png.begin(), png.end()), cv::IMREAD_GRAYSCALE);
      REQUIRE_FALSE(image.empty());
      CHECK(image.cols == 1200);
      CHECK(image.rows == 620);
      cv::Scalar mean, stddev;
      cv::meanStdDev(image, mean, stddev);
      CHECK(stddev[0] > 5.0);  // drawn on, not a blank canvas
      pngs.push_back(png);
    }
  }
  CHECK(pngs[0] != pngs[1]);  // the board's outline is drawn
}
