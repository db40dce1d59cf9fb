// The ChArUco and AprilTag frontends: corner ids and target points against
// boards rendered with a known projection (the libraries' own patterns,
// warped and box-filtered), the AprilTag corner order, partial and empty
// views, kuka_3 end to end, the manifest's board fields, detector selection
// and the detect tool.
#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "rwhe/apriltag_family.h"
#include "rwhe/dataset.h"
#include "rwhe/detector.h"
#include "rwhe/pipeline.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;

namespace {

// ---------------------------------------------------------------------------
// Rendering: a flat board image F (pixel centres at integer coordinates) and a
// homography G from the board plane (target x, y in metres) to the image.

struct FlatBoard {
  cv::Mat image;
  cv::Matx33d flat_from_target;  // target (x, y, 1) -> flat pixel (centre convention)
};

// Target-frame plane -> image homography of a pinhole camera at cam_from_target.
cv::Matx33d PlaneHomography(const Mat3& K, const Rigid& cam_from_target) {
  const Mat3 R = cam_from_target.linear();
  const Vec3 t = cam_from_target.translation();
  Mat3 H;
  H.col(0) = R.col(0);
  H.col(1) = R.col(1);
  H.col(2) = t;
  H = K * H;
  cv::Matx33d out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = H(r, c);
  return out;
}

Vec2 Apply(const cv::Matx33d& H, const Vec3& p) {
  const cv::Vec3d q = H * cv::Vec3d(p.x(), p.y(), 1.0);
  return Vec2(q[0] / q[2], q[1] / q[2]);
}

struct RenderSpec {
  int width = 1280;
  int height = 960;
  int supersample = 4;       // box filter over n x n samples per pixel
  double blur_sigma = 0.0;   // px, optics
  double noise_sigma = 0.0;  // grey levels
  uint64_t seed = 7;
};

// The flat board seen through image_from_target: warped at `supersample`
// times the resolution, box-filtered down, blurred, noised. A board point P
// then appears at Apply(image_from_target, P).
cv::Mat RenderView(const FlatBoard& flat, const cv::Matx33d& image_from_target,
                   const RenderSpec& spec) {
  const double s = spec.supersample;
  // Final pixel x is the mean of samples s x + 0 .. s - 1: centre s x + (s - 1) / 2.
  const cv::Matx33d big_from_image(s, 0, (s - 1) / 2, 0, s, (s - 1) / 2, 0, 0, 1);
  const cv::Matx33d big_from_flat =
      big_from_image * image_from_target * flat.flat_from_target.inv();
  cv::Mat big;
  cv::warpPerspective(flat.image, big, big_from_flat,
                      cv::Size(spec.width * spec.supersample, spec.height * spec.supersample),
                      cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(110));
  cv::Mat out;
  cv::resize(big, out, cv::Size(spec.width, spec.height), 0, 0, cv::INTER_AREA);
  cv::Mat f;
  out.convertTo(f, CV_32F);
  // Paper is not pure white nor ink pure black.
  f = 30.0 + f * (200.0 / 255.0);
  if (spec.blur_sigma > 0) cv::GaussianBlur(f, f, cv::Size(0, 0), spec.blur_sigma);
  if (spec.noise_sigma > 0) {
    cv::Mat noise(f.size(), CV_32F);
    cv::RNG rng(spec.seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, spec.noise_sigma);
    f += noise;
  }
  f.convertTo(out, CV_8U);
  return out;
}

// ---------------------------------------------------------------------------
// AprilTag boards from the library's own tag images.

using Family = rwhe::AprilTagFamilyEntry;
const std::vector<Family>& Families() { return rwhe::AprilTagLibraryFamilies(); }
const Family& FamilyNamed(const std::string& name) {
  if (const Family* f = rwhe::FindAprilTagFamily(name)) return *f;
  throw std::logic_error("no family " + name);
}

struct FamilyInfo {
  int width_at_border = 0;
  int total_width = 0;
  int ncodes = 0;
};
FamilyInfo Info(const std::string& name) {
  const Family& fam = FamilyNamed(name);
  apriltag_family_t* tf = fam.create();
  const FamilyInfo info{tf->width_at_border, tf->total_width, static_cast<int>(tf->ncodes)};
  fam.destroy(tf);
  return info;
}

// `bits_px` flat pixels per tag bit; tag_spacing must be whole bits.
FlatBoard AprilTagFlat(const BoardSpec& b, int bits_px) {
  const Family& fam = FamilyNamed(b.family);
  apriltag_family_t* tf = fam.create();
  const int border = tf->width_at_border, total = tf->total_width;
  const double px_per_m = bits_px * border / b.tag_size;
  const int margin = (total - border) / 2 * bits_px + 2 * bits_px;
  const int pitch_px = static_cast<int>(std::lround((b.tag_size + b.tag_spacing) * px_per_m));
  const int side_px = border * bits_px;
  FlatBoard flat;
  flat.image = cv::Mat(2 * margin + (b.rows - 1) * pitch_px + side_px,
                       2 * margin + (b.cols - 1) * pitch_px + side_px, CV_8UC1, cv::Scalar(255));
  for (int t = 0; t < b.cols * b.rows; ++t) {
    image_u8_t* tag = apriltag_to_image(tf, b.first_id + t);
    const cv::Mat bits(tag->height, tag->width, CV_8UC1, tag->buf, tag->stride);
    cv::Mat big;
    cv::resize(bits, big, cv::Size(), bits_px, bits_px, cv::INTER_NEAREST);
    const int offset = (total - border) / 2 * bits_px;
    const int x = margin + (t % b.cols) * pitch_px - offset;
    const int y = margin + (t / b.cols) * pitch_px - offset;
    big.copyTo(flat.image(cv::Rect(x, y, big.cols, big.rows)));
    image_u8_destroy(tag);
  }
  fam.destroy(tf);
  // Target x (m) -> flat edge coordinate margin + x * px_per_m -> centre coordinate - 0.5.
  flat.flat_from_target =
      cv::Matx33d(px_per_m, 0, margin - 0.5, 0, px_per_m, margin - 0.5, 0, 0, 1);
  return flat;
}

BoardSpec TagBoard(const std::string& family, int cols, int rows, int first_id = 0) {
  const FamilyInfo info = Info(family);
  BoardSpec b;
  b.type = BoardType::kAprilTag;
  b.family = family;
  b.cols = cols;
  b.rows = rows;
  const double bit = 0.01;  // m
  b.tag_size = info.width_at_border * bit;
  b.tag_spacing = (info.total_width - info.width_at_border + 1) * bit;
  b.first_id = first_id;
  return b;
}

// ---------------------------------------------------------------------------
// ChArUco boards drawn by OpenCV.

BoardSpec CharucoSpec(int cols = 7, int rows = 5) {
  BoardSpec b;
  b.type = BoardType::kCharuco;
  b.cols = cols;
  b.rows = rows;
  b.square_size = 0.04;
  b.marker_size = 0.03;
  b.dictionary = "DICT_5X5_100";
  return b;
}

FlatBoard CharucoFlat(const BoardSpec& b, int square_px) {
  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_5X5_100);
  const auto board = cv::aruco::CharucoBoard::create(
      b.cols, b.rows, static_cast<float>(b.square_size), static_cast<float>(b.marker_size), dict);
  const int margin = square_px;
  FlatBoard flat;
  board->draw(cv::Size(b.cols * square_px + 2 * margin, b.rows * square_px + 2 * margin),
              flat.image, margin, 1);
  const double px_per_m = square_px / b.square_size;
  flat.flat_from_target =
      cv::Matx33d(px_per_m, 0, margin - 0.5, 0, px_per_m, margin - 0.5, 0, 0, 1);
  return flat;
}

