// The chessboard frontend's X-junction fit (plugins/detectors/chessboard/
// xjunction.h) on corners rendered with a known centre: supersampled
// (box-filtered) X-junctions with perspective-like skewed lines, Gaussian
// blur, a tone curve and 8-bit quantisation, against cv::cornerSubPix.
#include "xjunction.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

using namespace rwhe;

namespace {

struct Corner {
  cv::Point2d centre;
  double a1, a2;  // line angles (rad)
};

// 8-bit image of one X-junction: linear intensities 0.05 / 0.85, shaded,
// box-averaged over 8x8 sub-samples per pixel, blurred, then encoded with
// gamma 1/2.2 and quantised.
cv::Mat Render(const Corner& c, double blur, bool encode) {
  const int size = 64, sub = 8;
  cv::Mat linear(size, size, CV_64F);
  const cv::Point2d n1(-std::sin(c.a1), std::cos(c.a1)), n2(-std::sin(c.a2), std::cos(c.a2));
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      double sum = 0;
      for (int j = 0; j < sub; ++j) {
        for (int i = 0; i < sub; ++i) {
          const cv::Point2d p(x - 0.5 + (i + 0.5) / sub, y - 0.5 + (j + 0.5) / sub);
          const cv::Point2d d = p - c.centre;
          const bool white = (n1.dot(d) > 0) == (n2.dot(d) > 0);
          sum += white ? 0.85 : 0.05;
        }
      }
      linear.at<double>(y, x) = sum / (sub * sub) * (1.0 + 0.002 * (x - 32));  // shading
    }
  }
  if (blur > 0) cv::GaussianBlur(linear, linear, cv::Size(0, 0), blur);
  cv::Mat out(size, size, CV_8U);
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const double v =
          encode ? std::pow(linear.at<double>(y, x), 1 / 2.2) : linear.at<double>(y, x);
      out.at<uchar>(y, x) = cv::saturate_cast<uchar>(std::lround(255 * v));
    }
  }
  return out;
}

cv::Point2d Direction(double a) { return cv::Point2d(std::cos(a), std::sin(a)); }

// Trial t of the render tests: lines ~90 deg apart, skewed by up to +-23
// deg each, as under perspective, the blur cycling through 0.6-1.0 px, and
// the start where the classic detector's cornerSubPix would leave it.
struct RenderTrial {
  Corner corner;
  double blur;
  cv::Mat image;
  cv::Point2d start;
};
RenderTrial MakeRenderTrial(int t, std::mt19937* rng) {
  std::uniform_real_distribution<double> offset(-0.5, 0.5), angle(-0.4, 0.4);
  RenderTrial r{
      {cv::Point2d(32 + offset(*rng), 32 + offset(*rng)), angle(*rng), M_PI / 2 + angle(*rng)},
      0.6 + 0.1 * (t % 5),
      {},
      {}};
  r.image = Render(r.corner, r.blur, true);
  std::vector<cv::Point2f> start{cv::Point2f(r.corner.centre + cv::Point2d(0.3, -0.2))};
  cv::cornerSubPix(r.image, start, cv::Size(8, 8), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
  r.start = cv::Point2d(start[0]);
  return r;
}

}  // namespace

TEST_CASE("the X-junction fit finds rendered corners to a few thousandths of a pixel",
          "[detector][chessboard][xjunction]") {
  std::mt19937 rng(11);
  double worst_fit = 0, sum_fit = 0, sum_subpix = 0;
  const int trials = 40;
  for (int t = 0; t < trials; ++t) {
    const RenderTrial trial = MakeRenderTrial(t, &rng);
    const Corner& c = trial.corner;
    const double blur = trial.blur;
    const cv::Point2d subpix = trial.start;
    const XJunctionFit fit =
        FitXJunction(trial.image, GammaCurve(2.2), subpix, Direction(c.a1), Direction(c.a2), 12.0);
    INFO("trial " << t << ": centre " << c.centre << " blur " << blur);
    REQUIRE(fit.ok);
    const double error = cv::norm(fit.corner - c.centre);
    worst_fit = std::max(worst_fit, error);
    sum_fit += error * error;
    sum_subpix += std::pow(cv::norm(subpix - c.centre), 2);
    // The fitted blur: the Gaussian's sigma times sqrt(2) (erf's scale),
    // widened a little by the pixel box.
    CHECK(fit.blur > blur * std::sqrt(2.0) * 0.9);
    CHECK(fit.blur < blur * std::sqrt(2.0) * 1.2);
    // The misfit left: erf(d1) erf(d2) is the exact blurred junction only
    // for perpendicular lines (measured up to 0.038 of the contrast here).
    CHECK(fit.relative_rms < 0.05);
  }
  const double rms_fit = std::sqrt(sum_fit / trials), rms_subpix = std::sqrt(sum_subpix / trials);
  INFO("rms: fit " << rms_fit << " px, cornerSubPix " << rms_subpix << " px; worst fit "
                   << worst_fit);
  // Measured: fit 0.0070 px rms (worst 0.023), cornerSubPix 0.032 px.
  CHECK(rms_fit < 0.01);
  CHECK(worst_fit < 0.03);
  CHECK(rms_fit < 0.3 * rms_subpix);
}

