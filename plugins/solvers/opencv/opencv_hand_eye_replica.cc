// rwhe's Eigen replica of OpenCV 4.6's cv::calibrateHandEye (see
// opencv_hand_eye_replica.h). Each step names the OpenCV function it
// replicates; the OpenCV names Hg (gripper2base, A_i), Hc (target2cam, B_i),
// Hgij = inv(Hg_j) Hg_i, Hcij = Hc_j inv(Hc_i) are kept in the comments.
#include "opencv_hand_eye_replica.h"

#include <Eigen/Dense>
#include <cfloat>
#include <cmath>
#include <string>
#include <vector>

#include "rwhe/linalg.h"

namespace rwhe {
namespace {

using Vec4 = Eigen::Vector4d;
using Mat4d = Eigen::Matrix4d;
using Vec8 = Eigen::Matrix<double, 8, 1>;
using Mat8 = Eigen::Matrix<double, 8, 8>;
using Mat9 = Eigen::Matrix<double, 9, 9>;
using Vec12 = Eigen::Matrix<double, 12, 1>;
using Mat12 = Eigen::Matrix<double, 12, 12>;

// The largest condition number (largest over smallest eigenvalue) of a
// normal matrix N = A^T A that is solved here instead of OpenCV's SVD of A:
// the two solutions then agree to ~kMaxCondition * 1e-16 relative.
constexpr double kMaxCondition = 1e6;
// The smallest relative gap of an eigenvalue whose eigenvector (or
// eigenspace) is taken, for the same agreement.
constexpr double kMinGap = 1e-6;

// Rounding of the pair's matrix (~1e-16 here and in OpenCV, in other orders)
// could pick another branch of rot2quat, and with it the other sign: the
// trace within this of 0, or two diagonal entries within it of each other
// where they decide.
constexpr double kBranchMargin = 1e-12;
bool NearRot2QuatBranch(const Mat3& m) {
  const double trace = m(0, 0) + m(1, 1) + m(2, 2);
  if (std::fabs(trace) < kBranchMargin) return true;
  if (trace > 0) return false;
  return std::fabs(m(0, 0) - m(1, 1)) < kBranchMargin ||
         std::fabs(m(0, 0) - m(2, 2)) < kBranchMargin ||
         std::fabs(m(1, 1) - m(2, 2)) < kBranchMargin;
}

// rot2quatMinimal: rot2quat's (x, y, z), same branches and signs.
Vec3 Rot2QuatMinimal(const Mat3& m) { return OpenCvRot2Quat(m).tail<3>(); }

// quat2rot of (w, x, y, z), as written there (not normalised).
Mat3 Quat2Rot(const Vec4& q) {
  const double qw = q(0), qx = q(1), qy = q(2), qz = q(3);
  Mat3 r;
  r << 1 - 2 * qy * qy - 2 * qz * qz, 2 * qx * qy - 2 * qz * qw, 2 * qx * qz + 2 * qy * qw,  //
      2 * qx * qy + 2 * qz * qw, 1 - 2 * qx * qx - 2 * qz * qz, 2 * qy * qz - 2 * qx * qw,   //
      2 * qx * qz - 2 * qy * qw, 2 * qy * qz + 2 * qx * qw, 1 - 2 * qx * qx - 2 * qy * qy;
  return r;
}

// qmult(s, t), the Hamilton product in (w, x, y, z).
Vec4 QMult(const Vec4& s, const Vec4& t) {
  return {s(0) * t(0) - s(1) * t(1) - s(2) * t(2) - s(3) * t(3),
          s(0) * t(1) + s(1) * t(0) + s(2) * t(3) - s(3) * t(2),
          s(0) * t(2) - s(1) * t(3) + s(2) * t(0) + s(3) * t(1),
          s(0) * t(3) + s(1) * t(2) - s(2) * t(1) + s(3) * t(0)};
}

// cv::Rodrigues of a rotation matrix (its small-angle and near-180 branches),
// less its SVD re-orthogonalisation of R, which moves an orthonormal R by
// rounding only. *fragile: rounding could decide the branch (s within
// kBranchMargin of 1e-5), or the input is on the near-180 branch, whose
// signs rest on entries that vanish there. The small-angle branch (s <
// 1e-5, c > 0: a motion that hardly turns, rvec 0) is OpenCV's exactly.
Vec3 Rodrigues(const Mat3& r, bool* fragile) {
  Vec3 v(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));
  const double s = std::sqrt(v.squaredNorm() * 0.25);
  double c = (r(0, 0) + r(1, 1) + r(2, 2) - 1) * 0.5;
  c = c > 1. ? 1. : c < -1. ? -1. : c;
  double theta = std::acos(c);
  if (std::fabs(s - 1e-5) < kBranchMargin) *fragile = true;
  if (s < 1e-5) {
    if (c > 0) return Vec3::Zero();
    *fragile = true;
    double t = (r(0, 0) + 1) * 0.5;
    v.x() = std::sqrt(std::max(t, 0.));
    t = (r(1, 1) + 1) * 0.5;
    v.y() = std::sqrt(std::max(t, 0.)) * (r(0, 1) < 0 ? -1. : 1.);
    t = (r(2, 2) + 1) * 0.5;
    v.z() = std::sqrt(std::max(t, 0.)) * (r(0, 2) < 0 ? -1. : 1.);
    if (std::fabs(v.x()) < std::fabs(v.y()) && std::fabs(v.x()) < std::fabs(v.z()) &&
        (r(1, 2) > 0) != (v.y() * v.z() > 0)) {
      v.z() = -v.z();
    }
    theta /= v.norm();
    return v * theta;
  }
  double vth = 1 / (2 * s);
  vth *= theta;
  return v * vth;
}

// homogeneous2dualQuaternion: q = rot2quat(R), q' = 0.5 qmult((0, t), q).
void DualQuaternion(const Mat3& r, const Vec3& t, Vec4* q, Vec4* q_dual) {
  *q = OpenCvRot2Quat(r);
  *q_dual = 0.5 * QMult(Vec4(0, t.x(), t.y(), t.z()), *q);
}

// OpenCV's kron(A, B) of two 3x3 matrices: (3 ra + rb, 3 ca + cb) = A(ra, ca)
// B(rb, cb).
Mat9 Kron(const Mat3& a, const Mat3& b) {
  Mat9 k;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) k.block<3, 3>(3 * i, 3 * j) = a(i, j) * b;
  return k;
}