// A camera 0.5-0.8 m in front of the board centre, tilted about a skew axis.
struct Scene {
  Mat3 K;
  Rigid cam_from_target;
  cv::Matx33d H;  // image_from_target
};
Scene ViewOf(const Vec3& board_centre, double distance, double tilt_deg,
             const Vec2& shift = Vec2(0, 0)) {
  Scene s;
  s.K << 1100, 0, 640, 0, 1100, 480, 0, 0, 1;
  const Mat3 R = RotationFromAxisAngle(Vec3(0.8, 0.5, 0.1).normalized() * Rad(tilt_deg));
  // Centre of the board on the optical axis (plus a shift in metres).
  const Vec3 t = Vec3(shift.x(), shift.y(), distance) - R * board_centre;
  s.cam_from_target = MakeRigid(R, t);
  s.H = PlaneHomography(s.K, s.cam_from_target);
  return s;
}

struct CornerErrors {
  double mean = 0, max = 0;
  Vec2 bias = Vec2::Zero();  // mean of detected - true
  int n = 0;
};
CornerErrors Errors(const Detection& d, const cv::Matx33d& H) {
  CornerErrors e;
  for (size_t i = 0; i < d.ids.size(); ++i) {
    const Vec2 v = d.pixels[i] - Apply(H, d.target_points[i]);
    const double err = v.norm();
    e.bias += v;
    e.mean += err;
    e.max = std::max(e.max, err);
    ++e.n;
  }
  if (e.n) e.mean /= e.n, e.bias /= e.n;
  return e;
}

Detection Run(const std::string& detector, const cv::Mat& image, const BoardSpec& board,
              const DetectorOptions& options = DetectorOptions()) {
  return DetectorRegistry().Create(detector)->Detect(image, board, options);
}

void WriteText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

}  // namespace

// ===========================================================================
// AprilTag

TEST_CASE("AprilTag library corner order: p0 bottom-left, then counter-clockwise (y down)",
          "[detector][apriltag]") {
  // The library's own tag image, upright as printed, 20 px per bit: where do
  // p[0..3] land? Expected in bits from the tag image's top-left edge, for a
  // square of width_at_border bits starting at o = (total - border) / 2.
  for (const Family& fam : Families()) {
    INFO(fam.name);
    apriltag_family_t* tf = fam.create();
    image_u8_t* tag = apriltag_to_image(tf, 3);
    const int P = 20, M = 40;
    cv::Mat flat(tag->height * P + 2 * M, tag->width * P + 2 * M, CV_8UC1, cv::Scalar(255));
    const cv::Mat bits(tag->height, tag->width, CV_8UC1, tag->buf, tag->stride);
    cv::Mat big;
    cv::resize(bits, big, cv::Size(), P, P, cv::INTER_NEAREST);
    big.copyTo(flat(cv::Rect(M, M, big.cols, big.rows)));
    apriltag_detector_t* td = apriltag_detector_create();
    apriltag_detector_add_family(td, tf);
    td->nthreads = 1;
    image_u8_t im{flat.cols, flat.rows, static_cast<int32_t>(flat.step), flat.data};
    zarray_t* dets = apriltag_detector_detect(td, &im);
    REQUIRE(zarray_size(dets) == 1);
    apriltag_detection_t* d = nullptr;
    zarray_get(dets, 0, &d);
    CHECK(d->id == 3);
    const double o = (tf->total_width - tf->width_at_border) / 2.0;
    const double e = o + tf->width_at_border;
    const double want[4][2] = {{o, e}, {e, e}, {e, o}, {o, o}};  // BL, BR, TR, TL
    for (int k = 0; k < 4; ++k) {
      INFO("p[" << k << "]");
      // Pixel centre convention: a bit edge at flat edge coordinate M + b P.
      CHECK((d->p[k][0] + 0.5 - M) / P == Approx(want[k][0]).margin(0.1));
      CHECK((d->p[k][1] + 0.5 - M) / P == Approx(want[k][1]).margin(0.1));
    }
    apriltag_detections_destroy(dets);
    apriltag_detector_destroy(td);
    image_u8_destroy(tag);
    fam.destroy(tf);
  }
}

