// The pose planner's parts (rwhe/sim/plan.h) shared by its sources, each
// by its job: plan_predict.cc (a view's share of the predicted covariance
// and the criterion), plan_reach.cc (the reach and its candidates),
// plan_search.cc (the selection from the candidates and the refinement),
// plan.cc (PlanPoses and PlanNextPoses).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rwhe/sim/plan.h"
#include "rwhe/sim/render.h"
#include "rwhe/sim/synthetic.h"

namespace rwhe {
namespace plan_internal {

using Mat12 = Eigen::Matrix<double, 12, 12>;

// One view's share of the sandwich: H_v = J^T J, M_v = J^T (s^2 I + G S G^T) J.
struct Share {
  Mat12 h = Mat12::Zero();
  Mat12 m = Mat12::Zero();
};

// A view's share split by the noise's sources: J^T J, and J^T G S G^T J for
// the robot's translation noise and for its orientation noise. M =
// pixel_sigma^2 h + trans + rot.
// jg = J^T G S^1/2 and gg = S^1/2 G^T G S^1/2 keep what the maximum-
// likelihood information needs (PlanEstimator::kMaximumLikelihood).
struct Parts {
  Mat12 h = Mat12::Zero();
  Mat12 trans = Mat12::Zero();
  Mat12 rot = Mat12::Zero();
  Eigen::Matrix<double, 12, 6> jg = Eigen::Matrix<double, 12, 6>::Zero();
  Mat6 gg = Mat6::Zero();
};

// How much of each source a criterion counts (1, 1, 1: the noise planned for).
struct Weights {
  double pixel = 1, trans = 1, rot = 1;
};

// The view's share for the criterion of `noise`'s estimator: rp1's sandwich
// (H = J^T J, M = J^T (s^2 I + G S G^T) J), or the maximum-likelihood
// information I = J^T (s^2 I + G S G^T)^-1 J as both H and M (H^-1 M H^-1 =
// I^-1), by Woodbury I = (J^T J - jg (s^2 I + gg)^-1 jg^T) / s^2.
Share Weighted(const Parts& p, const PlanNoise& noise, const Weights& w);

Parts PartsOf(const GeneratorOptions& scene, const PlanNoise& noise, const Rigid& base_from_tool,
              const std::vector<Vec3>& points);

Share ShareOf(const GeneratorOptions& scene, const PlanNoise& noise, const Rigid& base_from_tool,
              const std::vector<Vec3>& points);

// trace(W Cov_X W) of Cov = H^-1 M H^-1, and the covariance; +inf when H
// does not factor.
double Criterion(const Mat12& h, const Mat12& m, double length, Mat12* covariance = nullptr);

// H of a set determines X and Z: positive definite, its smallest eigenvalue
// scaled to a unit diagonal at least 1e-12 of the largest (the Jacobian
// covariance's rank test).
bool Determined(const Mat12& h);

std::vector<Vec3> CornerPoints(const BoardSpec& board);

PosePrediction Predict(const Mat12& h, const Mat12& m, double length);

// The sums of the poses' shares.
void SumShares(const GeneratorOptions& scene, const PlanNoise& noise,
               const std::vector<PlannedPose>& poses, const std::vector<Vec3>& points, Mat12* h,
               Mat12* m);

// The reach in the sampler's own terms (MakeSyntheticProblem): the camera
// `distance` from the board's centre, `tilt` from its normal towards
// `azimuth`, aimed at the centre moved by (aim x, aim y) in the board's
// plane (the sampler draws at most aim_half either way, 0.15 of the board's
// width; the refinement's box is kBoxWidening times wider, as for the tilt:
// Reach::Clamped), turned by `roll` about its optical axis from the look-at
// frame. A planned pose keeps the reach's own bounds: its optical axis
// within max_tilt of the board's normal (the sampler bounds the viewpoint's
// angle, not the axis's), the distance and roll bounds, the
// whole board edge_margin px inside the image and kPlanInsetPx more (the
// printed pattern's outline too: the refinement drives poses to the image's
// edge, where a camera calibrated from a few views is off by a fraction of
// a pixel, more at the corners), and the limits.
constexpr double kPlanInsetPx = 5;
constexpr double kBoxWidening = 2;           // see Reach::Clamped
constexpr double kMaxViewpointTilt = 1.45;   // rad (83 deg): the board's plane not edge-on
using Params = Eigen::Matrix<double, 6, 1>;  // tilt, azimuth, distance, aim x, aim y, roll

class Reach {
 public:
  Reach(const GeneratorOptions& scene, const PlanLimits& limits)
      : scene_(scene), limits_(limits), inset_(scene.camera) {
    // The image kPlanInsetPx smaller on every side (the same distortion:
    // it acts before K).
    inset_.K(0, 2) -= kPlanInsetPx;
    inset_.K(1, 2) -= kPlanInsetPx;
    inset_.width -= static_cast<int>(2 * kPlanInsetPx);
    inset_.height -= static_cast<int>(2 * kPlanInsetPx);
    const BoardSpec& b = scene.board;
    if (b.type == BoardType::kChessboard) {
      centre_ = Vec3(0.5 * (b.cols - 1) * b.square_size, 0.5 * (b.rows - 1) * b.square_size, 0);
      aim_half_ = 0.15 * b.square_size * b.cols;
    } else {
      const auto [x0, y0, x1, y1] = PatternExtent(b);
      centre_ = Vec3(0.5 * (x0 + x1), 0.5 * (y0 + y1), 0);
      aim_half_ = 0.15 * (x1 - x0);
    }
  }

