#include "rwhe/board_check.h"

#include <algorithm>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "stats.h"
#include "text.h"

namespace rwhe {

namespace {

// The distance between neighbouring corners on the board, metres.
double BoardPitch(const BoardSpec& b) {
  return b.type == BoardType::kAprilTag ? b.TagPitch() : b.square_size;
}

// The manifest's field that holds the board's counts.
std::string CountField(const BoardSpec& b) {
  switch (b.type) {
    case BoardType::kChessboard:
      return "board.inner_corners";
    case BoardType::kCharuco:
      return "board.squares";
    case BoardType::kAprilTag:
      return "board.tags";
  }
  return "board";
}

std::string Counts(int cols, int rows) {
  return "[" + std::to_string(cols) + ", " + std::to_string(rows) + "]";
}

// Of `views`, those that misfit, and the median residual in pitches.
struct LayoutFit {
  std::vector<size_t> misfit;  // indices into the views
  int fitted = 0;              // views with enough corners to fit
  double median_pitches = kNaN;
};

LayoutFit FitLayout(const std::vector<BoardView>& views, double pitch_m) {
  LayoutFit out;
  std::vector<double> pitches;
  for (size_t k = 0; k < views.size(); ++k) {
    const PlaneFit f = FitBoardPlane(views[k], pitch_m);
    if (!std::isfinite(f.rms_px)) continue;
    ++out.fitted;
    pitches.push_back(f.rms_px / f.pitch_px);
    if (!f.Fits()) out.misfit.push_back(k);
  }
  out.median_pitches = Median(pitches);
  return out;
}

}  // namespace

PlaneFit FitBoardPlane(const BoardView& view, double pitch_m) {
  PlaneFit fit;
  if (view.raw_pixels.size() < 8 || view.raw_pixels.size() != view.target_points.size()) {
    return fit;
  }
  std::vector<cv::Point2f> board, image;
  for (size_t k = 0; k < view.raw_pixels.size(); ++k) {
    board.emplace_back(static_cast<float>(view.target_points[k].x()),
                       static_cast<float>(view.target_points[k].y()));
    image.emplace_back(static_cast<float>(view.raw_pixels[k].x()),
                       static_cast<float>(view.raw_pixels[k].y()));
  }
  std::vector<cv::Point2f> board_hull, image_hull;
  cv::convexHull(board, board_hull);
  cv::convexHull(image, image_hull);
  const double board_area = cv::contourArea(board_hull);
  const double image_area = cv::contourArea(image_hull);
  if (!(board_area > 0) || !(image_area > 0)) return fit;
  fit.pitch_px = pitch_m * std::sqrt(image_area / board_area);
  const cv::Mat h = cv::findHomography(board, image, 0);
  if (h.empty()) return fit;
  std::vector<cv::Point2f> mapped;
  cv::perspectiveTransform(board, mapped, h);
  double ss = 0;
  for (size_t k = 0; k < mapped.size(); ++k) {
    const cv::Point2f d = mapped[k] - image[k];
    ss += d.dot(d);
  }
  fit.rms_px = std::sqrt(ss / static_cast<double>(mapped.size()));
  return fit;
}

std::vector<std::string> CheckBoardLayout(const Dataset& dataset,
                                          const std::vector<BoardView>& views,
                                          const DetectOptions& options) {
  std::vector<std::string> notes;
  if (!dataset.board || views.empty()) return notes;
  const BoardSpec& board = *dataset.board;
  const std::string field = CountField(board);
  const std::string& manifest = dataset.manifest_path;
  if (board.type == BoardType::kChessboard) {
    if (board.cols < board.rows) {
      notes.push_back(manifest + ": " + field + " " + Counts(board.cols, board.rows) + " counts " +
                      std::to_string(board.cols) + " corners along the board's x axis and " +
                      std::to_string(board.rows) +
                      " along y, so Z's x axis runs along the board's short side; a chessboard "
                      "is found either way, and counted long side first (" +
                      Counts(board.rows, board.cols) +
                      ") its Z turns by 90 deg about the board's normal: set " + field + ": " +
                      Counts(board.rows, board.cols) + " if that is the frame you expect");
    }
    return notes;
  }
  const LayoutFit given = FitLayout(views, BoardPitch(board));
  if (given.fitted == 0 || 2 * given.misfit.size() <= static_cast<size_t>(given.fitted)) {
    return notes;
  }
  // Most views misfit: detect the first few of them again with the board
  // transposed.
  BoardSpec transposed = board;
  std::swap(transposed.cols, transposed.rows);
  std::string why = manifest + ": the detected corners fit no plane in " +
                    std::to_string(given.misfit.size()) + " of " + std::to_string(given.fitted) +
                    " images (a homography misses them by " + FixedText(given.median_pitches, 2) +
                    " " + (board.type == BoardType::kAprilTag ? "tag pitches" : "squares") +
                    " rms): the board's fields do not describe the printed board";
  if (transposed.Check().empty() && transposed.cols != transposed.rows) {
    Dataset again = dataset;
    again.board = transposed;
    again.image_files.clear();
    again.base_from_tool.clear();
    for (size_t k = 0; k < given.misfit.size() && k < 3; ++k) {
      const size_t i = views[given.misfit[k]].index;
      again.image_files.push_back(dataset.image_files[i]);
      again.base_from_tool.push_back(dataset.base_from_tool[i]);
    }
    DetectOptions o = options;
    o.min_views = 0;
    o.fail_fast_after = 0;
    o.progress = nullptr;
    DetectionResult det;
    try {
      det = DetectBoards(again, o);
    } catch (const InputError&) {
    }
    const LayoutFit fit = FitLayout(det.views, BoardPitch(transposed));
    if (fit.fitted > 0 && fit.misfit.empty()) {
      throw InputError(manifest + ": " + field + " " + Counts(board.cols, board.rows) +
                       " looks transposed: the codes are found, but where a " +
                       Counts(transposed.cols, transposed.rows) +
                       " board has them (the corners miss a plane by " +
                       FixedText(given.median_pitches, 2) + " pitches as given, " +
                       FixedText(fit.median_pitches, 3) + " transposed): set " + field + ": " +
                       Counts(transposed.cols, transposed.rows) + " in " + manifest +
                       " (columns, along the board's x axis, first)");
    }
  }
  throw InputError(
      why + " (check " + field + ", the sizes, " +
      (board.type == BoardType::kCharuco ? "board.dictionary" : "board.family and board.first_id") +
      ")");
}

}  // namespace rwhe
