// The two stages made linear in the views (issue 23): the camera stage's
// Zhang fit (CalibrateFromViews, CheckKnownCamera: calibrateCamera's
// Levenberg-Marquardt with its normal equations solved through the Schur
// complement of the views' poses) against cv::calibrateCamera on the same
// corners, and the outlier screening's leave-one-out (rwhe.li's normal
// equations less each view's terms) against a solve per fold.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>
#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/holdout.h"
#include "rwhe/noise.h"
#include "rwhe/outliers.h"
#include "rwhe/pipeline.h"
#include "rwhe/prepare.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/study.h"
#include "test_util.h"

namespace {

using rwhe::BoardView;
using rwhe::Camera;
using rwhe::Problem;
using rwhe::Vec2;
using rwhe::Vec3;

const Camera kCamera =
    Camera::Make(1280, 960, 1000.0, 1003.0, 645.0, 476.0, {-0.21, 0.09, 0.0012, -0.0007, -0.01});

// n views of a 9x6 board through `camera` (distortion included), corners
// with Gaussian noise of `noise_px`.
std::vector<BoardView> DistortedViews(int n, uint64_t seed, const Camera& camera, double noise_px) {
  rwhe::SceneSpec spec;
  spec.num_views = n;
  spec.seed = seed;
  spec.camera = camera.Pinhole();
  const Problem p = rwhe::MakeSyntheticProblem(spec);
  std::mt19937_64 rng(seed + 1000);
  std::normal_distribution<double> gauss(0.0, noise_px);
  std::vector<BoardView> views;
  for (size_t i = 0; i < p.views.size(); ++i) {
    BoardView bv;
    bv.index = i;
    for (size_t k = 0; k < p.views[i].target_points.size(); ++k) {
      Vec2 px;
      REQUIRE(camera.Project(p.views[i].cam_from_target * p.views[i].target_points[k], &px));
      bv.ids.push_back(p.views[i].corner_ids[k]);
      bv.target_points.push_back(p.views[i].target_points[k]);
      bv.raw_pixels.push_back(px + Vec2(gauss(rng), gauss(rng)));
    }
    views.push_back(bv);
  }
  REQUIRE(static_cast<int>(views.size()) == n);
  return views;
}

// BoardViews of a prepared problem's views (their detected corners).
std::vector<BoardView> ViewsOf(const Problem& p) {
  std::vector<BoardView> views;
  for (size_t i = 0; i < p.views.size(); ++i) {
    views.push_back({i, p.views[i].corner_ids, p.views[i].raw_pixels, p.views[i].target_points});
  }
  return views;
}

struct CvFit {
  Camera camera;
  double rms = 0;
};

// cv::calibrateCamera itself, as the camera stage called it before.
CvFit OpenCvFit(const std::vector<BoardView>& views, int width, int height, int flags,
                const Camera* guess = nullptr) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (const BoardView& v : views) {
    object.emplace_back();
    image.emplace_back();
    for (const Vec3& p : v.target_points) object.back().emplace_back(p.x(), p.y(), p.z());
    for (const Vec2& q : v.raw_pixels) image.back().emplace_back(q.x(), q.y());
  }
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F), dist;
  if (guess) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) K.at<double>(r, c) = guess->K(r, c);
    dist = cv::Mat(guess->dist, true);
  }
  std::vector<cv::Mat> rvecs, tvecs;
  CvFit fit;
  fit.rms = cv::calibrateCamera(object, image, cv::Size(width, height), K, dist, rvecs, tvecs,
                                flags | cv::CALIB_USE_LU);
  // With CALIB_RATIONAL_MODEL OpenCV returns 14 terms, the last 6 zero.
  std::vector<double> d(dist.begin<double>(), dist.end<double>());
  if (d.size() == 14) {
    for (size_t k = 8; k < 14; ++k) CHECK(d[k] == 0.0);
    d.resize(8);
  }
  fit.camera = Camera::Make(width, height, K.at<double>(0, 0), K.at<double>(1, 1),
                            K.at<double>(0, 2), K.at<double>(1, 2), d);
  return fit;
}