// The eigen decomposition of a symmetric kN x kN matrix: rwhe::SymmetricEigen
// (compiled once) for 3, Eigen's fixed-size solver here for 12 (linalg.h has
// no 12: its dynamic-size solver gives other bits there).
template <int kN>
SymmetricEigenResult<kN> SymmetricEigenOf(const Eigen::Matrix<double, kN, kN>& n) {
  if constexpr (kN == 12) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, kN, kN>> eig(n);
    SymmetricEigenResult<kN> result;
    result.ok = eig.info() == Eigen::Success;
    result.values = eig.eigenvalues();
    result.vectors = eig.eigenvectors();
    return result;
  } else {
    return SymmetricEigen<kN>(n);
  }
}

// x = n^-1 b for a symmetric positive definite n, failing (with *why) when n
// is not finite or its condition number exceeds kMaxCondition.
template <int kN>
bool SolveNormal(const Eigen::Matrix<double, kN, kN>& n, const Eigen::Matrix<double, kN, 1>& b,
                 const char* what, Eigen::Matrix<double, kN, 1>* x, std::string* why) {
  if (!n.allFinite() || !b.allFinite()) {
    *why = std::string("non-finite numbers in the ") + what + " system";
    return false;
  }
  const SymmetricEigenResult<kN> eig = SymmetricEigenOf<kN>(n);
  const auto& ev = eig.values;  // ascending
  if (!eig.ok || !(ev(kN - 1) > 0) || !(ev(0) * kMaxCondition > ev(kN - 1))) {
    *why = std::string("the ") + what + " system's normal matrix has condition number over 1e6";
    return false;
  }
  const auto& v = eig.vectors;
  *x = v * (v.transpose() * b).cwiseQuotient(ev);
  return true;
}

