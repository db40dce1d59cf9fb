// rwhe's own AX = XB closed forms, in Eigen, on every motion pair i < j as
// cv::calibrateHandEye forms them (see hand_eye_closed_forms.h):
//
//   rwhe.tsai        R. Y. Tsai, R. K. Lenz, "A new technique for fully
//                    autonomous and efficient 3D robotics hand/eye
//                    calibration", IEEE T-RA 5(3), 1989. Eq. 12 for
//                    tan(angle / 2) * axis of R_X from P = 2 sin(angle / 2)
//                    * axis of each motion, eq. 14 back to R_X, eq. 15 for
//                    t_X; with OpenCV 4.10's motion-pair filter and, when X
//                    turns more than 90 degrees, solved in a turned camera
//                    frame (TsaiOptions).
//   rwhe.park        F. C. Park, B. J. Martin, "Robot sensor calibration:
//                    solving AX = XB on the Euclidean group", IEEE T-RA
//                    10(5), 1994. M = sum beta alpha^T of the motions' log
//                    maps, R_X = (M^T M)^(-1/2) M^T; t_X by least squares.
//   rwhe.horaud      R. Horaud, F. Dornaika, "Hand-eye calibration", IJRR
//                    14(3), 1995. q_X the eigenvector of the smallest
//                    eigenvalue of sum (Q(q_A) - W(q_B))^T (Q(q_A) - W(q_B));
//                    t_X by least squares.
//   rwhe.daniilidis  K. Daniilidis, "Hand-eye calibration using dual
//                    quaternions", IJRR 18(3), 1999. The 6 x 8 rows of eq.
//                    31 per motion, the null space of their stack (SVD), and
//                    the unit dual quaternion in it (eq. 34, 35).
//
// Each agrees with OpenCV 4.6's on data where OpenCV's is sound (to ~1e-12).
// What differs is where OpenCV 4.6 breaks (opencv issue 24871):
//  - quaternion signs: OpenCV's rot2quat takes a quaternion's sign from the
//    branch it picks, so for motions over 120 degrees the tool and camera
//    quaternions of a pair can disagree. Here every quaternion has w >= 0
//    (OpenCV 4.10's fix); a pair within 11.5 degrees of 180 on both sides
//    (w < 0.1, where noise decides the sign of w) is signed instead by a
//    first solve without such pairs.
//  - Tsai near a 180-degree X, and Tsai on small motions (TsaiOptions).
#include "hand_eye_closed_forms.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "closed_form_solver.h"
#include "rwhe/linalg.h"
#include "rwhe/solver.h"

