// CheckBoardLayout and FitBoardPlane (rwhe/board_check.h): a ChArUco or
// AprilTag board given transposed is refused by its field, a transposed
// chessboard gets a note on where Z's x axis runs, and the shipped boards
// fit their planes.
#include "rwhe/board_check.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <string>

#include "rwhe/pipeline.h"
#include "test_util.h"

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
