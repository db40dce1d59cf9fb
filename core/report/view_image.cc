#include "rwhe/report/view_image.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace rwhe {
namespace {

// The largest of 1, 2, 5 times a power of ten that is at most v (v > 0).
double Round125Down(double v) {
  const double decade = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {5.0, 2.0, 1.0}) {
    if (m * decade <= v * (1 + 1e-12)) return m * decade;
  }
  return decade;
}

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

double ErrorVectorScale(std::vector<double> error_lengths_px, double target_px) {
  error_lengths_px.erase(std::remove_if(error_lengths_px.begin(), error_lengths_px.end(),
                                        [](double e) { return !std::isfinite(e) || e <= 0; }),
                         error_lengths_px.end());
  if (error_lengths_px.empty() || !(target_px > 0)) return 1.0;
  const size_t k = static_cast<size_t>(0.95 * (error_lengths_px.size() - 1));
  std::nth_element(error_lengths_px.begin(), error_lengths_px.begin() + k, error_lengths_px.end());
  const double p95 = error_lengths_px[k];
  return std::max(1.0, Round125Down(target_px / p95));
}

cv::Mat DrawCornerErrors(const cv::Mat& image, const std::vector<CornerPair>& corners, double scale,
                         int max_width) {
  if (image.empty()) throw std::invalid_argument("DrawCornerErrors: empty image");
  cv::Mat colour;
  if (image.channels() == 1) {
    cv::cvtColor(image, colour, cv::COLOR_GRAY2BGR);
  } else {
    colour = image.clone();
  }
  if (colour.depth() != CV_8U) colour.convertTo(colour, CV_8U);
  const double f = max_width > 0 && colour.cols > max_width ? double(max_width) / colour.cols : 1.0;
  if (f < 1.0) cv::resize(colour, colour, cv::Size(), f, f, cv::INTER_AREA);
  // Sub-pixel positions: OpenCV's drawing takes fixed-point coordinates
  // with `shift` fractional bits.
  constexpr int kShift = 4;
  const double one = 1 << kShift;
  // A pixel centre at (u, v) in the original image is at (u + 0.5) f - 0.5
  // in the reduced one.
  const auto at = [&](const Vec2& p) {
    return cv::Point(static_cast<int>(std::lround(((p.x() + 0.5) * f - 0.5) * one)),
                     static_cast<int>(std::lround(((p.y() + 0.5) * f - 0.5) * one)));
  };
  const cv::Scalar green(60, 200, 60), red(40, 40, 230), yellow(0, 230, 255);
  const int r = 2;
  for (const CornerPair& c : corners) {
    cv::circle(colour, at(c.detected), r * (1 << kShift), green, 1, cv::LINE_AA, kShift);
  }
  for (const CornerPair& c : corners) {
    const cv::Point p = at(c.reprojected);
    const int d = r * (1 << kShift);
    cv::line(colour, p - cv::Point(d, 0), p + cv::Point(d, 0), red, 1, cv::LINE_AA, kShift);
    cv::line(colour, p - cv::Point(0, d), p + cv::Point(0, d), red, 1, cv::LINE_AA, kShift);
  }
  for (const CornerPair& c : corners) {
    const Vec2 tip = c.detected + scale * (c.reprojected - c.detected);
    cv::line(colour, at(c.detected), at(tip), yellow, 1, cv::LINE_AA, kShift);
  }
  // Legend: the marks, the factor, and a bar whose length is a round error.
  const double bar_error = Round125Down(std::max(1e-9, 60.0 / (scale * f)));
  const int bar = static_cast<int>(std::lround(bar_error * scale * f));
  const std::string bar_text = "error x " + Number(scale) + ": bar = " + Number(bar_error) + " px";
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const double fs = 0.45;
  int base = 0;
  const int row1 = 108 + cv::getTextSize("reprojected", font, fs, 1, &base).width;
  const int row2 = 12 + bar + cv::getTextSize(bar_text, font, fs, 1, &base).width;
  const int box_w = std::max(row1, row2) + 8, box_h = 44;
  const cv::Rect box(4, colour.rows - box_h - 4, std::min(box_w, colour.cols - 8), box_h);
  if (box.width > 0 && box.y >= 0) {
    cv::Mat roi = colour(box);
    cv::Mat shade(roi.size(), roi.type(), cv::Scalar(30, 30, 30));
    cv::addWeighted(shade, 0.75, roi, 0.25, 0, roi);
    const int y0 = box.y + 17, y1 = box.y + 36;
    cv::circle(colour, cv::Point(box.x + 10, y0 - 4), 4, green, 1, cv::LINE_AA);
    cv::putText(colour, "detected", cv::Point(box.x + 18, y0), font, fs, cv::Scalar(235, 235, 235),
                1, cv::LINE_AA);
    const int cx = box.x + 100;
    cv::line(colour, cv::Point(cx - 4, y0 - 4), cv::Point(cx + 4, y0 - 4), red, 1, cv::LINE_AA);
    cv::line(colour, cv::Point(cx, y0 - 8), cv::Point(cx, y0), red, 1, cv::LINE_AA);
    cv::putText(colour, "reprojected", cv::Point(cx + 8, y0), font, fs, cv::Scalar(235, 235, 235),
                1, cv::LINE_AA);
    cv::line(colour, cv::Point(box.x + 6, y1 - 4), cv::Point(box.x + 6 + bar, y1 - 4), yellow, 2,
             cv::LINE_AA);
    cv::putText(colour, bar_text, cv::Point(box.x + 12 + bar, y1), font, fs,
                cv::Scalar(235, 235, 235), 1, cv::LINE_AA);
  }
  return colour;
}

std::string EncodeJpeg(const cv::Mat& image, int quality) {
  std::vector<unsigned char> buf;
  if (!cv::imencode(".jpg", image, buf, {cv::IMWRITE_JPEG_QUALITY, quality})) {
    throw std::runtime_error("EncodeJpeg: OpenCV could not encode the image");
  }
  return std::string(buf.begin(), buf.end());
}

std::string EncodePng(const cv::Mat& image) {
  std::vector<unsigned char> buf;
  if (!cv::imencode(".png", image, buf)) {
    throw std::runtime_error("EncodePng: OpenCV could not encode the image");
  }
  return std::string(buf.begin(), buf.end());
}

}  // namespace rwhe
