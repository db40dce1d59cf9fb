// AprilTag frontend: the AprilTag 3 library finds and decodes the tags at full
// resolution (quad_decimate 1, refine_edges on); each tag of the board gives
// its 4 corners in the library's order p[0..3], moved from the library's pixel
// convention (centres at +0.5) to OpenCV's (centres at integers), then
// refined: each side of the tag's square is re-fitted as a line through
// sub-pixel edge points and the corners are where the lines meet.
//
// Corner order (measured on the library's own tag images, image y down, tag
// upright as printed): p[0] bottom-left, p[1] bottom-right, p[2] top-right,
// p[3] top-left. BoardSpec::CornerPoint places corner 4 t + k accordingly.
//
// Accuracy on rendered tag grids (tests/apriltag_detector_test.cc, "[measure]"; 5-18
// px per bit, tilts 0-50 deg, blur 0.7-1.2 px, noise 2-5 grey levels):
//   library corners as returned    0.66-0.71 px mean (a (+0.5, +0.5) offset)
//   the same, moved by -0.5        0.05-0.19 px mean, worst near frontal views
//   + cv::cornerSubPix (0.5 bit)   0.11-0.54 px mean: an L-shaped corner under
//                                  blur pulls it inwards; not used by default
//   + edge lines (default)         0.02-0.12 px mean, max below 0.3 px
#include <apriltag/apriltag.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <set>

#include "frontend.h"
#include "rwhe/apriltag_family.h"
#include "rwhe/detector.h"

namespace rwhe {
namespace {

// Owns the library's objects for one Detect call (the detector keeps no state).
class TagDetector {
 public:
  // `decimate` > 1 and fewer `bits_corrected` for a quick look (ExplainMiss).
  explicit TagDetector(const AprilTagFamilyEntry& entry, float decimate = 1.0f,
                       int bits_corrected = -1)
      : entry_(entry) {
    family_ = entry.create();
    detector_ = apriltag_detector_create();
    apriltag_detector_add_family_bits(detector_, family_,
                                      bits_corrected < 0 ? entry.bits_corrected : bits_corrected);
    detector_->quad_decimate = decimate;  // default 1, full resolution: small tags are found too
    detector_->quad_sigma = 0.0f;
    detector_->refine_edges = 1;
    detector_->decode_sharpening = 0.25;
    detector_->nthreads = 1;
  }
  ~TagDetector() {
    if (detections_) apriltag_detections_destroy(detections_);
    apriltag_detector_destroy(detector_);
    entry_.destroy(family_);
  }
  TagDetector(const TagDetector&) = delete;
  TagDetector& operator=(const TagDetector&) = delete;

  const apriltag_family_t& family() const { return *family_; }

  // The detections in `gray` (8-bit, one channel), valid while this object lives.
  std::vector<const apriltag_detection_t*> Detect(const cv::Mat& gray) {
    image_u8_t im{gray.cols, gray.rows, static_cast<int32_t>(gray.step), gray.data};
    detections_ = apriltag_detector_detect(detector_, &im);
    std::vector<const apriltag_detection_t*> out;
    for (int i = 0; i < zarray_size(detections_); ++i) {
      apriltag_detection_t* d = nullptr;
      zarray_get(detections_, i, &d);
      out.push_back(d);
    }
    return out;
  }