TEST_CASE("AprilTag families: the loader's list matches the library and each detects",
          "[detector][apriltag]") {
  REQUIRE(AprilTagFamilies().size() == Families().size());
  for (const CodeSet& set : AprilTagFamilies()) {
    INFO(set.name);
    CHECK(Info(set.name).ncodes == set.codes);
    BoardSpec b = TagBoard(set.name, 1, 1, 4);  // a single tag is a board
    const FlatBoard flat = AprilTagFlat(b, 40);
    const Scene scene = ViewOf(Vec3(0.5 * b.tag_size, 0.5 * b.tag_size, 0), 0.4, 20);
    const cv::Mat image = RenderView(flat, scene.H, RenderSpec());
    const Detection d = Run("apriltag", image, b);
    INFO(d.reason);
    REQUIRE(d.found);
    REQUIRE(d.ids == std::vector<int>({0, 1, 2, 3}));
    CHECK(Errors(d, scene.H).max < 0.3);
  }
}

TEST_CASE("AprilTag grid: ids, target points and sub-pixel accuracy under a known projection",
          "[detector][apriltag]") {
  const BoardSpec b = TagBoard("tag36h11", 4, 3, 10);  // tags 10..21, 80 mm, 30 mm gaps
  const FlatBoard flat = AprilTagFlat(b, 64);
  const Vec3 centre(0.5 * (3 * (b.tag_size + b.tag_spacing) + b.tag_size),
                    0.5 * (2 * (b.tag_size + b.tag_spacing) + b.tag_size), 0);
  const Scene scene = ViewOf(centre, 0.75, 30);
  RenderSpec spec;
  spec.blur_sigma = 0.7;
  spec.noise_sigma = 2.0;
  const cv::Mat image = RenderView(flat, scene.H, spec);

  const Detection d = Run("apriltag", image, b);
  INFO(d.reason);
  REQUIRE(d.found);
  REQUIRE(d.ids.size() == 48u);
  for (size_t i = 0; i < d.ids.size(); ++i) {
    CHECK(d.ids[i] == static_cast<int>(i));
    CHECK((d.target_points[i] - b.CornerPoint(d.ids[i])).norm() == 0);
  }
  // Measured on this render (~14.7 px per bit, blur 0.7 px, noise 2): the
  // default edge lines mean 0.016 / max 0.036 px; the library's corners moved
  // to pixel centres 0.050 / 0.18 (as returned, ~0.7 px: a half-pixel
  // convention); cv::cornerSubPix instead of the edge lines 0.17 / 0.27.
  const CornerErrors edges = Errors(d, scene.H);
  DetectorOptions none, subpix;
  none.apriltag.tag_refinement = AprilTagOptions::TagRefinement::kNone;
  subpix.apriltag.tag_refinement = AprilTagOptions::TagRefinement::kCornerSubPix;
  const CornerErrors library = Errors(Run("apriltag", image, b, none), scene.H);
  const CornerErrors corner_subpix = Errors(Run("apriltag", image, b, subpix), scene.H);
  INFO("edges mean " << edges.mean << " max " << edges.max << "; library mean " << library.mean
                     << " max " << library.max << "; cornerSubPix mean " << corner_subpix.mean
                     << " max " << corner_subpix.max);
  CHECK(edges.max < 0.1);
  CHECK(edges.mean < 0.05);
  CHECK(library.max < 0.3);  // the pixel-convention shift: otherwise ~0.7 px
  CHECK(edges.mean < library.mean);
  CHECK(edges.mean < corner_subpix.mean);
}

TEST_CASE("AprilTag: partial views, foreign tags, blank and tiny images", "[detector][apriltag]") {
  const BoardSpec b = TagBoard("tag36h11", 4, 3);
  const FlatBoard flat = AprilTagFlat(b, 40);
  // The board's left part leaves the image: the visible tags still count.
  const Vec3 centre(0.5 * (3 * (b.tag_size + b.tag_spacing) + b.tag_size),
                    0.5 * (2 * (b.tag_size + b.tag_spacing) + b.tag_size), 0);
  const Scene shifted = ViewOf(centre, 0.6, 10, Vec2(-0.28, 0));
  const Detection part = Run("apriltag", RenderView(flat, shifted.H, RenderSpec()), b);
  INFO(part.reason);
  REQUIRE(part.found);
  CHECK(part.ids.size() % 4 == 0);
  CHECK(part.ids.size() < 48u);
  CHECK(part.ids.size() >= 16u);
  CHECK(Errors(part, shifted.H).max < 0.3);

  // The same image read with first_id 100: none of its tags belong to the board.
  BoardSpec other = b;
  other.first_id = 100;
  const Scene front = ViewOf(centre, 0.6, 10);
  const cv::Mat whole = RenderView(flat, front.H, RenderSpec());
  const Detection foreign = Run("apriltag", whole, other);
  CHECK_FALSE(foreign.found);
  CHECK_THAT(foreign.reason, Catch::Contains("first_id"));
  CHECK_THAT(foreign.reason, Catch::Contains("100..111"));

  for (const cv::Mat& img :
       {cv::Mat(), cv::Mat(1, 1, CV_8UC1, cv::Scalar(0)), cv::Mat(5, 300, CV_8UC1, cv::Scalar(0)),
        cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)), cv::Mat(480, 640, CV_8UC1, cv::Scalar(255))}) {
    const Detection d = Run("apriltag", img, b);
    CHECK_FALSE(d.found);
    CHECK_FALSE(d.reason.empty());
  }
  // Colour input is converted; a chessboard spec is refused with a reason.
  cv::Mat colour;
  cv::cvtColor(whole, colour, cv::COLOR_GRAY2BGR);
  CHECK(Run("apriltag", colour, b).ids.size() == 48u);
  BoardSpec chess;
  chess.cols = 9;
  chess.rows = 6;
  chess.square_size = 0.03;
  CHECK_THAT(Run("apriltag", whole, chess).reason, Catch::Contains("not an AprilTag board"));
}

