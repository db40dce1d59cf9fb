// The calibration board: its types, corner ids and geometry, the checks of its
// fields, the code sets (ArUco dictionaries, AprilTag families), and the board
// file (a manifest's `board:` block alone). datasets/README.md documents the
// fields.
#pragma once

#include <string>
#include <vector>

#include "rwhe/rigid.h"

namespace rwhe {

// The board types a manifest names in board.type. A switch over BoardType
// without a default makes a new type a compile error (-Wswitch) wherever a
// type must be handled.
enum class BoardType { kChessboard, kCharuco, kAprilTag };
const char* BoardTypeName(BoardType type);  // "chessboard" | "charuco" | "apriltag"
// False (and *type untouched) for a name that is not a board type.
bool ParseBoardType(const std::string& name, BoardType* type);

// The calibration board: which corners a detector reports (ids) and where
// they sit on the board (target frame, metres, z = 0 on the board plane).
//
//   chessboard  cols x rows INNER corners; id r * cols + c at (c * s, r * s, 0):
//               the origin is the first inner corner.
//   charuco     cols x rows SQUARES of OpenCV's CharucoBoard (markers of
//               `dictionary` in the white squares, ids 0, 1, ... from the top
//               left, the top-left square black); its (cols-1) x (rows-1) inner
//               corners have OpenCV's ChArUco ids k = r * (cols-1) + c at
//               ((c + 1) * s, (r + 1) * s, 0), i.e. chessboardCorners[k]: the
//               origin is the board's outer corner next to square (0, 0).
//   apriltag    cols x rows tags of `family`, ids first_id, first_id + 1, ...
//               row by row; tag t = id - first_id sits at column t % cols, row
//               t / cols with its detected square's top-left corner at
//               (c * p, r * p, 0), pitch p = tag_size + tag_spacing. Corner id
//               4 * t + k is the library's detection p[k]: k = 0 bottom-left,
//               1 bottom-right, 2 top-right, 3 top-left, with x right and y
//               down the board as the tag's image is printed.
//
// Example: a single tag36h11 tag of 80 mm (id 5):
//   BoardSpec b;  b.type = BoardType::kAprilTag;  b.family = "tag36h11";
//   b.cols = b.rows = 1;  b.tag_size = 0.08;  b.first_id = 5;
//   b.CornerPoint(0) == (0, 0.08, 0)   // p[0] of tag 5, its bottom-left corner
struct BoardSpec {
  BoardType type = BoardType::kChessboard;
  int cols = 0;  // along x: inner corners (chessboard), squares (charuco), tags (apriltag)
  int rows = 0;  // along y: the same
  double square_size = 0.0;  // metres: chessboard and charuco squares
  // charuco
  double marker_size = 0.0;  // metres: side of the ArUco markers (< square_size)
  std::string dictionary;    // one of ArucoDictionaries(), e.g. DICT_5X5_100
  // apriltag
  std::string family = "tag36h11";  // one of AprilTagFamilies()
  // Side of the square whose corners the library detects, in metres: the
  // outer edge of the black border for tag36h11, tag25h9 and tag16h5 (8, 7,
  // 6 bits of the 10, 9, 8-bit tag image); for tagStandard41h12 the inner
  // edge of its black ring (5 of 9 bits). The AprilTag docs' "tag size".
  double tag_size = 0.0;
  double tag_spacing = 0.0;  // metres: gap between the detected squares of neighbours
  int first_id = 0;          // the id of the tag at column 0, row 0
  // The manifest's `fit_scale: true`: the sizes above are nominal, and the
  // board's true scale s (true size = s x nominal) is fitted by the methods
  // that can (Dataset::fit_board_scale).
  bool fit_scale = false;

