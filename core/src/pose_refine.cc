// RefinePoseFromPixels (pose_refine.h): PnP by Gauss-Newton from a nearby pose,
// for the study's noisy views and the intrinsics' sensitivity.
#include "rwhe/pose_refine.h"

#include <cmath>

namespace rwhe {
namespace {

// The reprojection residuals of a pose (R, t): 2 per point, and (with
// jacobian) their Jacobian by (omega, dt) of R' = Exp(omega) R, t' = t + dt.
// False for a point at or behind the camera.
bool PnpResiduals(const std::vector<Vec3>& points, const std::vector<Vec2>& pixels, const Mat3& K,
                  const Mat3& R, const Vec3& t, double* cost, Eigen::Matrix<double, 6, 6>* jtj,
                  Eigen::Matrix<double, 6, 1>* jtr) {
  *cost = 0;
  if (jtj) {
    jtj->setZero();
    jtr->setZero();
  }
  for (size_t k = 0; k < points.size(); ++k) {
    const Vec3 rw = R * points[k];
    const Vec3 c = rw + t;
    const Vec3 h = K * c;
    if (!(c.z() > 1e-9) || !(h.z() > 0)) return false;
    const double inv_z = 1.0 / h.z();
    const Vec2 uv(h.x() * inv_z, h.y() * inv_z);
    const Vec2 r = pixels[k] - uv;
    *cost += r.squaredNorm();
    if (!jtj) continue;
    // d uv / dc, then dc / d(omega, dt) = [-[R W]x, I].
    Eigen::Matrix<double, 2, 3> duv_dc;
    duv_dc.row(0) = (K.row(0) - uv.x() * K.row(2)) * inv_z;
    duv_dc.row(1) = (K.row(1) - uv.y() * K.row(2)) * inv_z;
    Eigen::Matrix<double, 2, 6> j;  // of uv (the residual's is its negative)
    j.leftCols<3>() = -duv_dc * Skew(rw);
    j.rightCols<3>() = duv_dc;
    jtj->noalias() += j.transpose() * j;
    jtr->noalias() -= j.transpose() * r;
  }
  return std::isfinite(*cost);
}

}  // namespace

bool RefinePoseFromPixels(const std::vector<Vec3>& points, const std::vector<Vec2>& pixels,
                          const Mat3& K, Rigid* cam_from_target) {
  if (points.size() < 4 || points.size() != pixels.size()) return false;
  Mat3 R = cam_from_target->linear();
  Vec3 t = cam_from_target->translation();
  double cost = 0;
  Eigen::Matrix<double, 6, 6> jtj;
  Eigen::Matrix<double, 6, 1> jtr;
  for (int iteration = 0; iteration < 20; ++iteration) {
    if (!PnpResiduals(points, pixels, K, R, t, &cost, &jtj, &jtr)) return false;
    const Eigen::Matrix<double, 6, 1> step = jtj.ldlt().solve(jtr);
    if (!step.allFinite()) return false;
    double next = cost;
    double fraction = 1.0;
    for (int halving = 0; halving < 12; ++halving, fraction *= 0.5) {
      const Mat3 R_next = RotationFromAxisAngle(-fraction * step.head<3>()) * R;
      const Vec3 t_next = t - fraction * step.tail<3>();
      if (PnpResiduals(points, pixels, K, R_next, t_next, &next, nullptr, nullptr) &&
          next <= cost) {
        R = R_next;
        t = t_next;
        break;
      }
      next = cost;
    }
    // Converged when the cost no longer falls by 1e-12 of itself: along the
    // pose's least certain direction (tilt against shift) that is ~1e-9 rad.
    if (!(cost - next > 1e-12 * cost)) {
      *cam_from_target = MakeRigid(NearestRotation(R), t);
      return true;
    }
  }
  return false;
}

}  // namespace rwhe
