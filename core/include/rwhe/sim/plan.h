// Which robot poses to take (issue 25): the pose set whose calibration is
// predicted to be the most certain, and the next poses to add to a set.
//
// The prediction is first order, for ceres.rp1 (the board corners
// reprojected through the robot: r_ik = p_ik - K inv(X) inv(A_i) Z W_k,
// Ali et al. 2019, section 2) under the study's noise model
// (section 3.3): independent pixel noise of sigma_px on every corner and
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
// e_at, the benchmark's metric. (Measured with tools/benchmark/bench_plan,
// N = 10, seeds 1-20: e_at's median 0.36 mm at L = 0, 0.36 mm at 0.1 m,
// 0.51 mm at 1 m; random poses 0.88 mm; e_aR 0.054, 0.050, 0.053 deg,
// random's 0.167.)
//
//   rwhe::GeneratorOptions reach;  // camera, board, X, Z, distance/tilt/roll bounds
//   rwhe::PlanNoise noise;         // 0.5 px and the study's robot noise
//   rwhe::PosePlan plan = rwhe::PlanPoses(reach, noise, rwhe::PlanOptions{});
//   plan.poses[k].base_from_tool   // in path order
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rwhe/arm.h"
#include "rwhe/noise.h"
#include "rwhe/rigid.h"
#include "rwhe/sim/simulator.h"
#include "rwhe/study.h"

namespace rwhe {

// The calibration a prediction is for: ceres.rp1, which takes the robot's
// poses as exact (the sandwich above), or ceres.rp1_ml, the maximum-
// likelihood fit with each view's robot pose noise as unknowns under the
// noise's prior (its covariance the inverse of the information
// sum_i J_i^T (sigma_px^2 I + G_i S_n G_i^T)^-1 J_i).
enum class PlanEstimator { kRp1, kMaximumLikelihood };

// The noise the plan is made for, and the calibration that will see it.
struct PlanNoise {
  double pixel_sigma = 0.5;
  RobotPoseNoise robot_noise = RobotPoseNoise::Study();  // zero: an exact robot
  NoiseSide side = NoiseSide::kBase;
  PlanEstimator estimator = PlanEstimator::kRp1;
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

// Limits beyond the scene's reach (its distance, tilt and roll bounds and
// edge margin): a box for the tool's position (base_from_tool's
// translation, base frame, m) and an arm whose inverse kinematics must reach
// base_from_tool (taken as its base_from_tcp), within joint limits when
// given (radians, one pair per joint; some IK solution inside them).
struct PlanLimits {
  std::optional<std::pair<Vec3, Vec3>> workspace;  // min and max corner
  std::optional<Arm> arm;
  std::vector<std::pair<double, double>> joint_limits;  // empty: none
  // "" when usable, else why not (an empty box, limits not one per joint).
  std::string Check() const;
  // The pose's tool position is in the box and the arm reaches it.
  bool Reaches(const Rigid& base_from_tool) const;
};

// The candidates of a plan: the first of `count` poses the sampler draws
// under scene's reach (seed), those that show the whole board edge_margin
// px inside the image (and that `limits` reach).
std::vector<PlannedPose> ReachablePoses(const GeneratorOptions& scene, int count, uint64_t seed,
                                        const PlanLimits& limits = PlanLimits());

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
  double length_m = 0;      // L of the criterion (0: X's translation only)
  int exchange_passes = 8;  // Fedorov exchange passes after each start
  int random_starts = 0;    // exchanges also started from this many random sets
  bool part_starts = true;  // and from greedy sets for parts of the noise
  bool refine = true;       // continuous refinement of the best set's poses
  PlanLimits limits;        // workspace box and arm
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
// roll bounds, edge_margin; the optical axis within max_tilt of the board's
// normal; the board 5 px further inside the image than edge_margin asks,
// its printed outline too, for a camera a little off at the image's edge;
// options.limits) that minimise the criterion:
//  1. candidates: options.candidates sampler draws and half as many on the
//     reach's boundary, those in the reach;
//  2. Fedorov exchange (each pose replaced by the candidate that lowers the
//     criterion most, until none does) from several starts, the best kept:
//     greedy forward selections for the criterion of the whole noise and
//     for each part of it alone (the robot's noise, its translation noise,
//     the pixels), and options.random_starts random sets. The greedy start
//     of the whole noise alone stops at a set twice as uncertain: its first
//     poses are chosen for the pixels and leave the robot's noise to the
//     rest (bench_plan --decompose);
//  3. continuous refinement (options.refine): each pose moved by a compass
//     search on the sampler's six parameters (tilt, azimuth, distance, aim
//     point, roll), clamped to the bounds and kept in the reach;
//  4. ordered for a short tool path (nearest neighbour, then 2-opt; a
//     rotation of 1 rad counts as the middle of the distance bounds in
//     metres of path).
PosePlan PlanPoses(const GeneratorOptions& scene, const PlanNoise& noise,
                   const PlanOptions& options);

// The `count` poses that, added to `have`, lower the criterion most (the
// same search as PlanPoses on top of `have`: exchange from several starts,
// refinement), in the order that lowers it soonest; prediction[k] is the
// set's after the k-th addition.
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
