// RejectFarCorners, ViewPose, PoseFromPixels, ReverseCornerOrder and
// WithCamera (view_pose.h): from the detected corners to each view's pose.
#include "rwhe/view_pose.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <opencv2/calib3d.hpp>
#include <sstream>

#include "cv_points.h"
#include "raw_corners.h"

namespace rwhe {

bool RejectFarCorners(const Dataset& dataset, const Camera& camera, std::vector<BoardView>* views,
                      std::vector<DroppedView>* dropped, std::vector<CorrectedView>* corrected) {
  std::vector<cv::Mat> rvecs, tvecs;
  RawPoses(*views, camera, &rvecs, &tvecs);
  const std::vector<std::vector<double>> errors = CornerErrors(*views, camera, rvecs, tvecs);
  std::vector<double> all;
  for (const auto& view : errors)
    for (double e : view)
      if (std::isfinite(e)) all.push_back(e);
  if (all.empty()) return false;
  std::nth_element(all.begin(), all.begin() + all.size() / 2, all.end());
  const double sigma = 1.4826 * all[all.size() / 2] / std::sqrt(2.0);  // per axis
  const double limit_px = std::max(1.0, 10.0 * sigma);
  bool removed = false;
  std::vector<BoardView> kept_views;
  for (size_t v = 0; v < views->size(); ++v) {
    const BoardView& bv = (*views)[v];
    BoardView kept{bv.index, {}, {}, {}};
    double worst = 0;
    for (size_t k = 0; k < errors[v].size(); ++k) {
      if (!(errors[v][k] <= limit_px)) {
        worst = std::max(worst, errors[v][k]);
        continue;
      }
      kept.ids.push_back(bv.ids[k]);
      kept.raw_pixels.push_back(bv.raw_pixels[k]);
      kept.target_points.push_back(bv.target_points[k]);
    }
    if (kept.ids.size() < bv.ids.size()) {
      removed = true;
      std::ostringstream what;
      what << (bv.ids.size() - kept.ids.size()) << " corner(s) rejected: up to " << std::fixed
           << std::setprecision(1) << worst << " px from the calibrated camera's reprojection "
           << "(limit " << std::setprecision(2) << limit_px << " px)";
      if (kept.ids.size() < 4) {
        dropped->push_back({dataset.ViewName(bv.index), what.str() + "; fewer than 4 left"});
        continue;
      }
      corrected->push_back({dataset.ViewName(bv.index), what.str()});
    }
    kept_views.push_back(std::move(kept));
  }
  *views = std::move(kept_views);
  return removed;
}

bool PoseFromPixels(const std::vector<Vec3>& target_points, const std::vector<Vec2>& pixels,
                    const Mat3& K, Rigid* cam_from_target) {
  if (target_points.size() < 4 || target_points.size() != pixels.size()) return false;
  // Copied into cv::Mat buffers, which OpenCV allocates 64-byte aligned:
  // its SIMD loops round differently with the start address of the data, and
  // a std::vector's varies with the heap (and the thread), which moved the
  // study's results between thread counts.
  const cv::Mat object = cv::Mat(ToCv(target_points), true).reshape(3);
  const cv::Mat image = cv::Mat(ToCv(pixels), true).reshape(2);
  cv::Mat rvec, tvec;
  const cv::Mat no_dist;
  if (!cv::solvePnP(object, image, ToCv(K), no_dist, rvec, tvec, false, cv::SOLVEPNP_IPPE)) {
    return false;
  }
  cv::solvePnPRefineLM(object, image, ToCv(K), no_dist, rvec, tvec);
  const Vec3 aa(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  const Vec3 t(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  if (!aa.allFinite() || !t.allFinite()) return false;
  *cam_from_target = MakeRigid(RotationFromAxisAngle(aa), t);
  return true;
}

bool ViewPose(const BoardView& bv, const Camera& camera, View* view) {
  std::vector<cv::Point2f> undist;
  cv::undistortPoints(ToCv(bv.raw_pixels), undist, ToCv(camera.K), camera.dist, cv::noArray(),
                      ToCv(camera.K));
  std::vector<Vec2> pixels;
  for (const cv::Point2f& p : undist) pixels.emplace_back(p.x, p.y);
  if (!PoseFromPixels(bv.target_points, pixels, camera.K, &view->cam_from_target)) return false;
  view->corner_ids = bv.ids;
  view->target_points = bv.target_points;
  view->pixels = pixels;
  view->raw_pixels = bv.raw_pixels;
  return true;
}

BoardView ReverseCornerOrder(const BoardView& bv) {
  BoardView flipped = bv;
  std::reverse(flipped.raw_pixels.begin(), flipped.raw_pixels.end());
  return flipped;
}

Problem WithCamera(const Problem& problem, const Camera& camera) {
  Problem out = problem;
  out.camera = camera;
  for (View& v : out.views) {
    if (v.raw_pixels.empty()) continue;
    std::vector<cv::Point2f> undist;
    cv::undistortPoints(ToCv(v.raw_pixels), undist, ToCv(camera.K), camera.dist, cv::noArray(),
                        ToCv(camera.K));
    for (size_t k = 0; k < undist.size(); ++k) v.pixels[k] = Vec2(undist[k].x, undist[k].y);
  }
  return out;
}

}  // namespace rwhe
