// make_board: a calibration board to print, and its board file.
//
//   make_board --out board.png --board charuco --cols 7 --rows 5 --square 0.04 --dpi 300
//
// writes board.png (black and white at --dpi, which the PNG carries, inside a
// white margin) and board.yaml (the manifest's board: block, as `detect
// --board` and dataset.yaml read it), and says how large the print must
// come out. Exit 0 on success, 2 on bad input with one line on stderr.
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <initializer_list>
#include <opencv2/core.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "board_options.h"
#include "rwhe/output_file.h"
#include "rwhe/sim/printable_board.h"
#include "rwhe/sim/render.h"
#include "tool_main.h"

namespace {

// The fewest printer dots that keep a board's elements detectable once
// printed: a square (chessboard, ChArUco) or a tag's detected square across
// 10 dots, and a marker's or tag's bit across 2 (one dot per bit blurs into
// its neighbours in print).
constexpr double kMinDotsPerSquare = 10;
constexpr double kMinDotsPerBit = 2;

// Bits across an ArUco marker, its one-bit black border included
// (DICT_5X5_100: 5 + 2); 0 when the name does not say.
int MarkerCells(const std::string& dictionary) {
  if (dictionary == "DICT_ARUCO_ORIGINAL") return 5 + 2;
  for (const auto& [tag, bits] : std::initializer_list<std::pair<const char*, int>>{
           {"16h5", 4}, {"25h9", 5}, {"36h10", 6}, {"36h11", 6}}) {
    if (dictionary.find(tag) != std::string::npos) return bits + 2;
  }
  const size_t x = dictionary.find('X');
  if (x != std::string::npos && x > 0 &&
      std::isdigit(static_cast<unsigned char>(dictionary[x - 1])))
    return dictionary[x - 1] - '0' + 2;
  return 0;
}

// Bits across an AprilTag's detected square (rwhe::BoardSpec::tag_size).
int TagCells(const std::string& family) {
  if (family == "tag25h9") return 7;
  if (family == "tag16h5") return 6;
  if (family == "tagStandard41h12") return 5;
  return 8;  // tag36h11
}

// Refuses a board whose squares, tags or bits come out too few dots wide at
// `dpi` to be printed and detected, with the dpi they need (or the size, when
// no printer's dpi is enough).
void CheckPrintable(const rwhe::BoardSpec& board, double dpi) {
  struct Element {
    const char* what;
    const char* flag;
    double size_m;
    double min_dots;
  };
  std::vector<Element> elements;
  if (board.type == rwhe::BoardType::kAprilTag) {
    elements.push_back({"tags", "--tag-size", board.tag_size, kMinDotsPerSquare});
    elements.push_back(
        {"tags' bits", "--tag-size", board.tag_size / TagCells(board.family), kMinDotsPerBit});
  } else {
    elements.push_back({"squares", "--square", board.square_size, kMinDotsPerSquare});
  }
  if (board.type == rwhe::BoardType::kCharuco && MarkerCells(board.dictionary) > 0) {
    elements.push_back({"markers' bits", "--marker",
                        board.marker_size / MarkerCells(board.dictionary), kMinDotsPerBit});
  }
  for (const Element& e : elements) {
    const double dots = e.size_m / 0.0254 * dpi;
    if (dots >= e.min_dots) continue;
    const double need_dpi = std::ceil(e.min_dots * 0.0254 / e.size_m);
    std::ostringstream s;
    s.precision(3);
    s << "at " << static_cast<long>(std::lround(dpi)) << " dpi the " << e.what << " of "
      << e.size_m * 1000 << " mm are " << dots
      << " dots wide, too few to print and detect (at least " << e.min_dots << "): ";
    if (need_dpi <= 2400) {
      s << "give --dpi " << need_dpi << " or more";
    } else {
      s << "give a larger " << e.flag << " (2400 dpi, the most, needs "
        << e.min_dots * 0.0254 / 2400 * 1000 << " mm " << e.what << ")";
    }
    throw rwhe::InputError(s.str());
  }
}

int Run(int argc, char** argv) {
  CLI::App app{
      "Writes a calibration board to print (chessboard, ChArUco, AprilTag grid) as a PNG at "
      "--dpi, and its board: block for dataset.yaml beside it (same name, .yaml)."};
  std::string out;
  double dpi = 300;
  double margin = -1;
  rwhe_tools::BoardFlags board_flags;
  app.add_option("--out", out, "the PNG to write (board.yaml goes beside it)")->required();
  board_flags.Add(app);
  app.add_option("--dpi", dpi, "printer resolution, dots per inch (50 to 2400)")
      ->check(CLI::Range(50.0, 2400.0));
  const CLI::Option* margin_flag =
      app.add_option("--margin", margin,
                     "white paper around the pattern, m (default: one square, or one tag pitch)");
  if (const int code = rwhe_tools::Parse(app, argc, argv, "make_board"); code >= 0) return code;

  const rwhe::BoardSpec board = board_flags.Make();
  if (const std::string why = board.Check(); !why.empty()) {
    throw rwhe::InputError("make_board: " + why);
  }
  if (margin_flag->count() > 0 && margin < 0) {
    throw rwhe::InputError("--margin " + margin_flag->as<std::string>() +
                           ": give the white paper around the pattern in metres, 0 or more "
                           "(default: one square, or one tag pitch)");
  }
  if (margin < 0)
    margin = board.type == rwhe::BoardType::kAprilTag ? board.TagPitch() : board.square_size;
  CheckPrintable(board, dpi);
  if (!(margin <= 1))
    throw rwhe::InputError("--margin " + std::to_string(margin) + ": at most 1 m");
  const std::filesystem::path png(out);
  if (png.extension() != ".png") {
    throw rwhe::InputError("--out " + out + ": give a file name ending in .png");
  }
  const std::filesystem::path yaml = std::filesystem::path(png).replace_extension(".yaml");
  // Both files checked before either is written: a PNG without its board
  // file is a board nobody can detect.
  rwhe::CheckOutputPath("--out", png.string());
  rwhe::CheckOutputPath("--out", yaml.string());
  cv::Mat image;
  try {
    image = rwhe::RenderPrintableBoard(board, dpi, margin);
  } catch (const std::invalid_argument& e) {
    throw rwhe::InputError(std::string("make_board: ") + e.what());
  }
  rwhe::WriteFileAtomically(png.string(), rwhe::EncodePngWithDpi(image, dpi));
  rwhe::WriteBoardFile(yaml.string(), board);
  const double mm_per_dot = 25.4 / dpi;
  const double side = board.type == rwhe::BoardType::kAprilTag ? board.tag_size : board.square_size;
  std::printf("%s: %d x %d px at %g dpi = %.1f x %.1f mm (%s)\n", png.string().c_str(), image.cols,
              image.rows, dpi, image.cols * mm_per_dot, image.rows * mm_per_dot,
              board.Describe().c_str());
  std::printf("%s: its board: block, for dataset.yaml or detect --board\n", yaml.string().c_str());
  std::printf(
      "Print at 100%% (actual size, no fit to page), glue it flat, then measure: a %s must be "
      "%.2f mm; if not, put the measured size in board.yaml.\n",
      board.type == rwhe::BoardType::kAprilTag ? "tag's black square" : "square", side * 1000);
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return rwhe_tools::Main("make_board", Run, argc, argv); }
