// The dataset generator's renderer (rwhe/sim/render.h): its lens
// model is OpenCV's, its ChArUco and AprilTag patterns are the libraries'
// own, and a corner detected in a rendered image lies where
// cv::projectPoints puts the board corner of the same id.
#include "rwhe/sim/render.h"

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>
#include <catch2/catch.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <tuple>
#include <vector>

#include "rwhe/detector.h"
#include "rwhe/sim/simulator.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

namespace {

using rwhe::Vec2;
using rwhe::Vec3;

// The make_dataset defaults, with the principal point off centre so that a
// swapped cx/cy or a centred assumption would show.
rwhe::Camera TestCamera() {
  return rwhe::Camera::Make(1024, 768, 900, 905, 517.3, 380.9,
                                {-0.15, 0.05, 0.001, -0.0005, 0.0});
}

rwhe::BoardSpec TestBoard() {
  rwhe::BoardSpec board;
  board.cols = 9;
  board.rows = 6;
  board.square_size = 0.03;
  return board;
}

// Poses with the whole board at least 20 px inside the distorted image.
std::vector<rwhe::Rigid> TestPoses(int count, uint64_t seed) {
  const rwhe::Camera cam = TestCamera();
  rwhe::SceneSpec spec;
  spec.seed = seed;
  spec.num_views = 10 * count;
  spec.board = TestBoard();
  spec.camera.K = cam.K;
  spec.camera.width = cam.width;
  spec.camera.height = cam.height;
  std::vector<rwhe::Rigid> poses;
  for (const rwhe::View& v : rwhe::MakeSyntheticProblem(spec).views) {
    if (rwhe::BoardFullyVisible(cam, spec.board, v.cam_from_target, 20.0)) {
      poses.push_back(v.cam_from_target);
    }
    if (static_cast<int>(poses.size()) == count) break;
  }
  return poses;
}

cv::Mat CvK(const rwhe::Camera& cam) {
  cv::Mat k(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) k.at<double>(r, c) = cam.K(r, c);
  }
  return k;
}

std::vector<cv::Point2d> ProjectWithOpenCV(const rwhe::Camera& cam,
                                           const std::vector<Vec3>& points,
                                           const rwhe::Rigid& cam_from_target) {
  std::vector<cv::Point3d> object;
  for (const Vec3& p : points) object.emplace_back(p.x(), p.y(), p.z());
  const Vec3 rv = rwhe::AxisAngleFromRotation(cam_from_target.rotation());
  const Vec3 t = cam_from_target.translation();
  const cv::Vec3d rvec(rv.x(), rv.y(), rv.z()), tvec(t.x(), t.y(), t.z());
  std::vector<cv::Point2d> image;
  const std::vector<double> dist(cam.dist.begin(), cam.dist.end());
  cv::projectPoints(object, rvec, tvec, CvK(cam), dist, image);
  return image;
}

}  // namespace

TEST_CASE("Camera projects like cv::projectPoints and inverts its distortion", "[render]") {
  const rwhe::Camera cam = TestCamera();
  REQUIRE(cam.Check().empty());
  const rwhe::BoardSpec board = TestBoard();
  const std::vector<rwhe::Rigid> poses = TestPoses(3, 7);
  REQUIRE(poses.size() == 3);
  std::vector<Vec3> points;
  for (int id = 0; id < board.NumCorners(); ++id) points.push_back(board.CornerPoint(id));
  double worst_projection = 0.0, worst_round_trip = 0.0;
  for (const rwhe::Rigid& cam_from_target : poses) {
    const std::vector<cv::Point2d> expected = ProjectWithOpenCV(cam, points, cam_from_target);
    for (size_t k = 0; k < points.size(); ++k) {
      const Vec3 p_cam = cam_from_target * points[k];
      Vec2 px;
      REQUIRE(cam.Project(p_cam, &px));
      worst_projection =
          std::max(worst_projection, (px - Vec2(expected[k].x, expected[k].y)).norm());
      Vec3 ray;
      REQUIRE(cam.PixelRay(px, &ray));
      const Vec2 xy = p_cam.head<2>() / p_cam.z();
      worst_round_trip = std::max(worst_round_trip, (ray.head<2>() - xy).norm());
    }
  }
  CAPTURE(worst_projection, worst_round_trip);
  CHECK(worst_projection < 1e-9);   // pixels
  CHECK(worst_round_trip < 1e-11);  // normalised coordinates
  // The image corners, where distortion is largest, invert too.
  for (const Vec2& px :
       {Vec2(-0.5, -0.5), Vec2(1023.5, -0.5), Vec2(-0.5, 767.5), Vec2(1023.5, 767.5)}) {
    Vec3 ray;
    REQUIRE(cam.PixelRay(px, &ray));
    Vec2 back;
    REQUIRE(cam.Project(ray, &back));
    CHECK((back - px).norm() < 1e-8);
  }
  // A lens model that folds over inside the image is refused.
  rwhe::Camera folded = cam;
  folded.dist = {-0.9, 0.0, 0.0, 0.0, 0.0};
  CHECK_FALSE(folded.Check().empty());
}

