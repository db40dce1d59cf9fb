// ChArUco frontend: the ArUco markers of the board (cv::aruco::detectMarkers,
// then refineDetectedMarkers against the board layout), its chessboard
// corners interpolated between them (cv::aruco::interpolateCornersCharuco),
// a final cv::cornerSubPix per corner with a window that stops short of
// the neighbouring markers, and then (by default) the X-junction model fit
// of the chessboard frontend (xjunction.h) on a disc that stops short of
// them too.
//
// Why the final refinement: on a board rendered through a known projection
// (tests/charuco_detector_test.cc), OpenCV 4.6's interpolateCornersCharuco returns
// corners offset by +0.49 px along both image axes (0.69 px mean error);
// refining again brings them to 0.015-0.03 px, and lowers the intrinsics rms
// on kuka_3 from 0.206 to 0.137 px.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "frontend.h"
#include "rwhe/detector.h"
#include "xjunction.h"

namespace rwhe {
namespace {

// Index of the dictionary in ArucoDictionaries() = OpenCV's enum value, or -1.
int DictionaryIndex(const std::string& name) {
  const std::vector<CodeSet>& sets = ArucoDictionaries();
  for (size_t i = 0; i < sets.size(); ++i)
    if (sets[i].name == name) return static_cast<int>(i);
  return -1;
}

// The ArUco markers in `gray` of the largest dictionary of each kind
// (the smaller ones of a kind are its first codes), on a copy at most 1024
// px on its long side: "DICT_4X4_50 (ids 0..34)" for the kind with the most
// markers, 4 or more, named by the smallest dictionary that holds them; ""
// when none has 4. `skip`: the board's own dictionary, already searched.
std::string OtherDictionary(const cv::Mat& gray, const std::string& skip) {
  const int factor = static_cast<int>(std::ceil(std::max(gray.cols, gray.rows) / 1024.0));
  cv::Mat small = gray;
  if (factor > 1) {
    cv::resize(gray, small, cv::Size(gray.cols / factor, gray.rows / factor), 0, 0, cv::INTER_AREA);
  }
  // Each kind: its dictionaries in ArucoDictionaries() order, smallest first.
  const std::vector<std::vector<std::string>> kinds = {
      {"DICT_4X4_50", "DICT_4X4_100", "DICT_4X4_250", "DICT_4X4_1000"},
      {"DICT_5X5_50", "DICT_5X5_100", "DICT_5X5_250", "DICT_5X5_1000"},
      {"DICT_6X6_50", "DICT_6X6_100", "DICT_6X6_250", "DICT_6X6_1000"},
      {"DICT_7X7_50", "DICT_7X7_100", "DICT_7X7_250", "DICT_7X7_1000"},
      {"DICT_ARUCO_ORIGINAL"},
      {"DICT_APRILTAG_36h11"}};
  std::string best;
  size_t best_count = 3;
  for (const std::vector<std::string>& kind : kinds) {
    const int index = DictionaryIndex(kind.back());
    if (index < 0) continue;
    if (skip == kind.back()) continue;  // Detect searched for all of these
    std::vector<std::vector<cv::Point2f>> markers;
    std::vector<int> ids;
    cv::aruco::detectMarkers(small,
                             cv::aruco::getPredefinedDictionary(
                                 static_cast<cv::aruco::PREDEFINED_DICTIONARY_NAME>(index)),
                             markers, ids);
    const std::set<int> distinct(ids.begin(), ids.end());
    if (distinct.size() <= best_count) continue;
    const int top = *distinct.rbegin();
    std::string name = kind.back();
    for (const std::string& n : kind) {
      const int i = DictionaryIndex(n);
      if (i >= 0 && ArucoDictionaries()[i].codes > top) {
        name = n;
        break;
      }
    }
    if (name == skip) continue;  // the board's own: Detect has seen those
    best_count = distinct.size();
    best = name + " (" + std::to_string(distinct.size()) + " markers, ids " +
           std::to_string(*distinct.begin()) + ".." + std::to_string(top) + ")";
  }
  return best;
}

// True when every target point lies on one line (no PnP from them).
bool Collinear(const std::vector<Vec3>& pts) {
  if (pts.size() < 3) return true;
  const Vec3& a = pts.front();
  size_t far = 0;
  for (size_t i = 1; i < pts.size(); ++i)
    if ((pts[i] - a).norm() > (pts[far] - a).norm()) far = i;
  const Vec3 dir = (pts[far] - a).normalized();
  for (const Vec3& p : pts)
    if ((p - a).cross(dir).norm() > 1e-9) return false;
  return true;
}

// Distance from p to the nearest marker corner: how far a refinement window
// around a chessboard corner may reach before it takes in a marker.
double NearestMarkerCorner(const std::vector<std::vector<cv::Point2f>>& markers,
                           const cv::Point2f& p) {
  double d = 1e300;
  for (const auto& m : markers)
    for (const cv::Point2f& q : m) d = std::min(d, static_cast<double>(cv::norm(q - p)));
  return d;
}

// The X-junction fit of every corner with a detected neighbour along its
// row and its column (they give the board lines' directions), on the
// chessboard frontend's disc cut to end 1.5 px before the nearest marker
// corner; the others keep their cornerSubPix value.
void RefineByModel(const cv::Mat& gray, const BoardSpec& board,
                   const std::vector<std::vector<cv::Point2f>>& markers,
                   const std::vector<int>& ids, std::vector<cv::Point2f>* corners) {
  const int per_row = board.cols - 1, per_col = board.rows - 1;
  std::vector<int> index(board.NumCorners(), -1);
  for (size_t i = 0; i < ids.size(); ++i)
    if (ids[i] >= 0 && ids[i] < board.NumCorners()) index[ids[i]] = static_cast<int>(i);
  std::vector<XJunctionStart> starts(corners->size());
  for (size_t i = 0; i < ids.size(); ++i) {
    const int id = ids[i];
    if (id < 0 || id >= board.NumCorners()) continue;
    const int r = id / per_row, c = id % per_row;
    const cv::Point2f p = (*corners)[i];
    // The vector to the next detected corner along (dr, dc), or from the
    // previous one; zero when neither is detected.
    const auto along = [&](int dr, int dc) {
      const int rn = r + dr, cn = c + dc, rp = r - dr, cp = c - dc;
      if (rn < per_col && cn < per_row && index[rn * per_row + cn] >= 0) {
        return cv::Point2d((*corners)[index[rn * per_row + cn]] - p);
      }
      if (rp >= 0 && cp >= 0 && index[rp * per_row + cp] >= 0) {
        return cv::Point2d(p - (*corners)[index[rp * per_row + cp]]);
      }
      return cv::Point2d(0, 0);
    };
    const cv::Point2d row = along(0, 1), col = along(1, 0);
    const double side = std::min(cv::norm(row), cv::norm(col));
    if (!(side > 0)) continue;
    const double marker = NearestMarkerCorner(markers, p);
    const double radius =
        std::min({kXJunctionWindowFraction * side, marker - 1.5, kXJunctionMaxRadius});
    if (radius >= 3) starts[i] = {row, col, radius};
  }
  RefineXJunctions(gray, starts, corners);
}

class CharucoDetector : public BoardFrontend<BoardType::kCharuco> {
  Detection DetectBoard(const cv::Mat& image, const BoardSpec& board,
                        const DetectorOptions& options) const override {
    Detection det;
    det.reason = CheckImageSize(image, "a board");
    if (!det.reason.empty()) return det;
    try {
      Run(image, board, options, &det);
    } catch (const cv::Exception& e) {
      det = Detection();
      det.reason = std::string("OpenCV failed on this image: ") + e.what();
    }
    return det;
  }