  PlannedPose Pose(const Params& p) const {
    const Vec3 eye = centre_ + p(2) * Vec3(std::sin(p(0)) * std::cos(p(1)),
                                           std::sin(p(0)) * std::sin(p(1)), -std::cos(p(0)));
    const Rigid cam_from_target =
        TargetFromCamLookAt(eye, centre_ + Vec3(p(3), p(4), 0), p(5)).inverse();
    return {RobotPose(scene_.setup, scene_.x, scene_.z, cam_from_target), cam_from_target};
  }

  // The parameters of a pose (Pose's inverse; the optical axis must cross
  // the board's plane).
  Params ParamsOf(const Rigid& cam_from_target) const {
    const Rigid target_from_cam = cam_from_target.inverse();
    const Vec3 eye = target_from_cam.translation();
    const Vec3 v = eye - centre_;
    const Vec3 axis = target_from_cam.linear().col(2);
    const Vec3 aim = eye - (eye.z() / axis.z()) * axis;
    const Mat3 turn =
        TargetFromCamLookAt(eye, aim, 0).linear().transpose() * target_from_cam.linear();
    Params p;
    p << std::acos(std::clamp(-v.z() / v.norm(), -1.0, 1.0)), std::atan2(v.y(), v.x()), v.norm(),
        aim.x() - centre_.x(), aim.y() - centre_.y(), std::atan2(turn(1, 0), turn(0, 0));
    return p;
  }

  // The parameters' box. The bounds a pose must keep are the reach's own
  // (distance, roll, the optical axis's tilt, the board in view: Keeps); the
  // viewpoint's tilt and the aim point are only the sampler's way to draw
  // poses, so the box lets them go kBoxWidening times as far (a viewpoint
  // beyond max_tilt aimed off the centre can keep its axis within max_tilt).
  // bench_plan --next-bench, seeds 1-300: predicted 0.783 -> 0.773 mm.
  Params Clamped(Params p) const {
    const double aim = kBoxWidening * aim_half_;
    p(0) =
        std::clamp(p(0), 0.0, std::min(Rad(kBoxWidening * scene_.max_tilt_deg), kMaxViewpointTilt));
    p(2) = std::clamp(p(2), scene_.min_distance, scene_.max_distance);
    p(3) = std::clamp(p(3), -aim, aim);
    p(4) = std::clamp(p(4), -aim, aim);
    p(5) = std::clamp(p(5), -Rad(scene_.max_roll_deg), Rad(scene_.max_roll_deg));
    return p;
  }

