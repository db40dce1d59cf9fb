// Test helpers shared by the classical hand-eye tests: OpenCV's hand-eye
// calls made directly on a problem's views (no rwhe adapter between), and
// pose-only problems built from camera poses, exact or perturbed.
#pragma once

#include <opencv2/calib3d.hpp>
#include <random>
#include <string>
#include <vector>

#include "rwhe/problem.h"
#include "rwhe/rigid.h"

namespace rwhe_test {

inline cv::Mat CvRotation(const rwhe::Rigid& t) {
  cv::Mat r(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.at<double>(i, j) = t.linear()(i, j);
  return r;
}
inline cv::Mat CvTranslation(const rwhe::Rigid& t) {
  cv::Mat v(3, 1, CV_64F);
  for (int i = 0; i < 3; ++i) v.at<double>(i) = t.translation()(i);
  return v;
}
inline rwhe::Rigid RigidFromCv(const cv::Mat& r, const cv::Mat& t) {
  rwhe::Mat3 rotation;
  rwhe::Vec3 translation;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) rotation(i, j) = r.at<double>(i, j);
    translation(i) = t.at<double>(i);
  }
  return rwhe::MakeRigid(rotation, translation);
}

// cv::calibrateHandEye called directly: R_gripper2base = base_from_tool,
// R_target2cam = cam_from_target, R_cam2gripper = tool_from_cam.
inline rwhe::Rigid DirectHandEye(const rwhe::Problem& problem,
                                 cv::HandEyeCalibrationMethod method) {
  std::vector<cv::Mat> r_g2b, t_g2b, r_t2c, t_t2c;
  for (const rwhe::View& v : problem.views) {
    r_g2b.push_back(CvRotation(v.base_from_tool));
    t_g2b.push_back(CvTranslation(v.base_from_tool));
    r_t2c.push_back(CvRotation(v.cam_from_target));
    t_t2c.push_back(CvTranslation(v.cam_from_target));
  }
  cv::Mat r, t;
  cv::calibrateHandEye(r_g2b, t_g2b, r_t2c, t_t2c, r, t, method);
  return RigidFromCv(r, t);
}

// Pose-only problem from camera poses around the target: exact robot poses
// A_i = Z inv(B_i) inv(X) close the loop A_i X B_i = Z.
inline rwhe::Problem ProblemFromCameraPoses(const std::vector<rwhe::Rigid>& target_from_cam,
                                            const rwhe::Rigid& tool_from_cam,
                                            const rwhe::Rigid& base_from_target) {
  rwhe::Problem problem;
  for (size_t i = 0; i < target_from_cam.size(); ++i) {
    rwhe::View v;
    v.name = "pose " + std::to_string(i + 1);
    v.cam_from_target = target_from_cam[i].inverse();
    v.base_from_tool = base_from_target * target_from_cam[i] * tool_from_cam.inverse();
    problem.views.push_back(v);
  }
  return problem;
}

// Perturbs every A_i and B_i by a random rigid motion: rotation about a
// random axis with N(0, rotation_sigma) per component, translation
// N(0, translation_sigma) per component.
inline rwhe::Problem WithPoseNoise(rwhe::Problem problem, double rotation_sigma,
                                   double translation_sigma, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  auto noise = [&]() {
    const rwhe::Vec3 w(gauss(rng), gauss(rng), gauss(rng));
    const rwhe::Vec3 t(gauss(rng), gauss(rng), gauss(rng));
    return rwhe::MakeRigid(rwhe::RotationFromAxisAngle(rotation_sigma * w), translation_sigma * t);
  };
  for (rwhe::View& v : problem.views) {
    v.base_from_tool = v.base_from_tool * noise();
    v.cam_from_target = noise() * v.cam_from_target;
  }
  return problem;
}

}  // namespace rwhe_test