  // Markers of another dictionary, when the board's own show none: about
  // 0.3 s of CPU on a 1928 x 1208 image (six dictionaries at half size).
  std::string ExplainBoardMiss(const cv::Mat& image, const BoardSpec& board) const override {
    if (image.empty() || image.depth() != CV_8U) return "";
    try {
      const cv::Mat gray = GrayOf(image);
      if (gray.channels() != 1) return "";
      std::vector<std::vector<cv::Point2f>> markers;
      std::vector<int> ids;
      cv::aruco::detectMarkers(
          gray,
          cv::aruco::getPredefinedDictionary(static_cast<cv::aruco::PREDEFINED_DICTIONARY_NAME>(
              DictionaryIndex(board.dictionary))),
          markers, ids);
      if (!ids.empty()) return "";  // Detect's reason says what became of them
      const std::string other = OtherDictionary(gray, board.dictionary);
      if (other.empty()) return "";
      return "the image shows ArUco markers of " + other + ", not " + board.dictionary +
             " (board.dictionary)";
    } catch (const cv::Exception&) {
      return "";
    }
  }

 private:
  static void Run(const cv::Mat& image, const BoardSpec& board, const DetectorOptions& options,
                  Detection* det) {
    const cv::Mat gray = GrayOf(image);
    if (gray.depth() != CV_8U) {
      det->reason = "expected an 8-bit image";
      return;
    }
    const cv::Ptr<cv::aruco::Dictionary> dictionary = cv::aruco::getPredefinedDictionary(
        static_cast<cv::aruco::PREDEFINED_DICTIONARY_NAME>(DictionaryIndex(board.dictionary)));
    const cv::Ptr<cv::aruco::CharucoBoard> cv_board = cv::aruco::CharucoBoard::create(
        board.cols, board.rows, static_cast<float>(board.square_size),
        static_cast<float>(board.marker_size), dictionary);

    // Marker corners only seed the interpolation, which refines the
    // chessboard corners itself: no marker corner refinement.
    const cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
    params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;
    std::vector<std::vector<cv::Point2f>> markers, rejected;
    std::vector<int> marker_ids;
    cv::aruco::detectMarkers(gray, dictionary, markers, marker_ids, params, rejected);
    // Markers of the dictionary that are not on this board (other boards or
    // markers in the scene) are ignored.
    std::set<int> foreign;
    {
      std::vector<std::vector<cv::Point2f>> kept;
      std::vector<int> kept_ids;
      for (size_t i = 0; i < marker_ids.size(); ++i) {
        if (marker_ids[i] >= 0 && marker_ids[i] < board.NumCodes()) {
          kept.push_back(markers[i]);
          kept_ids.push_back(marker_ids[i]);
        } else {
          foreign.insert(marker_ids[i]);
        }
      }
      markers.swap(kept);
      marker_ids.swap(kept_ids);
    }
    if (marker_ids.empty()) {
      const std::string range = "ids 0.." + std::to_string(board.NumCodes() - 1);
      det->reason = foreign.empty()
                        ? "no " + board.dictionary + " markers of the board (" + range + ") found"
                        : "found " + board.dictionary + " markers " + IdList(foreign) +
                              " but none of the board's " + range + " (" +
                              std::to_string(board.cols) + " x " + std::to_string(board.rows) +
                              " squares hold " + std::to_string(board.NumCodes()) +
                              " markers: check board.squares)";
      return;
    }
    cv::aruco::refineDetectedMarkers(gray, cv_board, markers, marker_ids, rejected, cv::noArray(),
                                     cv::noArray(), 10.f, 3.f, true, cv::noArray(), params);

    std::vector<cv::Point2f> corners;
    std::vector<int> ids;
    cv::aruco::interpolateCornersCharuco(markers, marker_ids, gray, cv_board, corners, ids);

    // Refine each corner again, with a window that ends before the nearest
    // marker corner: at Chebyshev distance >= d / sqrt(2) for a marker corner
    // at distance d, whatever the board's rotation in the image.
    const cv::TermCriteria stop(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4);
    for (cv::Point2f& c : corners) {
      const int half = static_cast<int>(NearestMarkerCorner(markers, c) / std::sqrt(2.0) - 1.0);
      if (half < 2) continue;
      std::vector<cv::Point2f> one{c};
      cv::cornerSubPix(gray, one, cv::Size(half, half), cv::Size(-1, -1), stop);
      if (cv::norm(one[0] - c) < half) c = one[0];
    }
    if (options.corner_refinement == DetectorOptions::CornerRefinement::kModel) {
      RefineByModel(gray, board, markers, ids, &corners);
    }

    std::vector<size_t> order(ids.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return ids[a] < ids[b]; });
    for (size_t i : order) {
      if (ids[i] < 0 || ids[i] >= board.NumCorners()) continue;
      det->ids.push_back(ids[i]);
      det->pixels.emplace_back(corners[i].x, corners[i].y);
      det->target_points.push_back(board.CornerPoint(ids[i]));
    }
    const size_t n = det->ids.size();
    if (n < 4) {
      det->reason = n == 0 ? std::to_string(marker_ids.size()) +
                                 " markers found but no ChArUco corner (a corner needs both "
                                 "of its neighbouring markers)"
                           : "only " + std::to_string(n) + " ChArUco corner" + (n == 1 ? "" : "s") +
                                 " found; need 4 for PnP";
      return;
    }
    if (Collinear(det->target_points)) {
      det->reason = "the " + std::to_string(n) +
                    " ChArUco corners found lie on one line of the board; PnP needs corners "
                    "off that line";
      return;
    }
    det->found = true;
  }
};

}  // namespace

RWHE_REGISTER_DETECTOR(CharucoDetector, "charuco");

}  // namespace rwhe