TEST_CASE("the X-junction fit refuses what it cannot fit", "[detector][chessboard][xjunction]") {
  const Corner c{cv::Point2d(32.2, 31.7), 0.1, M_PI / 2 - 0.1};
  const cv::Mat image = Render(c, 0.7, true);
  const ToneCurve tone = GammaCurve(2.2);
  // A disc that leaves the image.
  CHECK_FALSE(
      FitXJunction(image, tone, cv::Point2d(5, 32), Direction(c.a1), Direction(c.a2), 12.0).ok);
  // A flat patch: no corner to find.
  const cv::Mat flat(64, 64, CV_8U, cv::Scalar(128));
  CHECK_FALSE(
      FitXJunction(flat, tone, cv::Point2d(32, 32), Direction(0), Direction(M_PI / 2), 10.0).ok);
  // A start far from the corner: the fit would have to move more than a
  // quarter of its radius.
  CHECK_FALSE(
      FitXJunction(image, tone, cv::Point2d(26, 37), Direction(c.a1), Direction(c.a2), 12.0).ok);
  // The right start: found.
  const XJunctionFit fit =
      FitXJunction(image, tone, cv::Point2d(32.5, 31.5), Direction(c.a1), Direction(c.a2), 12.0);
  REQUIRE(fit.ok);
  CHECK(cv::norm(fit.corner - c.centre) < 0.01);
}

// The first test's corners (same renders and starts), the rms and worst
// error with more digits: a kernel change should leave them alone.
//   rwhe_tests "[xjunction][measure]" -s
TEST_CASE("X-junction fit accuracy on the renders", "[.][measure][xjunction]") {
  std::mt19937 rng(11);
  double worst = 0, sum = 0, iterations = 0;
  const int trials = 40;
  for (int t = 0; t < trials; ++t) {
    const RenderTrial trial = MakeRenderTrial(t, &rng);
    const Corner& c = trial.corner;
    const XJunctionFit fit = FitXJunction(trial.image, GammaCurve(2.2), trial.start,
                                          Direction(c.a1), Direction(c.a2), 12.0);
    REQUIRE(fit.ok);
    const double error = cv::norm(fit.corner - c.centre);
    worst = std::max(worst, error);
    sum += error * error;
    iterations += fit.iterations;
  }
  std::printf("X-junction renders: %d corners, rms %.6f px, worst %.6f px, %.2f iterations\n",
              trials, std::sqrt(sum / trials), worst, iterations / trials);
}

// Sharp renders (no blur but the pixel box): the fitted blur shrinks
// below half a pixel over the steps, where the model's erf profile is far
// from the box-filtered edge. Measured: rms 0.0174 px, worst 0.072 px,
// blurs up to 0.46 px (the same with J^T J evaluated at every step).
TEST_CASE("the X-junction fit finds sharp rendered corners", "[detector][chessboard][xjunction]") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> offset(-0.5, 0.5), angle(-0.4, 0.4);
  double worst = 0, sum = 0, blur = 0;
  const int trials = 20;
  for (int t = 0; t < trials; ++t) {
    const Corner c{cv::Point2d(32 + offset(rng), 32 + offset(rng)), angle(rng),
                   M_PI / 2 + angle(rng)};
    const cv::Mat image = Render(c, 0.0, true);
    const XJunctionFit fit = FitXJunction(image, GammaCurve(2.2), c.centre + cv::Point2d(0.2, -0.1),
                                          Direction(c.a1), Direction(c.a2), 12.0);
    INFO("trial " << t << ": centre " << c.centre);
    REQUIRE(fit.ok);
    const double error = cv::norm(fit.corner - c.centre);
    worst = std::max(worst, error);
    sum += error * error;
    blur = std::max(blur, fit.blur);
  }
  const double rms = std::sqrt(sum / trials);
  INFO("rms " << rms << " px, worst " << worst << " px, largest blur " << blur << " px");
  CHECK(rms < 0.025);
  CHECK(worst < 0.1);
  CHECK(blur < 0.6);
}
