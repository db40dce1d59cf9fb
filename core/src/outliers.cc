#include "rwhe/outliers.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <exception>

#include "rwhe/cancel.h"
#include "rwhe/holdout.h"
#include "rwhe/metrics.h"
#include "rwhe/prepare.h"
#include "rwhe/solve.h"
#include "stats.h"
#include "text.h"

namespace rwhe {

namespace {

// A view's score: held-out px at its corners, or for pose-only data the mm
// at the target origin with the orientation error as a displacement at the
// camera-to-board distance.
double Score(const Problem& problem, const HeldOutView& h) {
  if (!h.solved) return kNaN;
  if (problem.HasPixels() && h.axzb.corners > 0) return h.axzb.rrmse_px;
  const double distance_mm = 1e3 * problem.views[h.view].cam_from_target.translation().norm();
  return std::hypot(h.axzb.mm, Rad(h.axzb.deg) * distance_mm);
}

// View i's board predicted as inv(X) inv(A_i) Z, scored as LeaveOneViewOut
// scores its AXZB prediction (holdout.cc: at the view's own corners, px,
// or for pose-only data the target origin's miss and the angle).
HeldOutView PredictView(const Problem& problem, size_t i, const Rigid& X, const Rigid& Z) {
  const View& v = problem.views[i];
  const Rigid predicted = X.inverse() * v.base_from_tool.inverse() * Z;
  HeldOutView h;
  h.view = static_cast<int>(i);
  h.solved = true;
  const double rad = GeodesicAngle(predicted.linear(), v.cam_from_target.linear());
  double px_sq = 0, mm_sq = 0;
  size_t px_count = 0, mm_count = 0;
  if (v.corner_ids.empty() || !problem.HasPixels()) {
    mm_sq = (predicted.translation() - v.cam_from_target.translation()).squaredNorm();
    mm_count = 1;
  } else {
    const Mat3& K = problem.camera->K;
    const double focal = 0.5 * (K(0, 0) + K(1, 1));
    ForEachPairedCorner(v, v, predicted, [&](const Vec3& p, const Vec2& pixel) {
      const Vec3 q = K * p;
      if (!(q.z() > 0)) return;
      const double e = (pixel - q.head<2>() / q.z()).squaredNorm();
      px_sq += e;
      ++px_count;
      mm_sq += e * std::pow(p.z() / focal, 2);
      ++mm_count;
    });
  }
  if (px_count > 0) h.axzb.rrmse_px = std::sqrt(px_sq / px_count);
  if (mm_count > 0) h.axzb.mm = 1e3 * std::sqrt(mm_sq / mm_count);
  h.axzb.deg = Deg(std::sqrt(rad * rad));
  h.axzb.corners = px_count;
  h.axzb.predictions = 1;
  return h;
}

// rwhe.li's two linear least-squares systems (plugins/solvers/rwhe,
// rwhe_closed_forms.cc) as sums of each view's normal equations, so that
// the solve without view i is the sums less view i's terms: the exact
// leave-one-out solutions at O(1) each after one O(n) pass, where a solve
// per fold is O(n) and the screening O(n^2) (3000 views: 78 s).
//   Joint, u = [vec R_X; vec R_Z; t_X; t_Z], per view (12 rows)
//     kron(R_B^T, R_A) vec R_X - vec R_Z = 0,
//     kron(t_B^T, R_A) vec R_X + R_A t_X - t_Z = -t_A;
//   translations with R_X fixed, [R_A  -I] [t_X; t_Z] = -t_A - R_A R_X t_B,
//   whose normal equations are sum [I, -R_A^T; -R_A, I] and
//   sum [-R_A^T t_A - R_X t_B; t_A + kron(t_B^T, R_A) vec R_X].
using Mat24 = Eigen::Matrix<double, 24, 24>;
using Vec24 = Eigen::Matrix<double, 24, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat39 = Eigen::Matrix<double, 3, 9>;

struct LiSums {
  Mat24 joint = Mat24::Zero();
  Vec24 joint_rhs = Vec24::Zero();
  Mat6 trans = Mat6::Zero();
  Vec3 ra_t_ta = Vec3::Zero();       // sum R_A^T t_A
  Vec3 ta = Vec3::Zero();            // sum t_A
  Vec3 tb = Vec3::Zero();            // sum t_B
  Mat39 kron_tb_ra = Mat39::Zero();  // sum kron(t_B^T, R_A)

