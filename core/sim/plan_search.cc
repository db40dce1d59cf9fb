// The search: the selection from the candidates (greedy starts, Fedorov
// exchange) and the continuous refinement.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>

#include "plan_internal.h"
#include "rwhe/cancel.h"
#include "rwhe/sim/plan.h"

namespace rwhe {
namespace plan_internal {
namespace {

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

}  // namespace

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

}  // namespace plan_internal

}  // namespace rwhe
