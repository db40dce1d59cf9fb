// Boards (rwhe/board.h): types by name, BoardSpec::Check and
// CheckFitsImage naming the manifest's field, and the board's geometry.
#include "rwhe/board.h"

#include <catch2/catch.hpp>
#include <set>
#include <string>
#include <vector>

#include "test_util.h"

using namespace rwhe;

TEST_CASE("board types by name, and BoardSpec::Check names the manifest's field",
          "[dataset][errors]") {
  for (const std::string& name : BoardSpec::Types()) {
    BoardType t = BoardType::kChessboard;
    REQUIRE(ParseBoardType(name, &t));
    CHECK(name == BoardTypeName(t));
    CHECK(rwhe_test::TestBoard(name).type == t);
    CHECK(rwhe_test::TestBoard(name).Check().empty());
  }
  BoardType untouched = BoardType::kCharuco;
  CHECK_FALSE(ParseBoardType("hexagons", &untouched));
  CHECK_FALSE(ParseBoardType("ChArUco", &untouched));
  CHECK(untouched == BoardType::kCharuco);

  auto why = [](BoardSpec b, auto change) {
    change(&b);
    return b.Check();
  };
  const BoardSpec chess = rwhe_test::TestBoard("chessboard");
  const BoardSpec charuco = rwhe_test::TestBoard("charuco");
  const BoardSpec tags = rwhe_test::TestBoard("apriltag");
  CHECK_THAT(why(chess, [](BoardSpec* b) { b->rows = 1; }),
             Catch::StartsWith("board.inner_corners: needs at least 2 x 2"));
  CHECK_THAT(why(chess, [](BoardSpec* b) { b->square_size = 0; }),
             Catch::StartsWith("board.square_size: expected a size in metres") &&
                 Catch::Contains("got '0'"));
  CHECK_THAT(why(charuco, [](BoardSpec* b) { b->cols = 2; }),
             Catch::StartsWith("board.squares: needs at least 3 x 3 squares") &&
                 Catch::Contains("got [2, 5]"));
  CHECK_THAT(why(charuco, [](BoardSpec* b) { b->rows = 6; }),
             Catch::StartsWith("board.squares: 6 rows: an even number of rows is refused"));
  CHECK_THAT(why(charuco, [](BoardSpec* b) { b->marker_size = 0.04; }),
             Catch::Contains("board.marker_size: the markers must be smaller than the squares "
                             "(marker_size 0.04 >= square_size 0.04)"));
  CHECK_THAT(why(charuco, [](BoardSpec* b) { b->dictionary = "DICT_9X9_1"; }),
             Catch::StartsWith("board.dictionary: unknown ArUco dictionary 'DICT_9X9_1'"));
  CHECK_THAT(why(tags, [](BoardSpec* b) { b->family = "tag99h1"; }),
             Catch::StartsWith("board.family: unknown or unsupported AprilTag family"));
  CHECK_THAT(why(tags, [](BoardSpec* b) { b->tag_spacing = -0.01; }),
             Catch::StartsWith("board.tag_spacing: expected a size in metres (0 <= s <= 10)"));
  CHECK(why(tags, [](BoardSpec* b) { b->tag_spacing = 0; }).empty());
  CHECK_THAT(why(tags, [](BoardSpec* b) { b->first_id = -1; }),
             Catch::StartsWith("board.first_id: expected a whole number >= 0"));
  CHECK_THAT(why(tags, [](BoardSpec* b) { b->first_id = 580; }),
             Catch::StartsWith("board.first_id: the board's tags 580..591 run past the 587"));
  CHECK_THAT(why(tags, [](BoardSpec* b) { b->cols = b->rows = 25; }),
             Catch::StartsWith("board.tags: the board's tags 0..624 run past the 587"));
}

TEST_CASE("a board whose cells cannot get 4 x 4 pixels of the image is refused",
          "[parser_hardening][board]") {
  // Before: handed to the detector, which spent seconds per image
  // (findChessboardCornersSB: about 3.5 s on 640 x 480) to find nothing.
  BoardSpec board = rwhe_test::TestBoard("chessboard");
  board.cols = 9;
  board.rows = 6;
  CHECK(board.CheckFitsImage(640, 480).empty());
  CHECK(board.CheckFitsImage(0, 0).empty());  // no image size known: no verdict
  // 160 x 120 cells of 4 x 4 pixels fill 640 x 480 exactly; one more row does not fit.
  board.cols = 159;
  board.rows = 119;
  CHECK(board.CheckFitsImage(640, 480).empty());
  board.rows = 120;
  CHECK_THAT(board.CheckFitsImage(640, 480),
             Catch::StartsWith("board.inner_corners: the board's 160 x 121 squares cannot be "
                               "seen whole in a 640 x 480 image"));
  BoardSpec charuco = rwhe_test::TestBoard("charuco");
  charuco.cols = 161;
  charuco.rows = 121;
  CHECK_THAT(charuco.CheckFitsImage(640, 480),
             Catch::StartsWith("board.squares: the board's 161 x 121 squares"));
  BoardSpec tags = rwhe_test::TestBoard("apriltag");
  tags.cols = tags.rows = 300;
  CHECK_THAT(tags.CheckFitsImage(640, 480),
             Catch::StartsWith("board.tags: the board's 300 x 300 tags"));
  tags.cols = tags.rows = 100;
  CHECK(tags.CheckFitsImage(640, 480).empty());
}