// normalizeRotation: R scaled to unit determinant, then U V^T of its SVD,
// the polar factor, here R (R^T R)^(-1/2); fails where OpenCV throws (|det|
// < FLT_EPSILON). The scaled R has determinant +1, so OpenCV's reflection
// case (det(U V^T) < 0) cannot arise but by rounding: declined.
bool NormalizeRotation(const Mat3& r_in, Mat3* r, std::string* why) {
  const double det = r_in.determinant();
  if (!(std::fabs(det) >= FLT_EPSILON)) {
    *why = "Rotation normalization issue: determinant(R) is null (OpenCV throws)";
    return false;
  }
  const Mat3 scaled = std::cbrt(std::copysign(1, det) / std::fabs(det)) * r_in;
  const SymmetricEigenResult<3> eig = SymmetricEigen<3>(scaled.transpose() * scaled);
  const Vec3& ev = eig.values;  // squared singular values, ascending
  if (!eig.ok || !(ev(0) > kMinGap * ev(2))) {
    *why = "the rotation block is near singular";
    return false;
  }
  const Mat3& v = eig.vectors;
  *r = scaled * v * ev.cwiseSqrt().cwiseInverse().asDiagonal() * v.transpose();
  if (!(r->determinant() > 0)) {
    *why = "the rotation block is a reflection";
    return false;
  }
  return true;
}

// The sum of the terms k that use(k) keeps, in order (one per pair).
template <typename Matrix, typename Use>
Matrix SumKept(const std::vector<Matrix>& terms, Use use) {
  Matrix sum = Matrix::Zero();
  for (size_t k = 0; k < terms.size(); ++k) {
    if (use(k)) sum += terms[k];
  }
  return sum;
}

}  // namespace

Eigen::Vector4d OpenCvRot2Quat(const Mat3& m) {
  const double trace = m(0, 0) + m(1, 1) + m(2, 2);
  if (trace > 0) {
    const double s = std::sqrt(trace + 1.0) * 2;
    return {0.25 * s, (m(2, 1) - m(1, 2)) / s, (m(0, 2) - m(2, 0)) / s, (m(1, 0) - m(0, 1)) / s};
  }
  if (m(0, 0) > m(1, 1) && m(0, 0) > m(2, 2)) {
    const double s = std::sqrt(1.0 + m(0, 0) - m(1, 1) - m(2, 2)) * 2;
    return {(m(2, 1) - m(1, 2)) / s, 0.25 * s, (m(0, 1) + m(1, 0)) / s, (m(0, 2) + m(2, 0)) / s};
  }
  if (m(1, 1) > m(2, 2)) {
    const double s = std::sqrt(1.0 + m(1, 1) - m(0, 0) - m(2, 2)) * 2;
    return {(m(0, 2) - m(2, 0)) / s, (m(0, 1) + m(1, 0)) / s, 0.25 * s, (m(1, 2) + m(2, 1)) / s};
  }
  const double s = std::sqrt(1.0 + m(2, 2) - m(0, 0) - m(1, 1)) * 2;
  return {(m(1, 0) - m(0, 1)) / s, (m(0, 2) + m(2, 0)) / s, (m(1, 2) + m(2, 1)) / s, 0.25 * s};
}