// Not run by default: the numbers quoted in apriltag_detector.cc.
//   rwhe_tests "[measure]" -s
TEST_CASE("AprilTag corner accuracy by refinement", "[.][measure][apriltag]") {
  const BoardSpec b = TagBoard("tag36h11", 4, 3, 10);
  const FlatBoard flat = AprilTagFlat(b, 64);
  const Vec3 centre(0.5 * (3 * (b.tag_size + b.tag_spacing) + b.tag_size),
                    0.5 * (2 * (b.tag_size + b.tag_spacing) + b.tag_size), 0);
  using R = AprilTagOptions::TagRefinement;
  for (double distance : {0.6, 1.4, 2.2}) {
    for (double tilt : {0.0, 4.0, 30.0, 50.0}) {
      for (const auto& [blur, noise] : std::vector<std::pair<double, double>>{{0.7, 2}, {1.2, 5}}) {
        const Scene scene = ViewOf(centre, distance, tilt);
        RenderSpec spec;
        spec.blur_sigma = blur;
        spec.noise_sigma = noise;
        const cv::Mat image = RenderView(flat, scene.H, spec);
        std::ostringstream line;
        line << "distance " << distance << " m (" << 1100 * 0.01 / distance << " px/bit), tilt "
             << tilt << " deg, blur " << blur << " px, noise " << noise << ":";
        for (const auto& [name, how] : std::vector<std::pair<std::string, R>>{
                 {"none", R::kNone}, {"cornerSubPix", R::kCornerSubPix}, {"edges", R::kEdges}}) {
          DetectorOptions options;
          options.apriltag.tag_refinement = how;
          const CornerErrors e = Errors(Run("apriltag", image, b, options), scene.H);
          line << "  " << name << " " << e.n << " corners mean " << e.mean << " max " << e.max;
        }
        WARN(line.str());
      }
    }
  }
}

// ===========================================================================
// ChArUco

TEST_CASE("ChArUco corner ids and target points are OpenCV's chessboardCorners",
          "[detector][charuco]") {
  for (const auto& [cols, rows] : std::vector<std::pair<int, int>>{{12, 9}, {5, 3}, {4, 7}}) {
    const BoardSpec b = CharucoSpec(cols, rows);
    const auto board = cv::aruco::CharucoBoard::create(
        cols, rows, static_cast<float>(b.square_size), static_cast<float>(b.marker_size),
        cv::aruco::getPredefinedDictionary(cv::aruco::DICT_5X5_100));
    REQUIRE(static_cast<int>(board->chessboardCorners.size()) == b.NumCorners());
    REQUIRE(static_cast<int>(board->ids.size()) == b.NumCodes());
    for (int k = 0; k < b.NumCorners(); ++k) {
      const cv::Point3f& p = board->chessboardCorners[k];
      CHECK((b.CornerPoint(k) - Vec3(p.x, p.y, p.z)).norm() < 1e-6);
    }
  }
}

TEST_CASE("ArUco dictionary list follows OpenCV's enum", "[detector][charuco]") {
  for (size_t i = 0; i < ArucoDictionaries().size(); ++i) {
    INFO(ArucoDictionaries()[i].name);
    const auto dict = cv::aruco::getPredefinedDictionary(static_cast<int>(i));
    CHECK(dict->bytesList.rows == ArucoDictionaries()[i].codes);
  }
  CHECK(ArucoDictionaries()[cv::aruco::DICT_5X5_100].name == "DICT_5X5_100");
  CHECK(ArucoDictionaries()[cv::aruco::DICT_APRILTAG_36h11].name == "DICT_APRILTAG_36h11");
}

TEST_CASE("ChArUco: every corner found at its known projection", "[detector][charuco]") {
  const BoardSpec b = CharucoSpec(7, 5);
  const FlatBoard flat = CharucoFlat(b, 240);
  const Vec3 centre(0.5 * b.cols * b.square_size, 0.5 * b.rows * b.square_size, 0);
  RenderSpec spec;
  spec.blur_sigma = 0.7;
  spec.noise_sigma = 2.0;
  for (double tilt : {0.0, 35.0}) {
    INFO("tilt " << tilt);
    const Scene scene = ViewOf(centre, 0.55, tilt);
    const cv::Mat image = RenderView(flat, scene.H, spec);
    const Detection d = Run("charuco", image, b);
    INFO(d.reason);
    REQUIRE(d.found);
    REQUIRE(static_cast<int>(d.ids.size()) == b.NumCorners());
    for (size_t i = 0; i < d.ids.size(); ++i) CHECK(d.ids[i] == static_cast<int>(i));
    // Measured: mean 0.015 / max 0.036 px (frontal), 0.030 / 0.053 px (35
    // deg); OpenCV's interpolated corners alone are ~0.5 px off along each
    // axis (see charuco_detector.cc).
    const CornerErrors e = Errors(d, scene.H);
    // OpenCV alone, for comparison: markers, then interpolateCornersCharuco.
    const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_5X5_100);
    const auto board =
        cv::aruco::CharucoBoard::create(b.cols, b.rows, b.square_size, b.marker_size, dict);
    std::vector<std::vector<cv::Point2f>> markers;
    std::vector<int> marker_ids, ids;
    std::vector<cv::Point2f> corners;
    cv::aruco::detectMarkers(image, dict, markers, marker_ids);
    cv::aruco::interpolateCornersCharuco(markers, marker_ids, image, board, corners, ids);
    Detection opencv;
    for (size_t i = 0; i < ids.size(); ++i) {
      opencv.ids.push_back(ids[i]);
      opencv.pixels.emplace_back(corners[i].x, corners[i].y);
      opencv.target_points.push_back(b.CornerPoint(ids[i]));
    }
    const CornerErrors o = Errors(opencv, scene.H);
    INFO("ours: mean " << e.mean << " max " << e.max << "; OpenCV's: mean " << o.mean << " max "
                       << o.max << " bias " << o.bias.transpose());
    CHECK(e.max < 0.3);
    CHECK(e.mean < 0.1);
    CHECK(e.mean < o.mean);
  }
}