// The largest relative difference of fx fy cx cy, and the largest absolute
// one of the distortion terms.
struct Difference {
  double k_rel = 0;
  double dist_abs = 0;
};
Difference Compare(const Camera& a, const Camera& b) {
  Difference d;
  const double av[4] = {a.fx(), a.fy(), a.cx(), a.cy()};
  const double bv[4] = {b.fx(), b.fy(), b.cx(), b.cy()};
  for (int k = 0; k < 4; ++k) d.k_rel = std::max(d.k_rel, std::abs(av[k] / bv[k] - 1));
  REQUIRE(a.dist.size() == b.dist.size());
  for (size_t k = 0; k < a.dist.size(); ++k) {
    d.dist_abs = std::max(d.dist_abs, std::abs(a.dist[k] - b.dist[k]));
  }
  return d;
}

void CheckSameFit(const std::string& what, const std::vector<BoardView>& views, int width,
                  int height) {
  const rwhe::CameraCalibration cal = rwhe::CalibrateFromViews(views, width, height, what);
  const CvFit cv_fit = OpenCvFit(views, width, height, 0);
  const Difference d = Compare(cal.camera, cv_fit.camera);
  INFO(what << ": " << views.size() << " views; fx " << cal.camera.fx() << " (OpenCV "
            << cv_fit.camera.fx() << "), K relative difference " << d.k_rel
            << ", distortion difference " << d.dist_abs << ", rms " << cal.rms_px << " (OpenCV "
            << cv_fit.rms << ")");
  CHECK(d.k_rel < 1e-8);
  CHECK(d.dist_abs < 1e-7);
  CHECK(std::abs(cal.rms_px / cv_fit.rms - 1) < 1e-9);
  if (cal.reduced) {
    const CvFit cv_reduced = OpenCvFit(views, width, height, cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3);
    const Difference r = Compare(*cal.reduced, cv_reduced.camera);
    INFO("reduced model (k2 = k3 = 0): K relative difference " << r.k_rel);
    CHECK(r.k_rel < 1e-8);
    CHECK(r.dist_abs < 1e-7);
  }
}

}  // namespace

TEST_CASE("camera stage: the Schur-complement Zhang fit gives cv::calibrateCamera's camera",
          "[camera_scaling]") {
  SECTION("40 views of a known camera, 0.2 px noise") {
    const std::vector<BoardView> views = DistortedViews(40, 3, kCamera, 0.2);
    CheckSameFit("known K", views, kCamera.width, kCamera.height);
    // And the camera it recovers is the one that made the corners.
    const rwhe::CameraCalibration cal =
        rwhe::CalibrateFromViews(views, kCamera.width, kCamera.height, "known K");
    CHECK(std::abs(cal.camera.fx() - kCamera.fx()) < 3 * cal.stddev[0] + 0.5);
    CHECK(std::abs(cal.camera.cx() - kCamera.cx()) < 3 * cal.stddev[2] + 0.5);
    CHECK(std::abs(cal.camera.dist[0] - kCamera.dist[0]) < 3 * cal.stddev[4] + 0.01);
    CHECK(cal.rms_px > 0.15);
    CHECK(cal.rms_px < 0.3);
  }
  SECTION("8 views: weak, so the reduced model is fitted too") {
    const std::vector<BoardView> views = DistortedViews(8, 5, kCamera, 0.3);
    const rwhe::CameraCalibration cal =
        rwhe::CalibrateFromViews(views, kCamera.width, kCamera.height, "weak");
    REQUIRE(cal.reduced);
    CHECK(cal.reduced->dist[1] == 0.0);
    CHECK(cal.reduced->dist[4] == 0.0);
    CheckSameFit("weak", views, kCamera.width, kCamera.height);
  }
  SECTION("the shipped sim_chessboard's detections") {
    const std::string manifest =
        std::string(RWHE_SOURCE_DIR) + "/datasets/sim_chessboard/dataset.yaml";
    const rwhe::Dataset d = rwhe::LoadDataset(manifest);
    CheckSameFit("sim_chessboard", ViewsOf(rwhe_test::UncheckedProblem(manifest)), d.image_width,
                 d.image_height);
  }
}

