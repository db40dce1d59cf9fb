// PlanPoses and PlanNextPoses: the candidates, the search, the path order.
#include "rwhe/sim/plan.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "plan_internal.h"

namespace rwhe {
namespace plan_internal {
namespace {

// The path's metres per radian of turn.
double TurnLength(const GeneratorOptions& scene) {
  return 0.5 * (scene.min_distance + scene.max_distance);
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

}  // namespace plan_internal

using namespace plan_internal;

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