TEST_CASE("ChArUco: partial views, too few corners, blank and tiny images", "[detector][charuco]") {
  const BoardSpec b = CharucoSpec(7, 5);
  const FlatBoard flat = CharucoFlat(b, 160);
  const Vec3 centre(0.5 * b.cols * b.square_size, 0.5 * b.rows * b.square_size, 0);
  const Scene scene = ViewOf(centre, 0.55, 15);
  const cv::Mat whole = RenderView(flat, scene.H, RenderSpec());

  // Cover all but the top-left 4 x 3 squares' markers: the 6 corners between
  // them remain (each needs both of its diagonal markers), not on one line.
  cv::Mat part = whole.clone();
  const Vec2 mid = Apply(scene.H, Vec3(4.5 * b.square_size, 3.5 * b.square_size, 0));
  part(cv::Rect(static_cast<int>(mid.x()), 0, part.cols - static_cast<int>(mid.x()), part.rows))
      .setTo(110);
  part(cv::Rect(0, static_cast<int>(mid.y()), part.cols, part.rows - static_cast<int>(mid.y())))
      .setTo(110);
  const Detection d = Run("charuco", part, b);
  INFO(d.reason);
  REQUIRE(d.found);
  CHECK(d.ids == std::vector<int>({0, 1, 2, 6, 7, 8}));
  CHECK(Errors(d, scene.H).max < 0.3);

  // Only the first square pair in view: at most a corner or two.
  cv::Mat corner = whole.clone();
  const Vec2 near = Apply(scene.H, Vec3(2.2 * b.square_size, 1.5 * b.square_size, 0));
  corner(cv::Rect(static_cast<int>(near.x()), 0, corner.cols - static_cast<int>(near.x()),
                  corner.rows))
      .setTo(110);
  corner(cv::Rect(0, static_cast<int>(near.y()), corner.cols,
                  corner.rows - static_cast<int>(near.y())))
      .setTo(110);
  const Detection few = Run("charuco", corner, b);
  CHECK_FALSE(few.found);
  INFO(few.reason);
  CHECK((few.reason.find("need 4 for PnP") != std::string::npos ||
         few.reason.find("no ChArUco corner") != std::string::npos));
  CHECK(few.ids.size() < 4u);

  for (const cv::Mat& img :
       {cv::Mat(), cv::Mat(1, 1, CV_8UC1, cv::Scalar(0)), cv::Mat(3, 500, CV_8UC1, cv::Scalar(0)),
        cv::Mat(480, 640, CV_8UC1, cv::Scalar(128))}) {
    const Detection e = Run("charuco", img, b);
    CHECK_FALSE(e.found);
    CHECK_FALSE(e.reason.empty());
  }
  // A board spec of another type or a dictionary too small is refused, not thrown.
  BoardSpec small = b;
  small.dictionary = "DICT_4X4_50";
  small.cols = 11;
  small.rows = 11;  // 60 markers
  CHECK_THAT(Run("charuco", whole, small).reason, Catch::Contains("DICT_4X4_50 holds 50 markers"));
  CHECK_THAT(Run("charuco", whole, TagBoard("tag36h11", 1, 1)).reason,
             Catch::Contains("not a ChArUco board"));
}

TEST_CASE("kuka_3: ChArUco corners in every image, intrinsics below 0.3 px",
          "[detector][charuco][shared][kuka_3]") {
  if (!rwhe_test::RequireShared("kuka_3")) return;
  const Dataset d = LoadDataset(rwhe_test::SharedDataset("kuka_3"));
  REQUIRE(d.board);
  REQUIRE(d.board->type == BoardType::kCharuco);
  REQUIRE(d.board->NumCorners() == 88);
  const std::unique_ptr<Detector> detector = DetectorRegistry().Create("charuco");
  // Measured: all 88 corners in each of the 29 images.
  for (const std::string& file : d.image_files) {
    INFO(file);
    const Detection det =
        detector->Detect(cv::imread(file, cv::IMREAD_GRAYSCALE), *d.board, DetectorOptions());
    INFO(det.reason);
    CHECK(det.found);
    CHECK(det.ids.size() >= 80u);
    const std::set<int> unique(det.ids.begin(), det.ids.end());
    CHECK(unique.size() == det.ids.size());
    for (int id : det.ids) CHECK((id >= 0 && id < 88));
  }
  PrepareOptions options;
  options.detector = ResolveDetectorName("auto", *d.board, d.manifest_path);
  CHECK(options.detector == "charuco");
  const PreparedData prep = PrepareProblem(d, options);
  for (const DroppedView& v : prep.dropped) WARN("kuka_3 dropped " << v.image << ": " << v.reason);
  REQUIRE(prep.intrinsics);
  // Measured: 0.137 px over 29 views (OpenCV's corners without the final
  // cornerSubPix: 0.206 px).
  CHECK(prep.intrinsics->rms_px < 0.3);
  CHECK(prep.problem.views.size() == 29u);
  CHECK(prep.dropped.empty());
}

// ===========================================================================
// Manifest, board files, detector selection

namespace {

// One blank image and one pose; the manifest's board block is `board`.
std::string WriteOneImageDataset(const fs::path& dir, const std::string& board) {
  cv::imwrite((dir / "a.png").string(), cv::Mat(60, 80, CV_8UC1, cv::Scalar(128)));
  WriteText(dir / "poses.txt", rwhe_test::PoseLine(Rigid::Identity()));
  WriteText(dir / "dataset.yaml",
            "images: [a.png]\nimage_size: [80, 60]\n"
            "robot_poses: {file: poses.txt, frame: base_from_tool, units: m}\n" +
                board);
  return (dir / "dataset.yaml").string();
}

}  // namespace

