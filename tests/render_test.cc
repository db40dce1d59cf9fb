// The dataset generator's renderer (tools/make_dataset/render.h): its lens
// model is OpenCV's, and a corner detected in a rendered image lies where
// cv::projectPoints puts the board corner of the same id.
#include "render.h"

#include <catch2/catch.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <vector>

#include "rwhe/synthetic.h"
#include "test_util.h"

namespace {

using rwhe::Vec2;
using rwhe::Vec3;

// The make_dataset defaults, with the principal point off centre so that a
// swapped cx/cy or a centred assumption would show.
rwhe::LensCamera TestCamera() {
  return rwhe::LensCamera::Make(1024, 768, 900, 905, 517.3, 380.9,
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
  const rwhe::LensCamera cam = TestCamera();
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

cv::Mat CvK(const rwhe::LensCamera& cam) {
  cv::Mat k(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) k.at<double>(r, c) = cam.K(r, c);
  }
  return k;
}

std::vector<cv::Point2d> ProjectWithOpenCV(const rwhe::LensCamera& cam,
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

TEST_CASE("LensCamera projects like cv::projectPoints and inverts its distortion", "[render]") {
  const rwhe::LensCamera cam = TestCamera();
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
  rwhe::LensCamera folded = cam;
  folded.dist = {-0.9, 0.0, 0.0, 0.0, 0.0};
  CHECK_FALSE(folded.Check().empty());
}

TEST_CASE("corners detected in rendered views lie at their distorted projections", "[render]") {
  const rwhe::LensCamera cam = TestCamera();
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
  const rwhe::LensCamera cam = TestCamera();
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
  const rwhe::LensCamera cam = TestCamera();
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