namespace rwhe {
namespace hand_eye {
namespace {

using Quat = Eigen::Quaterniond;
using Vec4 = Eigen::Vector4d;
using Mat4d = Eigen::Matrix4d;

// Relative eigen- or singular value below which a system counts as singular.
constexpr double kRankTolerance = 1e-10;
// Both |w| below this (motions within 11.5 degrees of 180): the pair's
// quaternion signs are set from a first estimate of X.
constexpr double kAmbiguousW = 0.1;
// OpenCV 4.10's Tsai filter on P = 2 sin(angle / 2): 0.3 and 1.7.
constexpr double kTsaiMinP = 0.3;
constexpr double kTsaiMaxP = 1.7;

// The quaternion of a rotation with w >= 0.
Quat CanonicalQuat(const Mat3& r) {
  Quat q(r);
  if (q.w() < 0) q.coeffs() *= -1.0;
  return q;
}

// The quaternion of (w, x, y, z), the order of the papers' matrices.
Quat FromWxyz(const Vec4& v) { return Quat(v(0), v(1), v(2), v(3)); }

// Smallest eigenvalue's eigenvector of a symmetric 4x4, failing (with *why)
// unless that eigenvalue is simple.
bool SmallestEigenvector(const Mat4d& m, const char* what, Vec4* v, std::string* why) {
  if (!m.allFinite()) {
    *why = "non-finite numbers in the poses";
    return false;
  }
  const SymmetricEigenResult<4> eig = SymmetricEigen<4>(m);
  const Vec4& ev = eig.values;  // ascending
  // Entries ~ sin^2(angle / 2) of the motions: below 1e-12 they hardly turn.
  if (!eig.ok || !(ev(3) > 1e-12) || !(ev(1) - ev(0) > kRankTolerance * ev(3))) {
    *why = std::string("the ") + what +
           " has a null space of more than one dimension: the motions turn about fewer than "
           "two axes, R_X is not determined";
    return false;
  }
  *v = eig.vectors.col(0);
  return true;
}

// Solves the 3x3 normal equations n x = rhs, failing (with *why) when n is
// (near) singular.
bool SolveNormal3(const Mat3& n, const Vec3& rhs, const char* what, Vec3* x, std::string* why) {
  if (!n.allFinite() || !rhs.allFinite()) {
    *why = std::string("non-finite numbers in the ") + what + " system";
    return false;
  }
  const SymmetricEigenResult<3> eig = SymmetricEigen<3>(n);
  const Vec3& ev = eig.values;
  if (!eig.ok || !(ev(2) > 1e-16) || !(ev(0) > kRankTolerance * ev(2))) {
    *why = std::string("the ") + what +
           " system is rank-deficient: the motions turn about fewer than two axes";
    return false;
  }
  const Mat3& v = eig.vectors;
  *x = v * (v.transpose() * rhs).cwiseQuotient(ev);
  return true;
}

// t_X from (R_Aij - I) t_X = R_X t_Bij - t_Aij over the pairs (eq. 15 of
// Tsai-Lenz; Park-Martin and Horaud-Dornaika solve the same system).
template <typename UsePair>
bool TranslationFromPairs(const std::vector<PairMotion>& pairs, const Mat3& r_x, UsePair use,
                          Vec3* t_x, std::string* why) {
  Mat3 n = Mat3::Zero();
  Vec3 rhs = Vec3::Zero();
  for (size_t k = 0; k < pairs.size(); ++k) {
    if (!use(k)) continue;
    const Mat3 c = pairs[k].r_a - Mat3::Identity();
    n.noalias() += c.transpose() * c;
    rhs.noalias() += c.transpose() * (r_x * pairs[k].t_b - pairs[k].t_a);
  }
  return SolveNormal3(n, rhs, "translation", t_x, why);
}

std::string PairCount(int count, size_t total) {
  return std::to_string(count) + " of " + std::to_string(total) + " motion pairs";
}

// ---------------------------------------------------------------------------
// Quaternions of the pairs, sign-consistent.

struct PairQuats {
  Quat a;  // of R_Aij, w >= 0
  Quat b;  // of R_Bij, w >= 0 or signed by a first estimate
  bool ambiguous = false;
};

std::vector<PairQuats> CanonicalPairQuats(const std::vector<PairMotion>& pairs,
                                          int* num_ambiguous) {
  std::vector<PairQuats> quats(pairs.size());
  *num_ambiguous = 0;
  for (size_t k = 0; k < pairs.size(); ++k) {
    quats[k].a = CanonicalQuat(pairs[k].r_a);
    quats[k].b = CanonicalQuat(pairs[k].r_b);
    quats[k].ambiguous = quats[k].a.w() < kAmbiguousW && quats[k].b.w() < kAmbiguousW;
    if (quats[k].ambiguous) ++*num_ambiguous;
  }
  return quats;
}

// q_A = q_X q_B q_X^*: each ambiguous pair's q_B gets the sign under which
// q_X q_B q_X^* agrees with q_A.
void SignByEstimate(const Quat& q_x, std::vector<PairQuats>* quats) {
  for (PairQuats& q : *quats) {
    if (!q.ambiguous) continue;
    if ((q_x * q.b * q_x.conjugate()).coeffs().dot(q.a.coeffs()) < 0) q.b.coeffs() *= -1.0;
  }
}

// Runs `rotation` (bool(quats, skip_ambiguous, Quat*, why)) with
// sign-consistent quaternions: first without the ambiguous pairs, whose
// signs its estimate then sets, then on all pairs.
template <typename RotationFn>
bool SignConsistentRotation(const std::vector<PairMotion>& pairs, RotationFn rotation, Quat* q_x,
                            std::string* note, std::string* why) {
  int num_ambiguous = 0;
  std::vector<PairQuats> quats = CanonicalPairQuats(pairs, &num_ambiguous);
  if (num_ambiguous > 0) {
    Quat first;
    std::string first_why;
    if (static_cast<size_t>(num_ambiguous) + 2 <= pairs.size() &&
        rotation(quats, true, &first, &first_why)) {
      SignByEstimate(first, &quats);
      *note = PairCount(num_ambiguous, pairs.size()) +
              " turn within 11.5 deg of 180 deg: their quaternion signs come from a first "
              "solve without them";
    } else {
      *note = PairCount(num_ambiguous, pairs.size()) +
              " turn within 11.5 deg of 180 deg, too many for a first solve without them: "
              "their quaternion signs are w >= 0 and may disagree";
    }
  }
  return rotation(quats, false, q_x, why);
}

// ---------------------------------------------------------------------------
// Horaud-Dornaika.

// Q(r): r * q = Q(r) q; W(r): q * r = W(r) q, in (w, x, y, z).
Mat4d LeftMatrix(const Quat& r) {
  Mat4d m;
  m << r.w(), -r.x(), -r.y(), -r.z(),  //
      r.x(), r.w(), -r.z(), r.y(),     //
      r.y(), r.z(), r.w(), -r.x(),     //
      r.z(), -r.y(), r.x(), r.w();
  return m;
}
Mat4d RightMatrix(const Quat& r) {
  Mat4d m;
  m << r.w(), -r.x(), -r.y(), -r.z(),  //
      r.x(), r.w(), r.z(), -r.y(),     //
      r.y(), -r.z(), r.w(), r.x(),     //
      r.z(), r.y(), -r.x(), r.w();
  return m;
}

bool HoraudRotation(const std::vector<PairQuats>& quats, bool skip_ambiguous, Quat* q_x,
                    std::string* why) {
  Mat4d a = Mat4d::Zero();
  for (const PairQuats& q : quats) {
    if (skip_ambiguous && q.ambiguous) continue;
    // q_A q_X = q_X q_B: (Q(q_A) - W(q_B)) q_X = 0.
    const Mat4d d = LeftMatrix(q.a) - RightMatrix(q.b);
    a.noalias() += d.transpose() * d;
  }
  Vec4 v;
  if (!SmallestEigenvector(a, "quaternion matrix", &v, why)) return false;
  *q_x = FromWxyz(v).normalized();
  return true;
}

// ---------------------------------------------------------------------------
// Daniilidis.

bool DaniilidisSolve(const std::vector<PairMotion>& pairs, const std::vector<PairQuats>& quats,
                     bool skip_ambiguous, Quat* q_x, Vec3* t_x, std::string* why) {
  int rows = 0;
  for (const PairQuats& q : quats) rows += (skip_ambiguous && q.ambiguous) ? 0 : 6;
  Eigen::MatrixXd t = Eigen::MatrixXd::Zero(rows, 8);
  int row = 0;
  for (size_t k = 0; k < quats.size(); ++k) {
    if (skip_ambiguous && quats[k].ambiguous) continue;
    // Dual parts q' = 0.5 (0, t) q.
    const Quat& qa = quats[k].a;
    const Quat& qb = quats[k].b;
    const Quat ta(0, pairs[k].t_a.x(), pairs[k].t_a.y(), pairs[k].t_a.z());
    const Quat tb(0, pairs[k].t_b.x(), pairs[k].t_b.y(), pairs[k].t_b.z());
    const Vec3 a = qa.vec(), b = qb.vec();
    const Vec3 a_dual = 0.5 * (ta * qa).vec(), b_dual = 0.5 * (tb * qb).vec();
    // Eq. 31: [a - b, [a + b]x, 0, 0; a' - b', [a' + b']x, a - b, [a + b]x] (q; q') = 0.
    t.block<3, 1>(row, 0) = a - b;
    t.block<3, 3>(row, 1) = Skew(a + b);
    t.block<3, 1>(row + 3, 0) = a_dual - b_dual;
    t.block<3, 3>(row + 3, 1) = Skew(a_dual + b_dual);
    t.block<3, 1>(row + 3, 4) = a - b;
    t.block<3, 3>(row + 3, 5) = Skew(a + b);
    row += 6;
  }
  if (!t.allFinite()) {
    *why = "non-finite numbers in the poses";
    return false;
  }
  if (rows < 8) {
    *why = "too few motion pairs for the dual-quaternion system";
    return false;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd = JacobiSvd(t, Eigen::ComputeFullV);
  const Eigen::VectorXd& s = svd.singularValues();
  // Singular values ~ sin(angle / 2) of the motions: below 1e-6 they hardly turn.
  if (!(s(0) > 1e-6) || !(s(5) > kRankTolerance * s(0))) {
    *why =
        "the dual-quaternion system has a null space of more than two dimensions: the motions "
        "turn about fewer than two axes, X is not determined";
    return false;
  }
  const Eigen::Matrix<double, 8, 1> v7 = svd.matrixV().col(6), v8 = svd.matrixV().col(7);
  const Vec4 u1 = v7.head<4>(), d1 = v7.tail<4>(), u2 = v8.head<4>(), d2 = v8.tail<4>();
  // X = l1 v7 + l2 v8 with |q| = 1 and q . q' = 0 (eq. 34, 35): with
  // s = l1 / l2, s^2 u1.d1 + s (u1.d2 + u2.d1) + u2.d2 = 0; of the two roots
  // the one of larger |s u1 + u2|^2.
  const double qa = u1.dot(d1), qb = u1.dot(d2) + u2.dot(d1), qc = u2.dot(d2);
  Eigen::Matrix<double, 8, 1> dq;
  if (std::abs(qa) <= 1e-14 * (std::abs(qb) + std::abs(qc))) {
    // A root at infinity (l2 = 0), whose |s u1 + u2|^2 is the larger.
    dq = v7 / u1.norm();
  } else {
    const double root = std::sqrt(std::max(0.0, qb * qb - 4 * qa * qc));
    const double s1 = (-qb + root) / (2 * qa), s2 = (-qb - root) / (2 * qa);
    const double val1 = (s1 * u1 + u2).squaredNorm(), val2 = (s2 * u1 + u2).squaredNorm();
    const double s = val1 > val2 ? s1 : s2;
    const double l2 = 1.0 / std::sqrt(val1 > val2 ? val1 : val2);
    dq = s * l2 * v7 + l2 * v8;
  }
  const Quat q = FromWxyz(dq.head<4>());
  const Quat q_dual = FromWxyz(dq.tail<4>());
  if (!dq.allFinite() || !(q.norm() > 0.5)) {
    *why = "the dual-quaternion solution is degenerate";
    return false;
  }
  *q_x = q.normalized();
  *t_x = 2.0 * (q_dual * q.conjugate()).vec();
  return true;
}

// ---------------------------------------------------------------------------
// Tsai-Lenz.

// Sign-free first estimate of R_X from Tsai's eq. 12 multiplied by
// cos(angle_X / 2): [a + b]x v = w (b - a) in q_X = (w, v), a and b the
// motions' sin(angle / 2) * axis, solved as a homogeneous system (the
// eigenvector of the smallest eigenvalue of its 4x4 normal matrix), which
// stays regular at w = 0.
template <typename UsePair>
bool TsaiHomogeneous(const std::vector<Vec3>& a, const std::vector<Vec3>& b, UsePair use, Quat* q_x,
                     std::string* why) {
  Mat4d n = Mat4d::Zero();
  for (size_t k = 0; k < a.size(); ++k) {
    if (!use(k)) continue;
    Eigen::Matrix<double, 3, 4> row;
    row.leftCols<3>() = Skew(a[k] + b[k]);
    row.col(3) = a[k] - b[k];
    n.noalias() += row.transpose() * row;
  }
  Vec4 v;
  if (!SmallestEigenvector(n, "Tsai rotation system", &v, why)) return false;
  *q_x = Quat(v(3), v(0), v(1), v(2)).normalized();
  return true;
}

// result's X from the rotation r_x and the translation solved from every
// pair (TranslationFromPairs), all pairs used (Park, Horaud).
bool WithTranslationOfAllPairs(const std::vector<PairMotion>& pairs, const Mat3& r_x,
                               HandEyeResult* result, std::string* why) {
  Vec3 t_x;
  if (!TranslationFromPairs(
          pairs, r_x, [](size_t) { return true; }, &t_x, why))
    return false;
  result->tool_from_cam = MakeRigid(r_x, t_x);
  result->pairs_used = static_cast<int>(pairs.size());
  return true;
}

}  // namespace

std::vector<PairMotion> AllPairMotions(const Problem& problem) {
  const size_t n = problem.views.size();
  std::vector<PairMotion> pairs;
  pairs.reserve(n * (n - 1) / 2);
  for (size_t i = 0; i < n; ++i) {
    const Rigid& a_i = problem.views[i].base_from_tool;
    const Rigid& b_i = problem.views[i].cam_from_target;
    const Mat3 rb_i_t = b_i.linear().transpose();
    for (size_t j = i + 1; j < n; ++j) {
      const Rigid& a_j = problem.views[j].base_from_tool;
      const Rigid& b_j = problem.views[j].cam_from_target;
      PairMotion p;
      const Mat3 ra_j_t = a_j.linear().transpose();
      p.r_a.noalias() = ra_j_t * a_i.linear();
      p.t_a.noalias() = ra_j_t * (a_i.translation() - a_j.translation());
      p.r_b.noalias() = b_j.linear() * rb_i_t;
      p.t_b = b_j.translation() - p.r_b * b_i.translation();
      pairs.push_back(p);
    }
  }
  return pairs;
}

bool Tsai(const std::vector<PairMotion>& pairs, const TsaiOptions& options, HandEyeResult* result,
          std::string* why) {
  // a, b: sin(angle / 2) * axis of each motion (w >= 0; Tsai's P / 2).
  std::vector<Vec3> a(pairs.size()), b(pairs.size());
  std::vector<char> keep(pairs.size(), 1);
  int kept = 0;
  for (size_t k = 0; k < pairs.size(); ++k) {
    a[k] = CanonicalQuat(pairs[k].r_a).vec();
    b[k] = CanonicalQuat(pairs[k].r_b).vec();
    if (options.filter_pairs) {
      const double pa = 2 * a[k].norm(), pb = 2 * b[k].norm();
      keep[k] = pa >= kTsaiMinP && pb >= kTsaiMinP && pa <= kTsaiMaxP && pb <= kTsaiMaxP;
    }
    kept += keep[k];
  }
  result->note.clear();
  if (kept < static_cast<int>(pairs.size())) {
    result->note = PairCount(static_cast<int>(pairs.size()) - kept, pairs.size()) +
                   " left out (rotation under 17.3 or over 116.4 deg, OpenCV 4.10's filter)";
  }
  if (kept < 2) {
    *why = "only " + PairCount(kept, pairs.size()) +
           " turn between 17.3 and 116.4 deg: too few informative motions for Tsai (include "
           "larger rotations)";
    return false;
  }
  const auto use = [&](size_t k) { return keep[k] != 0; };

  // The camera frame turned by C: b' = C^T b, X' = X C.
  Mat3 c = Mat3::Identity();
  if (options.turn_near_180) {
    Quat rough;
    if (!TsaiHomogeneous(a, b, use, &rough, why)) return false;
    if (std::abs(rough.w()) < std::cos(kPi / 4)) {  // turns more than 90 degrees
      c = rough.toRotationMatrix().transpose();
      result->note += std::string(result->note.empty() ? "" : "; ") + "X turns " +
                      std::to_string(static_cast<int>(std::lround(Deg(RotationAngle(c))))) +
                      " deg: solved for X' = X C with C its first estimate's inverse "
                      "(Tsai's tan(angle / 2) is singular at 180 deg)";
    }
  }
  // Eq. 12: [P_A + P_B']x v = P_B' - P_A, v = tan(angle' / 2) axis', by least
  // squares ([p]x^T [p]x = |p|^2 I - p p^T, [p]x^T r = r x p).
  Mat3 n = Mat3::Zero();
  Vec3 rhs = Vec3::Zero();
  for (size_t k = 0; k < pairs.size(); ++k) {
    if (!keep[k]) continue;
    const Vec3 pa = 2 * a[k];
    const Vec3 pb = 2 * (c.transpose() * b[k]);
    const Vec3 p = pa + pb;
    n.noalias() += p.squaredNorm() * Mat3::Identity() - p * p.transpose();
    rhs.noalias() += (pb - pa).cross(p);
  }
  Vec3 v;
  if (!SolveNormal3(n, rhs, "Tsai rotation", &v, why)) return false;
  // Eq. 14: the unit quaternion (1, v) / sqrt(1 + |v|^2).
  const Mat3 r_x = Quat(1.0, v.x(), v.y(), v.z()).normalized().toRotationMatrix() * c.transpose();
  Vec3 t_x;
  if (!TranslationFromPairs(pairs, r_x, use, &t_x, why)) return false;
  result->tool_from_cam = MakeRigid(r_x, t_x);
  result->pairs_used = kept;
  return true;
}

bool Park(const std::vector<PairMotion>& pairs, HandEyeResult* result, std::string* why) {
  // alpha = log R_A, beta = log R_B (rotation vectors); M = sum beta alpha^T.
  auto log = [](const Mat3& r) {
    const Quat q = CanonicalQuat(r);
    const double s = q.vec().norm();
    return s < 1e-300 ? Vec3(2 * q.vec()) : Vec3(q.vec() * (2 * std::atan2(s, q.w()) / s));
  };
  Mat3 m = Mat3::Zero();
  for (const PairMotion& p : pairs) m.noalias() += log(p.r_b) * log(p.r_a).transpose();
  if (!m.allFinite()) {
    *why = "non-finite numbers in the poses";
    return false;
  }
  // R_X = (M^T M)^(-1/2) M^T.
  const SymmetricEigenResult<3> eig = SymmetricEigen<3>(m.transpose() * m);
  const Vec3& ev = eig.values;
  if (!eig.ok || !(ev(2) > 0) || !(ev(0) > 1e-12 * ev(2))) {
    *why =
        "the motions' rotation axes do not span three directions: Park-Martin's "
        "(M^T M)^(-1/2) M^T is not defined";
    return false;
  }
  const Mat3& u = eig.vectors;
  const Mat3 r_x = u * ev.cwiseSqrt().cwiseInverse().asDiagonal() * u.transpose() * m.transpose();
  if (!WithTranslationOfAllPairs(pairs, r_x, result, why)) return false;
  result->note.clear();
  return true;
}

bool Horaud(const std::vector<PairMotion>& pairs, HandEyeResult* result, std::string* why) {
  Quat q_x;
  result->note.clear();
  if (!SignConsistentRotation(pairs, HoraudRotation, &q_x, &result->note, why)) return false;
  return WithTranslationOfAllPairs(pairs, q_x.toRotationMatrix(), result, why);
}

bool Daniilidis(const std::vector<PairMotion>& pairs, HandEyeResult* result, std::string* why) {
  Vec3 t_x;
  const auto rotation = [&](const std::vector<PairQuats>& quats, bool skip_ambiguous, Quat* q,
                            std::string* w) {
    return DaniilidisSolve(pairs, quats, skip_ambiguous, q, &t_x, w);
  };
  Quat q_x;
  result->note.clear();
  if (!SignConsistentRotation(pairs, rotation, &q_x, &result->note, why)) return false;
  result->tool_from_cam = MakeRigid(q_x.toRotationMatrix(), t_x);
  result->pairs_used = static_cast<int>(pairs.size());
  return true;
}

namespace {

enum class Method { kTsai, kPark, kHoraud, kDaniilidis };

template <Method kMethod>
class HandEyeSolver : public ClosedFormSolver<Formulation::kAXXB> {
  const char* Name() const override {
    return kMethod == Method::kTsai     ? "rwhe.tsai"
           : kMethod == Method::kPark   ? "rwhe.park"
           : kMethod == Method::kHoraud ? "rwhe.horaud"
                                        : "rwhe.daniilidis";
  }