OpenCvHandEyeReplica::OpenCvHandEyeReplica(OpenCvHandEye method, const Problem& problem)
    : method_(method), views_(static_cast<int>(problem.views.size())) {
  const size_t n = problem.views.size();
  pairs_.reserve(n * (n - 1) / 2);
  for (size_t i = 0; i < n; ++i) {
    const Rigid& hg_i = problem.views[i].base_from_tool;   // Hg_i
    const Rigid& hc_i = problem.views[i].cam_from_target;  // Hc_i
    const Mat3 rc_i_t = hc_i.linear().transpose();
    const Vec3 tc_i_inv = -(rc_i_t * hc_i.translation());
    for (size_t j = i + 1; j < n; ++j) {
      const Rigid& hg_j = problem.views[j].base_from_tool;
      const Rigid& hc_j = problem.views[j].cam_from_target;
      // homogeneousInverse(Hg_j) * Hg_i and Hc_j * homogeneousInverse(Hc_i).
      const Mat3 rg_j_t = hg_j.linear().transpose();
      const Mat3 rg = rg_j_t * hg_i.linear();
      const Vec3 tg = rg_j_t * hg_i.translation() - rg_j_t * hg_j.translation();
      const Mat3 rc = hc_j.linear() * rc_i_t;
      const Vec3 tc = hc_j.linear() * tc_i_inv + hc_j.translation();

      Pair p;
      p.i = static_cast<int>(i);
      p.j = static_cast<int>(j);
      p.c = rg - Mat3::Identity();
      p.ctc = p.c.transpose() * p.c;
      p.t_b = tc;
      p.ct_ta = p.c.transpose() * tg;
      switch (method_) {
        case OpenCvHandEye::kTsai: {
          if (NearRot2QuatBranch(rg) || NearRot2QuatBranch(rc)) ++fragile_pairs_;
          const Vec3 pg = 2 * Rot2QuatMinimal(rg);
          const Vec3 pc = 2 * Rot2QuatMinimal(rc);
          const Mat3 s = Skew(pg + pc);  // eq. 12: skew(Pg + Pc) Pcg' = Pc - Pg
          p.rot3 = s.transpose() * s;
          p.rhs3 = s.transpose() * (pc - pg);
          break;
        }
        case OpenCvHandEye::kPark: {
          bool fragile = false;
          const Vec3 a = Rodrigues(rg, &fragile);
          const Vec3 b = Rodrigues(rc, &fragile);
          if (fragile) ++fragile_pairs_;
          p.rot3 = b * a.transpose();  // M += b a^T
          break;
        }
        case OpenCvHandEye::kHoraud: {
          if (NearRot2QuatBranch(rg) || NearRot2QuatBranch(rc)) ++fragile_pairs_;
          const Vec4 qg = OpenCvRot2Quat(rg), qc = OpenCvRot2Quat(rc);
          // Q(qg) and W(qc), Appendix A.
          Mat4d q, w;
          q << qg(0), -qg(1), -qg(2), -qg(3), qg(1), qg(0), -qg(3), qg(2), qg(2), qg(3), qg(0),
              -qg(1), qg(3), -qg(2), qg(1), qg(0);
          w << qc(0), -qc(1), -qc(2), -qc(3), qc(1), qc(0), qc(3), -qc(2), qc(2), -qc(3), qc(0),
              qc(1), qc(3), qc(2), -qc(1), qc(0);
          const Mat4d d = q - w;
          rot4_.push_back(d.transpose() * d);
          break;
        }
        case OpenCvHandEye::kAndreff: {
          // Eq. 10: [I9 - kron(Rg, Rc), 0; kron(I3, tc^T), I3 - Rg] X = [0; tg].
          Eigen::Matrix<double, 12, 12> a = Eigen::Matrix<double, 12, 12>::Zero();
          a.topLeftCorner<9, 9>() = Mat9::Identity() - Kron(rg, rc);
          for (int r = 0; r < 3; ++r) a.block<1, 3>(9 + r, 3 * r) = tc.transpose();
          a.bottomRightCorner<3, 3>() = Mat3::Identity() - rg;
          Vec12 b = Vec12::Zero();
          b.tail<3>() = tg;
          ata12_.push_back(a.transpose() * a);
          atb12_.push_back(a.transpose() * b);
          break;
        }
        case OpenCvHandEye::kDaniilidis: {
          if (NearRot2QuatBranch(rg) || NearRot2QuatBranch(rc)) ++fragile_pairs_;
          Vec4 qa, qa_dual, qb, qb_dual;
          DualQuaternion(rg, tg, &qa, &qa_dual);
          DualQuaternion(rc, tc, &qb, &qb_dual);
          const Vec3 a = qa.tail<3>(), b = qb.tail<3>();
          const Vec3 a_dual = qa_dual.tail<3>(), b_dual = qb_dual.tail<3>();
          // Eq. 31.
          Eigen::Matrix<double, 6, 8> t = Eigen::Matrix<double, 6, 8>::Zero();
          t.block<3, 1>(0, 0) = a - b;
          t.block<3, 3>(0, 1) = Skew(a + b);
          t.block<3, 1>(3, 0) = a_dual - b_dual;
          t.block<3, 3>(3, 1) = Skew(a_dual + b_dual);
          t.block<3, 1>(3, 4) = a - b;
          t.block<3, 3>(3, 5) = Skew(a + b);
          rot8_.push_back(t.transpose() * t);
          break;
        }
      }
      pairs_.push_back(p);
    }
  }
}

bool OpenCvHandEyeReplica::Uses(const std::vector<char>& keep, const Pair& p) {
  return keep.empty() || (keep[p.i] && keep[p.j]);
}