  static LiSums Of(const View& v) {
    const Mat3& ra = v.base_from_tool.linear();
    const Vec3 t_a = v.base_from_tool.translation();
    const Mat3& rb = v.cam_from_target.linear();
    const Vec3 t_b = v.cam_from_target.translation();
    Eigen::Matrix<double, 12, 24> m = Eigen::Matrix<double, 12, 24>::Zero();
    Mat39 k;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) m.block<3, 3>(3 * i, 3 * j) = rb(j, i) * ra;
      k.block<3, 3>(0, 3 * i) = t_b(i) * ra;
    }
    m.block<9, 9>(0, 9) = -Eigen::Matrix<double, 9, 9>::Identity();
    m.block<3, 9>(9, 0) = k;
    m.block<3, 3>(9, 18) = ra;
    m.block<3, 3>(9, 21) = -Mat3::Identity();
    LiSums s;
    s.joint.noalias() = m.transpose() * m;
    s.joint_rhs.noalias() = m.bottomRows<3>().transpose() * (-t_a);
    s.trans.topLeftCorner<3, 3>() = Mat3::Identity();
    s.trans.topRightCorner<3, 3>() = -ra.transpose();
    s.trans.bottomLeftCorner<3, 3>() = -ra;
    s.trans.bottomRightCorner<3, 3>() = Mat3::Identity();
    s.ra_t_ta = ra.transpose() * t_a;
    s.ta = t_a;
    s.tb = t_b;
    s.kron_tb_ra = k;
    return s;
  }
  void Add(const LiSums& o, double sign) {
    joint += sign * o.joint;
    joint_rhs += sign * o.joint_rhs;
    trans += sign * o.trans;
    ra_t_ta += sign * o.ra_t_ta;
    ta += sign * o.ta;
    tb += sign * o.tb;
    kron_tb_ra += sign * o.kron_tb_ra;
  }
};

// x = a^-1 b through LDLT when a is clearly of full rank (its reciprocal
// condition above 1e-12, i.e. the system's singular values within 1e-6 of
// each other, and its smallest eigenvalue well above rounding); false
// otherwise, for the caller to fall back to the solver's own SVD, which
// decides near-rank-deficient systems as rwhe.li does.
template <int N>
bool ClearlySolvable(const Eigen::Matrix<double, N, N>& a, const Eigen::Matrix<double, N, 1>& b,
                     Eigen::Matrix<double, N, 1>* x) {
  if (!a.allFinite() || !b.allFinite()) return false;
  const Eigen::LDLT<Eigen::Matrix<double, N, N>> ldlt(a);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return false;
  const double rcond = ldlt.rcond();
  if (!(rcond > 1e-12) || !(rcond * a.cwiseAbs().colwise().sum().maxCoeff() > 1e-12)) {
    return false;
  }
  *x = ldlt.solve(b);
  return x->allFinite();
}

// The nearest rotation of a 3x3 block known up to scale, as rwhe.li takes
// it; false for a (near-)singular block.
bool BlockRotation(const Mat3& block, Mat3* rotation) {
  const double det = block.determinant();
  if (!std::isfinite(det) || std::abs(det) < 1e-6 * std::pow(block.norm(), 3)) return false;
  *rotation = NearestRotation(det > 0 ? block : Mat3(-block));
  return true;
}

// rwhe.li on the views whose sums are `s`; false where the closed form
// might fail or the normal equations might not carry its precision.
bool LiFromSums(const LiSums& s, Rigid* x, Rigid* z) {
  Vec24 u;
  if (!ClearlySolvable<24>(s.joint, s.joint_rhs, &u)) return false;
  const Mat3 block_x = Eigen::Map<const Mat3>(u.data());
  const Mat3 block_z = Eigen::Map<const Mat3>(u.data() + 9);
  const double sign = block_x.determinant() < 0 ? -1.0 : 1.0;
  Mat3 r_x, r_z;
  if (!BlockRotation(sign * block_x, &r_x) || !BlockRotation(sign * block_z, &r_z)) return false;
  Eigen::Matrix<double, 6, 1> rhs, t;
  rhs.head<3>() = -s.ra_t_ta - r_x * s.tb;
  rhs.tail<3>() = s.ta + s.kron_tb_ra * Eigen::Map<const Eigen::Matrix<double, 9, 1>>(r_x.data());
  if (!ClearlySolvable<6>(s.trans, rhs, &t)) return false;
  *x = MakeRigid(r_x, t.head<3>());
  *z = MakeRigid(r_z, t.tail<3>());
  return x->matrix().allFinite() && z->matrix().allFinite();
}

