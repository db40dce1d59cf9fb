// Board detectors: stateless frontends that turn one grayscale image into
// corner ids, sub-pixel (distorted, raw) pixels and target-frame points.
// PnP lives in core and is shared by every frontend.
#pragma once

#include <opencv2/core.hpp>
#include <set>
#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/registry.h"
#include "rwhe/rigid.h"

namespace rwhe {

struct Detection {
  bool found = false;
  std::string reason;               // why not found
  std::vector<int> ids;             // board corner ids
  std::vector<Vec2> pixels;         // raw image pixels (distorted)
  std::vector<Vec3> target_points;  // metres, target frame
};

// The chessboard frontend's own knobs.
struct ChessboardOptions {
  bool use_sb = false;  // cv::findChessboardCornersSB (slower)
  // Half-window of cornerSubPix as a fraction of the imaged square side,
  // clamped so the window never reaches past half a square.
  double subpix_window_fraction = 0.3;
};

// The AprilTag frontend's own knobs.
struct AprilTagOptions {
  // How the library's 4 corners of each tag are refined.
  //   kEdges        each side re-fitted as a line through sub-pixel edge points,
  //                 corners where the lines meet (default; the most accurate)
  //   kCornerSubPix cv::cornerSubPix per corner, half-window half a bit
  //   kNone         the library's corners (moved to OpenCV's pixel centres)
  enum class TagRefinement { kEdges, kCornerSubPix, kNone };
  TagRefinement tag_refinement = TagRefinement::kEdges;
};

// What every Detect call is given: the generic knobs, then each frontend's
// own struct (a frontend reads its own and the generic ones).
struct DetectorOptions {
  // The final sub-pixel step of a chessboard's corners, wherever a frontend
  // finds them (the chessboard and charuco frontends):
  //   kModel        a blurred X-junction fitted to each corner's intensities
  //                 (the default; 3-5x more accurate on clean images)
  //   kCornerSubPix cv::cornerSubPix alone (in the window each frontend
  //                 sizes; the chessboard's: ChessboardOptions)
  enum class CornerRefinement { kModel, kCornerSubPix };
  CornerRefinement corner_refinement = CornerRefinement::kModel;
  // The board was already found in another image of the same set (set by
  // DetectBoards). The chessboard detector then skips its whole-board size
  // check, which only saves a doomed cv::findChessboardCorners when the
  // board spec's size is wrong: a size that has been found once is not wrong.
  bool board_seen = false;

  ChessboardOptions chessboard;
  AprilTagOptions apriltag;
};

class Detector {
 public:
  virtual ~Detector() = default;
  Detector() = default;
  Detector(const Detector&) = delete;
  Detector& operator=(const Detector&) = delete;
  virtual Detection Detect(const cv::Mat& gray, const BoardSpec& board,
                           const DetectorOptions& options) const = 0;
  // Called when Detect found no board in the first images: a hint at why
  // from one of them, e.g. "the image shows a chessboard of 9 x 6 inner
  // corners, not 28 x 17"; "" when there is none. Must take well under a
  // second on a large image.
  virtual std::string ExplainMiss(const cv::Mat& /*gray*/, const BoardSpec& /*board*/) const {
    return "";
  }
};

Registry<Detector>& DetectorRegistry();

// The detector to run on `board`: "auto" is the detector named board.type.
// A name that is a board type, or starts with one and a dot
// ("chessboard.sb"), must match board.type: otherwise InputError, e.g.
//   --detector chessboard cannot read board.type 'charuco' in x/dataset.yaml
//   (use --detector auto or charuco)
// Other names (plugins, test frontends) pass unchanged. Throws
// std::invalid_argument, listing the registered detectors, when the result
// is not registered. `source` names the manifest in messages.
std::string ResolveDetectorName(const std::string& requested, const BoardSpec& board,
                                const std::string& source);

// Ids for a detector's reason: "3, 7, 12", the first 8 and then "...".
inline std::string IdList(const std::set<int>& ids) {
  std::string s;
  int shown = 0;
  for (int id : ids) {
    if (shown++ == 8) return s + ", ...";
    s += (s.empty() ? "" : ", ") + std::to_string(id);
  }
  return s;
}

#define RWHE_REGISTER_DETECTOR(Class, name) \
  RWHE_REGISTER_IN(::rwhe::DetectorRegistry(), ::rwhe::Detector, Class, name)

}  // namespace rwhe