TEST_CASE("corners detected in rendered views lie at their distorted projections", "[render]") {
  const rwhe::Camera cam = TestCamera();
  const rwhe::BoardSpec board = TestBoard();
  const std::vector<rwhe::Rigid> poses = TestPoses(6, 3);
  REQUIRE(poses.size() == 6);
  std::vector<Vec3> points;
  for (int id = 0; id < board.NumCorners(); ++id) points.push_back(board.CornerPoint(id));

  // Sharp and noise-free, then the make_dataset defaults (blur 0.8 px, noise
  // 1.5 grey levels). What remains is cornerSubPix's own bias on ideal edges
  // (the edge test below puts the rendered edges within 0.025 px). Measured
  // over these 6 views x 54 corners: sharp max 0.084 px, rms 0.044 px;
  // defaults max 0.047 px, rms 0.022 px.
  const auto [blur, noise, max_bound, rms_bound] = GENERATE(table<double, double, double, double>(
      {{0.0, 0.0, 0.12, 0.06}, {0.8, 1.5, 0.08, 0.035}}));
  rwhe::RenderOptions options;
  options.blur_sigma = blur;
  options.noise_sigma = noise;
  double worst = 0.0, sum_sq = 0.0;
  int count = 0;
  for (size_t v = 0; v < poses.size(); ++v) {
    options.noise_seed = 100 + v;
    const cv::Mat gray = rwhe::RenderChessboard(cam, board, poses[v], options);
    REQUIRE(gray.type() == CV_8UC1);
    REQUIRE(gray.cols == cam.width);
    REQUIRE(gray.rows == cam.height);

    std::vector<cv::Point2f> found;
    const bool ok = cv::findChessboardCorners(
        gray, cv::Size(board.cols, board.rows), found,
        cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
    CAPTURE(v, blur, noise);
    REQUIRE(ok);
    REQUIRE(found.size() == points.size());
    const std::vector<cv::Point2d> expected = ProjectWithOpenCV(cam, points, poses[v]);
    // Sub-pixel half-window: 0.4 of the smallest imaged square side.
    double side = 1e9;
    for (int id = 0; id < board.NumCorners(); ++id) {
      if ((id + 1) % board.cols != 0) {
        side = std::min(side, cv::norm(expected[id + 1] - expected[id]));
      }
      if (id + board.cols < board.NumCorners()) {
        side = std::min(side, cv::norm(expected[id + board.cols] - expected[id]));
      }
    }
    const int half = std::max(2, static_cast<int>(0.4 * side));
    cv::cornerSubPix(gray, found, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-5));
    // Same order: detection k is corner id k (no reordering allowed here).
    for (size_t k = 0; k < found.size(); ++k) {
      const double e = cv::norm(cv::Point2d(found[k].x, found[k].y) - expected[k]);
      worst = std::max(worst, e);
      sum_sq += e * e;
      ++count;
    }
  }
  const double rms = std::sqrt(sum_sq / count);
  CAPTURE(blur, noise, worst, rms);
  CHECK(worst < max_bound);
  CHECK(rms < rms_bound);
}