 private:
  const AprilTagFamilyEntry& entry_;
  apriltag_family_t* family_ = nullptr;
  apriltag_detector_t* detector_ = nullptr;
  zarray_t* detections_ = nullptr;
};

// Bilinear grey level at (x, y), pixel centres at integer coordinates.
double Sample(const cv::Mat& gray, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  auto at = [&](int xx, int yy) {
    xx = std::clamp(xx, 0, gray.cols - 1);
    yy = std::clamp(yy, 0, gray.rows - 1);
    return static_cast<double>(gray.at<uint8_t>(yy, xx));
  };
  return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) +
         fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
}

// Refines the quad's corners as the intersections of its 4 sides, each a line
// fitted (Huber) to sub-pixel edge points: one per pixel along the middle 80%
// of the side, at the centroid of the grey-level gradient (of the side's
// polarity) within +-reach px along the side's normal. Twice, the second time
// around the refined sides. Returns false, leaving the quad, for tiny tags.
bool RefineByEdges(const cv::Mat& gray, double reach, std::vector<cv::Point2f>* quad) {
  if (reach < 1.0) return false;
  std::vector<cv::Vec3d> lines(4);  // a x + b y + c = 0, (a, b) unit
  for (int iter = 0; iter < 2; ++iter) {
    for (int k = 0; k < 4; ++k) {
      const cv::Point2d p0 = (*quad)[k], p1 = (*quad)[(k + 1) % 4];
      const cv::Point2d along = p1 - p0;
      const double len = cv::norm(along);
      if (len < 8) return false;
      const cv::Point2d u = along / len, n(-u.y, u.x);
      std::vector<cv::Point2f> edge;
      const int samples = static_cast<int>(len);
      for (int i = 0; i <= samples; ++i) {
        const double s = 0.1 + 0.8 * i / samples;  // keep away from the corners
        const cv::Point2d q = p0 + s * along;
        double sum_w = 0, sum_wt = 0, sum_g = 0;
        std::vector<std::pair<double, double>> grads;
        for (double t = -reach; t <= reach + 1e-9; t += 0.25) {
          const double g = Sample(gray, q.x + (t + 0.25) * n.x, q.y + (t + 0.25) * n.y) -
                           Sample(gray, q.x + (t - 0.25) * n.x, q.y + (t - 0.25) * n.y);
          grads.emplace_back(t, g);
          sum_g += g;
        }
        const double sign = sum_g >= 0 ? 1 : -1;
        for (const auto& [t, g] : grads) {
          const double w = std::max(0.0, sign * g);
          sum_w += w;
          sum_wt += w * t;
        }
        if (sum_w <= 0) continue;
        const cv::Point2d e = q + (sum_wt / sum_w) * n;
        edge.emplace_back(static_cast<float>(e.x), static_cast<float>(e.y));
      }
      if (edge.size() < 4) return false;
      cv::Vec4f l;
      cv::fitLine(edge, l, cv::DIST_HUBER, 0, 0.01, 0.01);
      const double a = -l[1], b = l[0];
      lines[k] = cv::Vec3d(a, b, -(a * l[2] + b * l[3]));
    }
    for (int k = 0; k < 4; ++k) {
      // Corner k is where side k-1 (ends at k) meets side k (starts at k).
      const cv::Vec3d x = lines[(k + 3) % 4].cross(lines[k]);
      if (std::abs(x[2]) < 1e-12) return false;
      (*quad)[k] = cv::Point2f(static_cast<float>(x[0] / x[2]), static_cast<float>(x[1] / x[2]));
    }
  }
  return true;
}

class AprilTagDetector : public BoardFrontend<BoardType::kAprilTag> {
  Detection DetectBoard(const cv::Mat& image, const BoardSpec& board,
                        const DetectorOptions& options) const override {
    Detection det;
    const AprilTagFamilyEntry* entry = FindAprilTagFamily(board.family);
    if (!entry) {
      det.reason = "unsupported AprilTag family '" + board.family + "'";
      return det;
    }
    det.reason = CheckImageSize(image, "a tag");
    if (!det.reason.empty()) return det;
    const cv::Mat gray = GrayOf(image);
    if (gray.depth() != CV_8U || gray.channels() != 1) {
      det.reason = "expected an 8-bit image";
      return det;
    }

    TagDetector tags(*entry);
    const int n_tags = board.NumCodes();
    std::map<int, const apriltag_detection_t*> by_tag;  // t = id - first_id
    std::set<int> duplicates, foreign;
    for (const apriltag_detection_t* d : tags.Detect(gray)) {
      const int t = d->id - board.first_id;
      if (t < 0 || t >= n_tags) {
        foreign.insert(d->id);
        continue;
      }
      if (!by_tag.emplace(t, d).second) duplicates.insert(t);
    }
    // A tag seen twice (a reflection, a second board) cannot be placed.
    for (int t : duplicates) by_tag.erase(t);

    const double bits = tags.family().width_at_border;
    for (const auto& [t, d] : by_tag) {
      // The library puts pixel centres at +0.5 (pixel i covers [i, i + 1));
      // OpenCV and this project put them at integer coordinates.
      std::vector<cv::Point2f> quad;
      for (int k = 0; k < 4; ++k) {
        quad.emplace_back(static_cast<float>(d->p[k][0] - 0.5),
                          static_cast<float>(d->p[k][1] - 0.5));
      }
      double side = 1e300;  // the shortest imaged side, px
      for (int k = 0; k < 4; ++k) {
        side = std::min(side, static_cast<double>(cv::norm(quad[k] - quad[(k + 1) % 4])));
      }
      const double bit_px = side / bits;
      if (options.apriltag.tag_refinement == AprilTagOptions::TagRefinement::kEdges) {
        // Edge points within 0.4 bit of the side: the border's step and
        // nothing else (the next edge is one bit away on either side).
        // A corner moving by half a bit or more means the fit went astray
        // (the library's corners are within about half a pixel).
        std::vector<cv::Point2f> refined = quad;
        if (RefineByEdges(gray, 0.4 * bit_px, &refined)) {
          double moved = 0;
          for (int k = 0; k < 4; ++k) {
            moved = std::max(moved, static_cast<double>(cv::norm(refined[k] - quad[k])));
          }
          if (moved < 0.5 * bit_px) quad = refined;
        }
      } else if (options.apriltag.tag_refinement == AprilTagOptions::TagRefinement::kCornerSubPix) {
        const int half = static_cast<int>(0.5 * bit_px);
        const cv::TermCriteria stop(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4);
        if (half >= 2) {
          for (cv::Point2f& c : quad) {
            std::vector<cv::Point2f> one{c};
            cv::cornerSubPix(gray, one, cv::Size(half, half), cv::Size(-1, -1), stop);
            if (cv::norm(one[0] - c) < half) c = one[0];
          }
        }
      }
      for (int k = 0; k < 4; ++k) {
        const int id = 4 * t + k;
        det.ids.push_back(id);
        det.pixels.emplace_back(quad[k].x, quad[k].y);
        det.target_points.push_back(board.CornerPoint(id));
      }
    }

    const std::string range =
        std::to_string(board.first_id) + ".." + std::to_string(board.first_id + n_tags - 1);
    if (det.ids.empty()) {
      if (!duplicates.empty()) {
        det.reason = "every tag of the board was seen more than once (two boards in view?)";
      } else if (!foreign.empty()) {
        det.reason = "found " + board.family + " tags " + IdList(foreign) +
                     " but none of the board's ids " + range + " (check board.first_id)";
      } else {
        det.reason = "no " + board.family + " tags found";
      }
      return det;
    }
    det.found = true;
    return det;
  }