  void SolveViews(const Problem& problem, Estimate* estimate,
                  SolverSummary* summary) const override {
    const char* name = Name();
    const std::vector<PairMotion> pairs = AllPairMotions(problem);
    HandEyeResult result;
    std::string why;
    bool ok = false;
    switch (kMethod) {
      case Method::kTsai:
        ok = Tsai(pairs, TsaiOptions(), &result, &why);
        break;
      case Method::kPark:
        ok = Park(pairs, &result, &why);
        break;
      case Method::kHoraud:
        ok = Horaud(pairs, &result, &why);
        break;
      case Method::kDaniilidis:
        ok = Daniilidis(pairs, &result, &why);
        break;
    }
    if (!ok) return SetFailure(name, why, summary);
    if (!result.tool_from_cam.matrix().allFinite()) {
      return SetFailure(name, "the solution is not finite", summary);
    }
    estimate->tool_from_cam = result.tool_from_cam;
    estimate->base_from_target.reset();
    summary->success = true;
    summary->message = std::string(name) + ": closed form on " +
                       std::to_string(problem.views.size()) + " views (" +
                       PairCount(result.pairs_used, pairs.size()) + ")" +
                       (result.note.empty() ? "" : "; " + result.note);
  }
};

using TsaiSolver = HandEyeSolver<Method::kTsai>;
using ParkSolver = HandEyeSolver<Method::kPark>;
using HoraudSolver = HandEyeSolver<Method::kHoraud>;
using DaniilidisSolver = HandEyeSolver<Method::kDaniilidis>;

}  // namespace
}  // namespace hand_eye

RWHE_REGISTER_SOLVER(hand_eye::TsaiSolver, "rwhe.tsai");
RWHE_REGISTER_SOLVER(hand_eye::ParkSolver, "rwhe.park");
RWHE_REGISTER_SOLVER(hand_eye::HoraudSolver, "rwhe.horaud");
RWHE_REGISTER_SOLVER(hand_eye::DaniilidisSolver, "rwhe.daniilidis");

}  // namespace rwhe
