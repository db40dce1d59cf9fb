// make_board: a calibration board to print, and its board file.
//
//   make_board --out board.png --board charuco --cols 7 --rows 5 --square 0.04 --dpi 300
//
// writes board.png (black and white at --dpi, which the PNG carries, inside a
// white margin) and board.yaml (the manifest's board: block, as `detect
// --board` and dataset.yaml read it), and says how large the print must
// come out. Exit 0 on success, 2 on bad input with one line on stderr.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>

#include "board_options.h"
#include "rwhe/output_file.h"
#include "rwhe/sim/printable_board.h"
#include "rwhe/sim/render.h"
#include "tool_main.h"

namespace {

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
  app.add_option("--margin", margin,
                 "white paper around the pattern, m (default: one square, or one tag pitch)");
  if (const int code = rwhe_tools::Parse(app, argc, argv, "make_board"); code >= 0) return code;

  const rwhe::BoardSpec board = board_flags.Make();
  if (const std::string why = board.Check(); !why.empty()) {
    throw rwhe::InputError("make_board: " + why);
  }
  if (margin < 0)
    margin = board.type == rwhe::BoardType::kAprilTag ? board.TagPitch() : board.square_size;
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