TEST_CASE("rendered square edges lie on the projected board lines", "[render]") {
  // Independent of any corner detector: halfway between two neighbouring
  // corners the board line separates black from white, so along the projected
  // perpendicular the (slightly blurred, noise-free) image crosses mid-grey
  // exactly at the projected line point.
  const rwhe::Camera cam = TestCamera();
  const rwhe::BoardSpec board = TestBoard();
  const std::vector<rwhe::Rigid> poses = TestPoses(3, 5);
  REQUIRE(poses.size() == 3);
  rwhe::RenderOptions options;
  options.blur_sigma = 1.5;  // smooth enough for bilinear sampling
  const double mid = 0.5 * (options.black + options.white);
  const double s = board.square_size;
  double worst = 0.0;
  int count = 0;
  for (const rwhe::Rigid& cam_from_target : poses) {
    cv::Mat gray;
    rwhe::RenderChessboard(cam, board, cam_from_target, options).convertTo(gray, CV_64F);
    auto sample = [&](const Vec2& q) {
      const int x = static_cast<int>(std::floor(q.x())), y = static_cast<int>(std::floor(q.y()));
      const double fx = q.x() - x, fy = q.y() - y;
      return (1 - fx) * (1 - fy) * gray.at<double>(y, x) +
             fx * (1 - fy) * gray.at<double>(y, x + 1) +
             (1 - fx) * fy * gray.at<double>(y + 1, x) + fx * fy * gray.at<double>(y + 1, x + 1);
    };
    auto project = [&](const Vec3& p) {
      Vec2 px;
      REQUIRE(cam.Project(cam_from_target * p, &px));
      return px;
    };
    for (int id = 0; id < board.NumCorners(); ++id) {
      for (const Vec3& along : {Vec3(s, 0, 0), Vec3(0, s, 0)}) {
        const Vec3 p = board.CornerPoint(id) + 0.5 * along;  // mid-edge, on the board line
        if (p.x() > (board.cols - 1) * s + 1e-9 || p.y() > (board.rows - 1) * s + 1e-9) continue;
        const Vec3 perp(along.y(), along.x(), 0);
        const Vec2 on_line = project(p);
        const Vec2 a = project(p - 0.25 * perp), b = project(p + 0.25 * perp);
        // Walk from a to b and interpolate the mid-grey crossing.
        const int steps = 400;
        Vec2 prev = a;
        double prev_value = sample(a);
        for (int k = 1; k <= steps; ++k) {
          const Vec2 q = a + (b - a) * (k / double(steps));
          const double value = sample(q);
          if ((value - mid) * (prev_value - mid) <= 0 && value != prev_value) {
            const Vec2 crossing = prev + (q - prev) * ((mid - prev_value) / (value - prev_value));
            worst = std::max(worst, (crossing - on_line).norm());
            ++count;
            break;
          }
          prev = q;
          prev_value = value;
        }
      }
    }
  }
  CAPTURE(worst, count);
  // 3 views x 93 board edges; measured max 0.023 px, rms 0.008 px (the
  // bilinear sampling of this check accounts for most of it).
  CHECK(count == 3 * ((board.cols - 1) * board.rows + board.cols * (board.rows - 1)));
  CHECK(worst < 0.03);
}

TEST_CASE("the same seed renders identical pixels", "[render]") {
  const rwhe::Camera cam = TestCamera();
  const rwhe::BoardSpec board = TestBoard();
  const std::vector<rwhe::Rigid> poses = TestPoses(1, 11);
  REQUIRE(poses.size() == 1);
  // The pose sampler is reproducible too.
  const std::vector<rwhe::Rigid> again = TestPoses(1, 11);
  REQUIRE(again.size() == 1);
  CHECK(poses[0].matrix() == again[0].matrix());

  rwhe::RenderOptions options;
  options.noise_sigma = 1.5;
  options.blur_sigma = 0.7;
  options.noise_seed = 42;
  const cv::Mat a = rwhe::RenderChessboard(cam, board, poses[0], options);
  const cv::Mat b = rwhe::RenderChessboard(cam, board, again[0], options);
  CHECK(cv::countNonZero(a != b) == 0);
  options.noise_seed = 43;
  const cv::Mat c = rwhe::RenderChessboard(cam, board, poses[0], options);
  CHECK(cv::countNonZero(a != c) > 0);

  // PNG keeps every pixel.
  const std::filesystem::path dir = rwhe_test::TempDir("render");
  const std::string file = (dir / "view.png").string();
  REQUIRE(cv::imwrite(file, a));
  const cv::Mat read = cv::imread(file, cv::IMREAD_UNCHANGED);
  REQUIRE(read.type() == CV_8UC1);
  CHECK(cv::countNonZero(read != a) == 0);
  std::filesystem::remove_all(dir);
}

