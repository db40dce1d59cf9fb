// Chessboard frontend: OpenCV's classic detector (or the SB detector as an
// option) plus sub-pixel refinement with a window scaled to the imaged square.
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "rwhe/detector.h"

namespace rwhe {
namespace {

// Smallest distance between neighbouring corners along rows and columns, px.
double SmallestImagedSquare(const std::vector<cv::Point2f>& corners, int cols, int rows) {
  double best = 1e300;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const cv::Point2f& p = corners[r * cols + c];
      if (c + 1 < cols) best = std::min(best, cv::norm(p - corners[r * cols + c + 1]));
      if (r + 1 < rows) best = std::min(best, cv::norm(p - corners[(r + 1) * cols + c]));
    }
  }
  return best;
}

class ChessboardDetector : public Detector {
 public:
  Detection Detect(const cv::Mat& gray, const BoardSpec& board,
                   const DetectorOptions& options) const override {
    Detection det;
    if (board.type != "chessboard") {
      det.reason = "board type '" + board.type + "' is not a chessboard";
      return det;
    }
    const cv::Size pattern(board.cols, board.rows);
    std::vector<cv::Point2f> corners;
    bool found;
    if (options.use_sb) {
      found = cv::findChessboardCornersSB(gray, pattern, corners,
                                          cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY);
    } else {
      found = cv::findChessboardCorners(gray, pattern, corners,
                                        cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
    }
    if (!found || static_cast<int>(corners.size()) != board.NumCorners()) {
      det.reason = "chessboard with " + std::to_string(board.cols) + "x" +
                   std::to_string(board.rows) + " inner corners not found";
      return det;
    }
    if (!options.use_sb) {
      // Half-window: a fraction of the smallest imaged square, always below
      // half a square so that the window never reaches a neighbouring corner.
      const double square_px = SmallestImagedSquare(corners, board.cols, board.rows);
      const int half_limit = std::max(1, static_cast<int>(std::ceil(0.5 * square_px)) - 1);
      const int half = std::clamp(static_cast<int>(options.subpix_window_fraction * square_px),
                                  1, half_limit);
      cv::cornerSubPix(gray, corners, cv::Size(half, half), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
    }
    det.found = true;
    for (int id = 0; id < board.NumCorners(); ++id) {
      det.ids.push_back(id);
      det.pixels.emplace_back(corners[id].x, corners[id].y);
      det.target_points.push_back(board.CornerPoint(id));
    }
    return det;
  }
};

}  // namespace

RWHE_REGISTER_DETECTOR(ChessboardDetector, "chessboard");

}  // namespace rwhe
