#include "rwhe/sim/plan.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>

#include "rwhe/cancel.h"
#include "rwhe/sim/render.h"
#include "rwhe/sim/synthetic.h"

namespace rwhe {
namespace {

using Mat12 = Eigen::Matrix<double, 12, 12>;

// The solvers' A_i of a robot pose (the problem's base_from_tool field).
Rigid SolverA(Setup setup, const Rigid& base_from_tool) {
  return setup == Setup::kEyeInHand ? base_from_tool : base_from_tool.inverse();
}

// t perturbed as problem.h's Uncertainty has it: R Exp(d_rot), t + d_trans.
Rigid PerturbOwnAxes(const Rigid& t, const Vec6& d) {
  const Vec3 w = d.head<3>();
  const double angle = w.norm();
  const Mat3 exp =
      angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() : Mat3::Identity();
  return MakeRigid(Mat3(t.linear() * exp), Vec3(t.translation() + d.tail<3>()));
}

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

// The floor of the pixel weight of a maximum-likelihood share (a criterion
// for the robot's noise alone still needs the pixels to be informative).
constexpr double kMinPixelWeight = 1e-2;

// The view's share for the criterion of `noise`'s estimator: rp1's sandwich
// (H = J^T J, M = J^T (s^2 I + G S G^T) J), or the maximum-likelihood
// information I = J^T (s^2 I + G S G^T)^-1 J as both H and M (H^-1 M H^-1 =
// I^-1), by Woodbury I = (J^T J - jg (s^2 I + gg)^-1 jg^T) / s^2.
Share Weighted(const Parts& p, const PlanNoise& noise, const Weights& w) {
  const double s2 = noise.pixel_sigma * noise.pixel_sigma;
  if (noise.estimator == PlanEstimator::kRp1 || !(s2 > 0)) {
    return {p.h, w.pixel * s2 * p.h + w.trans * p.trans + w.rot * p.rot};
  }
  const double pixel = std::max(w.pixel, kMinPixelWeight) * s2;
  Vec6 scale;
  scale << Vec3::Constant(std::sqrt(w.rot)), Vec3::Constant(std::sqrt(w.trans));
  const Eigen::Matrix<double, 12, 6> jg = p.jg * scale.asDiagonal();
  const Mat6 inner = pixel * Mat6::Identity() + scale.asDiagonal() * p.gg * scale.asDiagonal();
  const Mat12 info = (p.h - jg * inner.ldlt().solve(jg.transpose())) / pixel;
  const Mat12 symmetric = 0.5 * (info + info.transpose());
  return {symmetric, symmetric};
}

// The board's corners projected (K only) through inv(X) inv(A) Z, stacked.
Eigen::VectorXd Project(const Mat3& k, const Rigid& x, const Rigid& a, const Rigid& z,
                        const std::vector<Vec3>& points) {
  const Rigid cam_from_target = x.inverse() * a.inverse() * z;
  Eigen::VectorXd out(2 * points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const Vec3 h = k * (cam_from_target * points[i]);
    out.segment<2>(2 * i) = h.head<2>() / h.z();
  }
  return out;
}

Parts PartsOf(const GeneratorOptions& scene, const PlanNoise& noise, const Rigid& base_from_tool,
              const std::vector<Vec3>& points) {
  ThrowIfCancelled();  // one candidate's Jacobians (Python's Ctrl-C)
  const Mat3& k = scene.camera.K;
  const Rigid a = SolverA(scene.setup, base_from_tool);
  const int rows = static_cast<int>(2 * points.size());
  // Central differences: the projections are smooth, and 1e-6 rad / m steps
  // leave errors near 1e-10 of the derivatives.
  constexpr double kStep = 1e-6;
  Eigen::MatrixXd j(rows, 12);
  for (int c = 0; c < 12; ++c) {
    Vec6 d = Vec6::Zero();
    d(c % 6) = kStep;
    const bool on_x = c < 6;
    const Eigen::VectorXd plus = Project(k, on_x ? PerturbOwnAxes(scene.x, d) : scene.x, a,
                                         on_x ? scene.z : PerturbOwnAxes(scene.z, d), points);
    const Eigen::VectorXd minus = Project(k, on_x ? PerturbOwnAxes(scene.x, -d) : scene.x, a,
                                          on_x ? scene.z : PerturbOwnAxes(scene.z, -d), points);
    j.col(c) = (plus - minus) / (2 * kStep);
  }
  Parts s;
  s.h = j.transpose() * j;
  const RobotPoseNoise& rn = noise.robot_noise;
  if (!rn.IsZero()) {
    // G: the projections' derivatives in the noise draw's six numbers
    // (yaw, pitch, roll in radians, x, y, z in metres; RobotPoseNoise::Draw).
    Eigen::MatrixXd g(rows, 6);
    Vec6 sigma;
    sigma << rn.rot_sigma_deg * (kPi / 180.0), rn.trans_sigma_m;
    for (int c = 0; c < 6; ++c) {
      Vec6 n = Vec6::Zero();
      n(c) = kStep;
      const auto measured = [&](const Vec6& v) {
        const Rigid draw = MakeRigid(RotationFromYawPitchRoll(v.head<3>()), Vec3(v.tail<3>()));
        return NoisyRobotPose(a, draw, scene.setup, noise.side);
      };
      g.col(c) = (Project(k, scene.x, measured(n), scene.z, points) -
                  Project(k, scene.x, measured(-n), scene.z, points)) /
                 (2 * kStep);
    }
    const Eigen::Matrix<double, 12, 6> jg = (j.transpose() * g) * sigma.asDiagonal();
    s.rot = jg.leftCols<3>() * jg.leftCols<3>().transpose();
    s.trans = jg.rightCols<3>() * jg.rightCols<3>().transpose();
    s.jg = jg;
    const Eigen::MatrixXd gs = g * sigma.asDiagonal();
    s.gg = gs.transpose() * gs;
  }
  return s;
}

Share ShareOf(const GeneratorOptions& scene, const PlanNoise& noise, const Rigid& base_from_tool,
              const std::vector<Vec3>& points) {
  return Weighted(PartsOf(scene, noise, base_from_tool, points), noise, Weights());
}

// trace(W Cov_X W) of Cov = H^-1 M H^-1, and the covariance; +inf when H
// does not factor.
double Criterion(const Mat12& h, const Mat12& m, double length, Mat12* covariance = nullptr) {
  const Eigen::LLT<Mat12> llt(h);
  if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  if (covariance) {
    const Mat12 inverse = llt.solve(Mat12::Identity());
    *covariance = inverse * m * inverse;
  }
  // X's rows of H^-1 (H symmetric: its columns), the translation's alone
  // when L = 0.
  const int first = length > 0 ? 0 : 3;
  const Eigen::Matrix<double, 12, Eigen::Dynamic, 0, 12, 6> y =
      llt.solve(Mat12::Identity().middleCols(first, 6 - first));
  double c = 0;
  for (int k = first; k < 6; ++k) {
    const auto col = y.col(k - first);
    c += (k < 3 ? length * length : 1.0) * col.dot(m * col);
  }
  return std::isfinite(c) && c >= 0 ? c : std::numeric_limits<double>::infinity();
}

// H of a set determines X and Z: positive definite, its smallest eigenvalue
// scaled to a unit diagonal at least 1e-12 of the largest (the Jacobian
// covariance's rank test).
bool Determined(const Mat12& h) {
  const Eigen::Matrix<double, 12, 1> d = h.diagonal();
  if (!(d.minCoeff() > 0)) return false;
  const Eigen::Matrix<double, 12, 1> s = d.cwiseSqrt().cwiseInverse();
  const Mat12 scaled = s.asDiagonal() * h * s.asDiagonal();
  const Eigen::Matrix<double, 12, 1> e =
      Eigen::SelfAdjointEigenSolver<Mat12>(scaled, Eigen::EigenvaluesOnly).eigenvalues();
  return e(0) > 1e-12 * e(11);
}

// The path's metres per radian of turn.
double TurnLength(const GeneratorOptions& scene) {
  return 0.5 * (scene.min_distance + scene.max_distance);
}

std::vector<Vec3> CornerPoints(const BoardSpec& board) {
  std::vector<Vec3> points;
  for (int id = 0; id < board.NumCorners(); ++id) points.push_back(board.CornerPoint(id));
  return points;
}

PosePrediction Predict(const Mat12& h, const Mat12& m, double length) {
  PosePrediction p;
  p.criterion = Criterion(h, m, length, &p.covariance);
  p.ok = std::isfinite(p.criterion) && Determined(h);
  return p;
}

// The tool path's step between two poses: the flange's travel plus L per
// radian of turn.
double PathStep(const Rigid& a, const Rigid& b, double length) {
  return (a.translation() - b.translation()).norm() +
         length * GeodesicAngle(a.linear(), b.linear());
}

// A short path through the poses: nearest neighbour from the first, then
// 2-opt until no reversal shortens it.
std::vector<PlannedPose> ShortPath(std::vector<PlannedPose> poses, double length, double* total) {
  const size_t n = poses.size();
  std::vector<size_t> order{0};
  std::vector<char> used(n, 0);
  if (n > 0) used[0] = 1;
  for (size_t step = 1; step < n; ++step) {
    size_t best = n;
    double best_d = std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < n; ++k) {
      if (used[k]) continue;
      const double d =
          PathStep(poses[order.back()].base_from_tool, poses[k].base_from_tool, length);
      if (d < best_d) best_d = d, best = k;
    }
    used[best] = 1;
    order.push_back(best);
  }
  const auto d = [&](size_t i, size_t j) {
    return PathStep(poses[order[i]].base_from_tool, poses[order[j]].base_from_tool, length);
  };
  for (bool improved = n > 3; improved;) {
    improved = false;
    for (size_t i = 0; i + 2 < n; ++i) {
      for (size_t j = i + 2; j + 1 < n; ++j) {
        // Reversing order[i+1..j] swaps the edges (i, i+1), (j, j+1) for (i, j), (i+1, j+1).
        if (d(i, j) + d(i + 1, j + 1) < d(i, i + 1) + d(j, j + 1) - 1e-12) {
          std::reverse(order.begin() + static_cast<long>(i) + 1,
                       order.begin() + static_cast<long>(j) + 1);
          improved = true;
        }
      }
    }
  }
  std::vector<PlannedPose> out;
  *total = 0;
  for (size_t k = 0; k < n; ++k) {
    out.push_back(poses[order[k]]);
    if (k > 0) *total += PathStep(out[k - 1].base_from_tool, out[k].base_from_tool, length);
  }
  return out;
}

// The reach in the sampler's own terms (MakeSyntheticProblem): the camera
// `distance` from the board's centre, `tilt` from its normal towards
// `azimuth`, aimed at the centre moved by (aim x, aim y) in the board's
// plane (at most aim_half either way, the sampler's 0.15 of the board's
// width), turned by `roll` about its optical axis from the look-at frame.
// A planned pose also keeps its optical axis within max_tilt of the board's
// normal (the sampler bounds the viewpoint's angle, not the axis's), the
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

// Poses on the reach's boundary, where the best sets sit and the sampler's
// uniform draws seldom land: the camera at the largest tilt (or, a third of
// them, straight on), at the nearest or the farthest distance, turned by
// the largest roll either way, aimed at the board's centre, azimuths drawn
// from `seed`.
std::vector<PlannedPose> BoundaryPoses(const Reach& reach, int count, uint64_t seed) {
  const GeneratorOptions& scene = reach.scene();
  std::mt19937_64 rng(seed ^ 0x706c616e);  // "plan"
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<PlannedPose> out;
  for (int k = 0; k < count; ++k) {
    Params p;
    p << (k % 3 == 2 ? 0.0 : Rad(scene.max_tilt_deg)), 2 * kPi * uniform(rng),
        (k % 2 == 0 ? scene.min_distance : scene.max_distance), 0, 0,
        ((k / 2) % 2 == 0 ? 1.0 : -1.0) * Rad(scene.max_roll_deg);
    const PlannedPose pose = reach.Pose(p);
    if (reach.Keeps(pose)) out.push_back(pose);
  }
  return out;
}

// The plan's candidates: the sampler's (options.candidates drawn) and half
// as many on the boundary, those the reach keeps.
std::vector<PlannedPose> Candidates(const Reach& reach, const PlanOptions& options) {
  std::vector<PlannedPose> pool;
  for (const PlannedPose& p :
       ReachablePoses(reach.scene(), options.candidates, options.seed, reach.limits())) {
    if (reach.Keeps(p)) pool.push_back(p);
  }
  const std::vector<PlannedPose> boundary =
      BoundaryPoses(reach, options.candidates / 2, options.seed);
  pool.insert(pool.end(), boundary.begin(), boundary.end());
  return pool;
}

// The sums of the poses' shares.
void SumShares(const GeneratorOptions& scene, const PlanNoise& noise,
               const std::vector<PlannedPose>& poses, const std::vector<Vec3>& points, Mat12* h,
               Mat12* m) {
  for (const PlannedPose& p : poses) {
    const Share s = ShareOf(scene, noise, p.base_from_tool, points);
    *h += s.h;
    *m += s.m;
  }
}

// A ridge of 1e-6 of a view's mean information (it keeps the criterion
// finite while the set does not yet determine X and Z: one view does not).
Mat12 Ridge(const std::vector<Parts>& parts) {
  Mat12 mean = Mat12::Zero();
  for (const Parts& p : parts) mean += p.h / static_cast<double>(parts.size());
  return 1e-6 * Mat12(mean.diagonal().asDiagonal());
}

std::vector<Share> WeightedShares(const std::vector<Parts>& parts, const PlanNoise& noise,
                                  const Weights& w) {
  std::vector<Share> out;
  out.reserve(parts.size());
  for (const Parts& p : parts) out.push_back(Weighted(p, noise, w));
  return out;
}

// The summed share of the views a set adds to (rp1's is linear in the
// parts: they are summed first).
Share FixedShare(const std::vector<Parts>& views, const PlanNoise& noise, const Weights& w) {
  Share total;
  if (noise.estimator == PlanEstimator::kRp1) {
    Parts sum;
    for (const Parts& v : views) sum.h += v.h, sum.trans += v.trans, sum.rot += v.rot;
    return Weighted(sum, noise, w);
  }
  for (const Parts& v : views) {
    const Share s = Weighted(v, noise, w);
    total.h += s.h;
    total.m += s.m;
  }
  return total;
}

// The candidate not in the set whose share added to (h, m) gives the
// lowest criterion below `bound` (*value), or shares.size() when none does.
size_t BestAddition(const std::vector<Share>& shares, const std::vector<char>& in, const Mat12& h,
                    const Mat12& m, double length, double bound, double* value) {
  ThrowIfCancelled();  // the search's step (Python's Ctrl-C)
  size_t best = shares.size();
  *value = bound;
  for (size_t c = 0; c < shares.size(); ++c) {
    if (in[c]) continue;
    const double v = Criterion(h + shares[c].h, m + shares[c].m, length);
    if (v < *value) *value = v, best = c;
  }
  return best;
}

// Greedy forward selection of n candidates onto (h, m).
std::vector<size_t> Greedy(const std::vector<Share>& shares, Mat12 h, Mat12 m, int n,
                           double length) {
  std::vector<size_t> chosen;
  std::vector<char> in(shares.size(), 0);
  for (int step = 0; step < n; ++step) {
    double value;
    const size_t best =
        BestAddition(shares, in, h, m, length, std::numeric_limits<double>::infinity(), &value);
    if (best == shares.size()) break;
    in[best] = 1;
    chosen.push_back(best);
    h += shares[best].h;
    m += shares[best].m;
  }
  return chosen;
}

// A set of candidates on top of a fixed part (the views a user has, or
// nothing, plus the ridge while that part does not determine X and Z).
struct Selection {
  std::vector<size_t> chosen;
  Mat12 h = Mat12::Zero(), m = Mat12::Zero();  // the fixed part's and the chosen's
  double value = std::numeric_limits<double>::infinity();
};

Selection Select(const std::vector<Share>& shares, const Mat12& h0, const Mat12& m0,
                 std::vector<size_t> chosen, double length) {
  Selection s;
  s.chosen = std::move(chosen);
  s.h = h0;
  s.m = m0;
  for (size_t c : s.chosen) s.h += shares[c].h, s.m += shares[c].m;
  s.value = Criterion(s.h, s.m, length);
  return s;
}

// Fedorov exchange: each chosen candidate for the one that lowers the
// criterion most, while one does (at most `passes` passes).
void Exchange(const std::vector<Share>& shares, int passes, double length, Selection* s) {
  std::vector<char> in(shares.size(), 0);
  for (size_t c : s->chosen) in[c] = 1;
  for (int pass = 0; pass < passes; ++pass) {
    bool changed = false;
    for (size_t& chosen : s->chosen) {
      const Mat12 h_without = s->h - shares[chosen].h, m_without = s->m - shares[chosen].m;
      double value;
      const size_t best =
          BestAddition(shares, in, h_without, m_without, length, s->value * (1 - 1e-9), &value);
      if (best == shares.size()) continue;
      in[chosen] = 0;
      in[best] = 1;
      chosen = best;
      s->h = h_without + shares[best].h;
      s->m = m_without + shares[best].m;
      s->value = value;
      changed = true;
    }
    if (!changed) break;
  }
}

// The exchange from several starts, the best kept: greedy selections for
// the noise planned for and for parts of it (the robot's noise alone, its
// translation noise alone, the pixels alone: each leads the greedy steps
// to a different corner of the reach), and `random_starts` random sets.
// `fixed`: the parts of the views a set adds to (none for a plan of its own),
// ridge added to their H.
Selection MultiStart(const std::vector<Parts>& parts, const PlanNoise& noise,
                     const std::vector<Parts>& fixed, const Mat12& ridge, int n,
                     const PlanOptions& options) {
  const double length = std::max(0.0, options.length_m);
  const Share fixed_share = FixedShare(fixed, noise, Weights());
  const Mat12 h0 = fixed_share.h + ridge;
  const Mat12 m0 = fixed_share.m;
  const std::vector<Share> shares = WeightedShares(parts, noise, Weights());
  const bool robot = !noise.robot_noise.IsZero(), pixel = noise.pixel_sigma > 0;
  std::vector<std::vector<size_t>> starts;
  starts.push_back(Greedy(shares, h0, m0, n, length));
  std::vector<Weights> parts_of_noise;
  if (options.part_starts && robot && pixel) parts_of_noise.push_back({0, 1, 1});
  if (options.part_starts && robot && noise.robot_noise.trans_sigma_m.norm() > 0 &&
      noise.robot_noise.rot_sigma_deg.norm() > 0) {
    parts_of_noise.push_back({0, 1, 0});
  }
  if (options.part_starts && robot && pixel) parts_of_noise.push_back({1, 0, 0});
  for (const Weights& w : parts_of_noise) {
    const Share f = FixedShare(fixed, noise, w);
    starts.push_back(Greedy(WeightedShares(parts, noise, w), f.h + ridge, f.m, n, length));
  }
  std::mt19937_64 rng(options.seed * 0x9e3779b97f4a7c15ULL + 25);
  std::vector<size_t> order(parts.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  for (int r = 0; r < options.random_starts && static_cast<int>(order.size()) >= n; ++r) {
    std::shuffle(order.begin(), order.end(), rng);
    starts.emplace_back(order.begin(), order.begin() + n);
  }
  Selection best;
  for (std::vector<size_t>& start : starts) {
    if (static_cast<int>(start.size()) < n) continue;
    Selection s = Select(shares, h0, m0, std::move(start), length);
    Exchange(shares, options.exchange_passes, length, &s);
    if (s.value < best.value) best = std::move(s);
  }
  return best;
}

// Continuous refinement: each pose in turn moved within the reach by a
// compass search on its six parameters (a step up and down each, clamped
// to the bounds; a move kept when the pose stays in the reach and the
// criterion falls; the steps halved when no move helps, from Reach::Steps
// down to 1/32 of them, at most 200 steps), `rounds` times over the poses. (h, m) hold the
// whole set's sums (with any fixed part), shares the poses' own.
void Refine(const Reach& reach, const PlanNoise& noise, const std::vector<Vec3>& points,
            double length, int rounds, std::vector<PlannedPose>* poses, std::vector<Share>* shares,
            Mat12* h, Mat12* m, double* value) {
  const Params steps = reach.Steps();
  for (int round = 0; round < rounds; ++round) {
    bool moved = false;
    for (size_t i = 0; i < poses->size(); ++i) {
      const Mat12 h_without = *h - (*shares)[i].h, m_without = *m - (*shares)[i].m;
      Params p = reach.ParamsOf((*poses)[i].cam_from_target);
      // At most 200 steps a pose (a search sliding along a bound).
      int tries = 0;
      for (double scale = 1; scale >= 1.0 / 32 && tries < 200; ++tries) {
        bool improved = false;
        for (int c = 0; c < 12 && !improved; ++c) {
          Params q = p;
          q(c / 2) += (c % 2 ? -1 : 1) * scale * steps(c / 2);
          q = reach.Clamped(q);
          if ((q - p).norm() == 0) continue;
          const PlannedPose pose = reach.Pose(q);
          if (!reach.Keeps(pose)) continue;
          const Share s = ShareOf(reach.scene(), noise, pose.base_from_tool, points);
          const double v = Criterion(h_without + s.h, m_without + s.m, length);
          if (!(v < *value * (1 - 1e-9))) continue;
          p = q;
          (*poses)[i] = pose;
          (*shares)[i] = s;
          *h = h_without + s.h;
          *m = m_without + s.m;
          *value = v;
          improved = moved = true;
        }
        if (!improved) scale /= 2;
      }
    }
    if (!moved) break;
  }
}

}  // namespace

std::string PlanLimits::Check() const {
  if (workspace) {
    const auto& [lo, hi] = *workspace;
    if (!lo.allFinite() || !hi.allFinite() || (lo.array() >= hi.array()).any()) {
      return "--workspace must give xmin,ymin,zmin,xmax,ymax,zmax with each min below its max";
    }
  }
  if (!joint_limits.empty()) {
    if (!arm) return "joint limits need an arm";
    if (static_cast<int>(joint_limits.size()) != arm->Dof()) {
      return "joint limits: " + std::to_string(joint_limits.size()) + " pairs for an arm of " +
             std::to_string(arm->Dof()) + " joints";
    }
    for (const auto& [lo, hi] : joint_limits) {
      if (!(lo <= hi)) return "joint limits: a minimum above its maximum";
    }
  }
  return "";
}

bool PlanLimits::Reaches(const Rigid& base_from_tool) const {
  if (workspace) {
    const Vec3 t = base_from_tool.translation();
    if ((t.array() < workspace->first.array()).any() ||
        (t.array() > workspace->second.array()).any()) {
      return false;
    }
  }
  if (!arm) return true;
  const std::vector<std::vector<double>> solutions = arm->Solve(base_from_tool);
  if (joint_limits.empty()) return !solutions.empty();
  // Solve wraps to (-pi, pi]; a joint whose range passes +-pi reaches q +- 2 pi too.
  const auto within = [&](const std::vector<double>& q) {
    for (size_t j = 0; j < q.size(); ++j) {
      bool ok = false;
      for (double turn : {-2 * kPi, 0.0, 2 * kPi}) {
        ok = ok || (q[j] + turn >= joint_limits[j].first && q[j] + turn <= joint_limits[j].second);
      }
      if (!ok) return false;
    }
    return true;
  };
  return std::any_of(solutions.begin(), solutions.end(), within);
}

std::vector<PlannedPose> ReachablePoses(const GeneratorOptions& scene, int count, uint64_t seed,
                                        const PlanLimits& limits) {
  GeneratorOptions o = scene;
  o.seed = seed;
  std::vector<PlannedPose> out;
  for (const PoseSample& s : SamplePoses(o, count)) {
    if (BoardFullyVisible(scene.camera, scene.board, s.cam_from_target, scene.edge_margin) &&
        limits.Reaches(s.base_from_tool)) {
      out.push_back({s.base_from_tool, s.cam_from_target});
    }
  }
  return out;
}

Problem ProblemAtPoses(const GeneratorOptions& scene, const std::vector<PlannedPose>& poses) {
  Problem p;
  Camera camera = scene.camera;
  camera.dist.clear();
  p.camera = camera;
  for (size_t i = 0; i < poses.size(); ++i) {
    View v;
    v.base_from_tool = SolverA(scene.setup, poses[i].base_from_tool);
    v.cam_from_target = poses[i].cam_from_target;
    for (int id = 0; id < scene.board.NumCorners(); ++id) {
      const Vec3 w = scene.board.CornerPoint(id);
      const Vec3 h = camera.K * (v.cam_from_target * w);
      v.corner_ids.push_back(id);
      v.target_points.push_back(w);
      v.pixels.emplace_back(h.head<2>() / h.z());
    }
    v.raw_pixels = v.pixels;
    v.name = "pose " + std::to_string(i + 1);
    p.views.push_back(std::move(v));
  }
  return p;
}

PosePrediction PredictPoseSet(const GeneratorOptions& scene, const PlanNoise& noise,
                              const std::vector<PlannedPose>& poses, double length_m) {
  Mat12 h = Mat12::Zero(), m = Mat12::Zero();
  SumShares(scene, noise, poses, CornerPoints(scene.board), &h, &m);
  return Predict(h, m, std::max(0.0, length_m));
}

namespace {

// The candidates' parts, or an error.
std::string PoolParts(const Reach& reach, const PlanNoise& noise, const PlanOptions& options,
                      int needed, std::vector<PlannedPose>* pool, std::vector<Parts>* parts) {
  if (const std::string why = reach.scene().Check(); !why.empty()) return why;
  if (const std::string why = options.limits.Check(); !why.empty()) return why;
  *pool = Candidates(reach, options);
  if (static_cast<int>(pool->size()) < needed) {
    return "only " + std::to_string(pool->size()) + " of " + std::to_string(options.candidates) +
           " sampled poses show the whole board within the reach; widen the distance bounds, "
           "the workspace or lower --edge-margin";
  }
  const std::vector<Vec3> points = CornerPoints(reach.scene().board);
  parts->reserve(pool->size());
  for (const PlannedPose& p : *pool) {
    parts->push_back(PartsOf(reach.scene(), noise, p.base_from_tool, points));
  }
  return "";
}

}  // namespace

namespace {

// The selection's poses and their shares, for the refinement.
void TakeChosen(const Selection& best, const std::vector<PlannedPose>& pool,
                const std::vector<Parts>& parts, const PlanNoise& noise,
                std::vector<PlannedPose>* poses, std::vector<Share>* shares) {
  for (size_t c : best.chosen) {
    poses->push_back(pool[c]);
    shares->push_back(Weighted(parts[c], noise, Weights()));
  }
}

}  // namespace

PosePlan PlanPoses(const GeneratorOptions& scene, const PlanNoise& noise,
                   const PlanOptions& options) {
  PosePlan plan;
  if (options.views < 3) {
    plan.error = "--views must be at least 3 (X and Z need two motions about distinct axes)";
    return plan;
  }
  const Reach reach(scene, options.limits);
  std::vector<PlannedPose> pool;
  std::vector<Parts> parts;
  plan.error = PoolParts(reach, noise, options, options.views, &pool, &parts);
  if (!plan.ok()) return plan;
  plan.candidates = static_cast<int>(pool.size());
  const double length = std::max(0.0, options.length_m);
  const Mat12 ridge = Ridge(parts);
  Selection best = MultiStart(parts, noise, {}, ridge, options.views, options);
  if (static_cast<int>(best.chosen.size()) < options.views) {
    plan.error = "the candidates do not determine X and Z";
    return plan;
  }
  std::vector<PlannedPose> poses;
  std::vector<Share> shares;
  TakeChosen(best, pool, parts, noise, &poses, &shares);
  Mat12 h = best.h - ridge, m = best.m;
  double value = Criterion(h, m, length);
  if (options.refine) {
    Refine(reach, noise, CornerPoints(scene.board), length, 3, &poses, &shares, &h, &m, &value);
  }
  plan.poses = ShortPath(poses, TurnLength(scene), &plan.path_m);
  plan.prediction = Predict(h, m, length);
  if (!plan.prediction.ok) plan.error = "the planned poses do not determine X and Z";
  return plan;
}

NextPoses PlanNextPoses(const GeneratorOptions& scene, const PlanNoise& noise,
                        const std::vector<PlannedPose>& have, int count,
                        const PlanOptions& options) {
  NextPoses next;
  const Reach reach(scene, options.limits);
  std::vector<PlannedPose> pool;
  std::vector<Parts> parts;
  next.error = PoolParts(reach, noise, options, count, &pool, &parts);
  if (!next.ok()) return next;
  const double length = std::max(0.0, options.length_m);
  const std::vector<Vec3> points = CornerPoints(scene.board);
  std::vector<Parts> fixed;
  for (const PlannedPose& p : have)
    fixed.push_back(PartsOf(scene, noise, p.base_from_tool, points));
  const Share fixed_share = FixedShare(fixed, noise, Weights());
  const Mat12 h0 = fixed_share.h, m0 = fixed_share.m;
  // The ridge only while the set the user has does not determine X and Z.
  const Mat12 ridge = Determined(h0) ? Mat12::Zero() : Ridge(parts);
  const Selection best = MultiStart(parts, noise, fixed, ridge, count, options);
  if (static_cast<int>(best.chosen.size()) < count) {
    next.error = "no candidate lowers X's predicted uncertainty";
    return next;
  }
  std::vector<PlannedPose> poses;
  std::vector<Share> shares;
  TakeChosen(best, pool, parts, noise, &poses, &shares);
  Mat12 h = best.h, m = best.m;
  double value = best.value;
  if (options.refine) Refine(reach, noise, points, length, 3, &poses, &shares, &h, &m, &value);
  // In the order that lowers the criterion soonest: each next the one of
  // the rest that lowers it most.
  Mat12 hk = h0 + ridge, mk = m0;
  std::vector<char> used(poses.size(), 0);
  for (size_t step = 0; step < poses.size(); ++step) {
    double value_k;
    const size_t k = BestAddition(shares, used, hk, mk, length,
                                  std::numeric_limits<double>::infinity(), &value_k);
    if (k == poses.size()) break;
    used[k] = 1;
    hk += shares[k].h;
    mk += shares[k].m;
    next.poses.push_back(poses[k]);
    next.predictions.push_back(Predict(hk - ridge, mk, length));
  }
  return next;
}

}  // namespace rwhe