TEST_CASE("ChArUco and AprilTag board fields load and bad ones name the field",
          "[detector][dataset][errors]") {
  const fs::path dir = rwhe_test::TempDir("boardfields");
  auto load = [&](const std::string& board) {
    return LoadDataset(WriteOneImageDataset(dir, board));
  };

  const Dataset c = load(
      "board: {type: charuco, squares: [12, 9], square_size: 0.06, "
      "marker_size: 0.045, dictionary: DICT_5X5_100}\n");
  REQUIRE(c.board);
  CHECK(c.board->cols == 12);
  CHECK(c.board->rows == 9);
  CHECK(c.board->NumCorners() == 88);
  CHECK(c.board->NumCodes() == 54);
  CHECK((c.board->CornerPoint(12) - Vec3(0.12, 0.12, 0)).norm() < 1e-12);  // second row, col 1
  CHECK(c.board->Describe() == "ChArUco 12 x 9 squares of 60 mm, 45 mm DICT_5X5_100 markers");

  const Dataset a = load(
      "board: {type: apriltag, tags: [6, 4], tag_size: 0.08, "
      "tag_spacing: 0.02, first_id: 5}\n");
  REQUIRE(a.board);
  CHECK(a.board->family == "tag36h11");  // the default
  CHECK(a.board->NumCorners() == 96);
  CHECK(a.board->first_id == 5);
  // Tag t = 7 (id 12) sits at column 1, row 1; its corner k = 2 (top-right).
  CHECK((a.board->CornerPoint(4 * 7 + 2) - Vec3(0.1 + 0.08, 0.1, 0)).norm() < 1e-12);
  CHECK((a.board->CornerPoint(0) - Vec3(0, 0.08, 0)).norm() < 1e-12);  // bottom-left of tag 0
  const Dataset one =
      load("board: {type: apriltag, family: tag16h5, tags: [1, 1], tag_size: 0.1}\n");
  CHECK(one.board->NumCorners() == 4);

  const std::string charuco_ok =
      "type: charuco, squares: [12, 9], square_size: 0.06, "
      "marker_size: 0.045";
  CHECK_INPUT_ERROR(load("board: {" + charuco_ok + ", dictionary: DICT_9X9_1}\n"), "dataset.yaml",
                    "field 'board.dictionary'", "unknown ArUco dictionary 'DICT_9X9_1'",
                    "(known: DICT_4X4_50, DICT_4X4_100");
  CHECK_INPUT_ERROR(load("board: {" + charuco_ok + "}\n"), "board.dictionary", "missing");
  CHECK_INPUT_ERROR(load("board: {" + charuco_ok + ", dictionary: DICT_4X4_50}\n"),
                    "board.dictionary", "holds 50 markers", "needs 54");
  CHECK_INPUT_ERROR(load("board: {type: charuco, squares: [12, 8], square_size: 0.06, "
                         "marker_size: 0.045, dictionary: DICT_5X5_100}\n"),
                    "board.squares", "even number of rows", "OpenCV 4.6");
  CHECK_INPUT_ERROR(load("board: {type: charuco, squares: [2, 9], square_size: 0.06, "
                         "marker_size: 0.045, dictionary: DICT_5X5_100}\n"),
                    "board.squares", "at least 3 x 3");
  CHECK_INPUT_ERROR(load("board: {type: charuco, inner_corners: [11, 8], square_size: 0.06, "
                         "marker_size: 0.045, dictionary: DICT_5X5_100}\n"),
                    "unknown key 'board.inner_corners'", "a key of 'chessboard' boards",
                    "'squares'");
  CHECK_INPUT_ERROR(load("board: {type: charuco, square_size: 0.06, "
                         "marker_size: 0.045, dictionary: DICT_5X5_100}\n"),
                    "board.squares", "missing");
  CHECK_INPUT_ERROR(load("board: {type: charuco, squares: [12, 9], square_size: 0.06, "
                         "marker_size: 0.06, dictionary: DICT_5X5_100}\n"),
                    "board.marker_size", "smaller than the squares");
  CHECK_INPUT_ERROR(load("board: {type: charuco, squares: [12, 9], square_size: 0.06, "
                         "marker_size: -1, dictionary: DICT_5X5_100}\n"),
                    "board.marker_size", "metres");

  CHECK_INPUT_ERROR(load("board: {type: apriltag, family: tag99h1, tags: [1, 1], tag_size: 0.1}\n"),
                    "board.family", "tag99h1",
                    "supported: tag36h11, tag25h9, tag16h5, tagStandard41h12");
  CHECK_INPUT_ERROR(load("board: {type: apriltag, tags: [3, 2], tag_size: 0.1}\n"),
                    "board.tag_spacing", "missing");
  CHECK_INPUT_ERROR(
      load("board: {type: apriltag, tags: [3, 2], tag_size: 0.1, tag_spacing: -0.01}\n"),
      "board.tag_spacing", "metres");
  CHECK_INPUT_ERROR(load("board: {type: apriltag, tags: [1, 1]}\n"), "board.tag_size", "missing");
  CHECK_INPUT_ERROR(load("board: {type: apriltag, tags: [0, 1], tag_size: 0.1}\n"),
                    "board.tags[0]");
  CHECK_INPUT_ERROR(load("board: {type: apriltag, tags: [1, 1], tag_size: 0.1, first_id: -2}\n"),
                    "board.first_id", ">= 0");
  CHECK_INPUT_ERROR(load("board: {type: apriltag, family: tag16h5, tags: [2, 2], tag_size: 0.1, "
                         "tag_spacing: 0.02, first_id: 28}\n"),
                    "board.first_id", "28..31", "30 tags of tag16h5");
  CHECK_INPUT_ERROR(load("board: {type: apriltag, family: tag25h9, tags: [6, 6], tag_size: 0.1, "
                         "tag_spacing: 0.02}\n"),
                    "board.tags", "0..35", "35 tags of tag25h9");
  CHECK_INPUT_ERROR(load("board: {type: hexagons}\n"), "board.type",
                    "'chessboard', 'charuco' or 'apriltag'", "hexagons");
  fs::remove_all(dir);
}

