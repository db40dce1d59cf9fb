// What every board frontend (chessboard, charuco, apriltag) does first, in
// one place: refuse a board of another type or an invalid one (BoardFrontend,
// CheckBoardFor), refuse an image too small, and take the image as one grey
// channel.
//
//   class ChessboardDetector : public BoardFrontend<BoardType::kChessboard> {
//     Detection DetectBoard(const cv::Mat& gray, const BoardSpec& board,
//                           const DetectorOptions& options) const override;
//   };
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "rwhe/board.h"
#include "rwhe/detector.h"

namespace rwhe {

// "" when `board` is of the frontend's `type` and valid (BoardSpec::Check),
// else why not: "board type 'charuco' is not a chessboard", or Check's
// reason. Boards made in code (tests, programs on the library) skip the
// manifest's checks, so a frontend checks again.
inline std::string CheckBoardFor(const BoardSpec& board, BoardType type) {
  if (board.type != type) {
    const char* what = type == BoardType::kChessboard ? "a chessboard"
                       : type == BoardType::kCharuco  ? "a ChArUco board"
                                                      : "an AprilTag board";
    return std::string("board type '") + BoardTypeName(board.type) + "' is not " + what;
  }
  return board.Check();
}

// "" when the image is at least 8 x 8 pixels, else "image too small (WxH)
// to hold " + what.
inline std::string CheckImageSize(const cv::Mat& image, const std::string& what) {
  if (!image.empty() && image.cols >= 8 && image.rows >= 8) return "";
  return "image too small (" + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
         ") to hold " + what;
}

// `image` as one grey channel: itself, or converted from BGR or BGRA (any
// other channel count is left as it is, for the caller to refuse).
inline cv::Mat GrayOf(const cv::Mat& image) {
  cv::Mat gray = image;
  if (image.channels() == 3) cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  if (image.channels() == 4) cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  return gray;
}

// A frontend for boards of kType: Detect and ExplainMiss refuse any other
// board, and one BoardSpec::Check refuses, before the frontend's own.
template <BoardType kType>
class BoardFrontend : public Detector {
 public:
  Detection Detect(const cv::Mat& image, const BoardSpec& board,
                   const DetectorOptions& options) const final {
    Detection det;
    det.reason = CheckBoardFor(board, kType);
    if (!det.reason.empty()) return det;
    return DetectBoard(image, board, options);
  }
  std::string ExplainMiss(const cv::Mat& image, const BoardSpec& board) const final {
    if (!CheckBoardFor(board, kType).empty()) return "";
    return ExplainBoardMiss(image, board);
  }

 private:
  // Detect and ExplainMiss on a valid board of kType.
  virtual Detection DetectBoard(const cv::Mat& image, const BoardSpec& board,
                                const DetectorOptions& options) const = 0;
  virtual std::string ExplainBoardMiss(const cv::Mat& image, const BoardSpec& board) const = 0;
};

}  // namespace rwhe
