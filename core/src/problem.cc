#include "rwhe/problem.h"

namespace rwhe {

const char* UncertaintySourceName(UncertaintySource s) {
  return s == UncertaintySource::kJacobian ? "jacobian" : "jackknife";
}

Vec6 PerturbationOf(const Rigid& center, const Rigid& t) {
  Vec6 d;
  d.head<3>() = AxisAngleFromRotation(center.linear().transpose() * t.linear());
  d.tail<3>() = t.translation() - center.translation();
  return d;
}

std::vector<Motion> ConsecutiveMotions(const Problem& problem) {
  std::vector<Motion> motions;
  for (size_t i = 0; i + 1 < problem.views.size(); ++i) {
    const View& vi = problem.views[i];
    const View& vj = problem.views[i + 1];
    Motion m;
    m.i = static_cast<int>(i);
    m.j = static_cast<int>(i + 1);
    m.tool_j_from_tool_i = vj.base_from_tool.inverse() * vi.base_from_tool;
    m.cam_j_from_cam_i = vj.cam_from_target * vi.cam_from_target.inverse();
    motions.push_back(m);
  }
  return motions;
}

Problem ScaleBoard(const Problem& problem, double s) {
  Problem scaled = problem;
  for (View& v : scaled.views) {
    for (Vec3& p : v.target_points) p *= s;
    v.cam_from_target.translation() *= s;
  }
  return scaled;
}

Rigid AverageBaseFromTarget(const Problem& problem, const Rigid& tool_from_cam) {
  std::vector<Rigid> base_from_target;
  for (const View& v : problem.views) {
    base_from_target.push_back(v.base_from_tool * tool_from_cam * v.cam_from_target);
  }
  return AverageRigid(base_from_target);
}

}  // namespace rwhe
