// The prediction: a view's share of X and Z's covariance, the criterion.

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "plan_internal.h"
#include "rwhe/cancel.h"
#include "rwhe/sim/plan.h"

namespace rwhe {
namespace plan_internal {
namespace {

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

// The floor of the pixel weight of a maximum-likelihood share (a criterion
// for the robot's noise alone still needs the pixels to be informative).
constexpr double kMinPixelWeight = 1e-2;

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

}  // namespace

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

double Criterion(const Mat12& h, const Mat12& m, double length, Mat12* covariance) {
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

bool Determined(const Mat12& h) {
  const Eigen::Matrix<double, 12, 1> d = h.diagonal();
  if (!(d.minCoeff() > 0)) return false;
  const Eigen::Matrix<double, 12, 1> s = d.cwiseSqrt().cwiseInverse();
  const Mat12 scaled = s.asDiagonal() * h * s.asDiagonal();
  const Eigen::Matrix<double, 12, 1> e =
      Eigen::SelfAdjointEigenSolver<Mat12>(scaled, Eigen::EigenvaluesOnly).eigenvalues();
  return e(0) > 1e-12 * e(11);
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

void SumShares(const GeneratorOptions& scene, const PlanNoise& noise,
               const std::vector<PlannedPose>& poses, const std::vector<Vec3>& points, Mat12* h,
               Mat12* m) {
  for (const PlannedPose& p : poses) {
    const Share s = ShareOf(scene, noise, p.base_from_tool, points);
    *h += s.h;
    *m += s.m;
  }
}

}  // namespace plan_internal

using namespace plan_internal;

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

}  // namespace rwhe