TEST_CASE("board files for the detect tool, and WriteDataset round trips every type",
          "[detector][dataset]") {
  const fs::path dir = rwhe_test::TempDir("boardfile");
  WriteText(dir / "board.yaml",
            "board:\n  type: apriltag\n  family: tagStandard41h12\n"
            "  tags: [2, 3]\n  tag_size: 0.05\n  tag_spacing: 0.01\n");
  const BoardSpec b = LoadBoardFile((dir / "board.yaml").string());
  CHECK(b.family == "tagStandard41h12");
  CHECK(b.NumCorners() == 24);
  CHECK_INPUT_ERROR(LoadBoardFile((dir / "none.yaml").string()), "none.yaml", "no such file");
  WriteText(dir / "bad.yaml", "name: x\n");
  CHECK_INPUT_ERROR(LoadBoardFile((dir / "bad.yaml").string()), "bad.yaml", "'board'", "missing");
  WriteText(dir / "bad.yaml",
            "board: {type: charuco, squares: [5, 5], square_size: 0.04, "
            "marker_size: 0.03, dictionary: nope}\n");
  CHECK_INPUT_ERROR(LoadBoardFile((dir / "bad.yaml").string()), "bad.yaml", "board.dictionary");

  for (const BoardSpec& spec : {CharucoSpec(), TagBoard("tag25h9", 3, 2, 4)}) {
    INFO(BoardTypeName(spec.type));
    DatasetWriteSpec w;
    w.name = "rt";
    w.image_names = {"a.png", "b.png", "c.png"};
    w.image_width = 80;
    w.image_height = 60;
    w.board = spec;
    w.base_from_tool.assign(3, Rigid::Identity());
    const fs::path out = dir / BoardTypeName(spec.type);
    WriteDataset(out.string(), w);
    for (const std::string& n : w.image_names)
      cv::imwrite((out / n).string(), cv::Mat(60, 80, CV_8UC1, cv::Scalar(0)));
    const Dataset d = LoadDataset((out / "dataset.yaml").string());
    REQUIRE(d.board);
    CHECK(d.board->Describe() == spec.Describe());
    for (int id = 0; id < spec.NumCorners(); ++id)
      CHECK((d.board->CornerPoint(id) - spec.CornerPoint(id)).norm() < 1e-12);
  }
  fs::remove_all(dir);
}

namespace {
class AnyBoardDetector : public Detector {
 public:
  Detection Detect(const cv::Mat&, const BoardSpec&, const DetectorOptions&) const override {
    return Detection();
  }
};
RWHE_REGISTER_DETECTOR(AnyBoardDetector, "test.any_board");
}  // namespace

TEST_CASE("detector auto is the board's type, and a mismatched board type is refused",
          "[detector][core]") {
  const BoardSpec charuco = CharucoSpec();
  CHECK(ResolveDetectorName("auto", charuco, "m.yaml") == "charuco");
  CHECK(ResolveDetectorName("auto", TagBoard("tag36h11", 1, 1), "m.yaml") == "apriltag");
  CHECK(ResolveDetectorName("auto", BoardSpec(), "m.yaml") == "chessboard");
  CHECK(ResolveDetectorName("charuco", charuco, "m.yaml") == "charuco");
  CHECK(ResolveDetectorName("test.any_board", charuco, "m.yaml") == "test.any_board");
  CHECK_INPUT_ERROR(ResolveDetectorName("chessboard", charuco, "x/dataset.yaml"),
                    "--detector chessboard cannot read board.type 'charuco' in x/dataset.yaml "
                    "(use --detector auto or charuco)");
  CHECK_INPUT_ERROR(ResolveDetectorName("apriltag.fast", charuco, "m.yaml"), "cannot read",
                    "'charuco'");
  CHECK_THROWS_AS(ResolveDetectorName("nosuch", charuco, "m.yaml"), std::invalid_argument);
  CHECK_THROWS_WITH(ResolveDetectorName("nosuch", charuco, "m.yaml"),
                    Catch::Contains("unknown detector 'nosuch'") && Catch::Contains("apriltag"));
}

TEST_CASE("every frontend refuses an invalid board with BoardSpec::Check's reason", "[detector]") {
  // Boards made in code skip the manifest's checks: each frontend applies
  // BoardSpec::Check itself, and says what it says, naming the field.
  const cv::Mat image(480, 640, CV_8UC1, cv::Scalar(128));
  BoardSpec chess;
  chess.cols = 9;
  chess.rows = 6;
  chess.square_size = 0;
  BoardSpec charuco = CharucoSpec(7, 6);  // an even number of rows
  BoardSpec tags = TagBoard("tag36h11", 2, 2);
  tags.tag_size = 0;
  for (const auto& [name, board] : std::vector<std::pair<std::string, BoardSpec>>{
           {"chessboard", chess}, {"charuco", charuco}, {"apriltag", tags}}) {
    INFO(name);
    REQUIRE_FALSE(board.Check().empty());
    const Detection d = Run(name, image, board);
    CHECK_FALSE(d.found);
    CHECK(d.reason == board.Check());
  }
  CHECK_THAT(charuco.Check(), Catch::Contains("board.squares"));
  CHECK_THAT(tags.Check(), Catch::Contains("board.tag_size"));
  // A board of another type is refused by type first.
  CHECK(Run("chessboard", image, CharucoSpec()).reason ==
        "board type 'charuco' is not a chessboard");
}

// ===========================================================================
// The detect tool

namespace {

rwhe_test::ToolRun RunDetect(const std::string& args) {
  return rwhe_test::RunTool(RWHE_DETECT, args);
}

}  // namespace

