#include "visp_vvs.h"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "rwhe/linalg.h"

namespace rwhe {
namespace visp_vvs {

namespace {

// The 6 residuals of one pair at X (rotation, then translation).
Vec6 Residual(const MotionPair& p, const Mat3& r_x, const Vec3& t_x) {
  Vec6 e;
  e.head<3>() = r_x * p.c_theta_u - p.e_theta_u;
  e.tail<3>() = (p.e_rotation - Mat3::Identity()) * t_x - r_x * p.c_translation + p.e_translation;
  return e;
}

}  // namespace

std::vector<MotionPair> MotionPairs(const Problem& problem) {
  const size_t n = problem.views.size();
  std::vector<MotionPair> pairs;
  pairs.reserve(n * (n - 1) / 2);
  for (size_t i = 0; i < n; ++i) {
    const View& vi = problem.views[i];
    const Rigid target_from_cam_i = vi.cam_from_target.inverse();
    for (size_t j = i + 1; j < n; ++j) {
      const View& vj = problem.views[j];
      const Rigid e = vj.base_from_tool.inverse() * vi.base_from_tool;  // ejMei
      const Rigid c = vj.cam_from_target * target_from_cam_i;           // cjMci
      MotionPair p;
      p.e_rotation = e.linear();
      p.e_translation = e.translation();
      p.e_theta_u = AxisAngleFromRotation(e.linear());
      p.c_translation = c.translation();
      p.c_theta_u = AxisAngleFromRotation(c.linear());
      pairs.push_back(p);
    }
  }
  return pairs;
}

double Cost(const std::vector<MotionPair>& pairs, const Rigid& tool_from_cam) {
  const Mat3 r_x = tool_from_cam.linear();
  const Vec3 t_x = tool_from_cam.translation();
  double sum = 0;
  for (const MotionPair& p : pairs) sum += Residual(p, r_x, t_x).squaredNorm();
  return 0.5 * sum;
}

Rigid Exp(const Vec6& v) {
  const Vec3 w = v.tail<3>();
  const double theta = w.norm();
  // sin(t)/t, (1 - cos t)/t^2, (1 - sin(t)/t)/t^2, by series near 0.
  double sinc, mcosc, msinc;
  if (theta < 1e-4) {
    const double t2 = theta * theta;
    sinc = 1 - t2 / 6;
    mcosc = 0.5 - t2 / 24;
    msinc = 1.0 / 6 - t2 / 120;
  } else {
    sinc = std::sin(theta) / theta;
    mcosc = (1 - std::cos(theta)) / (theta * theta);
    msinc = (1 - sinc) / (theta * theta);
  }
  const Mat3 s = Skew(w);
  const Mat3 v_left = sinc * Mat3::Identity() + mcosc * s + msinc * w * w.transpose();
  return MakeRigid(RotationFromAxisAngle(w), v_left * v.head<3>());
}

StepsResult Steps(const std::vector<MotionPair>& pairs, const Rigid& start, double gain,
                  int max_steps, double tolerance) {
  StepsResult out;
  out.tool_from_cam = start;
  out.initial_cost = Cost(pairs, start);
  out.final_cost = out.initial_cost;
  while (out.steps < max_steps && !out.converged) {
    const Mat3 r_x = out.tool_from_cam.linear();
    const Vec3 t_x = out.tool_from_cam.translation();
    // Normal equations of the stacked L (6 rows a pair): H = L^T L, g = L^T e.
    Mat6 h = Mat6::Zero();
    Vec6 g = Vec6::Zero();
    for (const MotionPair& p : pairs) {
      Eigen::Matrix<double, 6, 6> l = Eigen::Matrix<double, 6, 6>::Zero();
      l.block<3, 3>(0, 3) = -r_x * Skew(p.c_theta_u);
      l.block<3, 3>(3, 0) = (p.e_rotation - Mat3::Identity()) * r_x;
      l.block<3, 3>(3, 3) = r_x * Skew(p.c_translation);
      h.noalias() += l.transpose() * l;
      g.noalias() += l.transpose() * Residual(p, r_x, t_x);
    }
    // L^+ e through H's eigen-decomposition, with ViSP's rank test: L's
    // singular values (sqrt of H's eigenvalues) under 1e-6 of the largest
    // make its rank below 6, where ViSP's VVS gives up.
    const SymmetricEigenResult<6> eig = SymmetricEigen<6>(h);
    const Vec6 lambda = eig.values;
    if (!(lambda.minCoeff() > 1e-12 * lambda.maxCoeff())) {
      out.rank_deficient = true;
      return out;
    }
    const Vec6 v =
        -gain * (eig.vectors * ((eig.vectors.transpose() * g).array() / lambda.array()).matrix());
    out.tool_from_cam = out.tool_from_cam * Exp(v);
    ++out.steps;
    out.converged = std::sqrt(v.squaredNorm() / 6) < tolerance;
  }
  out.final_cost = Cost(pairs, out.tool_from_cam);
  return out;
}

}  // namespace visp_vvs
}  // namespace rwhe