// ===========================================================================
// ChArUco boards and AprilTag grids

namespace {

rwhe::BoardSpec CharucoBoard(const std::string& dictionary = "DICT_5X5_100") {
  rwhe::BoardSpec b;
  b.type = rwhe::BoardType::kCharuco;
  b.cols = 7;
  b.rows = 5;
  b.square_size = 0.04;
  b.marker_size = 0.03;
  b.dictionary = dictionary;
  return b;
}

rwhe::BoardSpec TagGrid(const std::string& family = "tag36h11") {
  rwhe::BoardSpec b;
  b.type = rwhe::BoardType::kAprilTag;
  b.family = family;
  b.cols = 4;
  b.rows = 3;
  b.tag_size = 0.05;
  b.tag_spacing = family == "tag36h11" ? 0.015 : 0.045;
  b.first_id = 3;
  return b;
}

// Poses of the generator's sampler that show the whole board 20 px inside
// the test camera's distorted image.
std::vector<rwhe::Rigid> CodedPoses(const rwhe::BoardSpec& board, int count, uint64_t seed) {
  rwhe::GeneratorOptions o;
  o.camera = TestCamera();
  o.board = board;
  o.seed = seed;
  std::vector<rwhe::Rigid> poses;
  for (const rwhe::PoseSample& s : rwhe::SamplePoses(o, 20 * count)) {
    if (rwhe::BoardFullyVisible(o.camera, board, s.cam_from_target, 20.0)) {
      poses.push_back(s.cam_from_target);
    }
    if (static_cast<int>(poses.size()) == count) break;
  }
  return poses;
}

rwhe::Detection Detect(const cv::Mat& gray, const rwhe::BoardSpec& board) {
  return rwhe::DetectorRegistry()
      .Create(rwhe::BoardTypeName(board.type))
      ->Detect(gray, board, rwhe::DetectorOptions());
}

struct Accuracy {
  double max = 0.0, sum = 0.0, sum_sq = 0.0;
  int n = 0;
  double mean() const { return n ? sum / n : 0.0; }
  double rms() const { return n ? std::sqrt(sum_sq / n) : 0.0; }
};

// Pixel errors of a detection against the distorted projection; every
// detected id must be a corner of the board with its own target point.
void Score(const rwhe::Detection& d, const rwhe::BoardSpec& board, const rwhe::Camera& cam,
           const rwhe::Rigid& cam_from_target, Accuracy* acc) {
  std::set<int> seen;
  for (size_t k = 0; k < d.ids.size(); ++k) {
    REQUIRE(d.ids[k] >= 0);
    REQUIRE(d.ids[k] < board.NumCorners());
    CHECK(seen.insert(d.ids[k]).second);
    CHECK((d.target_points[k] - board.CornerPoint(d.ids[k])).norm() == 0.0);
    Vec2 truth;
    REQUIRE(cam.Project(cam_from_target * board.CornerPoint(d.ids[k]), &truth));
    const double e = (d.pixels[k] - truth).norm();
    acc->max = std::max(acc->max, e);
    acc->sum += e;
    acc->sum_sq += e * e;
    ++acc->n;
  }
}

}  // namespace