bool OpenCvHandEyeReplica::TsaiRotation(const std::vector<char>& keep, Mat3* r,
                                        std::string* why) const {
  Mat3 n = Mat3::Zero();
  Vec3 rhs = Vec3::Zero();
  for (const Pair& p : pairs_) {
    if (!Uses(keep, p)) continue;
    n += p.rot3;
    rhs += p.rhs3;
  }
  Vec3 pcg_;
  if (!SolveNormal<3>(n, rhs, "Tsai rotation", &pcg_, why)) return false;
  // Eq. 14 and quatMinimal2rot(Pcg / 2).
  const Vec3 pcg = 2 * pcg_ / std::sqrt(1 + pcg_.squaredNorm());
  const Vec3 q = pcg / 2.0;
  const double pq = q.squaredNorm();
  const double w = std::sqrt(1 - pq);
  *r = 2 * q * q.transpose() + 2 * w * Skew(q) + Mat3::Identity() - 2 * pq * Mat3::Identity();
  return true;
}

bool OpenCvHandEyeReplica::ParkRotation(const std::vector<char>& keep, Mat3* r,
                                        std::string* why) const {
  Mat3 m = Mat3::Zero();
  for (const Pair& p : pairs_) {
    if (Uses(keep, p)) m += p.rot3;
  }
  if (!m.allFinite()) {
    *why = "non-finite numbers in Park's M";
    return false;
  }
  // R = (M^T M)^(-1/2) M^T from eigen(M^T M).
  const SymmetricEigenResult<3> eig = SymmetricEigen<3>(m.transpose() * m);
  const Vec3& ev = eig.values;
  if (!eig.ok || !(ev(2) > 0) || !(ev(0) * kMaxCondition > ev(2))) {
    *why = "Park's M^T M has condition number over 1e6";
    return false;
  }
  const Mat3& u = eig.vectors;
  *r = u * ev.cwiseSqrt().cwiseInverse().asDiagonal() * u.transpose() * m.transpose();
  return true;
}

bool OpenCvHandEyeReplica::HoraudRotation(const std::vector<char>& keep, Mat3* r,
                                          std::string* why) const {
  const Mat4d a = SumKept(rot4_, [&](size_t k) { return Uses(keep, pairs_[k]); });
  if (!a.allFinite()) {
    *why = "non-finite numbers in Horaud's matrix";
    return false;
  }
  const SymmetricEigenResult<4> eig = SymmetricEigen<4>(a);
  const Vec4& ev = eig.values;  // ascending: OpenCV's row 3 is column 0
  if (!eig.ok || !(ev(1) - ev(0) > kMinGap * ev(3))) {
    *why = "Horaud's smallest eigenvalue is not well separated";
    return false;
  }
  *r = Quat2Rot(eig.vectors.col(0));
  return true;
}

bool OpenCvHandEyeReplica::AndreffTransform(const std::vector<char>& keep, Mat3* r, Vec3* t,
                                            std::string* why) const {
  const auto use = [&](size_t k) { return Uses(keep, pairs_[k]); };
  const Mat12 n = SumKept(ata12_, use);
  const Vec12 rhs = SumKept(atb12_, use);
  Vec12 x;
  if (!SolveNormal<12>(n, rhs, "Andreff", &x, why)) return false;
  // R = X(0:9) reshaped to 3x3 row by row; eq. 15: normalizeRotation.
  Mat3 block;
  block << x(0), x(1), x(2), x(3), x(4), x(5), x(6), x(7), x(8);
  if (!NormalizeRotation(block, r, why)) return false;
  *t = x.tail<3>();
  return true;
}

