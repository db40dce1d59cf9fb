// Which robot poses to take (issue 25): the pose set whose calibration is
// predicted to be the most certain, and the next poses to add to a set.
//
// The prediction is first order, for ceres.rp1 (the board corners
// reprojected through the robot: r_ik = p_ik - K inv(X) inv(A_i) Z W_k,
// ../shared/reference/methods.md) under the study's noise model
// (noise_model.md): independent pixel noise of sigma_px on every corner and
// a robot pose error N_i per view (yaw, pitch, roll, x, y, z Gaussian,
// rwhe::RobotPoseNoise, on the base or the tool side: NoisyRobotPose).
// Linearised at the true X and Z, with J_i = dr_i / d(X, Z) and G_i =
// dr_i / dn_i, least squares gives
//   Cov(X, Z) = H^-1 (sum_i J_i^T (sigma_px^2 I + G_i S_n G_i^T) J_i) H^-1,
//   H = sum_i J_i^T J_i,
// the sandwich of a fit that takes the robot as exact while it is not (S_n
// the robot noise's covariance). X and Z are perturbed as problem.h's
// Uncertainty has it (R = R Exp(dtheta) about their own axes, t = t + dt).
//
// The criterion to minimise: trace(W Cov_X W), W = diag(L, L, L, 1, 1, 1),
// i.e. the sum of X's translation variance and its rotation variance times
// L^2, L the length at which a rotation error counts as a translation. By
// default L = 0: X's translation variance alone, the expected square of
// e_at. (Measured with tools/benchmark/bench_plan, N = 10, 20 seeds: e_at's
// median 0.51 mm at L = 0.001 m, 0.69 mm at 0.1 m, 0.80 mm at 1 m; random
// poses 0.88 mm; e_aR stays below random's at every L.)
//
//   rwhe::GeneratorOptions reach;  // camera, board, X, Z, distance/tilt/roll bounds
//   rwhe::PlanNoise noise;         // 0.5 px and the study's robot noise
//   rwhe::PosePlan plan = rwhe::PlanPoses(reach, noise, rwhe::PlanOptions{});
//   plan.poses[k].base_from_tool   // in path order
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rwhe/noise.h"
#include "rwhe/rigid.h"
#include "rwhe/sim/simulator.h"
#include "rwhe/study.h"

namespace rwhe {

// The noise the plan is made for.
struct PlanNoise {
  double pixel_sigma = 0.5;
  RobotPoseNoise robot_noise = RobotPoseNoise::Study();  // zero: an exact robot
  NoiseSide side = NoiseSide::kBase;
};

// One pose: the robot's base_from_tool and the board's pose in the camera
// there (the scene's cam_from_target).
struct PlannedPose {
  Rigid base_from_tool;
  Rigid cam_from_target;
};

// The predicted covariance of ceres.rp1's X and Z (12 x 12, X's rotation
// and translation then Z's, problem.h's tangent convention) on a pose set,
// and the criterion. ok false when the set does not determine X and Z
// (fewer than 3 views, or rotations about one axis only).
struct PosePrediction {
  bool ok = false;
  Eigen::Matrix<double, 12, 12> covariance = Eigen::Matrix<double, 12, 12>::Zero();
  double criterion = 0;  // trace(W Cov_X W), m^2
  Mat6 ToolFromCam() const { return covariance.topLeftCorner<6, 6>(); }
  Mat6 BaseFromTarget() const { return covariance.bottomRightCorner<6, 6>(); }
};

// The candidates of a plan: the first of `count` poses the sampler draws
// under scene's reach (seed), those that show the whole board edge_margin
// px inside the image.
std::vector<PlannedPose> ReachablePoses(const GeneratorOptions& scene, int count, uint64_t seed);

// A problem in the solvers' form at the poses, its pixels the exact
// projections (K, no distortion) of every board corner (the truth: scene.x, scene.z).
Problem ProblemAtPoses(const GeneratorOptions& scene, const std::vector<PlannedPose>& poses);

// The prediction on `poses` in the scene of `scene` (its camera's K, board,
// setup, X and Z in the solvers' form; distortion is not modelled).
// length_m: L of the criterion (0: X's translation only).
PosePrediction PredictPoseSet(const GeneratorOptions& scene, const PlanNoise& noise,
                              const std::vector<PlannedPose>& poses, double length_m = 0);

struct PlanOptions {
  int views = 10;
  // Candidates drawn from the reach (SamplePoses with `seed`, those that
  // show the whole board edge_margin px inside the image).
  int candidates = 1500;
  uint64_t seed = 1;
  double length_m = 0;      // L of the criterion; 0: the middle of the distance bounds
  int exchange_passes = 4;  // Fedorov exchange passes after the greedy start
};

struct PosePlan {
  std::string error;               // "" when the plan was made
  std::vector<PlannedPose> poses;  // in path order (a short tool path)
  PosePrediction prediction;
  int candidates = 0;  // drawn that show the whole board
  double path_m = 0;   // tool path length through the poses in order
  bool ok() const { return error.empty(); }
};

// N poses from the reach of `scene` (GeneratorOptions' distance, tilt and
// roll bounds, edge_margin) that minimise the criterion: greedy forward
// selection from the candidates, then exchange passes (each pose replaced
// by the candidate that lowers the criterion most, until none does), then
// ordered for a short tool path (nearest neighbour, then 2-opt; a rotation
// of 1 rad counts as the middle of the distance bounds in metres of path).
PosePlan PlanPoses(const GeneratorOptions& scene, const PlanNoise& noise,
                   const PlanOptions& options);

// The `count` poses that, added to `have` one at a time (greedy), lower the
// criterion most; prediction[k] is the set's after the k-th addition.
struct NextPoses {
  std::string error;
  std::vector<PlannedPose> poses;
  std::vector<PosePrediction> predictions;
  bool ok() const { return error.empty(); }
};
NextPoses PlanNextPoses(const GeneratorOptions& scene, const PlanNoise& noise,
                        const std::vector<PlannedPose>& have, int count,
                        const PlanOptions& options);

}  // namespace rwhe