TEST_CASE("camera stage: a known camera's refit is calibrateCamera's from the given camera",
          "[camera_scaling]") {
  for (const bool rational : {false, true}) {
    // The rational model's views come from a rational lens (a 5-term
    // lens leaves its k4 k5 k6 a flat valley, where any two fits part).
    Camera truth = kCamera;
    if (rational) truth.dist = {0.6, -0.1, 0.0012, -0.0007, 0.02, 0.8, 0.05, 0.0};
    Camera given = truth;
    given.K(0, 0) *= 1.01;
    given.K(0, 2) += 4;
    if (rational) given.dist = {0.5, 0.0, 0.0, 0.0, 0.0, 0.7, 0.0, 0.0};
    const std::vector<BoardView> views = DistortedViews(20, 7, truth, 0.2);
    rwhe::KnownCamera known;
    known.camera = given;
    known.source = "test camera";
    rwhe::CameraCalibration cal = rwhe::UseKnownCamera(known, views);
    rwhe::CheckKnownCamera(views, true, &cal);
    REQUIRE(cal.refit);
    const CvFit cv_fit = OpenCvFit(
        views, given.width, given.height,
        cv::CALIB_USE_INTRINSIC_GUESS | (rational ? cv::CALIB_RATIONAL_MODEL : 0), &given);
    const Difference d = Compare(*cal.refit, cv_fit.camera);
    INFO((rational ? "rational" : "5-term")
         << " model: K relative difference " << d.k_rel << ", distortion difference " << d.dist_abs
         << "; fx " << cal.refit->fx() << " (OpenCV " << cv_fit.camera.fx() << "), k4 "
         << cal.refit->dist.back() << " (OpenCV " << cv_fit.camera.dist.back() << "), OpenCV rms "
         << cv_fit.rms);
    if (!rational) {
      CHECK(d.k_rel < 1e-8);
      CHECK(d.dist_abs < 1e-6);
    } else {
      // The rational model's numerator and denominator trade along a flat
      // valley that neither fit leaves in its 30 iterations (OpenCV's own
      // fx moves 2e-4 by 1000), where rounding parts them: measured 1.1e-6
      // relative in K.
      CHECK(d.k_rel < 1e-5);
      CHECK(std::abs(cal.refit->fx() - cv_fit.camera.fx()) < 0.01);
    }
  }
}

// The study's datasets and kuka_3 (detection takes a while: run by name).
TEST_CASE("camera stage: the shared datasets' cameras are calibrateCamera's",
          "[.][camera_scaling_shared]") {
  for (const std::string name : {"kuka_1", "kuka_3", "CS_synthetic_1", "CS_synthetic_3"}) {
    if (!rwhe_test::RequireShared(name)) return;
    const std::string manifest = rwhe_test::SharedDataset(name);
    const rwhe::Dataset d = rwhe::LoadDataset(manifest);
    const std::vector<BoardView> views = ViewsOf(rwhe_test::UncheckedProblem(manifest));
    const rwhe::CameraCalibration cal =
        rwhe::CalibrateFromViews(views, d.image_width, d.image_height, name);
    const CvFit cv_fit = OpenCvFit(views, d.image_width, d.image_height, 0);
    const Difference diff = Compare(cal.camera, cv_fit.camera);
    WARN(name << ": " << views.size() << " views, fx " << cal.camera.fx() << " fy "
              << cal.camera.fy() << " cx " << cal.camera.cx() << " cy " << cal.camera.cy()
              << "; K relative difference to calibrateCamera " << diff.k_rel << ", distortion "
              << diff.dist_abs << ", rms " << cal.rms_px << " vs " << cv_fit.rms << " (relative "
              << std::abs(cal.rms_px / cv_fit.rms - 1) << ")");
    CHECK(diff.k_rel < 1e-6);
    CHECK(std::abs(cal.rms_px / cv_fit.rms - 1) < 1e-6);
  }
}