bool OpenCvHandEyeReplica::DaniilidisTransform(const std::vector<char>& keep, Mat3* r, Vec3* t,
                                               std::string* why) const {
  const Mat8 tt = SumKept(rot8_, [&](size_t k) { return Uses(keep, pairs_[k]); });
  if (!tt.allFinite()) {
    *why = "non-finite numbers in Daniilidis' system";
    return false;
  }
  // V's last two columns of SVDecomp(T): the eigenvectors of T^T T's two
  // smallest eigenvalues (7th: the second smallest).
  const SymmetricEigenResult<8> eig = SymmetricEigen<8>(tt);
  const Vec8& ev = eig.values;  // ascending
  if (!eig.ok || !(ev(2) - ev(1) > kMinGap * ev(7))) {
    *why = "Daniilidis' two-dimensional null space is not well separated";
    return false;
  }
  const Vec8 v7 = eig.vectors.col(1), v8 = eig.vectors.col(0);
  const Vec4 u1 = v7.head<4>(), v1 = v7.tail<4>(), u2 = v8.head<4>(), v2 = v8.tail<4>();
  // Eq. 34, 35.
  const double a = u1.dot(v1);
  const double b = u1.dot(v2) + u2.dot(v1);
  const double c = u2.dot(v2);
  const double s1 = (-b + std::sqrt(b * b - 4 * a * c)) / (2 * a);
  const double s2 = (-b - std::sqrt(b * b - 4 * a * c)) / (2 * a);
  const double sol1 = s1 * s1 * u1.dot(u1) + 2 * s1 * u1.dot(u2) + u2.dot(u2);
  const double sol2 = s2 * s2 * u1.dot(u1) + 2 * s2 * u1.dot(u2) + u2.dot(u2);
  double s, val;
  if (sol1 > sol2) {
    s = s1;
    val = sol1;
  } else {
    s = s2;
    val = sol2;
  }
  const double lambda2 = std::sqrt(1.0 / val);
  const double lambda1 = s * lambda2;
  const Vec8 dualq = lambda1 * v7 + lambda2 * v8;
  // dualQuaternion2homogeneous.
  const Vec4 q = dualq.head<4>();
  const Vec4 q_conj(q(0), -q(1), -q(2), -q(3));
  *r = Quat2Rot(q);
  *t = (2 * QMult(dualq.tail<4>(), q_conj)).tail<3>();
  return true;
}

bool OpenCvHandEyeReplica::TranslationByPairs(const std::vector<char>& keep, const Mat3& r, Vec3* t,
                                              std::string* why) const {
  // (Rgij - I) t = R tcij - tgij by least squares (Park and Horaud: the
  // same system negated).
  Mat3 n = Mat3::Zero();
  Vec3 rhs = Vec3::Zero();
  for (const Pair& p : pairs_) {
    if (!Uses(keep, p)) continue;
    n += p.ctc;
    rhs += p.c.transpose() * (r * p.t_b) - p.ct_ta;
  }
  return SolveNormal<3>(n, rhs, "translation", t, why);
}

bool OpenCvHandEyeReplica::Solve(const std::vector<char>& keep, Rigid* tool_from_cam,
                                 std::string* why) const {
  if (!keep.empty() && keep.size() != static_cast<size_t>(views_)) {
    *why = "keep does not match the problem's views";
    return false;
  }
  int kept_views = 0;
  for (int i = 0; i < views_; ++i) kept_views += keep.empty() || keep[i];
  if (kept_views < 3) {  // CV_Check: at least 3 measurements
    *why = "At least 3 measurements are needed";
    return false;
  }
  Mat3 r = Mat3::Identity();
  Vec3 t = Vec3::Zero();
  bool ok = false;
  switch (method_) {
    case OpenCvHandEye::kTsai:
      ok = TsaiRotation(keep, &r, why) && TranslationByPairs(keep, r, &t, why);
      break;
    case OpenCvHandEye::kPark:
      ok = ParkRotation(keep, &r, why) && TranslationByPairs(keep, r, &t, why);
      break;
    case OpenCvHandEye::kHoraud:
      ok = HoraudRotation(keep, &r, why) && TranslationByPairs(keep, r, &t, why);
      break;
    case OpenCvHandEye::kAndreff:
      ok = AndreffTransform(keep, &r, &t, why);
      break;
    case OpenCvHandEye::kDaniilidis:
      ok = DaniilidisTransform(keep, &r, &t, why);
      break;
  }
  if (!ok) return false;
  // RigidFromCv in opencv_solvers.cc: a rotation to 1e-6, then the nearest.
  Mat4 m = Mat4::Identity();
  m.topLeftCorner<3, 3>() = r;
  m.topRightCorner<3, 1>() = t;
  std::string reason;
  if (!m.allFinite() || !IsRigidMatrix(m, 1e-6, &reason)) {
    *why = "OpenCV would return an invalid transform: " + (reason.empty() ? "NaN" : reason);
    return false;
  }
  *tool_from_cam = RigidFromMatrix(m);
  return true;
}

}  // namespace rwhe
