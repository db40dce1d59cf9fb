// Boards (rwhe/board.h): types by name, BoardSpec::Check and
// CheckFitsImage naming the manifest's field, and the board's geometry.
#include "rwhe/board.h"

#include <catch2/catch.hpp>
#include <set>
#include <string>
#include <utility>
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

TEST_CASE("board geometry: corner points, counts and squares of each type, the code tables",
          "[board]") {
  const double kTol = 1e-15;
  // Chessboard 9 x 6 inner corners of 30 mm: corner id at (id % 9, id / 9) squares.
  const BoardSpec chess = rwhe_test::TestBoard("chessboard");
  CHECK(chess.NumCorners() == 54);
  CHECK(chess.NumCodes() == 0);
  CHECK((chess.CornerPoint(0) - Vec3(0, 0, 0)).norm() < kTol);
  CHECK((chess.CornerPoint(10) - Vec3(0.03, 0.03, 0)).norm() < kTol);
  CHECK((chess.CornerPoint(53) - Vec3(8 * 0.03, 5 * 0.03, 0)).norm() < kTol);
  const BoardSpec::SquareGrid chess_squares = chess.Squares();
  CHECK(chess_squares.x0 == -1);
  CHECK(chess_squares.y0 == -1);
  CHECK(chess_squares.cols == 10);
  CHECK(chess_squares.rows == 7);
  CHECK(chess.Describe() == "chessboard 9 x 6 inner corners, 30 mm squares");

  // ChArUco 7 x 5 squares of 40 mm: its 6 x 4 inner corners, from (1, 1) squares.
  const BoardSpec charuco = rwhe_test::TestBoard("charuco");
  CHECK(charuco.NumCorners() == 24);
  CHECK(charuco.NumCodes() == 17);  // the white squares
  CHECK((charuco.CornerPoint(0) - Vec3(0.04, 0.04, 0)).norm() < kTol);
  CHECK((charuco.CornerPoint(6) - Vec3(0.04, 0.08, 0)).norm() < kTol);
  CHECK((charuco.CornerPoint(23) - Vec3(6 * 0.04, 4 * 0.04, 0)).norm() < kTol);
  const BoardSpec::SquareGrid charuco_squares = charuco.Squares();
  CHECK(charuco_squares.x0 == 0);
  CHECK(charuco_squares.cols == 7);
  CHECK(charuco_squares.rows == 5);
  CHECK(charuco.Describe() == "ChArUco 7 x 5 squares of 40 mm, 30 mm DICT_5X5_100 markers");

  // AprilTag 4 x 3 tags of 50 mm, 15 mm apart: four corners per tag, in the
  // library's order (bottom-left, bottom-right, top-right, top-left; y down).
  BoardSpec tags = rwhe_test::TestBoard("apriltag");
  tags.first_id = 3;
  CHECK(tags.NumCorners() == 48);
  CHECK(tags.NumCodes() == 12);
  CHECK(tags.TagPitch() == Approx(0.065).epsilon(1e-15));
  const Vec2 origin = tags.TagOrigin(5);  // column 1, row 1
  CHECK((origin - Vec2(0.065, 0.065)).norm() < kTol);
  CHECK((tags.CornerPoint(5 * 4 + 0) - Vec3(0.065, 0.115, 0)).norm() < kTol);
  CHECK((tags.CornerPoint(5 * 4 + 1) - Vec3(0.115, 0.115, 0)).norm() < kTol);
  CHECK((tags.CornerPoint(5 * 4 + 2) - Vec3(0.115, 0.065, 0)).norm() < kTol);
  CHECK((tags.CornerPoint(5 * 4 + 3) - Vec3(0.065, 0.065, 0)).norm() < kTol);
  CHECK(tags.Squares().cols == 0);
  CHECK(tags.Describe() == "AprilTag tag36h11 grid of 4 x 3 tags of 50 mm (gap 15 mm), ids 3..14");

  // Every corner of every type is its own point on the board's plane.
  for (const BoardSpec& b : {chess, charuco, tags}) {
    INFO(b.Describe());
    std::set<std::pair<double, double>> seen;
    for (int id = 0; id < b.NumCorners(); ++id) {
      const Vec3 p = b.CornerPoint(id);
      CHECK(p.z() == 0.0);
      seen.insert({p.x(), p.y()});
    }
    CHECK(static_cast<int>(seen.size()) == b.NumCorners());
  }

  // The code tables: names once each, and the sizes the checks use.
  auto codes = [](const std::vector<CodeSet>& sets, const std::string& name) {
    std::set<std::string> names;
    int found = -1;
    for (const CodeSet& s : sets) {
      CHECK(names.insert(s.name).second);
      if (s.name == name) found = s.codes;
    }
    return found;
  };
  CHECK(codes(ArucoDictionaries(), "DICT_5X5_100") == 100);
  CHECK(codes(ArucoDictionaries(), "DICT_4X4_50") == 50);
  CHECK(ArucoDictionaries()[0].name == "DICT_4X4_50");  // index = OpenCV's enum value
  CHECK(codes(AprilTagFamilies(), "tag36h11") == 587);

  // The first problem names the field; the counts alone are checked first.
  CHECK(FindBoardProblem(chess).field.empty());
  BoardSpec bad = charuco;
  bad.cols = 2;
  CHECK(FindBoardProblem(bad).field == "board.squares");
  CHECK(BoardCountProblem(bad).field.empty());
  bad = chess;
  bad.cols = bad.rows = 1000000;
  CHECK(BoardCountProblem(bad).field == "board.inner_corners");
  CHECK(FindBoardProblem(bad).field == "board.inner_corners");
}
