// The reach: the limits, the candidates a plan chooses from.

#include <algorithm>
#include <cmath>
#include <random>

#include "plan_internal.h"
#include "rwhe/sim/plan.h"

namespace rwhe {
namespace plan_internal {
namespace {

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

}  // namespace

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

}  // namespace plan_internal

using namespace plan_internal;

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

}  // namespace rwhe