  // Target-frame coordinates of corner `id` (0 <= id < NumCorners()).
  Vec3 CornerPoint(int id) const;
  // The printed squares of a chessboard or ChArUco board, counted in squares
  // from the target origin: square (i, j) covers [i s, (i + 1) s) x
  // [j s, (j + 1) s) for x0 <= i < x0 + cols, y0 <= j < y0 + rows, and square
  // (x0, y0) is black. Chessboard: the (cols + 1) x (rows + 1) squares around
  // the inner corners, from (-1, -1); ChArUco: its cols x rows squares, from
  // (0, 0). None (0 x 0) for AprilTag grids.
  struct SquareGrid {
    int x0 = 0, y0 = 0;
    int cols = 0, rows = 0;
  };
  SquareGrid Squares() const;
  // AprilTag grids: the distance between neighbouring tags' detected squares,
  // tag_size + tag_spacing, along x and y.
  double TagPitch() const;
  // AprilTag grids: the top-left corner (x, y) of the detected square of tag
  // t = id - first_id, at column t % cols, row t / cols: (c, r) * TagPitch().
  Vec2 TagOrigin(int t) const;
  // Corner ids run from 0 to NumCorners() - 1 for every type.
  int NumCorners() const;
  // Number of markers (charuco) or tags (apriltag) on the board; 0 for chessboards.
  int NumCodes() const;
  // One line for messages: "ChArUco 12 x 9 squares of 60 mm, 45 mm DICT_5X5_100 markers".
  std::string Describe() const;

  // "" when the board is valid, else what is wrong, naming the field as the
  // manifest spells it (datasets/README.md), e.g.
  //   "board.squares: needs at least 3 x 3 squares (...), got [2, 9]".
  // The checks LoadDataset applies after reading the fields: counts (in 64
  // bits: at most 100000 corners, squares or tags), sizes (0.0001 <= s <=
  // 10 m; tag_spacing 0 <= s <= 10), ChArUco rows odd, markers smaller
  // than squares, the dictionary or family known and large enough, first_id
  // in range. Whether tag_spacing was given at all is the reader's concern.
  std::string Check() const;

  // "" when the board, seen whole, can give each of its squares (tags for
  // AprilTag grids) at least 4 x 4 pixels of a width x height image, else
  // why not: "board.inner_corners: the board's 301 x 301 squares cannot be
  // seen whole in a 640 x 480 image ...". No detector finds a board whose
  // cells get fewer pixels even when the board fills the image, and
  // cv::findChessboardCornersSB takes seconds per image to give up on one.
  std::string CheckFitsImage(int width, int height) const;

  // The board types' names (BoardTypeName of each), for messages.
  static const std::vector<std::string>& Types();
};

// Code sets the loader accepts, with how many codes each holds. The ArUco
// dictionaries are listed in the order of OpenCV's
// cv::aruco::PREDEFINED_DICTIONARY_NAME (index = enum value).
struct CodeSet {
  std::string name;
  int codes = 0;
};
const std::vector<CodeSet>& ArucoDictionaries();
const std::vector<CodeSet>& AprilTagFamilies();

// What is wrong with one field of a board, named as the manifest spells it
// ("board.squares"); `field` is empty when nothing is.
struct BoardProblem {
  std::string field;
  std::string what;
};
// The first problem of `b`, in the order the manifest's fields are
// documented (BoardSpec::Check gives it as one line).
BoardProblem FindBoardProblem(const BoardSpec& b);
// Only the counts, in 64 bits (at most 100000 corners, squares or tags),
// checked before anything multiplies them as ints.
BoardProblem BoardCountProblem(const BoardSpec& b);

// Reads a file holding just a `board:` block in the manifest format (the
// detect tool's --board). Throws InputError naming the file and the field.
BoardSpec LoadBoardFile(const std::string& path);
// Writes a board file: the manifest's `board:` block alone, as LoadBoardFile
// and `detect --board` read it (make_board writes one beside each image).
void WriteBoardFile(const std::string& path, const BoardSpec& board);

}  // namespace rwhe
