#include "rwhe/sim/plan.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>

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

Share ShareOf(const GeneratorOptions& scene, const PlanNoise& noise, const Rigid& base_from_tool,
              const std::vector<Vec3>& points) {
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
  Share s;
  s.h = j.transpose() * j;
  s.m = noise.pixel_sigma * noise.pixel_sigma * s.h;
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
    const Eigen::Matrix<double, 12, 6> jg = j.transpose() * g;
    s.m += jg * sigma.cwiseAbs2().asDiagonal() * jg.transpose();
  }
  return s;
}

// trace(W Cov_X W) of Cov = H^-1 M H^-1, and the covariance; +inf when H
// does not factor.
double Criterion(const Mat12& h, const Mat12& m, double length, Mat12* covariance = nullptr) {
  const Eigen::LLT<Mat12> llt(h);
  if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  const Mat12 inverse = llt.solve(Mat12::Identity());
  if (covariance) *covariance = inverse * m * inverse;
  const Eigen::Matrix<double, 6, 12> rows = inverse.topRows<6>();
  const Mat6 cov_x = rows * m * rows.transpose();
  double c = 0;
  for (int k = 0; k < 6; ++k) c += (k < 3 ? length * length : 1.0) * cov_x(k, k);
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

// Poses on the reach's boundary, where the best sets sit and the sampler's
// uniform draws seldom land: the camera at the largest tilt (or, a third of
// them, straight on), at the nearest or the farthest distance, turned by
// the largest roll either way, aimed at the board's centre, azimuths drawn
// from `seed`.
std::vector<PlannedPose> BoundaryPoses(const GeneratorOptions& scene, int count, uint64_t seed) {
  std::mt19937_64 rng(seed ^ 0x706c616e);  // "plan"
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Vec3 centre = Vec3::Zero();
  for (int id = 0; id < scene.board.NumCorners(); ++id) centre += scene.board.CornerPoint(id);
  centre /= std::max(1, scene.board.NumCorners());
  std::vector<PlannedPose> out;
  for (int k = 0; k < count; ++k) {
    const double tilt = k % 3 == 2 ? 0.0 : Rad(scene.max_tilt_deg);
    const double azimuth = 2 * kPi * uniform(rng);
    const double distance = k % 2 == 0 ? scene.min_distance : scene.max_distance;
    const double roll = ((k / 2) % 2 == 0 ? 1.0 : -1.0) * Rad(scene.max_roll_deg);
    const Vec3 eye = centre + distance * Vec3(std::sin(tilt) * std::cos(azimuth),
                                              std::sin(tilt) * std::sin(azimuth), -std::cos(tilt));
    const Rigid cam_from_target = TargetFromCamLookAt(eye, centre, roll).inverse();
    if (!BoardFullyVisible(scene.camera, scene.board, cam_from_target, scene.edge_margin)) continue;
    out.push_back({RobotPose(scene.setup, scene.x, scene.z, cam_from_target), cam_from_target});
  }
  return out;
}

// The plan's candidates: the sampler's (options.candidates drawn) and half
// as many on the boundary.
std::vector<PlannedPose> Candidates(const GeneratorOptions& scene, const PlanOptions& options) {
  std::vector<PlannedPose> pool = ReachablePoses(scene, options.candidates, options.seed);
  const std::vector<PlannedPose> boundary =
      BoundaryPoses(scene, options.candidates / 2, options.seed);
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

// Each candidate's share, and a ridge of 1e-6 of a view's mean information
// (it keeps the criterion finite while the set does not yet determine X
// and Z: one view does not).
std::vector<Share> PoolShares(const GeneratorOptions& scene, const PlanNoise& noise,
                              const std::vector<PlannedPose>& pool, const std::vector<Vec3>& points,
                              Mat12* ridge) {
  std::vector<Share> shares;
  shares.reserve(pool.size());
  Mat12 mean = Mat12::Zero();
  for (const PlannedPose& p : pool) {
    shares.push_back(ShareOf(scene, noise, p.base_from_tool, points));
    mean += shares.back().h / static_cast<double>(pool.size());
  }
  *ridge = 1e-6 * mean.diagonal().asDiagonal();
  return shares;
}

// The candidate not in the set whose share added to (h, m) gives the
// lowest criterion below `bound` (*value), or shares.size() when none does.
size_t BestAddition(const std::vector<Share>& shares, const std::vector<char>& in, const Mat12& h,
                    const Mat12& m, double length, double bound, double* value) {
  size_t best = shares.size();
  *value = bound;
  for (size_t c = 0; c < shares.size(); ++c) {
    if (in[c]) continue;
    const double v = Criterion(h + shares[c].h, m + shares[c].m, length);
    if (v < *value) *value = v, best = c;
  }
  return best;
}

}  // namespace

std::vector<PlannedPose> ReachablePoses(const GeneratorOptions& scene, int count, uint64_t seed) {
  GeneratorOptions o = scene;
  o.seed = seed;
  std::vector<PlannedPose> out;
  for (const PoseSample& s : SamplePoses(o, count)) {
    if (BoardFullyVisible(scene.camera, scene.board, s.cam_from_target, scene.edge_margin)) {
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

PosePlan PlanPoses(const GeneratorOptions& scene, const PlanNoise& noise,
                   const PlanOptions& options) {
  PosePlan plan;
  if (const std::string why = scene.Check(); !why.empty()) {
    plan.error = why;
    return plan;
  }
  if (options.views < 3) {
    plan.error = "--views must be at least 3 (X and Z need two motions about distinct axes)";
    return plan;
  }
  const double length = std::max(0.0, options.length_m);
  const std::vector<PlannedPose> pool = Candidates(scene, options);
  plan.candidates = static_cast<int>(pool.size());
  if (static_cast<int>(pool.size()) < options.views) {
    plan.error = "only " + std::to_string(pool.size()) + " of " +
                 std::to_string(options.candidates) +
                 " sampled poses show the whole board; widen the distance bounds or lower "
                 "--edge-margin";
    return plan;
  }
  // Greedy start, on the ridge.
  Mat12 ridge;
  const std::vector<Share> shares =
      PoolShares(scene, noise, pool, CornerPoints(scene.board), &ridge);
  std::vector<size_t> chosen;
  std::vector<char> in(pool.size(), 0);
  Mat12 h = ridge, m = Mat12::Zero();
  for (int step = 0; step < options.views; ++step) {
    double value;
    const size_t best =
        BestAddition(shares, in, h, m, length, std::numeric_limits<double>::infinity(), &value);
    if (best == pool.size()) break;
    in[best] = 1;
    chosen.push_back(best);
    h += shares[best].h;
    m += shares[best].m;
  }
  // Exchange: each chosen pose for the candidate that lowers the criterion
  // most, while one does.
  h -= ridge;
  double current = Criterion(h, m, length);
  for (int pass = 0; pass < options.exchange_passes; ++pass) {
    bool changed = false;
    for (size_t i = 0; i < chosen.size(); ++i) {
      const Mat12 h_without = h - shares[chosen[i]].h, m_without = m - shares[chosen[i]].m;
      double best_c;
      const size_t best =
          BestAddition(shares, in, h_without, m_without, length, current * (1 - 1e-9), &best_c);
      if (best == pool.size()) continue;
      in[chosen[i]] = 0;
      in[best] = 1;
      chosen[i] = best;
      h = h_without + shares[best].h;
      m = m_without + shares[best].m;
      current = best_c;
      changed = true;
    }
    if (!changed) break;
  }
  std::vector<PlannedPose> poses;
  for (size_t c : chosen) poses.push_back(pool[c]);
  plan.poses = ShortPath(poses, TurnLength(scene), &plan.path_m);
  plan.prediction = Predict(h, m, length);
  if (!plan.prediction.ok) plan.error = "the planned poses do not determine X and Z";
  return plan;
}

NextPoses PlanNextPoses(const GeneratorOptions& scene, const PlanNoise& noise,
                        const std::vector<PlannedPose>& have, int count,
                        const PlanOptions& options) {
  NextPoses next;
  if (const std::string why = scene.Check(); !why.empty()) {
    next.error = why;
    return next;
  }
  const double length = std::max(0.0, options.length_m);
  const std::vector<Vec3> points = CornerPoints(scene.board);
  const std::vector<PlannedPose> pool = Candidates(scene, options);
  if (static_cast<int>(pool.size()) < count) {
    next.error = "only " + std::to_string(pool.size()) + " sampled poses show the whole board";
    return next;
  }
  Mat12 h = Mat12::Zero(), m = Mat12::Zero();
  SumShares(scene, noise, have, points, &h, &m);
  Mat12 ridge;
  const std::vector<Share> shares = PoolShares(scene, noise, pool, points, &ridge);
  // The ridge only while the set the user has does not determine X and Z.
  if (Determined(h)) ridge.setZero();
  std::vector<char> in(pool.size(), 0);
  for (int step = 0; step < count; ++step) {
    double value;
    const size_t best = BestAddition(shares, in, h + ridge, m, length,
                                     std::numeric_limits<double>::infinity(), &value);
    if (best == pool.size()) break;
    in[best] = 1;
    h += shares[best].h;
    m += shares[best].m;
    next.poses.push_back(pool[best]);
    next.predictions.push_back(Predict(h, m, length));
  }
  return next;
}

}  // namespace rwhe
