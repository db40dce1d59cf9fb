// Board files (LoadBoardFile, WriteBoardFile in rwhe/board.h): unknown keys
// refused with the nearest known one, and what is written reads back.
#include <catch2/catch.hpp>
#include <filesystem>
#include <string>

#include "rwhe/board.h"
#include "rwhe/errors.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;
using rwhe_test::WriteText;

namespace {

const std::string kChessboard =
    "board: {type: chessboard, inner_corners: [9, 6], square_size: 0.03}\n";

}  // namespace

TEST_CASE("board files: unknown keys are refused with the nearest known key",
          "[parser_hardening][board]") {
  const fs::path dir = rwhe_test::TempDir("hard_board_keys");
  const std::string path = (dir / "board.yaml").string();
  WriteText(path, "bord: {type: chessboard, inner_corners: [9, 6], square_size: 0.03}\n");
  CHECK_INPUT_ERROR(LoadBoardFile(path),
                    "board.yaml:1: unknown key 'bord' (did you mean "
                    "'board'?)");
  WriteText(path,
            "board: {type: charuco, squares: [7, 5], square_size: 0.04, marker_size: 0.03, "
            "dictionry: DICT_5X5_100}\n");
  CHECK_INPUT_ERROR(LoadBoardFile(path), "board.yaml:1:", "did you mean 'board.dictionary'?");
  // A whole manifest given as a board file.
  WriteText(path, kChessboard + "images: [a.png]\n");
  CHECK_INPUT_ERROR(LoadBoardFile(path), "board.yaml:2: unknown key 'images'", "dataset manifest");
  WriteText(path, kChessboard + "notes: printed on A3\n");
  CHECK_NOTHROW(LoadBoardFile(path));
  fs::remove_all(dir);
}

TEST_CASE("WriteBoardFile writes what LoadBoardFile reads back, for every board type", "[board]") {
  const fs::path dir = rwhe_test::TempDir("board_file_round_trip");
  for (const std::string& type : BoardSpec::Types()) {
    INFO(type);
    BoardSpec board = rwhe_test::TestBoard(type);
    if (board.type == BoardType::kAprilTag) board.first_id = 7;
    board.fit_scale = type == "charuco";
    const std::string path = (dir / (type + ".yaml")).string();
    WriteBoardFile(path, board);
    const BoardSpec back = LoadBoardFile(path);
    CHECK(back.type == board.type);
    CHECK(back.cols == board.cols);
    CHECK(back.rows == board.rows);
    CHECK(back.Describe() == board.Describe());
    CHECK(back.fit_scale == board.fit_scale);
    CHECK(back.NumCorners() == board.NumCorners());
    for (int id : {0, board.NumCorners() / 2, board.NumCorners() - 1}) {
      CHECK((back.CornerPoint(id) - board.CornerPoint(id)).norm() < 1e-12);
    }
  }
  // A board that fails its check is refused on reading, naming the file and the field.
  const std::string bad = (dir / "bad.yaml").string();
  WriteText(bad, "board: {type: chessboard, inner_corners: [1, 6], square_size: 0.03}\n");
  CHECK_INPUT_ERROR(LoadBoardFile(bad), "bad.yaml", "board.inner_corners");
}
