#include "rwhe/metrics.h"

#include <cmath>
#include <unordered_map>

namespace rwhe {

namespace {

Vec2 Project(const Mat3& K, const Vec3& p_cam) {
  const Vec3 h = K * p_cam;
  return h.head<2>() / h.z();
}

// Sum of squared reprojection errors of view `seen`'s corners mapped by
// cam_pred_from_target into view `pred`, pairing corners by id.
void AccumulateReprojection(const Mat3& K, const View& seen, const View& pred,
                            const Rigid& cam_pred_from_target, double* sum_sq, size_t* count) {
  ForEachPairedCorner(seen, pred, cam_pred_from_target, [&](const Vec3& p, const Vec2& pixel) {
    *sum_sq += (pixel - Project(K, p)).squaredNorm();
    ++*count;
  });
}

}  // namespace

void ForEachPairedCorner(const View& seen, const View& pred, const Rigid& cam_pred_from_target,
                         const std::function<void(const Vec3& p, const Vec2& pixel)>& f) {
  std::unordered_map<int, size_t> index;
  for (size_t k = 0; k < pred.corner_ids.size(); ++k) index[pred.corner_ids[k]] = k;
  for (size_t k = 0; k < seen.corner_ids.size(); ++k) {
    auto it = index.find(seen.corner_ids[k]);
    if (it == index.end()) continue;
    f(cam_pred_from_target * seen.target_points[k], pred.pixels[it->second]);
  }
}

const std::vector<MetricField>& MetricFields() {
  static const std::vector<MetricField> fields = {
      {"e_rR_deg", "e_rR deg", "e_rR (deg)", 5, false, &Metrics::e_rR_deg},
      {"e_rt_mm", "e_rt mm", "e_rt (mm)", 4, false, &Metrics::e_rt_mm},
      {"rrmse_px", "rrmse px", "rrmse (px)", 4, false, &Metrics::rrmse_px},
      {"e_aR_deg", "e_aR deg", "e_aR (deg)", 5, true, &Metrics::e_aR_deg},
      {"e_at_mm", "e_at mm", "e_at (mm)", 4, true, &Metrics::e_at_mm},
  };
  return fields;
}

Metrics MetricsAXXB(const Problem& problem, const Rigid& tool_from_cam) {
  Metrics m;
  const std::vector<Motion> motions = ConsecutiveMotions(problem);
  if (motions.empty()) return m;
  const Rigid& X = tool_from_cam;
  double sum_r = 0, sum_t = 0, sum_sq = 0;
  size_t count = 0;
  for (const Motion& mo : motions) {
    const Rigid& A = mo.tool_j_from_tool_i;
    const Rigid& B = mo.cam_j_from_cam_i;
    sum_r += RotationAngle((X.linear() * B.linear()).transpose() * A.linear() * X.linear());
    sum_t += ((A.linear() * X.translation() + A.translation()) -
              (X.linear() * B.translation() + X.translation()))
                 .norm();
    if (problem.HasPixels()) {
      const View& vi = problem.views[mo.i];
      const View& vj = problem.views[mo.j];
      // cam_j_from_target predicted through the robot: inv(X) A_ij X B_i.
      const Rigid cam_j_from_target = X.inverse() * A * X * vi.cam_from_target;
      AccumulateReprojection(problem.camera->K, vi, vj, cam_j_from_target, &sum_sq, &count);
    }
  }
  m.e_rR_deg = Deg(sum_r / motions.size());
  m.e_rt_mm = 1e3 * sum_t / motions.size();
  if (count > 0) m.rrmse_px = std::sqrt(sum_sq / count);
  return m;
}

Metrics MetricsAXZB(const Problem& problem, const Rigid& tool_from_cam,
                    const Rigid& base_from_target) {
  Metrics m;
  if (problem.views.empty()) return m;
  const Rigid& X = tool_from_cam;
  const Rigid& Z = base_from_target;
  double sum_r = 0, sum_t = 0, sum_sq = 0;
  size_t count = 0;
  for (const View& v : problem.views) {
    const Rigid tool_from_base = v.base_from_tool.inverse();
    const Rigid& B = v.cam_from_target;
    sum_r +=
        RotationAngle((X.linear() * B.linear()).transpose() * tool_from_base.linear() * Z.linear());
    sum_t += ((tool_from_base.linear() * Z.translation() + tool_from_base.translation()) -
              (X.linear() * B.translation() + X.translation()))
                 .norm();
    if (problem.HasPixels()) {
      // cam_from_target predicted through the robot: inv(X) inv(A_i) Z.
      const Rigid cam_from_target = X.inverse() * tool_from_base * Z;
      AccumulateReprojection(problem.camera->K, v, v, cam_from_target, &sum_sq, &count);
    }
  }
  m.e_rR_deg = Deg(sum_r / problem.views.size());
  m.e_rt_mm = 1e3 * sum_t / problem.views.size();
  if (count > 0) m.rrmse_px = std::sqrt(sum_sq / count);
  return m;
}

std::vector<double> PerViewRrmse(const Problem& problem, Formulation form,
                                 const Rigid& tool_from_cam, const Rigid& base_from_target) {
  std::vector<double> out(problem.views.size(), kNaN);
  if (!problem.HasPixels()) return out;
  const Rigid& X = tool_from_cam;
  for (size_t j = 0; j < problem.views.size(); ++j) {
    const View& v = problem.views[j];
    double sum_sq = 0;
    size_t count = 0;
    if (form == Formulation::kAXZB) {
      const Rigid cam_from_target = X.inverse() * v.base_from_tool.inverse() * base_from_target;
      AccumulateReprojection(problem.camera->K, v, v, cam_from_target, &sum_sq, &count);
    } else if (j > 0) {
      const View& prev = problem.views[j - 1];
      const Rigid a = v.base_from_tool.inverse() * prev.base_from_tool;  // tool_j_from_tool_i
      const Rigid cam_j_from_target = X.inverse() * a * X * prev.cam_from_target;
      AccumulateReprojection(problem.camera->K, prev, v, cam_j_from_target, &sum_sq, &count);
    }
    if (count > 0) out[j] = std::sqrt(sum_sq / count);
  }
  return out;
}

void AddAbsoluteErrors(const Rigid& tool_from_cam, const GroundTruth& truth, Metrics* m) {
  m->e_aR_deg = Deg(GeodesicAngle(tool_from_cam.linear(), truth.tool_from_cam.linear()));
  m->e_at_mm = 1e3 * (truth.tool_from_cam.translation() - tool_from_cam.translation()).norm();
}

}  // namespace rwhe
