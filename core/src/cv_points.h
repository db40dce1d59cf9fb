// Eigen points and matrices as OpenCV takes them (internal to core/src).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "rwhe/linalg.h"

namespace rwhe {

inline std::vector<cv::Point3f> ToCv(const std::vector<Vec3>& pts) {
  std::vector<cv::Point3f> out;
  for (const Vec3& p : pts) out.emplace_back(p.x(), p.y(), p.z());
  return out;
}

inline std::vector<cv::Point2f> ToCv(const std::vector<Vec2>& pts) {
  std::vector<cv::Point2f> out;
  for (const Vec2& p : pts) out.emplace_back(p.x(), p.y());
  return out;
}

inline cv::Matx33d ToCv(const Mat3& k) {
  cv::Matx33d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = k(r, c);
  return m;
}

}  // namespace rwhe
