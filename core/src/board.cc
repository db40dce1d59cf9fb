#include "rwhe/board.h"

#include <iomanip>
#include <sstream>

namespace rwhe {

namespace {

// The names in `sets`, for messages: "DICT_4X4_50, DICT_4X4_100, ...".
std::string Names(const std::vector<CodeSet>& sets) {
  std::string out;
  for (const CodeSet& c : sets) out += (out.empty() ? "" : ", ") + c.name;
  return out;
}

const CodeSet* FindCodeSet(const std::vector<CodeSet>& sets, const std::string& name) {
  for (const CodeSet& c : sets)
    if (c.name == name) return &c;
  return nullptr;
}

// A number in a message: 0.045, 1e-07 (15 significant digits at most).
std::string Num(double v) {
  std::ostringstream s;
  s << std::setprecision(15) << v;
  return s.str();
}

// Board sizes are metres whatever the pose files' units: from 0.1 mm (a
// printed microscope target) to 10 m. Outside that a number is a slip (mm
// for m) or garbage (1e-300) that would reach the solvers as 0 or infinity.
constexpr double kMinBoardSize = 1e-4, kMaxBoardSize = 10;

// "" when `v` is a size in metres, kMinBoardSize <= v <= kMaxBoardSize (or
// 0 <= v <= kMaxBoardSize with allow_zero: a gap).
std::string SizeProblem(double v, bool allow_zero = false) {
  if (allow_zero) {
    if (v >= 0 && v <= kMaxBoardSize) return "";
    return "expected a size in metres (0 <= s <= 10), got '" + Num(v) + "'";
  }
  if (v >= kMinBoardSize && v <= kMaxBoardSize) return "";
  std::string hint;
  if (v > kMaxBoardSize && v <= 1e4) {
    hint = " (board sizes are in metres whatever the pose files' units: " + Num(v) + " mm is " +
           Num(v / 1000) + ")";
  }
  return "expected a size in metres (0.0001 <= s <= 10, i.e. 0.1 mm to 10 m), got '" + Num(v) +
         "'" + hint;
}

// The most inner corners (chessboard), squares (ChArUco) or tags (AprilTag)
// a board may have: far above any printed board (a 9x6 chessboard has 54
// corners, a 12x9 ChArUco 108 squares), and small enough that every count
// derived from them (4 corners a tag) fits an int.
constexpr long long kMaxBoardCount = 100000;

}  // namespace

BoardProblem BoardCountProblem(const BoardSpec& b) {
  const long long cols = b.cols, rows = b.rows;
  const std::string grid = "[" + std::to_string(b.cols) + ", " + std::to_string(b.rows) + "]";
  const std::string limit = " (at most " + std::to_string(kMaxBoardCount) + ")";
  switch (b.type) {
    case BoardType::kChessboard:
      if (cols * rows > kMaxBoardCount) {
        return {"board.inner_corners", grid + " is " + std::to_string(cols * rows) +
                                           " inner corners, more than any board has" + limit};
      }
      return {};
    case BoardType::kCharuco:
      if (cols * rows > kMaxBoardCount) {
        return {"board.squares", grid + " is " + std::to_string(cols * rows) +
                                     " squares, more than any board has" + limit};
      }
      return {};
    case BoardType::kAprilTag:
      if (cols * rows > kMaxBoardCount) {
        return {"board.tags", grid + " is " + std::to_string(cols * rows) +
                                  " tags, more than any board has" + limit};
      }
      return {};
  }
  return {};
}

BoardProblem FindBoardProblem(const BoardSpec& b) {
  if (BoardProblem p = BoardCountProblem(b); !p.field.empty()) return p;
  const std::string grid = "[" + std::to_string(b.cols) + ", " + std::to_string(b.rows) + "]";
  switch (b.type) {
    case BoardType::kChessboard:
      if (b.cols < 2 || b.rows < 2) return {"board.inner_corners", "needs at least 2 x 2 corners"};
      if (const std::string why = SizeProblem(b.square_size); !why.empty()) {
        return {"board.square_size", why};
      }
      return {};
    case BoardType::kCharuco: {
      if (b.cols < 3 || b.rows < 3) {
        return {"board.squares",
                "needs at least 3 x 3 squares (columns x rows of SQUARES, not inner corners), "
                "got " +
                    grid};
      }
      if (b.rows % 2 == 0) {
        return {"board.squares",
                std::to_string(b.rows) +
                    " rows: an even number of rows is refused because OpenCV 4.6 changed where "
                    "the markers of such boards sit (opencv_contrib issue 3291: the top-left "
                    "square became black), so a board printed with another version or tool "
                    "would get silently wrong corner ids; use a board with an odd number of rows "
                    "(their layout is the same in every version)"};
      }
      if (const std::string why = SizeProblem(b.square_size); !why.empty()) {
        return {"board.square_size", why};
      }
      if (const std::string why = SizeProblem(b.marker_size); !why.empty()) {
        return {"board.marker_size", why};
      }
      if (b.marker_size >= b.square_size) {
        return {"board.marker_size", "the markers must be smaller than the squares (marker_size " +
                                         Num(b.marker_size) + " >= square_size " +
                                         Num(b.square_size) + ")"};
      }
      const CodeSet* dict = FindCodeSet(ArucoDictionaries(), b.dictionary);
      if (!dict) {
        return {"board.dictionary", "unknown ArUco dictionary '" + b.dictionary +
                                        "' (known: " + Names(ArucoDictionaries()) + ")"};
      }
      const long long markers = static_cast<long long>(b.cols) * b.rows / 2;
      if (markers > dict->codes) {
        return {"board.dictionary", b.dictionary + " holds " + std::to_string(dict->codes) +
                                        " markers but a board of " + std::to_string(b.cols) +
                                        " x " + std::to_string(b.rows) + " squares needs " +
                                        std::to_string(markers)};
      }
      return {};
    }
    case BoardType::kAprilTag: {
      const CodeSet* fam = FindCodeSet(AprilTagFamilies(), b.family);
      if (!fam) {
        return {"board.family", "unknown or unsupported AprilTag family '" + b.family +
                                    "' (supported: " + Names(AprilTagFamilies()) + ")"};
      }
      if (b.cols < 1 || b.rows < 1) return {"board.tags", "needs at least 1 x 1 tags, got " + grid};
      if (const std::string why = SizeProblem(b.tag_size); !why.empty()) {
        return {"board.tag_size", why};
      }
      if (const std::string why = SizeProblem(b.tag_spacing, true); !why.empty()) {
        return {"board.tag_spacing", why};
      }
      if (b.first_id < 0) {
        return {"board.first_id",
                "expected a whole number >= 0, got '" + std::to_string(b.first_id) + "'"};
      }
      const long long last =
          static_cast<long long>(b.first_id) + static_cast<long long>(b.cols) * b.rows - 1;
      if (last >= fam->codes) {
        return {b.first_id != 0 ? "board.first_id" : "board.tags",
                "the board's tags " + std::to_string(b.first_id) + ".." + std::to_string(last) +
                    " run past the " + std::to_string(fam->codes) + " tags of " + b.family +
                    " (ids 0.." + std::to_string(fam->codes - 1) + ")"};
      }
      return {};
    }
  }
  return {"board.type", "unknown board type"};  // not reached: the switch names every type
}

const char* BoardTypeName(BoardType type) {
  switch (type) {
    case BoardType::kChessboard:
      return "chessboard";
    case BoardType::kCharuco:
      return "charuco";
    case BoardType::kAprilTag:
      return "apriltag";
  }
  return "?";
}

bool ParseBoardType(const std::string& name, BoardType* type) {
  for (BoardType t : {BoardType::kChessboard, BoardType::kCharuco, BoardType::kAprilTag}) {
    if (name == BoardTypeName(t)) {
      *type = t;
      return true;
    }
  }
  return false;
}

const std::vector<std::string>& BoardSpec::Types() {
  static const std::vector<std::string> types{BoardTypeName(BoardType::kChessboard),
                                              BoardTypeName(BoardType::kCharuco),
                                              BoardTypeName(BoardType::kAprilTag)};
  return types;
}

std::string BoardSpec::Check() const {
  const BoardProblem problem = FindBoardProblem(*this);
  return problem.field.empty() ? "" : problem.field + ": " + problem.what;
}

std::string BoardSpec::CheckFitsImage(int width, int height) const {
  constexpr long long kMinCellPixels = 4 * 4;
  const SquareGrid squares = Squares();
  const bool tags = type == BoardType::kAprilTag;
  const long long across = tags ? cols : squares.cols, down = tags ? rows : squares.rows;
  if (width <= 0 || height <= 0 || across <= 0 || down <= 0) return "";
  if (across * down * kMinCellPixels <= static_cast<long long>(width) * height) return "";
  const char* field = type == BoardType::kChessboard ? "board.inner_corners"
                      : tags                         ? "board.tags"
                                                     : "board.squares";
  return std::string(field) + ": the board's " + std::to_string(across) + " x " +
         std::to_string(down) + (tags ? " tags" : " squares") + " cannot be seen whole in a " +
         std::to_string(width) + " x " + std::to_string(height) +
         " image: each would get under 4 x 4 pixels even if the board filled the image (" +
         Describe() + "); check the counts against the printed board";
}

int BoardSpec::NumCorners() const {
  switch (type) {
    case BoardType::kChessboard:
      return cols * rows;
    case BoardType::kCharuco:
      return (cols - 1) * (rows - 1);
    case BoardType::kAprilTag:
      return 4 * cols * rows;
  }
  return 0;
}

int BoardSpec::NumCodes() const {
  switch (type) {
    case BoardType::kChessboard:
      return 0;
    case BoardType::kCharuco:
      return cols * rows / 2;  // the white squares
    case BoardType::kAprilTag:
      return cols * rows;
  }
  return 0;
}
Vec3 BoardSpec::CornerPoint(int id) const {
  switch (type) {
    case BoardType::kChessboard:
      break;
    case BoardType::kCharuco: {
      const int n = cols - 1;
      return Vec3((id % n + 1) * square_size, (id / n + 1) * square_size, 0.0);
    }
    case BoardType::kAprilTag: {
      const int k = id % 4;
      const Vec2 origin = TagOrigin(id / 4);
      // The library's p[0..3]: bottom-left, bottom-right, top-right, top-left (y down).
      static const double dx[4] = {0, 1, 1, 0}, dy[4] = {1, 1, 0, 0};
      return Vec3(origin.x() + dx[k] * tag_size, origin.y() + dy[k] * tag_size, 0.0);
    }
  }
  return Vec3((id % cols) * square_size, (id / cols) * square_size, 0.0);
}

BoardSpec::SquareGrid BoardSpec::Squares() const {
  switch (type) {
    case BoardType::kChessboard:
      return {-1, -1, cols + 1, rows + 1};
    case BoardType::kCharuco:
      return {0, 0, cols, rows};
    case BoardType::kAprilTag:
      break;
  }
  return {};
}

double BoardSpec::TagPitch() const { return tag_size + tag_spacing; }

Vec2 BoardSpec::TagOrigin(int t) const {
  const double pitch = TagPitch();
  return Vec2((t % cols) * pitch, (t / cols) * pitch);
}

std::string BoardSpec::Describe() const {
  auto mm = [](double m) {
    std::ostringstream t;
    t << std::setprecision(6) << m * 1000 << " mm";
    return t.str();
  };
  std::ostringstream s;
  switch (type) {
    case BoardType::kChessboard:
      s << "chessboard " << cols << " x " << rows << " inner corners, " << mm(square_size)
        << " squares";
      break;
    case BoardType::kCharuco:
      s << "ChArUco " << cols << " x " << rows << " squares of " << mm(square_size) << ", "
        << mm(marker_size) << " " << dictionary << " markers";
      break;
    case BoardType::kAprilTag:
      s << "AprilTag " << family << " grid of " << cols << " x " << rows << " tags of "
        << mm(tag_size) << " (gap " << mm(tag_spacing) << "), ids " << first_id << ".."
        << first_id + static_cast<long long>(cols) * rows - 1;
      break;
  }
  return s.str();
}

const std::vector<CodeSet>& ArucoDictionaries() {
  // Index = cv::aruco::PREDEFINED_DICTIONARY_NAME (a test checks it against OpenCV).
  static const std::vector<CodeSet> sets{
      {"DICT_4X4_50", 50},        {"DICT_4X4_100", 100},         {"DICT_4X4_250", 250},
      {"DICT_4X4_1000", 1000},    {"DICT_5X5_50", 50},           {"DICT_5X5_100", 100},
      {"DICT_5X5_250", 250},      {"DICT_5X5_1000", 1000},       {"DICT_6X6_50", 50},
      {"DICT_6X6_100", 100},      {"DICT_6X6_250", 250},         {"DICT_6X6_1000", 1000},
      {"DICT_7X7_50", 50},        {"DICT_7X7_100", 100},         {"DICT_7X7_250", 250},
      {"DICT_7X7_1000", 1000},    {"DICT_ARUCO_ORIGINAL", 1024}, {"DICT_APRILTAG_16h5", 30},
      {"DICT_APRILTAG_25h9", 35}, {"DICT_APRILTAG_36h10", 2320}, {"DICT_APRILTAG_36h11", 587}};
  return sets;
}

const std::vector<CodeSet>& AprilTagFamilies() {
  // Square families with a black border the corners sit on (a test checks the
  // counts against the library).
  static const std::vector<CodeSet> sets{
      {"tag36h11", 587}, {"tag25h9", 35}, {"tag16h5", 30}, {"tagStandard41h12", 2115}};
  return sets;
}

}  // namespace rwhe
