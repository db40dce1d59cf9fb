// Whether the detected corners fit the board as given (rwhe/board_check.h):
// FitBoardPlane on a board's exact and noisy corners, and on the corners of
// a board given transposed. (CheckBoardLayout on datasets of transposed
// boards: diagnosis_mistakes_test.cc.)
#include "rwhe/board_check.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "test_util.h"

using namespace rwhe;

TEST_CASE("FitBoardPlane: the board's own corners fit, a transposed layout does not",
          "[board_check]") {
  const Camera pinhole = rwhe_test::DistortedCamera().Pinhole();
  const BoardSpec board = rwhe_test::TestBoard("chessboard");  // 9 x 6, 30 mm
  const std::vector<BoardView> exact = rwhe_test::DistortedViews(4, 11, pinhole, 0.0);
  const std::vector<BoardView> noisy = rwhe_test::DistortedViews(4, 11, pinhole, 0.3);
  BoardSpec transposed = board;
  std::swap(transposed.cols, transposed.rows);
  for (size_t i = 0; i < exact.size(); ++i) {
    INFO("view " << i);
    REQUIRE(exact[i].ids.size() == 54);
    const PlaneFit fit = FitBoardPlane(exact[i], board.square_size);
    // A homography maps the plane onto a pinhole image exactly.
    CHECK(fit.rms_px < 1e-3);  // float points
    // The pitch is the square's size in the image: fx * 30 mm / distance.
    CHECK(fit.pitch_px > 20);
    CHECK(fit.pitch_px < 200);
    CHECK(fit.Fits());
    // Pixel noise of 0.3 px leaves a residual of that order.
    const PlaneFit with_noise = FitBoardPlane(noisy[i], board.square_size);
    CHECK(with_noise.rms_px > 0.1);
    CHECK(with_noise.rms_px < 0.5);
    CHECK(with_noise.pitch_px == Approx(fit.pitch_px).epsilon(0.02));
    CHECK(with_noise.Fits());
    // Each id placed where a 6 x 9 board has it: no plane maps it.
    BoardView swapped = exact[i];
    for (size_t k = 0; k < swapped.ids.size(); ++k) {
      swapped.target_points[k] = transposed.CornerPoint(swapped.ids[k]);
    }
    const PlaneFit misfit = FitBoardPlane(swapped, board.square_size);
    INFO("transposed: rms " << misfit.rms_px << " px, pitch " << misfit.pitch_px << " px");
    CHECK(misfit.rms_px > misfit.pitch_px / 3);
    CHECK_FALSE(misfit.Fits());
  }
  // Fewer than 8 corners: no verdict (NaN), which counts as a fit.
  BoardView few = exact[0];
  few.ids.resize(7);
  few.raw_pixels.resize(7);
  few.target_points.resize(7);
  const PlaneFit none = FitBoardPlane(few, board.square_size);
  CHECK(std::isnan(none.rms_px));
  CHECK(none.Fits());
}