  // The compass search's first steps.
  Params Steps() const {
    Params s;
    s << Rad(scene_.max_tilt_deg) / 4, 0.4, (scene_.max_distance - scene_.min_distance) / 4,
        aim_half_ / 2, aim_half_ / 2, Rad(scene_.max_roll_deg) / 4;
    return s;
  }

  bool Keeps(const PlannedPose& p) const {
    const double axis_z = std::abs(p.cam_from_target.linear()(2, 2));
    return axis_z >= std::cos(Rad(scene_.max_tilt_deg)) - 1e-12 &&
           BoardFullyVisible(inset_, scene_.board, p.cam_from_target, scene_.edge_margin) &&
           limits_.Reaches(p.base_from_tool);
  }

  const GeneratorOptions& scene() const { return scene_; }
  const PlanLimits& limits() const { return limits_; }

 private:
  const GeneratorOptions& scene_;
  const PlanLimits& limits_;
  Camera inset_;
  Vec3 centre_;
  double aim_half_ = 0;
};

// The plan's candidates: the sampler's (options.candidates drawn) and half
// as many on the boundary, those the reach keeps.
std::vector<PlannedPose> Candidates(const Reach& reach, const PlanOptions& options);

// A set of candidates on top of a fixed part (the views a user has, or
// nothing, plus the ridge while that part does not determine X and Z).
struct Selection {
  std::vector<size_t> chosen;
  Mat12 h = Mat12::Zero(), m = Mat12::Zero();  // the fixed part's and the chosen's
  double value = std::numeric_limits<double>::infinity();
};

// A ridge of 1e-6 of a view's mean information (it keeps the criterion
// finite while the set does not yet determine X and Z: one view does not).
Mat12 Ridge(const std::vector<Parts>& parts);

std::vector<Share> WeightedShares(const std::vector<Parts>& parts, const PlanNoise& noise,
                                  const Weights& w);

// The summed share of the views a set adds to (rp1's is linear in the
// parts: they are summed first).
Share FixedShare(const std::vector<Parts>& views, const PlanNoise& noise, const Weights& w);

// The candidate not in the set whose share added to (h, m) gives the
// lowest criterion below `bound` (*value), or shares.size() when none does.
size_t BestAddition(const std::vector<Share>& shares, const std::vector<char>& in, const Mat12& h,
                    const Mat12& m, double length, double bound, double* value);

// Greedy forward selection of n candidates onto (h, m).
std::vector<size_t> Greedy(const std::vector<Share>& shares, Mat12 h, Mat12 m, int n,
                           double length);

// The exchange from several starts, the best kept: greedy selections for
// the noise planned for and for parts of it (the robot's noise alone, its
// translation noise alone, the pixels alone: each leads the greedy steps
// to a different corner of the reach), and `random_starts` random sets.
// `fixed`: the parts of the views a set adds to (none for a plan of its own),
// ridge added to their H.
Selection MultiStart(const std::vector<Parts>& parts, const PlanNoise& noise,
                     const std::vector<Parts>& fixed, const Mat12& ridge, int n,
                     const PlanOptions& options);

// Continuous refinement: each pose in turn moved within the reach by a
// compass search on its six parameters (a step up and down each, clamped
// to the bounds; a move kept when the pose stays in the reach and the
// criterion falls; the steps halved when no move helps, from Reach::Steps
// down to 1/32 of them, at most 200 steps), `rounds` times over the poses. (h, m) hold the
// whole set's sums (with any fixed part), shares the poses' own.
void Refine(const Reach& reach, const PlanNoise& noise, const std::vector<Vec3>& points,
            double length, int rounds, std::vector<PlannedPose>* poses, std::vector<Share>* shares,
            Mat12* h, Mat12* m, double* value);

}  // namespace plan_internal
}  // namespace rwhe
