// Chessboard frontend: OpenCV's classic detector (or the SB detector as an
// option), cv::cornerSubPix with a window scaled to the imaged square, and
// then (by default) a blurred X-junction model fitted to each corner
// (xjunction.h) in linear light.
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "chessboard_grid.h"
#include "frontend.h"
#include "rwhe/cancel.h"
#include "rwhe/detector.h"
#include "xjunction.h"

namespace rwhe {
namespace {

// Distance from corner k to its nearest neighbour along its row and column:
// the side of the imaged squares around it, in pixels.
double LocalSquareSide(const std::vector<cv::Point2f>& corners, int cols, int rows, int k) {
  const int r = k / cols, c = k % cols;
  double best = 1e300;
  auto consider = [&](int rr, int cc) {
    if (rr >= 0 && rr < rows && cc >= 0 && cc < cols) {
      best = std::min(best, static_cast<double>(cv::norm(corners[k] - corners[rr * cols + cc])));
    }
  };
  consider(r, c - 1);
  consider(r, c + 1);
  consider(r - 1, c);
  consider(r + 1, c);
  return best;
}

// The image direction of the board line through corner k along its row
// (dc = 1) or its column (dr = 1): towards the next corner, or from the
// previous one at the board's edge.
cv::Point2d LineDirection(const std::vector<cv::Point2f>& corners, int cols, int rows, int k,
                          int dr, int dc) {
  const int r = k / cols, c = k % cols;
  const bool forward = r + dr < rows && c + dc < cols;
  const cv::Point2f d = forward ? corners[(r + dr) * cols + c + dc] - corners[k]
                                : corners[k] - corners[(r - dr) * cols + c - dc];
  return cv::Point2d(d.x, d.y);
}

// Fits every corner; a corner whose fit fails keeps its cornerSubPix value.
void RefineByModel(const cv::Mat& gray, const BoardSpec& board, std::vector<cv::Point2f>* corners) {
  if (board.cols < 2 || board.rows < 2) return;  // a line of corners: no second direction
  std::vector<XJunctionStart> starts(board.NumCorners());
  for (int k = 0; k < board.NumCorners(); ++k) {
    starts[k].dir1 = LineDirection(*corners, board.cols, board.rows, k, 0, 1);
    starts[k].dir2 = LineDirection(*corners, board.cols, board.rows, k, 1, 0);
    const double side = LocalSquareSide(*corners, board.cols, board.rows, k);
    starts[k].radius = std::min(kXJunctionWindowFraction * side, kXJunctionMaxRadius);
  }
  RefineXJunctions(gray, starts, corners);
}

std::string Dims(int a, int b) { return std::to_string(a) + " x " + std::to_string(b); }

// "28 x 17 (or 17 x 28)": a board's size in the manifest's order, long side
// first when board.inner_corners puts it first; either order describes the
// same board (they differ in which side is the target's x axis).
std::string BothOrders(int a, int b, const BoardSpec& board) {
  const int hi = std::max(a, b), lo = std::min(a, b);
  const bool long_first = board.cols >= board.rows;
  const int c = long_first ? hi : lo, r = long_first ? lo : hi;
  return Dims(c, r) + (c == r ? "" : " (or " + Dims(r, c) + ")");
}

// What the grid of X-corners says about a board that was not found.
std::string ExplainGrid(const ChessboardGrid& grid, const BoardSpec& board) {
  const int hi = std::max(grid.across, grid.down), lo = std::min(grid.across, grid.down);
  if (lo < 3 || grid.corners < 12) return "";  // no board, or too little of one to count
  const std::string given = Dims(board.cols, board.rows);
  const double patterned =
      grid.cells > 0 ? static_cast<double>(grid.patterned_cells) / grid.cells : 0;
  if (patterned > 0.25) {
    // ChArUco: a marker in every other square. Anything else: not a chessboard.
    if (patterned > 0.75 || grid.cells < 6) return "";
    return "the image shows a grid of " + BothOrders(hi, lo, board) +
           " chessboard corners with patterns in every other square: a ChArUco board of " +
           BothOrders(hi + 1, lo + 1, board) + " squares? (board.type is 'chessboard')";
  }
  const bool same_size =
      hi == std::max(board.cols, board.rows) && lo == std::min(board.cols, board.rows);
  if (!grid.Complete() || grid.clipped) {
    if (same_size) return "";  // the right size, partly hidden or out of view: nothing to add
    return "the image shows part of a chessboard (some of it hidden or out of view), at least " +
           BothOrders(hi, lo, board) + " inner corners; board.inner_corners says " + given;
  }
  if (same_size) {
    return "the image shows a chessboard of " + given +
           " inner corners, as board.inner_corners says, but OpenCV's detector did not find it "
           "(blur, glare, or too little white margin around the board?)";
  }
  std::string hint = "the image shows a chessboard of " + BothOrders(hi, lo, board) +
                     " inner corners, not " + given +
                     " (board.inner_corners counts INNER corners: columns x rows)";
  if ((board.cols == grid.across + 1 && board.rows == grid.down + 1) ||
      (board.cols == grid.down + 1 && board.rows == grid.across + 1)) {
    hint += "; " + given + " is its number of squares";
  }
  return hint;
}

// True when the grid is a whole chessboard (every corner, none at the
// image's edge, no patterned cell) of another size than the board's: then
// cv::findChessboardCorners cannot find the board's pattern in it.
bool OtherSize(const ChessboardGrid& grid, const BoardSpec& board) {
  if (!grid.Complete() || grid.clipped || grid.patterned_cells > 0) return false;
  if (std::min(grid.across, grid.down) < 3) return false;
  return !((grid.across == board.cols && grid.down == board.rows) ||
           (grid.across == board.rows && grid.down == board.cols));
}

class ChessboardDetector : public BoardFrontend<BoardType::kChessboard> {
  Detection DetectBoard(const cv::Mat& gray, const BoardSpec& board,
                        const DetectorOptions& options) const override {
    Detection det;
    const ChessboardOptions& own = options.chessboard;
    const cv::Size pattern(board.cols, board.rows);
    const std::string not_found = "chessboard with " + std::to_string(board.cols) + "x" +
                                  std::to_string(board.rows) + " inner corners not found";
    if (!own.use_sb && !options.board_seen) {
      // cv::findChessboardCorners takes seconds of CPU to give up on a
      // board of another size; the grid count (5-9 ms of CPU on 1928 x 1208)
      // skips it when the whole board is in view and plainly has another
      // size. Once the board has been found in another image, its size is
      // not wrong, and the count is not made.
      ChessboardGrid grid;
      try {
        grid = FindChessboardGrid(gray);
      } catch (const cv::Exception&) {
        grid = ChessboardGrid();  // no verdict: the full detector decides
      }
      if (OtherSize(grid, board)) {
        det.reason = not_found + ": " + ExplainGrid(grid, board);
        return det;
      }
    }
    std::vector<cv::Point2f> corners;
    bool found;
    if (own.use_sb) {
      found = cv::findChessboardCornersSB(gray, pattern, corners,
                                          cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY);
    } else {
      found = cv::findChessboardCorners(
          gray, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
    }
    if (!found || static_cast<int>(corners.size()) != board.NumCorners()) {
      det.reason = not_found;
      return det;
    }
    ThrowIfCancelled();  // rwhe/cancel.h: the refinements below take as long again
    if (!own.use_sb) {
      // Each corner is refined with its own window: a fraction of the local
      // square side, always below half a square so that the window never
      // reaches a neighbouring corner (perspective shrinks far squares).
      // The stop is OpenCV's tutorial's (30 iterations, or a step under
      // sqrt(0.001) = 0.03 px; cornerSubPix compares eps with the squared
      // step), as the stock pipeline has it: 100 iterations and 1e-4 (0.01
      // px) cost 1.7x the CPU on kuka_1 (247 against 142 ms over its 30
      // images) and buy nothing measurable: CS_synthetic_3's corners are
      // 0.03876 px rms from the truth with either (cornerSubPix alone; the
      // X-junction fit started from them, 0.007681 px with either), the
      // corners move by at most 0.0016 px (kuka_1; the fitted ones by
      // 0.0034 px, CS_synthetic_3's by 0.00012 px).
      const cv::TermCriteria stop(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 1e-3);
      for (int k = 0; k < board.NumCorners(); ++k) {
        const double side = LocalSquareSide(corners, board.cols, board.rows, k);
        const int half_limit = std::max(1, static_cast<int>(std::ceil(0.5 * side)) - 1);
        const int half =
            std::clamp(static_cast<int>(own.subpix_window_fraction * side), 1, half_limit);
        std::vector<cv::Point2f> one{corners[k]};
        cv::cornerSubPix(gray, one, cv::Size(half, half), cv::Size(-1, -1), stop);
        corners[k] = one[0];
      }
    }
    if (options.corner_refinement == DetectorOptions::CornerRefinement::kModel) {
      ThrowIfCancelled();
      RefineByModel(gray, board, &corners);
    }
    det.found = true;
    for (int id = 0; id < board.NumCorners(); ++id) {
      det.ids.push_back(id);
      det.pixels.emplace_back(corners[id].x, corners[id].y);
      det.target_points.push_back(board.CornerPoint(id));
    }
    return det;
  }

  // The board the image does show, counted by FindChessboardGrid: about
  // 0.1 s of CPU on a 1928 x 1208 image.
  std::string ExplainBoardMiss(const cv::Mat& gray, const BoardSpec& board) const override {
    try {
      return ExplainGrid(FindChessboardGrid(gray), board);
    } catch (const cv::Exception&) {
      return "";
    }
  }
};

}  // namespace

RWHE_REGISTER_DETECTOR(ChessboardDetector, "chessboard");

}  // namespace rwhe