TEST_CASE("the ChArUco pattern is what cv::aruco::CharucoBoard::draw prints", "[render]") {
  // Drawn at 100 px per square (markers 70 px, 10 px per bit for 5x5 bits
  // and their border), compared pixel by pixel away from the pattern's
  // edges: OpenCV places markers to within a pixel (it scales by size - 1).
  for (const auto& [dict_name, dict_id, cols, rows] :
       std::vector<std::tuple<std::string, int, int, int>>{
           {"DICT_5X5_100", cv::aruco::DICT_5X5_100, 7, 5},
           {"DICT_4X4_50", cv::aruco::DICT_4X4_50, 4, 3},
           {"DICT_6X6_250", cv::aruco::DICT_6X6_250, 6, 7}}) {
    INFO(dict_name << " " << cols << " x " << rows);
    rwhe::BoardSpec b = CharucoBoard(dict_name);
    b.cols = cols;
    b.rows = rows;
    const int markers_bits = cv::aruco::getPredefinedDictionary(dict_id)->markerSize + 2;
    b.marker_size = 0.004 * markers_bits;  // 10 px per bit at 100 px per 40 mm square
    const int P = 100, M = 50;
    const auto board = cv::aruco::CharucoBoard::create(
        cols, rows, static_cast<float>(b.square_size), static_cast<float>(b.marker_size),
        cv::aruco::getPredefinedDictionary(dict_id));
    cv::Mat drawn;
    board->draw(cv::Size(cols * P + 2 * M, rows * P + 2 * M), drawn, M, 1);
    rwhe::RenderOptions options;
    options.black = 0;
    options.white = 255;
    const rwhe::BoardPattern pattern = rwhe::BoardPattern::Make(b, options);
    auto near_cut = [](const std::vector<double>& cuts, double u, double reach) {
      const auto it = std::lower_bound(cuts.begin(), cuts.end(), u - reach);
      return it != cuts.end() && *it <= u + reach;
    };
    int compared = 0, differ = 0;
    for (int y = 0; y < drawn.rows; ++y) {
      for (int x = 0; x < drawn.cols; ++x) {
        // Pixel x covers [x, x + 1) of the drawing: its centre in square units.
        const double u = (x + 0.5 - M) / P, v = (y + 0.5 - M) / P;
        if (u < 0 || v < 0 || u > cols || v > rows) continue;  // OpenCV's margin
        if (near_cut(pattern.xs, u, 2.0 / P) || near_cut(pattern.ys, v, 2.0 / P)) continue;
        ++compared;
        const double grey = pattern.GreyAt(u * b.square_size, v * b.square_size);
        if (grey != drawn.at<uint8_t>(y, x)) ++differ;
      }
    }
    CAPTURE(compared, differ);
    CHECK(compared > cols * rows * P * P / 3);
    CHECK(differ == 0);
  }
}

TEST_CASE("the AprilTag pattern is the library's tag images, upright at the board's places",
          "[render]") {
  for (const auto& [name, create, destroy] :
       std::vector<std::tuple<std::string, apriltag_family_t* (*)(), void (*)(apriltag_family_t*)>>{
           {"tag36h11", tag36h11_create, tag36h11_destroy},
           {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy}}) {
    INFO(name);
    const rwhe::BoardSpec b = TagGrid(name);
    apriltag_family_t* tf = create();
    rwhe::RenderOptions options;
    options.black = 0;
    options.white = 255;
    const rwhe::BoardPattern pattern = rwhe::BoardPattern::Make(b, options);
    const double bit = b.tag_size / tf->width_at_border;
    const int outer = (tf->total_width - tf->width_at_border) / 2;
    int differ = 0;
    for (int t = 0; t < b.NumCodes(); ++t) {
      image_u8_t* tag = apriltag_to_image(tf, b.first_id + t);
      // The detected square's top-left corner is corner 4 t + 3 (p[3]).
      const Vec3 top_left = b.CornerPoint(4 * t + 3);
      for (int r = 0; r < tag->height; ++r) {
        for (int c = 0; c < tag->width; ++c) {
          const double x = top_left.x() + (c - outer + 0.5) * bit;
          const double y = top_left.y() + (r - outer + 0.5) * bit;
          if (pattern.GreyAt(x, y) != (tag->buf[r * tag->stride + c] ? 255 : 0)) ++differ;
        }
      }
      image_u8_destroy(tag);
    }
    CHECK(differ == 0);
    // Around the tags: paper; beyond the margin: background.
    CHECK(pattern.GreyAt(-(outer + 0.5) * bit, 0.5 * b.tag_size) == 255);
    CHECK(pattern.GreyAt(-b.tag_size - b.tag_spacing - (outer + 1) * bit, 0) == options.background);
    destroy(tf);
    // Spacing too small for the family's outer bits: refused.
    rwhe::BoardSpec tight = b;
    tight.tag_spacing = 0.5 * rwhe::MinTagSpacing(name, b.tag_size);
    CHECK_THROWS_AS(rwhe::BoardPattern::Make(tight, options), std::invalid_argument);
  }
}

