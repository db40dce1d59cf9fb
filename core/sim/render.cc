#include "rwhe/sim/render.h"

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>
#include <vector>

#include "rwhe/apriltag_family.h"

namespace rwhe {

namespace {

// Standard normal deviates from mt19937_64 (whose sequence the standard fixes)
// by Box-Muller, so that noise does not depend on the library's distributions.
class GaussianSource {
 public:
  explicit GaussianSource(uint64_t seed) : rng_(seed) {}
  double Next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = (static_cast<double>(rng_() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
    const double u2 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;          // [0, 1)
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2 * kPi * u2);
    has_spare_ = true;
    return r * std::cos(2 * kPi * u2);
  }

 private:
  std::mt19937_64 rng_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace

// ---------------------------------------------------------------------------
// Board patterns

namespace {

struct Rect {
  double x0, y0, x1, y1;  // pattern units, [x0, x1) x [y0, y1)
  double grey;
};

int DictionaryIndex(const std::string& name) {
  const std::vector<CodeSet>& sets = ArucoDictionaries();
  for (size_t i = 0; i < sets.size(); ++i) {
    if (sets[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

// Cuts every rectangle edge, then paints the rectangles in order (later ones
// on top) by the cell centres. Cells no rectangle covers are background.
BoardPattern Paint(double unit, const std::vector<Rect>& rects, double background) {
  BoardPattern p;
  p.unit = unit;
  for (const Rect& r : rects) {
    p.xs.push_back(r.x0);
    p.xs.push_back(r.x1);
    p.ys.push_back(r.y0);
    p.ys.push_back(r.y1);
  }
  for (std::vector<double>* cuts : {&p.xs, &p.ys}) {
    std::sort(cuts->begin(), cuts->end());
    cuts->erase(std::unique(cuts->begin(), cuts->end()), cuts->end());
  }
  const size_t ny = p.ys.size() + 1;
  p.grey.assign((p.xs.size() + 1) * ny, background);
  auto first_cell = [](const std::vector<double>& cuts, double a) {
    return static_cast<size_t>(std::lower_bound(cuts.begin(), cuts.end(), a) - cuts.begin()) + 1;
  };
  auto last_cell = [](const std::vector<double>& cuts, double b) {
    return static_cast<size_t>(std::lower_bound(cuts.begin(), cuts.end(), b) - cuts.begin());
  };
  for (const Rect& r : rects) {
    const size_t i0 = first_cell(p.xs, r.x0), i1 = last_cell(p.xs, r.x1);
    const size_t j0 = first_cell(p.ys, r.y0), j1 = last_cell(p.ys, r.y1);
    for (size_t i = i0; i <= i1; ++i) {
      for (size_t j = j0; j <= j1; ++j) p.grey[i * ny + j] = r.grey;
    }
  }
  return p;
}

BoardPattern ChessboardPattern(const BoardSpec& b, const RenderOptions& o) {
  if (b.cols < 1 || b.rows < 1 || !(b.square_size > 0)) {
    throw std::invalid_argument("a chessboard needs inner corners >= 1 x 1 and square_size > 0");
  }
  const double m = std::max(0.0, o.margin_squares);
  // Square units: the board's squares (BoardSpec::Squares), the first one black.
  const BoardSpec::SquareGrid g = b.Squares();
  std::vector<Rect> rects{{g.x0 - m, g.y0 - m, g.x0 + g.cols + m, g.y0 + g.rows + m, o.white}};
  for (int i = g.x0; i < g.x0 + g.cols; ++i) {
    for (int j = g.y0; j < g.y0 + g.rows; ++j) {
      rects.push_back({double(i), double(j), double(i + 1), double(j + 1),
                       (i - g.x0 + j - g.y0) % 2 == 0 ? o.black : o.white});
    }
  }
  return Paint(b.square_size, rects, o.background);
}

// OpenCV's own board object gives the layout (which squares hold which
// marker); the bits come from the dictionary. Square units.
BoardPattern CharucoPattern(const BoardSpec& b, const RenderOptions& o) {
  const int dict_index = DictionaryIndex(b.dictionary);
  if (dict_index < 0) {
    throw std::invalid_argument("unknown ArUco dictionary '" + b.dictionary + "'");
  }
  if (b.cols < 2 || b.rows < 2 || !(b.square_size > 0) || !(b.marker_size > 0) ||
      b.marker_size >= b.square_size) {
    throw std::invalid_argument(
        "a ChArUco board needs squares >= 2 x 2 and 0 < marker_size < square_size");
  }
  const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(
      static_cast<cv::aruco::PREDEFINED_DICTIONARY_NAME>(dict_index));
  if (b.NumCodes() > dict->bytesList.rows) {
    throw std::invalid_argument(b.dictionary + " has too few markers for " +
                                std::to_string(b.cols) + " x " + std::to_string(b.rows) +
                                " squares");
  }
  const cv::Ptr<cv::aruco::CharucoBoard> board = cv::aruco::CharucoBoard::create(
      b.cols, b.rows, static_cast<float>(b.square_size), static_cast<float>(b.marker_size), dict);
  const double s = b.square_size, ms = b.marker_size / s, d = 0.5 * (1.0 - ms);
  const double m = std::max(0.0, o.margin_squares);
  // The board's squares (BoardSpec::Squares): from the origin, cols x rows.
  const BoardSpec::SquareGrid g = b.Squares();
  std::vector<Rect> rects{{g.x0 - m, g.y0 - m, g.x0 + g.cols + m, g.y0 + g.rows + m, o.white}};
  std::vector<char> has_marker(static_cast<size_t>(g.cols) * g.rows, 0);
  std::vector<Rect> markers;
  const int cells = dict->markerSize + 2;  // one-bit black border, as CharucoBoard::draw
  for (size_t k = 0; k < board->ids.size(); ++k) {
    const std::vector<cv::Point3f>& c = board->objPoints[k];
    const int sx = static_cast<int>(std::floor(c[0].x / s)) - g.x0;  // from the first square
    const int sy = static_cast<int>(std::floor(c[0].y / s)) - g.y0;
    // Corner 0 is the marker image's top-left, 1 its top-right, 3 its bottom-left.
    const Vec2 c0((g.x0 + sx) * s + d * s, (g.y0 + sy) * s + d * s);
    auto near = [s](double a, double b) { return std::abs(a - b) < 1e-5 * s; };
    const bool as_expected = sx >= 0 && sy >= 0 && sx < g.cols && sy < g.rows &&
                             near(c[0].x, c0.x()) && near(c[0].y, c0.y()) &&
                             near(c[1].x, c0.x() + b.marker_size) && near(c[1].y, c0.y()) &&
                             near(c[3].x, c0.x()) && near(c[3].y, c0.y() + b.marker_size);
    if (!as_expected) {
      throw std::logic_error("OpenCV's ChArUco marker layout differs from the renderer's (marker " +
                             std::to_string(board->ids[k]) + ")");
    }
    has_marker[static_cast<size_t>(sy) * g.cols + sx] = 1;
    const double x0 = g.x0 + sx + d, y0 = g.y0 + sy + d;
    markers.push_back({x0, y0, x0 + ms, y0 + ms, o.black});
    const cv::Mat bits = cv::aruco::Dictionary::getBitsFromByteList(
        dict->bytesList.rowRange(board->ids[k], board->ids[k] + 1), dict->markerSize);
    for (int r = 0; r < dict->markerSize; ++r) {
      for (int col = 0; col < dict->markerSize; ++col) {
        if (!bits.at<uint8_t>(r, col)) continue;
        // Cell edges as x0 + ms * (i / cells), the same expression for every
        // edge a neighbouring cell shares.
        markers.push_back({x0 + ms * (col + 1) / cells, y0 + ms * (r + 1) / cells,
                           x0 + ms * (col + 2) / cells, y0 + ms * (r + 2) / cells, o.white});
      }
    }
  }
  for (int y = 0; y < g.rows; ++y) {
    for (int x = 0; x < g.cols; ++x) {
      if (!has_marker[static_cast<size_t>(y) * g.cols + x]) {
        const double x0 = g.x0 + x, y0 = g.y0 + y;
        rects.push_back({x0, y0, x0 + 1, y0 + 1, o.black});
      }
    }
  }
  rects.insert(rects.end(), markers.begin(), markers.end());
  return Paint(s, rects, o.background);
}

// Bit units; the tag images of apriltag_to_image.
BoardPattern AprilTagPattern(const BoardSpec& b, const RenderOptions& o) {
  AprilTagFamilyHandle family(b.family);
  apriltag_family_t* tf = family.get();
  if (b.cols < 1 || b.rows < 1 || !(b.tag_size > 0) || b.tag_spacing < 0 || b.first_id < 0) {
    throw std::invalid_argument(
        "an AprilTag board needs tags >= 1 x 1, tag_size > 0, tag_spacing >= 0, first_id >= 0");
  }
  if (static_cast<long long>(b.first_id) + b.NumCodes() > static_cast<long long>(tf->ncodes)) {
    throw std::invalid_argument("the board's tags run past the " + std::to_string(tf->ncodes) +
                                " tags of " + b.family);
  }
  const int border = tf->width_at_border, total = tf->total_width;
  const double bit = b.tag_size / border;
  const double pitch = b.TagPitch() / bit;  // bits
  const int outer = (total - border) / 2;   // tag image bits beyond the square
  if (b.NumCodes() > 1 && pitch < total - 1e-9) {
    throw std::invalid_argument(
        "tag_spacing " + std::to_string(b.tag_spacing) + " m is less than the " +
        std::to_string(total - border) + " bits (" + std::to_string((total - border) * bit) +
        " m) of " + b.family + " outside the detected square: neighbouring tags would overlap");
  }
  const double m = std::max(0.0, o.margin_squares) * pitch;
  // Tag t's detected square from BoardSpec::TagOrigin(t), its image `outer`
  // bits beyond; the paper from the first tag's image to the last one's.
  const Vec2 first = b.TagOrigin(0) / bit, last = b.TagOrigin(b.NumCodes() - 1) / bit;
  std::vector<Rect> rects{{first.x() - outer - m, first.y() - outer - m,
                           last.x() + border + outer + m, last.y() + border + outer + m, o.white}};
  for (int t = 0; t < b.NumCodes(); ++t) {
    image_u8_t* tag = apriltag_to_image(tf, b.first_id + t);
    const Vec2 square = b.TagOrigin(t) / bit;
    const double x0 = square.x() - outer, y0 = square.y() - outer;
    for (int r = 0; r < tag->height; ++r) {
      for (int c = 0; c < tag->width; ++c) {
        if (tag->buf[r * tag->stride + c] >= 128) continue;  // white: the paper
        rects.push_back({x0 + c, y0 + r, x0 + c + 1, y0 + r + 1, o.black});
      }
    }
    image_u8_destroy(tag);
  }
  return Paint(bit, rects, o.background);
}

}  // namespace

size_t BoardPattern::CellX(double u) const {
  return static_cast<size_t>(std::upper_bound(xs.begin(), xs.end(), u) - xs.begin());
}
size_t BoardPattern::CellY(double v) const {
  return static_cast<size_t>(std::upper_bound(ys.begin(), ys.end(), v) - ys.begin());
}
double BoardPattern::GreyAt(double x, double y) const {
  return Grey(CellX(x / unit), CellY(y / unit));
}

BoardPattern BoardPattern::Make(const BoardSpec& board, const RenderOptions& options) {
  switch (board.type) {
    case BoardType::kChessboard:
      return ChessboardPattern(board, options);
    case BoardType::kCharuco:
      return CharucoPattern(board, options);
    case BoardType::kAprilTag:
      return AprilTagPattern(board, options);
  }
  throw std::invalid_argument("cannot render board type " +
                              std::to_string(static_cast<int>(board.type)));
}

std::array<double, 4> PatternExtent(const BoardSpec& b) {
  switch (b.type) {
    case BoardType::kChessboard:
    case BoardType::kCharuco:
      break;
    case BoardType::kAprilTag: {
      if (b.cols < 1 || b.rows < 1) {
        throw std::invalid_argument("PatternExtent: an AprilTag board needs tags >= 1 x 1");
      }
      AprilTagFamilyHandle family(b.family);
      const double bit = b.tag_size / family.get()->width_at_border;
      const double outer = 0.5 * (family.get()->total_width - family.get()->width_at_border) * bit;
      // The first tag's detected square to the last one's, and the images' outer bits.
      const Vec2 first = b.TagOrigin(0), last = b.TagOrigin(b.NumCodes() - 1);
      return {first.x() - outer, first.y() - outer, last.x() + b.tag_size + outer,
              last.y() + b.tag_size + outer};
    }
  }
  const BoardSpec::SquareGrid g = b.Squares();
  const double s = b.square_size;
  return {g.x0 * s, g.y0 * s, (g.x0 + g.cols) * s, (g.y0 + g.rows) * s};
}

double MinTagSpacing(const std::string& family, double tag_size) {
  AprilTagFamilyHandle f(family);
  return (f.get()->total_width - f.get()->width_at_border) * tag_size / f.get()->width_at_border;
}

bool InsideConvexPolygon(const std::vector<Vec2>& polygon, const Vec2& p) {
  if (polygon.size() < 3) return false;
  bool positive = false, negative = false;
  for (size_t k = 0; k < polygon.size(); ++k) {
    const Vec2& a = polygon[k];
    const Vec2& b = polygon[(k + 1) % polygon.size()];
    const double cross = (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
    if (cross > 0) positive = true;
    if (cross < 0) negative = true;
    if (positive && negative) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------
// Rendering

namespace {

// The target plane in pattern units (u, v) = (x, y) / unit is cut into
// rectangles of one grey (the pattern's cells); the occluder, convex, is one
// more region on top. A region is a key: the cell (i << 32 | j), or
// kOccluder, or kNoHit for rays that miss the plane.
constexpr int64_t kNoHit = std::numeric_limits<int64_t>::min();
constexpr int64_t kOccluder = -1;

// A ray inside a pixel whose four corner rays hit cells (none off the plane
// or on the occluder) has its (u, v) in the hull of the corners' (the
// pixel's footprint is convex), so its cell is searched for among the
// corners' cells and one beyond on each side (a CellRange). An answer on
// the edge of that range is not certain (rounding) and is searched for
// again among all the cuts: the result is that of the full search.
struct CellRange {
  size_t x_lo, x_hi, y_lo, y_hi;  // searched: cuts [lo, hi)
};

// Inlined: it runs for every sample ray of an edge pixel (out of line, the
// renderer takes ~7% more CPU time).
[[gnu::always_inline]] inline size_t BoundedCell(const std::vector<double>& cuts, size_t lo,
                                                 size_t hi, double w) {
  const size_t i =
      static_cast<size_t>(std::upper_bound(cuts.begin() + lo, cuts.begin() + hi, w) - cuts.begin());
  if ((i == lo && lo > 0) || (i == hi && hi < cuts.size())) {
    return static_cast<size_t>(std::upper_bound(cuts.begin(), cuts.end(), w) - cuts.begin());
  }
  return i;
}

// One view's rays (normalised image coordinates) against the target plane:
// the region each hits and its grey.
class PlaneCaster {
 public:
  PlaneCaster(const BoardPattern& pattern, const Rigid& cam_from_target,
              const RenderOptions& options)
      : pattern_(pattern), options_(options), unit_(pattern.unit) {
    const Rigid target_from_cam = cam_from_target.inverse();
    rot_ = target_from_cam.rotation();
    origin_ = target_from_cam.translation();
    for (const Vec2& p : options.occluder) occluder_.push_back(p / unit_);
    if (occluder_.size() < 3) occluder_.clear();
  }

  // The region a ray hits; its cell searched for among all the cuts, or in
  // `cells` when given.
  int64_t Region(const Vec2& ray, const CellRange* cells = nullptr) const {
    const Vec3 dir = rot_ * Vec3(ray.x(), ray.y(), 1.0);
    const double lambda = -origin_.z() / dir.z();
    if (!(lambda > 0) || !std::isfinite(lambda)) return kNoHit;
    const double u = (origin_.x() + lambda * dir.x()) / unit_;
    const double v = (origin_.y() + lambda * dir.y()) / unit_;
    if (!std::isfinite(u) || !std::isfinite(v)) return kNoHit;
    if (!occluder_.empty() && InsideConvexPolygon(occluder_, Vec2(u, v))) return kOccluder;
    const size_t i =
        cells ? BoundedCell(pattern_.xs, cells->x_lo, cells->x_hi, u) : pattern_.CellX(u);
    const size_t j =
        cells ? BoundedCell(pattern_.ys, cells->y_lo, cells->y_hi, v) : pattern_.CellY(v);
    return (static_cast<int64_t>(i) << 32) | static_cast<int64_t>(j);
  }

  double Colour(int64_t key) const {
    if (key == kNoHit) return options_.background;
    if (key == kOccluder) return options_.occluder_grey;
    return pattern_.Grey(static_cast<size_t>(key >> 32), static_cast<size_t>(key & 0xffffffff));
  }

  const std::vector<Vec2>& occluder() const { return occluder_; }  // pattern units

 private:
  const BoardPattern& pattern_;
  const RenderOptions& options_;
  double unit_;
  Mat3 rot_;
  Vec3 origin_;
  std::vector<Vec2> occluder_;
};

// Exact rays through the pixel corners (x +- 0.5, y +- 0.5), on a grid of
// (width + 1) x (height + 1), and the regions they hit.
struct CornerRays {
  int gw = 0;  // grid width
  std::vector<Vec2> rays;
  std::vector<int64_t> region;
  std::vector<char> ok;  // inside the invertible lens model
};

CornerRays CastPixelCorners(const Camera& camera, const PlaneCaster& caster) {
  CornerRays c;
  c.gw = camera.width + 1;
  const int gw = c.gw, gh = camera.height + 1;
  c.rays.resize(static_cast<size_t>(gw) * gh);
  c.region.assign(c.rays.size(), kNoHit);
  c.ok.assign(c.rays.size(), 0);
  cv::parallel_for_(cv::Range(0, gh), [&](const cv::Range& range) {
    for (int y = range.start; y < range.end; ++y) {
      for (int x = 0; x < gw; ++x) {
        Vec3 ray;
        const size_t k = static_cast<size_t>(y) * gw + x;
        c.ok[k] = camera.PixelRay(Vec2(x - 0.5, y - 0.5), &ray);
        if (c.ok[k]) {
          c.rays[k] = ray.head<2>();
          c.region[k] = caster.Region(c.rays[k]);
        }
      }
    }
  });
  return c;
}

// Pixels that may hold a vertex of the occluder (pattern units): there a
// pixel can reach into the occluder with none of its corners inside, so
// they are sampled.
std::vector<char> OccluderVertexPixels(const Camera& camera, const Rigid& cam_from_target,
                                       const std::vector<Vec2>& occluder, double unit) {
  std::vector<char> force(static_cast<size_t>(camera.width) * camera.height, 0);
  for (const Vec2& q : occluder) {
    Vec2 px;
    if (!camera.Project(cam_from_target * Vec3(q.x() * unit, q.y() * unit, 0.0), &px)) continue;
    const int cx = static_cast<int>(std::lround(px.x()));
    const int cy = static_cast<int>(std::lround(px.y()));
    for (int y = cy - 1; y <= cy + 1; ++y) {
      for (int x = cx - 1; x <= cx + 1; ++x) {
        if (x >= 0 && y >= 0 && x < camera.width && y < camera.height) {
          force[static_cast<size_t>(y) * camera.width + x] = 1;
        }
      }
    }
  }
  return force;
}

// Sample positions inside a pixel (0..1 from its top-left corner), n x n of
// them: the R2 low-discrepancy sequence (Roberts 2018). Unlike a regular
// n x n grid, its projections onto any edge normal are nearly uniform, so an
// edge's coverage (and its apparent position) is not quantised to 1/n pixel.
std::vector<Vec2> R2Offsets(int n) {
  std::vector<Vec2> offsets(static_cast<size_t>(n) * n);
  const double g = 1.32471795724474602596;  // plastic number, g^3 = g + 1
  for (size_t k = 0; k < offsets.size(); ++k) {
    offsets[k] = Vec2(std::fmod(0.5 + (k + 1) / g, 1.0), std::fmod(0.5 + (k + 1) / (g * g), 1.0));
  }
  return offsets;
}

// The cuts searched for rays inside a pixel whose corners hit `corners`:
// cells i .. i' hold u in [xs[i - 1], xs[i']), so cuts i - 2 .. i' + 1.
// False (search them all) when a corner misses the cells (kNoHit, kOccluder).
bool CornerCellRange(const int64_t (&corners)[4], const BoardPattern& pattern, CellRange* range) {
  *range = CellRange{~size_t{0}, 0, ~size_t{0}, 0};
  for (const int64_t c : corners) {
    if (c < 0) return false;
    const size_t i = static_cast<size_t>(c >> 32), j = static_cast<size_t>(c & 0xffffffff);
    range->x_lo = std::min(range->x_lo, i);
    range->x_hi = std::max(range->x_hi, i);
    range->y_lo = std::min(range->y_lo, j);
    range->y_hi = std::max(range->y_hi, j);
  }
  range->x_lo = range->x_lo >= 2 ? range->x_lo - 2 : 0;
  range->y_lo = range->y_lo >= 2 ? range->y_lo - 2 : 0;
  range->x_hi = std::min(range->x_hi + 1, pattern.xs.size());
  range->y_hi = std::min(range->y_hi + 1, pattern.ys.size());
  return true;
}

// The grey of every pixel (CV_64F, before blur and noise). A pixel whose
// four corners hit the same region lies inside it: the footprint of a pixel
// is convex (rays in front of the plane map projectively) and so are the
// cells and the occluder. Only the others are sampled, at `offsets`, with
// rays bilinear between its corner rays (the lens model is smooth: the
// error is far below 1e-3 px).
cv::Mat ShadePixels(const Camera& camera, const BoardPattern& pattern, const PlaneCaster& caster,
                    const CornerRays& corner, const std::vector<char>& force,
                    const std::vector<Vec2>& offsets, double background) {
  const int gw = corner.gw;
  cv::Mat image(camera.height, camera.width, CV_64F);
  cv::parallel_for_(cv::Range(0, camera.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      double* row = image.ptr<double>(y);
      for (int x = 0; x < camera.width; ++x) {
        const size_t k00 = static_cast<size_t>(y) * gw + x, k10 = k00 + 1;
        const size_t k01 = k00 + gw, k11 = k01 + 1;
        if (!(corner.ok[k00] && corner.ok[k10] && corner.ok[k01] && corner.ok[k11])) {
          row[x] = background;  // outside the invertible lens model
          continue;
        }
        const int64_t r = corner.region[k00];
        if (r != kNoHit && r == corner.region[k10] && r == corner.region[k01] &&
            r == corner.region[k11] && !force[static_cast<size_t>(y) * camera.width + x]) {
          row[x] = caster.Colour(r);
          continue;
        }
        const Vec2 &r00 = corner.rays[k00], &r10 = corner.rays[k10];
        const Vec2 &r01 = corner.rays[k01], &r11 = corner.rays[k11];
        const int64_t corners[4] = {r, corner.region[k10], corner.region[k01], corner.region[k11]};
        CellRange range;
        const bool cells = CornerCellRange(corners, pattern, &range);
        double sum = 0.0;
        for (const Vec2& ab : offsets) {
          const Vec2 left = (1 - ab.y()) * r00 + ab.y() * r01;
          const Vec2 right = (1 - ab.y()) * r10 + ab.y() * r11;
          const Vec2 ray = (1 - ab.x()) * left + ab.x() * right;
          sum += caster.Colour(caster.Region(ray, cells ? &range : nullptr));
        }
        row[x] = sum / offsets.size();
      }
    }
  });
  return image;
}

// The lens's blur, then the sensor's noise (seeded), on a CV_64F image.
void BlurAndAddNoise(const RenderOptions& options, cv::Mat* image) {
  if (options.blur_sigma > 0) {
    cv::GaussianBlur(*image, *image, cv::Size(0, 0), options.blur_sigma, options.blur_sigma,
                     cv::BORDER_REFLECT);
  }
  if (options.noise_sigma > 0) {
    GaussianSource gauss(options.noise_seed);
    for (int y = 0; y < image->rows; ++y) {
      double* row = image->ptr<double>(y);
      for (int x = 0; x < image->cols; ++x) row[x] += options.noise_sigma * gauss.Next();
    }
  }
}

// 8-bit grey, rounded and clamped to 0..255.
cv::Mat ToGrey8(const cv::Mat& image) {
  cv::Mat out(image.size(), CV_8UC1);
  for (int y = 0; y < image.rows; ++y) {
    const double* in = image.ptr<double>(y);
    uint8_t* o = out.ptr<uint8_t>(y);
    for (int x = 0; x < image.cols; ++x) {
      o[x] = static_cast<uint8_t>(std::lround(std::clamp(in[x], 0.0, 255.0)));
    }
  }
  return out;
}

}  // namespace

cv::Mat RenderPattern(const Camera& camera, const BoardPattern& pattern,
                      const Rigid& cam_from_target, const RenderOptions& options) {
  const int n = std::max(1, options.supersample);
  const PlaneCaster caster(pattern, cam_from_target, options);
  const CornerRays corners = CastPixelCorners(camera, caster);
  const std::vector<char> force =
      OccluderVertexPixels(camera, cam_from_target, caster.occluder(), pattern.unit);
  cv::Mat image =
      ShadePixels(camera, pattern, caster, corners, force, R2Offsets(n), options.background);
  BlurAndAddNoise(options, &image);
  return ToGrey8(image);
}

cv::Mat RenderBoard(const Camera& camera, const BoardSpec& board, const Rigid& cam_from_target,
                    const RenderOptions& options) {
  return RenderPattern(camera, BoardPattern::Make(board, options), cam_from_target, options);
}

cv::Mat RenderChessboard(const Camera& camera, const BoardSpec& board, const Rigid& cam_from_target,
                         const RenderOptions& options) {
  if (board.type != BoardType::kChessboard) {
    throw std::invalid_argument(std::string("RenderChessboard: board type '") +
                                BoardTypeName(board.type) + "'");
  }
  return RenderBoard(camera, board, cam_from_target, options);
}

bool BoardFullyVisible(const Camera& camera, const BoardSpec& board, const Rigid& cam_from_target,
                       double margin_px) {
  auto inside = [&](const Vec3& p_target, double margin) {
    Vec2 px;
    if (!camera.Project(cam_from_target * p_target, &px)) return false;
    return px.x() >= margin - 0.5 && px.y() >= margin - 0.5 &&
           px.x() <= camera.width - 0.5 - margin && px.y() <= camera.height - 0.5 - margin;
  };
  for (int id = 0; id < board.NumCorners(); ++id) {
    if (!inside(board.CornerPoint(id), margin_px)) return false;
  }
  // Outline of the pattern, sampled densely (distortion bends it).
  const auto [x0, y0, x1, y1] = PatternExtent(board);
  int samples = 16 * (board.cols + board.rows + 2);
  if (board.type != BoardType::kChessboard) samples = std::max(samples, 256);
  for (int k = 0; k <= samples; ++k) {
    const double t = k / double(samples);
    const double x = x0 + t * (x1 - x0), y = y0 + t * (y1 - y0);
    if (!inside(Vec3(x, y0, 0), 2) || !inside(Vec3(x, y1, 0), 2) || !inside(Vec3(x0, y, 0), 2) ||
        !inside(Vec3(x1, y, 0), 2)) {
      return false;
    }
  }
  return true;
}

}  // namespace rwhe
