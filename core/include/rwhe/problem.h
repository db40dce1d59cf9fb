// The calibration problem every solver sees, always in the eye-in-hand form:
//   A_i = base_from_tool_i (robot),  B_i = cam_from_target_i (PnP),
//   unknowns X = tool_from_cam, Z = base_from_target, and A_i X B_i = Z.
// Eye-to-hand data arrive in the same form (see rwhe::Setup): the names below
// then stand for A_i = tool_from_base_i, X = base_from_cam, Z = tool_from_target.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rwhe/camera.h"
#include "rwhe/rigid.h"

namespace rwhe {

// Problem::camera is the camera of the raw corners; the pixels handed to
// solvers are already undistorted with its K (cv::undistortPoints(P = K)),
// so they follow camera->Pinhole(). Methods that refine the camera on raw
// pixels use camera->dist.
struct View {
  std::string name;        // image file name, or "pose <n>" for pose-only data
  int dataset_index = -1;  // the view's place in the dataset (-1: not from one)
  Rigid base_from_tool;    // A_i
  Rigid cam_from_target;   // B_i
  // Board corners seen in this view (empty for pose-only data). ids index the
  // board's corners; metrics and costs pair corners by id, never by position.
  std::vector<int> corner_ids;
  std::vector<Vec3> target_points;  // metres, target frame
  std::vector<Vec2> pixels;         // undistorted pixels (pinhole camera)
  std::vector<Vec2> raw_pixels;     // the same corners as detected (distorted)
};

struct Problem {
  std::vector<View> views;
  std::optional<Camera> camera;  // absent for pose-only data
  bool HasPixels() const { return camera.has_value(); }
};

// 1-sigma uncertainty of the unknowns: for each, the 6x6 covariance of the
// perturbation [dtheta; dt] with R = R_est * Exp(dtheta) (radians, about the
// estimate's own axes) and t = t_est + dt (metres, in the parent frame, i.e.
// the translation vector's own components).
using Mat6 = Eigen::Matrix<double, 6, 6>;
enum class UncertaintySource {
  kJacobian,   // sigma^2 (J^T J)^-1 at the optimum of a least-squares cost
  kJackknife,  // leave-one-view-out solves (core, rwhe/holdout.h)
};
const char* UncertaintySourceName(UncertaintySource s);  // "jacobian" / "jackknife"
using Vec6 = Eigen::Matrix<double, 6, 1>;
// `t` as the perturbation [dtheta; dt] of `center` in Uncertainty's
// convention: dtheta = Log(R_center^T R_t) (radians), dt = t_t - t_center.
Vec6 PerturbationOf(const Rigid& center, const Rigid& t);
struct Uncertainty {
  UncertaintySource source = UncertaintySource::kJacobian;
  Mat6 tool_from_cam = Mat6::Zero();
  std::optional<Mat6> base_from_target;  // absent when the method does not estimate Z
  // The variance of Estimate::board_scale, when the method fitted it.
  std::optional<double> board_scale_variance;
};

// The two unknowns. Solvers of the AX=XB kind leave base_from_target empty;
// core fills it with the chordal average of A_i X B_i for the AXZB metrics.
struct Estimate {
  Rigid tool_from_cam = Rigid::Identity();
  std::optional<Rigid> base_from_target;
  // Set by methods that also refine the camera (K, and the distortion when
  // asked); metrics still use the problem's camera, for all methods alike.
  std::optional<Camera> refined_camera;
  // Least-squares methods may fill this from their Jacobian at the optimum;
  // core fills it by the jackknife for the others.
  std::optional<Uncertainty> uncertainty;
  // Methods that estimate the pixel noise (ceres.rp1_ml): the sigma, in
  // pixels, they settled at.
  std::optional<double> pixel_sigma;
  // Methods that correct the robot poses (ceres.rp1_ml): each view's
  // correction N_i (yaw, pitch, roll in radians, x, y, z in metres), in the
  // problem's view order. As SolverOptions::initial, one per view of the
  // problem solved starts the corrections there (the held-out folds pass the
  // full solve's, less the left-out views'); otherwise they start at the
  // prior's mean.
  std::vector<Vec6> robot_pose_corrections;
  // With SolverOptions::fit_board_scale, the methods that can fit it
  // (ceres.*): the board's scale s, its true size over the size its views
  // were computed with (the manifest's). The views' target points and camera
  // translations are then s times too small: the estimate holds for the
  // problem ScaleBoard(problem, s). Absent: not fitted (s = 1 assumed).
  std::optional<double> board_scale;
};

// Relative motion of consecutive views i -> j = i + 1:
//   A_ij = inv(A_j) A_i  (tool_j_from_tool_i),  B_ij = B_j inv(B_i)  (cam_j_from_cam_i)
// so that A_ij X = X B_ij.
struct Motion {
  int i = 0;
  int j = 0;
  Rigid tool_j_from_tool_i;  // A_ij
  Rigid cam_j_from_cam_i;    // B_ij
};
std::vector<Motion> ConsecutiveMotions(const Problem& problem);

// The problem with a board s times the size its views were computed with
// (s > 0): every view's target points and cam_from_target translation times
// s (PnP on points s W gives the rotation of PnP on W and s times its
// translation); pixels, robot poses and the camera unchanged.
Problem ScaleBoard(const Problem& problem, double s);

// Z from X alone: chordal mean of base_from_tool_i * X * cam_from_target_i.
Rigid AverageBaseFromTarget(const Problem& problem, const Rigid& tool_from_cam);

}  // namespace rwhe