  // Tags of another family, when the image shows none of the board's: each
  // other family at half resolution, exact codes only (no bit corrected).
  std::string ExplainBoardMiss(const cv::Mat& image, const BoardSpec& board) const override {
    const AprilTagFamilyEntry* own = FindAprilTagFamily(board.family);
    if (!own || !CheckImageSize(image, "").empty() || image.depth() != CV_8U) {
      return "";
    }
    const cv::Mat gray = GrayOf(image);
    if (gray.channels() != 1) return "";
    {
      TagDetector tags(*own, 2.0f);
      if (!tags.Detect(gray).empty()) return "";  // Detect's reason tells of them
    }
    std::string best;
    size_t best_count = 1;  // two tags or more
    for (const AprilTagFamilyEntry& f : AprilTagLibraryFamilies()) {
      if (&f == own) continue;
      TagDetector tags(f, 2.0f, 0);
      std::set<int> ids;
      for (const apriltag_detection_t* d : tags.Detect(gray)) ids.insert(d->id);
      if (ids.size() <= best_count) continue;
      best_count = ids.size();
      best = std::string(f.name) + " tags " + IdList(ids);
    }
    if (best.empty()) return "";
    return "the image shows " + best + ", not " + board.family + " (board.family)";
  }
};

}  // namespace

RWHE_REGISTER_DETECTOR(AprilTagDetector, "apriltag");

}  // namespace rwhe
