// A view's image with the board's corners where the detector found them and
// where a calibration puts them, and the error between the two as a vector
// drawn longer by a stated factor, for the report (rwhe/report/
// calibration_report.h). Drawn with OpenCV.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "rwhe/rigid.h"

namespace rwhe {

// One corner in the image's own pixels (distorted, as detected).
struct CornerPair {
  Vec2 detected;
  Vec2 reprojected;
};

// The factor for the error vectors of a set of views: a 1-2-5 number with
// which the 95th percentile of `error_lengths_px` is drawn no longer than
// target_px image pixels (1 when there is no error to draw).
double ErrorVectorScale(std::vector<double> error_lengths_px, double target_px);

// A copy of `image` (gray or BGR) reduced to at most max_width pixels wide,
// in colour, with each detected corner as a green circle, its reprojection
// as a red cross and the error (reprojected - detected) times `scale` as a
// yellow line from the detected corner; a legend box at the bottom left
// names the marks, the factor, and gives a scale bar of a round error in px.
cv::Mat DrawCornerErrors(const cv::Mat& image, const std::vector<CornerPair>& corners, double scale,
                         int max_width);

// JPEG bytes of an 8-bit image (quality 0..100); PNG bytes.
std::string EncodeJpeg(const cv::Mat& image, int quality = 85);
std::string EncodePng(const cv::Mat& image);

}  // namespace rwhe