// Every view's held-out prediction by rwhe.li, as LeaveOneViewOut gives
// them: by the sums where they are clearly solvable, else by the solver on
// the views without it.
std::vector<HeldOutView> LiHeldOut(const std::string& method, const Problem& p, int threads) {
  const long n = static_cast<long>(p.views.size());
  LiSums all;
  for (const View& v : p.views) all.Add(LiSums::Of(v), 1.0);
  std::vector<HeldOutView> out(n);
  std::exception_ptr failure;                      // rethrown after the loop, which must not throw
  const std::atomic<bool>* cancel = CancelFlag();  // passed on to the workers
#pragma omp parallel for schedule(static) num_threads(threads > 0 ? threads : 1)
  for (long i = 0; i < n; ++i) {
    try {
      const CancelScope scope(cancel);
      ThrowIfCancelled();
      LiSums fold = all;
      fold.Add(LiSums::Of(p.views[i]), -1.0);
      Rigid x, z;
      if (n > 3 && LiFromSums(fold, &x, &z)) {
        out[i] = PredictView(p, i, x, z);
        continue;
      }
      const MethodResult r = SolveMethod(method, WithoutView(p, i), SolverOptions());
      if (r.status == MethodStatus::kOk && r.estimate && r.estimate->base_from_target) {
        out[i] = PredictView(p, i, r.estimate->tool_from_cam, *r.estimate->base_from_target);
      } else {
        out[i].view = static_cast<int>(i);
        out[i].failure = r.message;
      }
    } catch (...) {
#pragma omp critical(rwhe_screening_failure)
      if (!failure) failure = std::current_exception();
    }
  }
  if (failure) std::rethrow_exception(failure);
  return out;
}

}  // namespace

ScreenResult ScreenViews(const Problem& problem, const ScreenOptions& options) {
  ScreenResult out;
  out.kept = problem;
  out.unit = problem.HasPixels() ? "px" : "mm";
  for (const std::string& m : options.methods) {
    if (SolverRegistry().Has(m)) {
      out.method = m;
      break;
    }
  }
  if (out.method.empty()) {
    out.note = "no closed-form method to screen the views with is registered";
    return out;
  }
  const size_t n0 = problem.views.size();
  const size_t max_drop = static_cast<size_t>(std::floor(options.max_fraction * n0));
  while (true) {
    const Problem& p = out.kept;
    const MethodResult full = RunMethod(out.method, p, std::nullopt);
    if (full.status != MethodStatus::kOk) {
      out.note = out.method + " failed on the views: " + full.message;
      return out;
    }
    // rwhe.li's folds from the sums of its normal equations (linear in the
    // views); any other method's by a solve per fold.
    const std::vector<HeldOutView> held =
        out.method == "rwhe.li"
            ? LiHeldOut(out.method, p, options.threads)
            : LeaveOneViewOut(out.method, p, *full.estimate, SolverOptions(), options.threads)
                  .views;
    std::vector<double> scores, finite;
    for (const HeldOutView& v : held) {
      scores.push_back(Score(p, v));
      if (std::isfinite(scores.back())) finite.push_back(scores.back());
    }
    if (out.outliers.empty()) out.scores = scores;
    if (finite.size() < 3) {
      out.note = "too few views could be predicted to screen them";
      return out;
    }
    const double median = Median(finite);
    const double threshold =
        std::max(RobustLimit(finite, options.k_mad, options.floor), options.ratio * median);
    size_t worst = 0;
    for (size_t i = 1; i < scores.size(); ++i) {
      if (!(scores[i] <= scores[worst])) worst = i;  // NaN never worst
    }
    if (!(scores[worst] > threshold)) return out;
    if (out.outliers.size() >= max_drop || static_cast<int>(p.views.size()) <= options.min_views) {
      out.note = "view " + p.views[worst].name + " does not fit (held-out " +
                 FixedText(scores[worst], 2) + " " + out.unit + ", threshold " +
                 FixedText(threshold, 2) +
                 ") but is kept: at most a quarter of the views are "
                 "dropped and at least " +
                 std::to_string(options.min_views) + " kept";
      return out;
    }
    OutlierView o;
    o.name = p.views[worst].name;
    o.dataset_index = p.views[worst].dataset_index;
    o.score = scores[worst];
    o.median = median;
    o.threshold = threshold;
    o.reason = "does not fit the other views: predicted from them (" + out.method +
               ") its board is off by " + FixedText(o.score, 2) + " " + out.unit +
               " against a median of " + FixedText(median, 2) + " " + out.unit + " (threshold " +
               FixedText(threshold, 2) + "); check its robot pose and image";
    out.outliers.push_back(o);
    out.kept = WithoutView(p, worst);
  }
}

ScreenResult DropOutlierViews(PreparedData* data, const ScreenOptions& options) {
  ScreenResult s = ScreenViews(data->problem, options);
  if (s.outliers.empty()) return s;
  data->problem = s.kept;
  for (const OutlierView& o : s.outliers) {
    data->dropped.push_back({o.name, "outlier: " + o.reason});
    if (o.dataset_index >= 0 && o.dataset_index < static_cast<int>(data->views.size())) {
      ViewRecord& v = data->views[o.dataset_index];
      v.used = false;
      v.reason = "outlier: " + o.reason;
    }
  }
  return s;
}

}  // namespace rwhe