TEST_CASE("the pattern's squares and tags sit where BoardSpec places them", "[render]") {
  rwhe::RenderOptions options;
  options.black = 0;
  options.white = 255;
  // Squares: the first one black, the next white, the corners on their
  // vertices, the extent their outline.
  for (const rwhe::BoardSpec& b : {TestBoard(), CharucoBoard()}) {
    INFO(rwhe::BoardTypeName(b.type));
    const rwhe::BoardSpec::SquareGrid g = b.Squares();
    const double s = b.square_size;
    const rwhe::BoardPattern pattern = rwhe::BoardPattern::Make(b, options);
    CHECK(pattern.GreyAt((g.x0 + 0.5) * s, (g.y0 + 0.5) * s) == 0);
    CHECK(pattern.GreyAt((g.x0 + 1.5) * s, (g.y0 + 0.5) * s) == 255);
    CHECK((b.CornerPoint(0) - Vec3((g.x0 + 1) * s, (g.y0 + 1) * s, 0)).norm() < 1e-12);
    CHECK((b.CornerPoint(b.NumCorners() - 1) -
           Vec3((g.x0 + g.cols - 1) * s, (g.y0 + g.rows - 1) * s, 0))
              .norm() < 1e-12);
    const std::array<double, 4> outline{g.x0 * s, g.y0 * s, (g.x0 + g.cols) * s,
                                        (g.y0 + g.rows) * s};
    CHECK(rwhe::PatternExtent(b) == outline);
  }
  CHECK(TagGrid().Squares().cols == 0);
  // Tags: the detected square's top-left corner (p[3]) at TagOrigin, one
  // TagPitch apart; the black border starts there.
  const rwhe::BoardSpec b = TagGrid();
  const rwhe::BoardPattern pattern = rwhe::BoardPattern::Make(b, options);
  const double bit = b.tag_size / 8;  // tag36h11: 8 bits across the detected square
  for (int t = 0; t < b.NumCodes(); ++t) {
    const Vec2 origin = b.TagOrigin(t);
    CHECK((b.CornerPoint(4 * t + 3).head<2>() - origin).norm() < 1e-12);
    CHECK(pattern.GreyAt(origin.x() + 0.5 * bit, origin.y() + 0.5 * bit) == 0);
    CHECK(pattern.GreyAt(origin.x() - 0.5 * bit, origin.y() + 0.5 * bit) == 255);
  }
  CHECK(b.TagPitch() == b.tag_size + b.tag_spacing);
  CHECK((b.TagOrigin(b.cols + 1) - Vec2(b.TagPitch(), b.TagPitch())).norm() < 1e-12);
}

