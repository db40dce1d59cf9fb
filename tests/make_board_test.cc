// make_board: a board to print. The PNG carries its dpi, its size follows
// from the board and the margin, the board file reads back to the same
// board, and the project's detectors find every corner where the board's
// geometry puts it on the paper.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "rwhe/dataset.h"
#include "rwhe/detector.h"
#include "rwhe/sim/render.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace {

// The pHYs chunk's dots per metre (x), -1 when there is none.
long PngDotsPerMetre(const std::string& png) {
  const size_t at = png.find("pHYs");
  if (at == std::string::npos || at + 13 > png.size()) return -1;
  long v = 0;
  for (int k = 0; k < 4; ++k) v = v * 256 + static_cast<unsigned char>(png[at + 4 + k]);
  return static_cast<unsigned char>(png[at + 12]) == 1 ? v : -1;
}

}  // namespace

TEST_CASE("make_board prints each board type at its dpi, detectable where its geometry says",
          "[make_board][cli]") {
  const fs::path dir = rwhe_test::TempDir("make_board");
  struct Request {
    std::string args;
    std::string detector;
  };
  const std::vector<Request> requests = {
      {"--board chessboard --cols 9 --rows 6 --square 0.03", "chessboard"},
      {"--board charuco --cols 7 --rows 5 --square 0.04 --marker 0.03", "charuco"},
      {"--board apriltag --cols 3 --rows 2 --tag-size 0.05", "apriltag"},
  };
  // 127 dpi: a dot is 0.2 mm, so every edge of these boards falls on a dot
  // boundary and the corners lie exactly where the geometry says.
  const double dpi = 127, per_metre = dpi / 0.0254;
  for (const Request& req : requests) {
    INFO(req.args);
    const std::string png = (dir / (req.detector + ".png")).string();
    const rwhe_test::ToolRun run =
        rwhe_test::RunTool(RWHE_MAKE_BOARD, "--out " + png + " --dpi 127 " + req.args);
    INFO(run.err);
    REQUIRE(run.code == 0);
    CHECK_THAT(run.out, Catch::Contains("Print at 100%"));
    const rwhe::BoardSpec board = rwhe::LoadBoardFile((dir / (req.detector + ".yaml")).string());
    CHECK(board.Check().empty());
    CHECK(PngDotsPerMetre(rwhe_test::ReadFile(png)) == std::lround(per_metre));

    const cv::Mat gray = cv::imread(png, cv::IMREAD_GRAYSCALE);
    REQUIRE(!gray.empty());
    const auto [x0, y0, x1, y1] = rwhe::PatternExtent(board);
    const double margin =
        board.type == rwhe::BoardType::kAprilTag ? board.TagPitch() : board.square_size;
    CHECK(gray.cols == static_cast<int>(std::ceil((x1 - x0 + 2 * margin) * per_metre - 1e-9)));
    CHECK(gray.rows == static_cast<int>(std::ceil((y1 - y0 + 2 * margin) * per_metre - 1e-9)));

    rwhe::DetectorOptions options;
    options.corner_refinement = rwhe::DetectorOptions::CornerRefinement::kCornerSubPix;
    const rwhe::Detection det =
        rwhe::DetectorRegistry().Create(req.detector)->Detect(gray, board, options);
    INFO(det.reason);
    REQUIRE(det.found);
    CHECK(det.ids.size() == static_cast<size_t>(board.NumCorners()));
    double worst = 0;
    for (size_t k = 0; k < det.ids.size(); ++k) {
      const rwhe::Vec3 p = board.CornerPoint(det.ids[k]);
      // Pixel c covers [c, c + 1) dots from the paper's edge: its centre is
      // image coordinate c (OpenCV's convention).
      const rwhe::Vec2 expected((p.x() - x0 + margin) * per_metre - 0.5,
                                (p.y() - y0 + margin) * per_metre - 0.5);
      worst = std::max(worst, (det.pixels[k] - expected).norm());
    }
    // The detectors' own error on a sharp binary image. The AprilTag edge
    // fit puts an unblurred step a quarter pixel off along each axis (0.354
    // px); on real, blurred images it is the most accurate refinement.
    CHECK(worst < (req.detector == "apriltag" ? 0.4 : 0.15));
  }

  // Mistakes: exit 2, one line, the fix named.
  const auto refused = [&](const std::string& args, const std::string& part) {
    const rwhe_test::ToolRun r = rwhe_test::RunTool(RWHE_MAKE_BOARD, args);
    INFO(args << "\n" << r.err);
    CHECK(r.code == 2);
    CHECK(rwhe_test::CountLines(r.err) == 1);
    CHECK_THAT(r.err, Catch::Contains(part));
  };
  const std::string out = "--out " + (dir / "b.png").string() + " ";
  refused(out + "--dpi 10", "--dpi");
  refused(out + "--dpi nan", "--dpi");
  refused("--out " + (dir / "b.jpg").string(), "ending in .png");
  refused(out + "--cols 1", "board.inner_corners");
  refused(out + "--board apriltag --cols 20 --rows 20 --tag-size 0.1 --dpi 2400", "150 megapixels");
  refused(out + "--margin 5", "--margin");
  refused("--dpi 300", "--out");
  fs::remove_all(dir);
}

TEST_CASE("make_board refuses a board too small to print at its dpi, and a negative margin",
          "[make_board][cli][errors]") {
  const fs::path dir = rwhe_test::TempDir("make_board_refused");
  const std::string out = " --out " + (dir / "b.png").string();
  struct Refused {
    std::string args;
    std::vector<std::string> parts;
  };
  const std::vector<Refused> cases = {
      // 0.1 mm squares are 0.2 dots at 50 dpi; no printer's dpi is enough.
      {"--square 0.0001 --dpi 50", {"0.197 dots", "at least 10", "larger --square"}},
      // 2 mm squares: 3.9 dots at 50 dpi, 10 from 127 dpi.
      {"--square 0.002 --dpi 50", {"squares of 2 mm", "--dpi 127 or more"}},
      {"--board charuco --square 0.01 --marker 0.007 --dpi 50",
       {"markers' bits of 1 mm", "at least 2", "--dpi 51 or more"}},
      {"--board apriltag --tag-size 0.005 --dpi 50", {"tags of 5 mm", "--dpi 51 or more"}},
      {"--margin -5", {"--margin -5", "0 or more"}},
  };
  for (const Refused& c : cases) {
    INFO(c.args);
    const rwhe_test::ToolRun r = rwhe_test::RunTool(RWHE_MAKE_BOARD, c.args + out);
    CHECK(r.code == 2);
    CHECK(rwhe_test::CountLines(r.err) == 1);
    for (const std::string& part : c.parts) CHECK_THAT(r.err, Catch::Contains(part));
    CHECK_FALSE(fs::exists(dir / "b.png"));
  }
  // The same small squares at a dpi that prints them, and a margin of 0.
  CHECK(rwhe_test::RunTool(RWHE_MAKE_BOARD, "--square 0.002 --dpi 130 --margin 0" + out).code == 0);
  CHECK(fs::exists(dir / "b.yaml"));
  fs::remove_all(dir);
}