TEST_CASE("detect: bad invocations exit 2 with one line naming the problem", "[detector][cli]") {
  const fs::path dir = rwhe_test::TempDir("detect_bad");
  WriteText(dir / "board.yaml",
            "board: {type: charuco, squares: [7, 5], square_size: 0.04, "
            "marker_size: 0.03, dictionary: DICT_5X5_100}\n");
  const std::string board = (dir / "board.yaml").string();
  cv::imwrite((dir / "a.png").string(), cv::Mat(60, 80, CV_8UC1, cv::Scalar(128)));
  const std::string image = (dir / "a.png").string();

  rwhe_test::ToolRun r = RunDetect("");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("--board"));
  CHECK(rwhe_test::CountLines(r.err) == 1);

  r = RunDetect("--board /nonexistent/board.yaml " + image);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("/nonexistent/board.yaml"));
  CHECK(rwhe_test::CountLines(r.err) == 1);

  r = RunDetect("--board " + board);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("no images"));

  r = RunDetect("--board " + board + " " + (dir / "missing.png").string());
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("missing.png"));
  CHECK(rwhe_test::CountLines(r.err) == 1);

  r = RunDetect("--board " + board + " --detector chessboard " + image);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("--detector chessboard cannot read board.type 'charuco'"));
  CHECK(rwhe_test::CountLines(r.err) == 1);

  r = RunDetect("--board " + board + " --detector nosuch " + image);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("unknown detector 'nosuch'"));

  r = RunDetect("--board " + board + " --dataset x.yaml " + image);
  CHECK(r.code == 2);
  CHECK(rwhe_test::CountLines(r.err) == 1);

  WriteText(dir / "bad.yaml",
            "board: {type: apriltag, family: tag99h1, tags: [1, 1], tag_size: 0.1}\n");
  r = RunDetect("--board " + (dir / "bad.yaml").string() + " " + image);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("board.family"));
  CHECK(rwhe_test::CountLines(r.err) == 1);

  r = RunDetect("--bogus");
  CHECK(r.code == 2);
  fs::remove_all(dir);
}

TEST_CASE("detect: JSON per image and overlays", "[detector][cli]") {
  const fs::path dir = rwhe_test::TempDir("detect_json");
  const BoardSpec b = TagBoard("tag36h11", 2, 2);
  WriteText(dir / "board.yaml",
            "board:\n  type: apriltag\n  tags: [2, 2]\n  tag_size: " + std::to_string(b.tag_size) +
                "\n  tag_spacing: " + std::to_string(b.tag_spacing) + "\n");
  const Vec3 centre(0.5 * (b.tag_size + b.tag_spacing + b.tag_size),
                    0.5 * (b.tag_size + b.tag_spacing + b.tag_size), 0);
  const Scene scene = ViewOf(centre, 0.5, 20);
  cv::imwrite((dir / "tags.png").string(), RenderView(AprilTagFlat(b, 40), scene.H, RenderSpec()));
  cv::imwrite((dir / "blank.png").string(), cv::Mat(120, 160, CV_8UC1, cv::Scalar(200)));

  const rwhe_test::ToolRun r =
      RunDetect("--board " + (dir / "board.yaml").string() + " --json " +
                (dir / "out.json").string() + " --overlay " + (dir / "ov").string() + " " +
                (dir / "tags.png").string() + " " + (dir / "blank.png").string());
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(r.err.empty());
  CHECK_THAT(r.out, Catch::Contains("tags.png: 16 corners"));
  CHECK_THAT(r.out, Catch::Contains("blank.png: not found"));

  const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile((dir / "out.json").string()));
  CHECK(j["detector"] == "apriltag");
  REQUIRE(j["images"].size() == 2);
  const auto& tags = j["images"][0];
  CHECK(tags["image"] == (dir / "tags.png").string());
  CHECK(tags["detected"] == true);
  CHECK(tags["reason"] == "");
  REQUIRE(tags["corners"].size() == 16);
  for (const auto& c : tags["corners"]) {
    REQUIRE(c["id"].is_number_integer());
    REQUIRE(c["px"].size() == 2);
    REQUIRE(c["target"].size() == 3);
    const int id = c["id"];
    const Vec3 t(c["target"][0], c["target"][1], c["target"][2]);
    CHECK((t - b.CornerPoint(id)).norm() < 1e-9);
    const Vec2 px(c["px"][0], c["px"][1]);
    CHECK((px - Apply(scene.H, t)).norm() < 0.3);
  }
  const auto& blank = j["images"][1];
  CHECK(blank["detected"] == false);
  CHECK(blank["reason"] == "no tag36h11 tags found");
  CHECK(blank["corners"].empty());
  CHECK(fs::exists(dir / "ov" / "tags_corners.png"));
  CHECK(fs::exists(dir / "ov" / "blank_corners.png"));
  const cv::Mat ov = cv::imread((dir / "ov" / "tags_corners.png").string());
  CHECK(ov.channels() == 3);
  CHECK(ov.cols == 1280);
  fs::remove_all(dir);
}

TEST_CASE("detect: a dataset's own images", "[detector][cli][shared][kuka_3]") {
  if (!rwhe_test::RequireShared("kuka_3")) return;
  const fs::path dir = rwhe_test::TempDir("detect_kuka3");
  const rwhe_test::ToolRun r = RunDetect("--dataset " + rwhe_test::SharedDataset("kuka_3") +
                                         " --json " + (dir / "k.json").string());
  REQUIRE(r.code == 0);
  const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile((dir / "k.json").string()));
  CHECK(j["detector"] == "charuco");
  REQUIRE(j["images"].size() == 29);
  for (const auto& im : j["images"]) {
    INFO(im["image"]);
    CHECK(im["detected"] == true);
    CHECK(im["corners"].size() == 88);
  }
  fs::remove_all(dir);
}