namespace {

Problem Scene(int views, uint64_t seed, double noise_px) {
  rwhe::SceneSpec spec;
  spec.num_views = views;
  spec.seed = seed;
  rwhe::StudyOptions o;
  rwhe::NoiseRng rng(99, 0, seed);
  return rwhe::NoisyProblem(rwhe::MakeSyntheticProblem(spec), noise_px, o, &rng);
}

Problem PoseOnly(Problem p) {
  p.camera.reset();
  for (rwhe::View& v : p.views) {
    v.corner_ids.clear();
    v.target_points.clear();
    v.pixels.clear();
    v.raw_pixels.clear();
  }
  return p;
}

// The first round's scores as a solve per fold gives them (LeaveOneViewOut
// of rwhe.li; outliers.cc's Score).
std::vector<double> ScoresBySolves(const Problem& p) {
  const rwhe::MethodResult full = rwhe::RunMethod("rwhe.li", p, std::nullopt);
  REQUIRE(full.status == rwhe::MethodStatus::kOk);
  const rwhe::HoldoutResult h = rwhe::LeaveOneViewOut("rwhe.li", p, *full.estimate);
  std::vector<double> scores;
  for (const rwhe::HeldOutView& v : h.views) {
    if (!v.solved) {
      scores.push_back(rwhe::kNaN);
    } else if (p.HasPixels() && v.axzb.corners > 0) {
      scores.push_back(v.axzb.rrmse_px);
    } else {
      const double distance_mm = 1e3 * p.views[v.view].cam_from_target.translation().norm();
      scores.push_back(std::hypot(v.axzb.mm, rwhe::Rad(v.axzb.deg) * distance_mm));
    }
  }
  return scores;
}

// ScreenViews' rule with a solve per fold (as it was before the sums): the
// names of the views dropped, in order.
std::vector<std::string> DroppedBySolves(Problem p) {
  const rwhe::ScreenOptions o;
  const size_t max_drop = static_cast<size_t>(std::floor(o.max_fraction * p.views.size()));
  std::vector<std::string> dropped;
  while (true) {
    const std::vector<double> scores = ScoresBySolves(p);
    std::vector<double> finite;
    for (double v : scores)
      if (std::isfinite(v)) finite.push_back(v);
    std::vector<double> sorted = finite, dev;
    std::sort(sorted.begin(), sorted.end());
    const size_t m = sorted.size() / 2;
    const double median = sorted.size() % 2 ? sorted[m] : 0.5 * (sorted[m - 1] + sorted[m]);
    for (double v : finite) dev.push_back(std::abs(v - median));
    std::sort(dev.begin(), dev.end());
    const double mad = dev.size() % 2 ? dev[m] : 0.5 * (dev[m - 1] + dev[m]);
    const double threshold =
        std::max(std::max(o.floor, median + o.k_mad * 1.4826 * mad), o.ratio * median);
    size_t worst = 0;
    for (size_t i = 1; i < scores.size(); ++i)
      if (!(scores[i] <= scores[worst])) worst = i;
    if (!(scores[worst] > threshold) || dropped.size() >= max_drop ||
        static_cast<int>(p.views.size()) <= o.min_views) {
      return dropped;
    }
    dropped.push_back(p.views[worst].name);
    p = rwhe::WithoutView(p, worst);
  }
}

}  // namespace

TEST_CASE("screening: rwhe.li's leave-one-out sums give a solve per fold's scores",
          "[camera_scaling][outliers]") {
  for (const bool pose_only : {false, true}) {
    Problem p = Scene(40, 21, 0.3);
    p.views[7].base_from_tool.pretranslate(Vec3(0.01, 0.0, 0.0));
    if (pose_only) p = PoseOnly(p);
    const std::vector<double> expected = ScoresBySolves(p);
    const rwhe::ScreenResult s = rwhe::ScreenViews(p);
    REQUIRE(s.scores.size() == expected.size());
    double worst = 0;
    for (size_t i = 0; i < expected.size(); ++i) {
      worst = std::max(worst, std::abs(s.scores[i] / expected[i] - 1));
    }
    INFO((pose_only ? "pose-only" : "pixels") << ": largest relative score difference " << worst);
    CHECK(worst < 1e-8);
    REQUIRE(s.outliers.size() == 1);
    CHECK(s.outliers[0].name == p.views[7].name);
  }
}

TEST_CASE("screening: 200 views lose the views a solve per fold drops, the planted ones among them",
          "[camera_scaling][outliers]") {
  for (const bool pose_only : {false, true}) {
    Problem p = Scene(200, 33, 0.3);
    const std::vector<size_t> planted = {11, 57, 140};
    p.views[11].base_from_tool.pretranslate(Vec3(0.0, 0.012, 0.0));
    p.views[57].base_from_tool.rotate(Eigen::AngleAxisd(rwhe::Rad(1.0), Vec3::UnitX()));
    p.views[140].base_from_tool.pretranslate(Vec3(0.008, 0.0, 0.006));
    if (pose_only) p = PoseOnly(p);
    const rwhe::ScreenResult s = rwhe::ScreenViews(p);
    std::vector<std::string> dropped;
    for (const rwhe::OutlierView& o : s.outliers) dropped.push_back(o.name);
    INFO((pose_only ? "pose-only" : "pixels") << ", note: " << s.note);
    // The same views, in the same order, as a solve per fold drops.
    CHECK(dropped == DroppedBySolves(p));
    CHECK(s.kept.views.size() == p.views.size() - dropped.size());
    // Among them the planted ones.
    for (size_t i : planted) {
      INFO("planted " << p.views[i].name);
      CHECK(std::count(dropped.begin(), dropped.end(), p.views[i].name) == 1);
    }
  }
}
