// Board detectors: stateless frontends that turn one grayscale image into
// corner ids, sub-pixel (distorted, raw) pixels and target-frame points.
// PnP lives in core and is shared by every frontend.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/registry.h"
#include "rwhe/rigid.h"

namespace rwhe {

struct Detection {
  bool found = false;
  std::string reason;             // why not found
  std::vector<int> ids;           // board corner ids
  std::vector<Vec2> pixels;       // raw image pixels (distorted)
  std::vector<Vec3> target_points;  // metres, target frame
};

struct DetectorOptions {
  bool use_sb = false;  // chessboard: cv::findChessboardCornersSB (slower)
  // Half-window of cornerSubPix as a fraction of the imaged square side,
  // clamped so the window never reaches past half a square.
  double subpix_window_fraction = 0.3;
};

class Detector {
 public:
  virtual ~Detector() = default;
  Detector() = default;
  Detector(const Detector&) = delete;
  Detector& operator=(const Detector&) = delete;
  virtual Detection Detect(const cv::Mat& gray, const BoardSpec& board,
                           const DetectorOptions& options) const = 0;
};

Registry<Detector>& DetectorRegistry();

#define RWHE_REGISTER_DETECTOR(Class, name) \
  RWHE_REGISTER_IN(::rwhe::DetectorRegistry(), ::rwhe::Detector, Class, name)

}  // namespace rwhe
