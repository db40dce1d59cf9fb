#include "rwhe/consistency.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "stats.h"
#include "text.h"

namespace rwhe {

namespace {

// The pair checks compare each view with at most kPartners others, so that
// they stay linear in the views (all pairs of 1000 views is half a million
// checks per round, and the screening drops views round by round). Up to
// kPartners + 1 views every pair is compared, as before.
constexpr size_t kPartners = 64;

// The views compared with view v of n: all the others, or beyond
// kPartners + 1 views kPartners of them spread evenly around it (offsets
// 1 + k (n - 1) / kPartners, distinct since n - 1 > kPartners).
std::vector<size_t> Partners(size_t n, size_t v) {
  std::vector<size_t> out;
  if (n <= kPartners + 1) {
    for (size_t j = 0; j < n; ++j)
      if (j != v) out.push_back(j);
    return out;
  }
  for (size_t k = 0; k < kPartners; ++k) out.push_back((v + 1 + k * (n - 1) / kPartners) % n);
  return out;
}

// Calls fn(i, j) for the pairs of n views the checks compare: every pair
// i < j once up to kPartners + 1 views, else each view with its Partners.
template <typename Fn>
void ForEachPair(size_t n, Fn fn) {
  for (size_t i = 0; i < n; ++i) {
    for (size_t j : Partners(n, i)) {
      if (n > kPartners + 1 || j > i) fn(i, j);
    }
  }
}

// Of view v's pairs with the other kept views: how many, how many break,
// how many of those break the angle, and how many the pitch.
struct ViewCount {
  int total = 0;
  int broken = 0;
  int angle = 0;
  int pitch = 0;
  double Fraction() const { return total ? static_cast<double>(broken) / total : 0.0; }
};

ViewCount CountView(const Problem& p, const std::vector<bool>& kept, size_t v,
                    const ConsistencyOptions& options) {
  ViewCount c;
  for (size_t j : Partners(p.views.size(), v)) {
    if (!kept[j]) continue;
    const PairCheck pc = CheckPair(p.views[v], p.views[j], options);
    ++c.total;
    c.broken += pc.Broken();
    c.angle += pc.angle_broken;
    c.pitch += pc.pitch_broken;
  }
  return c;
}

// The relative motions of views i -> j: A_ij = inv(A_j) A_i and
// B_ij = B_j inv(B_i), so that A_ij X = X B_ij.
Rigid ToolMotion(const View& vi, const View& vj) {
  return vj.base_from_tool.inverse() * vi.base_from_tool;
}
// camera_scale: ConsistencyOptions::camera_scale (the translation scales
// with the board, the rotation does not).
Rigid CameraMotion(const View& vi, const View& vj, double camera_scale) {
  Rigid b = vj.cam_from_target * vi.cam_from_target.inverse();
  b.translation() *= camera_scale;
  return b;
}

// Kabsch: the rotation R minimising sum |alpha - R beta|^2, from
// h = sum beta alpha^T: the rotation nearest to h^T.
Mat3 KabschRotation(const Mat3& h) { return NearestRotation(h.transpose()); }

}  // namespace

Screw ScrewOf(const Rigid& motion) {
  Screw s;
  const Vec3 aa = AxisAngleFromRotation(motion.linear());
  s.angle = aa.norm();
  if (s.angle > 1e-12) s.axis = aa / s.angle;
  s.pitch = motion.translation().dot(s.axis);
  return s;
}

PairCheck CheckPair(const View& vi, const View& vj, const ConsistencyOptions& options) {
  const Rigid a = ToolMotion(vi, vj);
  const Rigid b = CameraMotion(vi, vj, options.camera_scale);
  const Screw sa = ScrewOf(a), sb = ScrewOf(b);
  PairCheck c;
  c.angle_a = sa.angle;
  c.angle_b = sb.angle;
  c.pitch_a = sa.pitch;
  c.pitch_b = sb.pitch;
  c.translation_b = b.translation().norm();
  c.angle_broken = std::abs(sa.angle - sb.angle) > Rad(options.angle_tol_deg);
  const double min_angle = Rad(options.pitch_min_angle_deg);
  c.pitch_compared = sa.angle > min_angle && sb.angle > min_angle;
  if (c.pitch_compared) {
    // Near a half turn the axis' sign is noise, and with it the pitch's.
    const bool half_turn = std::max(sa.angle, sb.angle) > kPi - Rad(10.0);
    const double diff = half_turn ? std::abs(std::abs(sa.pitch) - std::abs(sb.pitch))
                                  : std::abs(sa.pitch - sb.pitch);
    c.pitch_tol = options.pitch_tol_m + options.pitch_tol_rel * c.translation_b;
    c.pitch_broken = diff > c.pitch_tol;
  }
  return c;
}

double BrokenFraction(const Problem& p, const std::vector<bool>& kept, size_t v,
                      const ConsistencyOptions& options) {
  return CountView(p, kept, v, options).Fraction();
}

PairCount CountBrokenPairs(const Problem& p, const ConsistencyOptions& options) {
  // The invariants cannot see every misreading: inverted robot poses give
  // relative motions conjugate to the inverses of the true ones, with the
  // same angles and pitches. One common R_X must also map every B axis onto
  // its A axis; it is fitted to all pairs (Kabsch on the axis-angle vectors).
  struct Axes {
    Vec3 alpha, beta;
  };
  std::vector<Axes> axes;
  std::vector<bool> broken, angle_broken;
  ForEachPair(p.views.size(), [&](size_t i, size_t j) {
    const PairCheck pc = CheckPair(p.views[i], p.views[j], options);
    const Rigid a = ToolMotion(p.views[i], p.views[j]);
    const Rigid b = CameraMotion(p.views[i], p.views[j], options.camera_scale);
    axes.push_back({AxisAngleFromRotation(a.linear()), AxisAngleFromRotation(b.linear())});
    broken.push_back(pc.Broken());
    angle_broken.push_back(pc.angle_broken);
  });
  // Fitted to the pairs that keep the invariants, then twice again to those
  // that also fit, so that a few bad views do not spoil R_X for the rest.
  std::vector<bool> fits(axes.size());
  for (size_t k = 0; k < axes.size(); ++k) fits[k] = !broken[k];
  for (int round = 0; round < 3; ++round) {
    Mat3 h = Mat3::Zero();
    for (size_t k = 0; k < axes.size(); ++k)
      if (fits[k]) h += axes[k].beta * axes[k].alpha.transpose();
    const Mat3 r = KabschRotation(h);
    for (size_t k = 0; k < axes.size(); ++k) {
      const double misfit = (axes[k].alpha - r * axes[k].beta).norm();
      fits[k] = !broken[k] &&
                misfit <= Rad(options.angle_tol_deg) + options.axis_tol_rel * axes[k].alpha.norm();
    }
  }
  PairCount c;
  for (size_t k = 0; k < axes.size(); ++k) {
    ++c.pairs;
    c.broken += !fits[k];
    c.angle_broken += angle_broken[k];
  }
  return c;
}

ConsistencyReport CheckMotionConsistency(const Problem& problem, double tol_deg) {
  ConsistencyOptions options;
  options.angle_tol_deg = tol_deg;
  return CheckMotionConsistency(problem, options);
}

ConsistencyReport CheckMotionConsistency(const Problem& problem,
                                         const ConsistencyOptions& options) {
  ConsistencyReport report;
  const std::vector<bool> kept(problem.views.size(), true);
  for (size_t v = 0; v < problem.views.size(); ++v) {
    const double f = BrokenFraction(problem, kept, v, options);
    if (f > 0.5) {
      report.bad_views.push_back(static_cast<int>(v));
      report.bad_fraction.push_back(f);
    }
  }
  return report;
}

void EnforceConsistency(Problem* problem, const ConsistencyOptions& options,
                        const AlternativeView& alternative, const std::string& alternative_note,
                        std::vector<DroppedView>* dropped, std::vector<CorrectedView>* corrected) {
  Problem& p = *problem;
  if (p.views.size() < 3) return;
  std::vector<bool> kept(p.views.size(), true);
  for (;;) {
    size_t worst = 0;
    ViewCount worst_c;
    for (size_t v = 0; v < p.views.size(); ++v) {
      if (!kept[v]) continue;
      const ViewCount c = CountView(p, kept, v, options);
      if (c.Fraction() > worst_c.Fraction()) worst_c = c, worst = v;
    }
    if (worst_c.Fraction() <= 0.5) break;
    View other;
    bool fixed = false;
    if (alternative && alternative(worst, &other)) {
      std::swap(p.views[worst], other);
      if (BrokenFraction(p, kept, worst, options) <= 0.5) {
        fixed = true;
        corrected->push_back({p.views[worst].name, alternative_note});
      } else {
        std::swap(p.views[worst], other);
      }
    }
    if (!fixed) {
      kept[worst] = false;
      std::ostringstream why;
      why << "breaks motion consistency with " << worst_c.broken << " of " << worst_c.total
          << " views (" << static_cast<int>(100 * worst_c.Fraction() + 0.5) << "%): ";
      if (worst_c.angle > 0) {
        why << "the tool and camera rotation angles differ by more than " << options.angle_tol_deg
            << " deg for " << worst_c.angle;
        if (worst_c.pitch > 0) why << ", ";
      }
      if (worst_c.pitch > 0) {
        why << "their pitch (translation along the rotation axis) differs by more than "
            << FixedText(1e3 * options.pitch_tol_m, 0) << " mm + "
            << FixedText(100 * options.pitch_tol_rel, 0) << "% of the camera's translation for "
            << worst_c.pitch;
      }
      why << " (robot pose not matching the image, or images out of order)";
      dropped->push_back({p.views[worst].name, why.str()});
    }
  }
  std::vector<View> views;
  for (size_t v = 0; v < p.views.size(); ++v)
    if (kept[v]) views.push_back(std::move(p.views[v]));
  p.views = std::move(views);
}

bool EstimateToolFromCam(const Problem& p, const ConsistencyOptions& options,
                         Rigid* tool_from_cam) {
  struct Pair {
    Rigid a, b;
  };
  std::vector<Pair> pairs;
  Mat3 h = Mat3::Zero();  // sum of beta alpha^T
  std::vector<Vec3> axes;
  ForEachPair(p.views.size(), [&](size_t i, size_t j) {
    const PairCheck pc = CheckPair(p.views[i], p.views[j], options);
    if (pc.Broken() || std::min(pc.angle_a, pc.angle_b) < Rad(5.0)) return;
    const Rigid a = ToolMotion(p.views[i], p.views[j]);
    const Rigid b = CameraMotion(p.views[i], p.views[j], options.camera_scale);
    const Vec3 alpha = AxisAngleFromRotation(a.linear());
    const Vec3 beta = AxisAngleFromRotation(b.linear());
    h += beta * alpha.transpose();
    axes.push_back(alpha.normalized());
    pairs.push_back({a, b});
  });
  double spread = 0;
  for (size_t k = 1; k < axes.size(); ++k) spread = std::max(spread, axes[0].cross(axes[k]).norm());
  if (pairs.size() < 2 || spread < std::sin(Rad(5.0))) return false;
  const Mat3 r = KabschRotation(h);
  // (R_A - I) t_X = R_X t_B - t_A, normal equations.
  Mat3 n = Mat3::Zero();
  Vec3 rhs = Vec3::Zero();
  for (const Pair& q : pairs) {
    const Mat3 m = q.a.linear() - Mat3::Identity();
    n += m.transpose() * m;
    rhs += m.transpose() * (r * q.b.translation() - q.a.translation());
  }
  *tool_from_cam = MakeRigid(r, n.ldlt().solve(rhs));
  return tool_from_cam->matrix().allFinite();
}

LoopResiduals ComputeLoopResiduals(const Problem& problem, const Rigid& tool_from_cam,
                                   double camera_scale) {
  const bool scaled = camera_scale != 1.0;
  const Problem rescaled = scaled ? ScaleBoard(problem, camera_scale) : Problem();
  const Problem& p = scaled ? rescaled : problem;
  const Rigid z = AverageBaseFromTarget(p, tool_from_cam);
  LoopResiduals r;
  for (const View& v : p.views) {
    Vec3 centre = Vec3::Zero();
    for (const Vec3& w : v.target_points) centre += w;
    if (!v.target_points.empty()) centre /= static_cast<double>(v.target_points.size());
    const Rigid zi = v.base_from_tool * tool_from_cam * v.cam_from_target;
    r.translation.push_back((zi * centre - z * centre).norm());
    r.rotation.push_back(GeodesicAngle(zi.linear(), z.linear()));
  }
  return r;
}

void DropLoopOutliers(Problem* problem, const ConsistencyOptions& options,
                      std::vector<DroppedView>* dropped) {
  Problem& p = *problem;
  const size_t max_drops = p.views.size() / 4;
  for (size_t drops = 0; drops < max_drops && p.views.size() >= 5; ++drops) {
    Rigid x;
    if (!EstimateToolFromCam(p, options, &x)) return;
    const LoopResiduals r = ComputeLoopResiduals(p, x, options.camera_scale);
    const double limit_t = RobustLimit(r.translation, options.loop_sigmas, options.loop_floor_m);
    const double limit_r =
        RobustLimit(r.rotation, options.loop_sigmas, Rad(options.loop_floor_deg));
    size_t worst = 0;
    double worst_score = 0;
    for (size_t v = 0; v < p.views.size(); ++v) {
      const double score = std::max(r.translation[v] / limit_t, r.rotation[v] / limit_r);
      if (score > worst_score) worst_score = score, worst = v;
    }
    if (worst_score <= 1.0) return;
    const ViewCount c = CountView(p, std::vector<bool>(p.views.size(), true), worst, options);
    int pitch_compared = 0;
    for (size_t j : Partners(p.views.size(), worst)) {
      pitch_compared += CheckPair(p.views[worst], p.views[j], options).pitch_compared;
    }
    std::ostringstream why;
    why << "breaks motion consistency: its loop base_from_tool * X * cam_from_target misses the "
           "common base_from_target by "
        << FixedText(1e3 * r.translation[worst], 1) << " mm / "
        << FixedText(Deg(r.rotation[worst]), 2) << " deg (limit " << FixedText(1e3 * limit_t, 1)
        << " mm / " << FixedText(Deg(limit_r), 2) << " deg; median of the views "
        << FixedText(1e3 * Median(r.translation), 1) << " mm / "
        << FixedText(Deg(Median(r.rotation)), 2) << " deg), and its motions' pitch (translation "
        << "along the rotation axis) disagrees with the camera's for " << c.pitch << " of "
        << pitch_compared << " pairs, the angle for " << c.angle << " of " << c.total
        << " (robot pose off, or not matching the image)";
    dropped->push_back({p.views[worst].name, why.str()});
    p.views.erase(p.views.begin() + static_cast<long>(worst));
  }
}

namespace {

// The weighted median of `values` (weights > 0): the minimiser of
// sum w |v - m|.
double WeightedMedian(std::vector<std::pair<double, double>> value_weight) {
  std::sort(value_weight.begin(), value_weight.end());
  double total = 0;
  for (const auto& vw : value_weight) total += vw.second;
  double run = 0;
  for (const auto& vw : value_weight) {
    run += vw.second;
    if (run >= 0.5 * total) return vw.first;
  }
  return value_weight.empty() ? kNaN : value_weight.back().first;
}

}  // namespace

ScaleFit FitCameraScale(const Problem& p, const ConsistencyOptions& options) {
  ScaleFit fit;
  const size_t n = p.views.size();
  if (n < 3) return fit;
  struct Pair {
    size_t i, j;
    Rigid a, b;
    double pitch_a, pitch_b, translation_b;
  };
  std::vector<Pair> pairs;
  Mat3 h = Mat3::Zero();  // sum of beta alpha^T (Kabsch)
  const double lo = Rad(options.pitch_min_angle_deg), hi = Rad(170.0);
  ForEachPair(n, [&](size_t i, size_t j) {
    const Rigid a = ToolMotion(p.views[i], p.views[j]);
    const Rigid b = CameraMotion(p.views[i], p.views[j], 1.0);
    const Screw sa = ScrewOf(a), sb = ScrewOf(b);
    if (std::abs(sa.angle - sb.angle) > Rad(options.angle_tol_deg)) return;
    if (std::min(sa.angle, sb.angle) <= lo || std::max(sa.angle, sb.angle) >= hi) return;
    h += (sb.angle * sb.axis) * (sa.angle * sa.axis).transpose();
    pairs.push_back({i, j, a, b, sa.pitch, sb.pitch, b.translation().norm()});
  });
  fit.pairs = static_cast<int>(pairs.size());
  if (pairs.size() < 6) return fit;
  const Mat3 r = KabschRotation(h);
  // Pitch tolerance of a pair with the camera's translations divided by f.
  const auto agrees = [&](const Pair& q, double f) {
    return std::abs(q.pitch_b / f - q.pitch_a) <=
           options.pitch_tol_m + options.pitch_tol_rel * q.translation_b / f;
  };
  std::vector<std::pair<double, double>> ratios;
  for (const Pair& q : pairs) {
    if (std::abs(q.pitch_a) < 1e-6) continue;
    const double tol = options.pitch_tol_m + options.pitch_tol_rel * q.translation_b;
    ratios.push_back({q.pitch_b / q.pitch_a, std::abs(q.pitch_a) / tol});
  }
  double f = WeightedMedian(ratios);
  if (!(f > 0) || !std::isfinite(f)) return fit;
  // Normal equations of (R_A - I) t_X - lambda R_X t_B = -t_A, unknowns
  // (t_X, lambda = 1 / f), each pair weighted by its pitch tolerance; per
  // view too, for the jackknife.
  using Mat4x4 = Eigen::Matrix4d;
  using Vec4 = Eigen::Vector4d;
  Mat4x4 normal;
  Vec4 rhs;
  std::vector<Mat4x4> view_normal(n);
  std::vector<Vec4> view_rhs(n);
  std::vector<int> view_pairs(n);
  for (int round = 0; round < 2; ++round) {
    normal.setZero();
    rhs.setZero();
    for (size_t v = 0; v < n; ++v)
      view_normal[v].setZero(), view_rhs[v].setZero(), view_pairs[v] = 0;
    for (const Pair& q : pairs) {
      if (!agrees(q, f)) continue;
      const double w = 1.0 / (options.pitch_tol_m + options.pitch_tol_rel * q.translation_b / f);
      Eigen::Matrix<double, 3, 4> m;
      m.leftCols<3>() = q.a.linear() - Mat3::Identity();
      m.col(3) = -(r * q.b.translation());
      const Mat4x4 nn = w * w * m.transpose() * m;
      const Vec4 g = -w * w * m.transpose() * q.a.translation();
      normal += nn;
      rhs += g;
      for (size_t v : {q.i, q.j}) view_normal[v] += nn, view_rhs[v] += g, ++view_pairs[v];
    }
    const Vec4 u = normal.ldlt().solve(rhs);
    if (!u.allFinite() || !(u(3) > 0)) return fit;
    f = 1.0 / u(3);
  }
  fit.factor = f;
  for (const Pair& q : pairs) {
    fit.agree += agrees(q, f);
    fit.agree_given += agrees(q, 1.0);
  }
  // Jackknife over the views that have pairs in the fit.
  std::vector<double> leave_one_out;
  for (size_t v = 0; v < n; ++v) {
    if (view_pairs[v] == 0) continue;
    const Vec4 u = (normal - view_normal[v]).ldlt().solve(rhs - view_rhs[v]);
    if (u.allFinite() && u(3) > 0) leave_one_out.push_back(1.0 / u(3));
  }
  const double m = static_cast<double>(leave_one_out.size());
  if (m >= 3) {
    double mean = 0;
    for (double x : leave_one_out) mean += x;
    mean /= m;
    double ss = 0;
    for (double x : leave_one_out) ss += (x - mean) * (x - mean);
    fit.sigma = std::sqrt((m - 1) / m * ss);
  }
  // t_X at f and at f = 1 (lambda fixed).
  const Vec4 u = normal.ldlt().solve(rhs);
  const Vec3 t_fixed =
      normal.topLeftCorner<3, 3>().ldlt().solve(rhs.head<3>() - normal.topRightCorner<3, 1>());
  fit.x_shift_m = (u.head<3>() - t_fixed).norm();
  fit.valid = fit.agree >= 6 && std::isfinite(fit.sigma);
  return fit;
}

void CheckMotionNotDegenerate(const Problem& p, const std::string& source) {
  std::vector<Vec3> axes;
  ForEachPair(p.views.size(), [&](size_t i, size_t j) {
    const Vec3 aa = AxisAngleFromRotation(ToolMotion(p.views[i], p.views[j]).linear());
    if (aa.norm() > Rad(2.0)) axes.push_back(aa.normalized());
  });
  // The widest angle between two of the axes (as lines), by two sweeps:
  // the axis farthest from the first, then the axis farthest from that one.
  // Linear in the axes (all pairs of them made this quartic in the views:
  // 1.8 s at 300 views); never more than the widest angle, and at least
  // half of it, so a set refused here has no two axes 10 deg apart.
  const auto farthest = [&](const Vec3& from, double* sine) {
    size_t far = 0;
    *sine = 0;
    for (size_t k = 0; k < axes.size(); ++k) {
      const double s = from.cross(axes[k]).norm();
      if (s > *sine) *sine = s, far = k;
    }
    return far;
  };
  double best = 0, second = 0;
  if (!axes.empty()) {
    const size_t b = farthest(axes[0], &best);
    farthest(axes[b], &second);
    best = std::max(best, second);
  }
  if (best < std::sin(Rad(5.0))) {
    throw InputError(source +
                     ": degenerate robot motion: the tool poses need rotations of more "
                     "than 2 degrees about at least two non-parallel axes to determine "
                     "tool_from_cam (add poses that tilt the tool about different axes)");
  }
}

}  // namespace rwhe