TEST_CASE("ChArUco and AprilTag corners detected in rendered views lie at their projections",
          "[render][detector]") {
  // The project's detectors on the renderer's views (test camera, whole
  // board in view, tilts up to 35 deg): every corner found, ids and target
  // points the board's, pixels at the distorted projection. Measured over
  // these 4 views each (mean / max px; 96 ChArUco, 192 AprilTag corners):
  //   ChArUco 7x5 DICT_5X5_100  sharp 0.011 / 0.144  blur 0.8 noise 1.5  0.008 / 0.020
  //   AprilTag 4x3 tag36h11     sharp 0.042 / 0.135  blur 0.8 noise 1.5  0.042 / 0.129
  // (ChArUco with cornerSubPix alone, before the X-junction fit: sharp
  // 0.046 / 0.102, blurred 0.024 / 0.048. The fit's worst sharp corner sits
  // near the image edge, where the lens bends the board lines within its
  // disc.)
  const auto [blur, noise] = GENERATE(table<double, double>({{0.0, 0.0}, {0.8, 1.5}}));
  for (const rwhe::BoardSpec& board : {CharucoBoard(), TagGrid()}) {
    const rwhe::Camera cam = TestCamera();
    const std::vector<rwhe::Rigid> poses = CodedPoses(board, 4, 21);
    REQUIRE(poses.size() == 4);
    rwhe::RenderOptions options;
    options.blur_sigma = blur;
    options.noise_sigma = noise;
    const rwhe::BoardPattern pattern = rwhe::BoardPattern::Make(board, options);
    Accuracy acc;
    for (size_t v = 0; v < poses.size(); ++v) {
      options.noise_seed = 300 + v;
      const cv::Mat gray = rwhe::RenderPattern(cam, pattern, poses[v], options);
      const rwhe::Detection d = Detect(gray, board);
      CAPTURE(rwhe::BoardTypeName(board.type), v, blur, noise, d.reason);
      REQUIRE(d.found);
      CHECK(static_cast<int>(d.ids.size()) == board.NumCorners());
      Score(d, board, cam, poses[v], &acc);
    }
    CAPTURE(rwhe::BoardTypeName(board.type), blur, noise, acc.mean(), acc.max);
    if (board.type == rwhe::BoardType::kCharuco) {
      CHECK(acc.mean() < (blur > 0 ? 0.015 : 0.02));
      CHECK(acc.max < (blur > 0 ? 0.035 : 0.16));
    } else {
      CHECK(acc.mean() < 0.06);
      CHECK(acc.max < 0.18);
    }
  }
}

TEST_CASE("the chessboard frontend's corners lie at their projections, both refinements",
          "[render][detector]") {
  // The project's chessboard detector on the views of the renderer test
  // above (lens distortion, tilted board), with its default X-junction fit
  // and with cornerSubPix alone. Measured over 6 views x 54 corners (rms /
  // max px): model sharp 0.0086 / 0.063, blurred and noisy 0.0066 / 0.016;
  // cornerSubPix sharp 0.045 / 0.088, blurred 0.022 / 0.045. (On sharp
  // edges the blur the model fits is far below a pixel, and the worst
  // corner sits where the lens bends the lines within its disc.)
  const rwhe::Camera cam = TestCamera();
  const rwhe::BoardSpec board = TestBoard();
  const std::vector<rwhe::Rigid> poses = TestPoses(6, 3);
  const auto [blur, noise] = GENERATE(table<double, double>({{0.0, 0.0}, {0.8, 1.5}}));
  using Refinement = rwhe::DetectorOptions::CornerRefinement;
  Accuracy model, subpix;
  for (size_t v = 0; v < poses.size(); ++v) {
    rwhe::RenderOptions options;
    options.blur_sigma = blur;
    options.noise_sigma = noise;
    options.noise_seed = 100 + v;
    const cv::Mat gray = rwhe::RenderChessboard(cam, board, poses[v], options);
    const auto detector = rwhe::DetectorRegistry().Create("chessboard");
    rwhe::DetectorOptions detector_options;
    for (Refinement refinement : {Refinement::kModel, Refinement::kCornerSubPix}) {
      detector_options.corner_refinement = refinement;
      const rwhe::Detection d = detector->Detect(gray, board, detector_options);
      CAPTURE(v, blur, noise, d.reason);
      REQUIRE(d.found);
      Score(d, board, cam, poses[v], refinement == Refinement::kModel ? &model : &subpix);
    }
  }
  CAPTURE(blur, noise, model.rms(), model.max, subpix.rms(), subpix.max);
  CHECK(model.rms() < 0.012);
  CHECK(model.max < (blur > 0 ? 0.03 : 0.08));
  CHECK(model.max < subpix.max);
  CHECK(model.rms() < 0.35 * subpix.rms());
}

