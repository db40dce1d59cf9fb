// RawPoses, CornerErrors and Rms (raw_corners.h).
#include "raw_corners.h"

#include <cmath>
#include <opencv2/calib3d.hpp>

#include "cv_points.h"

namespace rwhe {

// PnP through the full camera (distortion included) on the raw corners.
bool RawPose(const BoardView& bv, const Camera& camera, cv::Mat* rvec, cv::Mat* tvec) {
  const std::vector<cv::Point3f> object = ToCv(bv.target_points);
  const std::vector<cv::Point2f> image = ToCv(bv.raw_pixels);
  if (!cv::solvePnP(object, image, ToCv(camera.K), camera.dist, *rvec, *tvec, false,
                    cv::SOLVEPNP_IPPE)) {
    return false;
  }
  cv::solvePnPRefineLM(object, image, ToCv(camera.K), camera.dist, *rvec, *tvec);
  return cv::checkRange(*rvec) && cv::checkRange(*tvec);
}

// Reprojection error of each corner of each view through `camera` at the
// given poses.
std::vector<std::vector<double>> CornerErrors(const std::vector<BoardView>& views,
                                              const Camera& camera,
                                              const std::vector<cv::Mat>& rvecs,
                                              const std::vector<cv::Mat>& tvecs) {
  std::vector<std::vector<double>> errors(views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    std::vector<cv::Point2f> projected;
    cv::projectPoints(ToCv(views[v].target_points), rvecs[v], tvecs[v], ToCv(camera.K), camera.dist,
                      projected);
    for (size_t k = 0; k < projected.size(); ++k) {
      errors[v].push_back(cv::norm(
          projected[k] - cv::Point2f(views[v].raw_pixels[k].x(), views[v].raw_pixels[k].y())));
    }
  }
  return errors;
}

double Rms(const std::vector<std::vector<double>>& errors) {
  double sum = 0;
  size_t n = 0;
  for (const auto& view : errors)
    for (double e : view) sum += e * e, ++n;
  return n ? std::sqrt(sum / n) : kNaN;
}

// Each view's pose through `camera`; views where PnP fails get a NaN pose
// (their corners then count as far).
void RawPoses(const std::vector<BoardView>& views, const Camera& camera,
              std::vector<cv::Mat>* rvecs, std::vector<cv::Mat>* tvecs) {
  rvecs->assign(views.size(), cv::Mat());
  tvecs->assign(views.size(), cv::Mat());
  for (size_t v = 0; v < views.size(); ++v) {
    cv::Mat r, t;
    if (!RawPose(views[v], camera, &r, &t)) {
      r = cv::Mat(3, 1, CV_64F, cv::Scalar(0));
      t = cv::Mat(3, 1, CV_64F, cv::Scalar(kNaN));
    }
    (*rvecs)[v] = r;
    (*tvecs)[v] = t;
  }
}

}  // namespace rwhe
