// Whether the detected corners fit the board as given (rwhe/board_check.h):
// FitBoardPlane on a board's exact and noisy corners, on the corners of a
// board given transposed, and on the shipped boards; CheckBoardLayout: a
// ChArUco or AprilTag board given transposed is refused by its field, a
// transposed chessboard gets a note on where Z's x axis runs.
#include "rwhe/board_check.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "rwhe/pipeline.h"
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

using namespace rwhe;
namespace fs = std::filesystem;

namespace {

using rwhe_test::CopyWith;
using rwhe_test::PrepareError;
using rwhe_test::Shipped;

}  // namespace

TEST_CASE("board layout: a ChArUco or AprilTag board given transposed is refused by its field",
          "[diagnosis][board_layout]") {
  const auto error = [](const std::string& manifest) {
    return PrepareError(LoadDataset(manifest));
  };
  std::string m = CopyWith("sim_charuco", "layout", "squares: [7, 5]", "squares: [5, 7]");
  std::string e = error(m);
  CHECK_THAT(e, Catch::Contains(m + ": board.squares [5, 7] looks transposed") &&
                    Catch::Contains("set board.squares: [7, 5] in " + m));
  fs::remove_all(fs::path(m).parent_path());
  m = CopyWith("sim_apriltag", "layout", "tags: [4, 3]", "tags: [3, 4]");
  e = error(m);
  CHECK_THAT(e, Catch::Contains("board.tags [3, 4] looks transposed") &&
                    Catch::Contains("set board.tags: [4, 3]"));
  fs::remove_all(fs::path(m).parent_path());
  // A chessboard is found either way: a note says where Z's x axis runs.
  m = CopyWith("sim_chessboard", "layout", "inner_corners: [9, 6]", "inner_corners: [6, 9]");
  PrepareOptions o;
  o.intrinsics_sensitivity = false;
  const PreparedData prep = PrepareProblem(LoadDataset(m), o);
  REQUIRE(prep.warnings.size() == 1);
  CHECK(prep.warnings[0].code == "board_frame");
  CHECK_THAT(prep.warnings[0].message, Catch::Contains("board.inner_corners [6, 9]") &&
                                           Catch::Contains("turns by 90 deg") &&
                                           Catch::Contains("set board.inner_corners: [9, 6]"));
  fs::remove_all(fs::path(m).parent_path());
  // The boards as shipped fit their planes to a hundredth of a pitch.
  for (const char* name : {"sim_charuco", "sim_apriltag", "sim_franka"}) {
    const Dataset d = LoadDataset(Shipped(name));
    DetectOptions detect;
    const DetectionResult det = DetectBoards(d, detect);
    CHECK(CheckBoardLayout(d, det.views, detect).empty());
    const double pitch =
        d.board->type == BoardType::kAprilTag ? d.board->TagPitch() : d.board->square_size;
    for (const BoardView& v : det.views) {
      const PlaneFit fit = FitBoardPlane(v, pitch);
      INFO(name << " view " << v.index << ": " << fit.rms_px << " px of " << fit.pitch_px);
      CHECK(fit.rms_px < 0.05 * fit.pitch_px);
    }
  }
}