TEST_CASE("an occluder hides corners without changing the ids or pixels of the others",
          "[render][detector]") {
  // The same view with and without a card over part of the board: the
  // occluded detection keeps a subset of the ids, and its corners stay at
  // their projections; the corners the card covers are gone (ChArUco reads
  // a corner between two whole markers; an AprilTag corner is only kept
  // where the tag's sides still meet under the card's tip).
  for (const rwhe::BoardSpec& board : {CharucoBoard(), TagGrid()}) {
    const rwhe::Camera cam = TestCamera();
    const std::vector<rwhe::Rigid> poses = CodedPoses(board, 3, 5);
    REQUIRE(poses.size() == 3);
    rwhe::RenderOptions options;
    options.blur_sigma = 0.8;
    options.noise_sigma = 1.5;
    const rwhe::BoardPattern pattern = rwhe::BoardPattern::Make(board, options);
    int hidden_total = 0, lost_total = 0;
    for (size_t v = 0; v < poses.size(); ++v) {
      options.noise_seed = 40 + v;
      options.occluder.clear();
      const rwhe::Detection full =
          Detect(rwhe::RenderPattern(cam, pattern, poses[v], options), board);
      REQUIRE(full.found);
      REQUIRE(static_cast<int>(full.ids.size()) == board.NumCorners());

      const rwhe::Occluder occ = rwhe::SampleOccluder(board, 1000 + v);
      // The sampler's promise: 10-35% of the corners under the card.
      const std::vector<int> hidden = rwhe::HiddenCorners(board, occ.polygon);
      CHECK(hidden.size() >= 0.1 * board.NumCorners());
      CHECK(hidden.size() <= 0.35 * board.NumCorners());
      CHECK(rwhe::SampleOccluder(board, 1000 + v).polygon == occ.polygon);  // seeded
      options.occluder = occ.polygon;
      options.occluder_grey = occ.grey;
      const cv::Mat gray = rwhe::RenderPattern(cam, pattern, poses[v], options);
      // The card is there: its middle shows its grey (noise aside).
      Vec2 middle_px;
      Vec2 middle = Vec2::Zero();
      for (const Vec2& q : occ.polygon) middle += q / occ.polygon.size();
      REQUIRE(cam.Project(poses[v] * Vec3(middle.x(), middle.y(), 0), &middle_px));
      CHECK(std::abs(gray.at<uint8_t>(static_cast<int>(std::lround(middle_px.y())),
                                      static_cast<int>(std::lround(middle_px.x()))) -
                     occ.grey) < 8);

      const rwhe::Detection part = Detect(gray, board);
      CAPTURE(rwhe::BoardTypeName(board.type), v, part.reason);
      REQUIRE(part.found);
      const std::set<int> all(full.ids.begin(), full.ids.end());
      const std::set<int> hidden_set(hidden.begin(), hidden.end());
      for (int id : part.ids) {
        CHECK(all.count(id) == 1);
        if (board.type == rwhe::BoardType::kCharuco) CHECK(hidden_set.count(id) == 0);
      }
      const size_t slack =
          board.type == rwhe::BoardType::kAprilTag ? 4 : 0;  // a tag under the card's tip
      CHECK(part.ids.size() + hidden.size() <= full.ids.size() + slack);
      Accuracy acc;
      Score(part, board, cam, poses[v], &acc);
      CHECK(acc.max < 0.3);
      hidden_total += static_cast<int>(hidden.size());
      lost_total += static_cast<int>(full.ids.size() - part.ids.size());
    }
    CAPTURE(rwhe::BoardTypeName(board.type), hidden_total, lost_total);
    CHECK(lost_total >= hidden_total - (board.type == rwhe::BoardType::kAprilTag ? 4 : 0));
  }
}

TEST_CASE("rendering a coded board is deterministic, with or without an occluder", "[render]") {
  const rwhe::Camera cam = TestCamera();
  for (const rwhe::BoardSpec& board : {CharucoBoard(), TagGrid()}) {
    const std::vector<rwhe::Rigid> poses = CodedPoses(board, 1, 9);
    REQUIRE(poses.size() == 1);
    rwhe::RenderOptions options;
    options.supersample = 4;  // quicker; determinism does not depend on it
    options.noise_sigma = 1.5;
    options.blur_sigma = 0.8;
    options.noise_seed = 5;
    options.occluder = rwhe::SampleOccluder(board, 77).polygon;
    const cv::Mat a = rwhe::RenderBoard(cam, board, poses[0], options);
    const cv::Mat b = rwhe::RenderBoard(cam, board, poses[0], options);
    CHECK(cv::countNonZero(a != b) == 0);
    options.occluder.clear();
    const cv::Mat c = rwhe::RenderBoard(cam, board, poses[0], options);
    CHECK(cv::countNonZero(a != c) > 1000);
  }
}
