// Cost functors of the iterative methods (Ali et al. 2019, Section 3; README, Methods),
// templated for Ceres automatic differentiation; the reprojection functors'
// Jacobians are also written out (CornerReprojectionCost, at the end), which
// is what the solvers use. Only this plugin and its tests include this
// header.
//
// Parameter blocks: a rotation as an Eigen-ordered unit quaternion (x, y, z, w)
// on ceres::EigenQuaternionManifold and a translation in metres:
//   q_x, t_x : X = tool_from_cam       q_z, t_z : Z = base_from_target
// Data: A_i = base_from_tool_i, B_i = cam_from_target_i, and for consecutive
// views i -> j: A_ij = inv(A_j) A_i, B_ij = B_j inv(B_i).
// rp1_ml adds one block n_i per view: the robot pose noise N_i as ZYX angles
// (radians) and a translation (metres), see NoiseTransform.
// With the board's scale fitted (SolverOptions::fit_board_scale), one more
// block s of size 1: the true board is s times the one the data were
// computed with, so the board points W become s W and the camera
// translations t(B_i) become s t(B_i) (PnP on W of a board s times larger
// gives t(B_i) / s). The pose costs take it first (BoardScaled), the
// reprojection costs last (CornerReprojectionCost's fit_board_scale).
//
//   // n(A_ij X - X B_ij) for a motion (the paper's Xc1): the residual e
//   // with the loss that makes its cost 1/2 n(E)^2.
//   using namespace rwhe::ceres_costs;
//   problem.AddResidualBlock(
//       NewMotionCost<Residual::kXc1, Aggregation::kTranslation>(
//           motion.tool_j_from_tool_i, motion.cam_j_from_cam_i),
//       new ReleasedNormLoss, q_x, t_x);
//
// Two aggregations of a 4x4 difference matrix E = [D e; 0 0]:
//  - kTranslation: the 3 entries of e. With ReleasedNormLoss this is the
//    study's n(E) as released, n(E) = 1 + |e| (ReleasedNorm; methods.md:
//    MATLAB's quatnorm(rotm2quat(D)) is the squared norm of a unit
//    quaternion, 1 for every D), one per view or motion, Ceres' cost
//    1/2 sum n(E)^2. The rotation block D does not enter; the rotations are
//    reached through the translations they multiply. n is 1 at the truth,
//    not 0, and kinked there (|e| at e = 0).
//  - kBlock: the 12 entries of the 3x4 block [D e / length_scale] (the
//    solvers take the RMS camera-to-board distance), smooth and
//    zero at the truth.
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>
#include <ceres/jet.h>
#include <ceres/loss_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <type_traits>
#include <utility>
#include <vector>

#include "rwhe/camera_model.h"
#include "rwhe/rigid.h"

namespace rwhe {
namespace ceres_costs {

template <typename T>
using Mat3T = Eigen::Matrix<T, 3, 3>;
template <typename T>
using Vec3T = Eigen::Matrix<T, 3, 1>;

// A rigid transform (R, t) over a scalar type T.
template <typename T>
struct RigidT {
  Mat3T<T> R;
  Vec3T<T> t;

  RigidT operator*(const RigidT& o) const { return {R * o.R, R * o.t + t}; }
  RigidT Inverse() const {
    const Mat3T<T> rt = R.transpose();
    return {rt, -(rt * t)};
  }
  Vec3T<T> operator*(const Vec3T<T>& p) const { return R * p + t; }
};

// From an Eigen-ordered unit quaternion (x, y, z, w) and a translation.
template <typename T>
RigidT<T> FromParameters(const T* q, const T* t) {
  const Eigen::Map<const Eigen::Quaternion<T>> quaternion(q);
  return {quaternion.toRotationMatrix(), Eigen::Map<const Vec3T<T>>(t)};
}

// R(q) v for an Eigen-ordered unit quaternion q = (x, y, z, w) and
// R(q)^T v (inverse): v + w t + u x t with u = (x, y, z), t = 2 u x v (w
// negated for the inverse). The translation-only residuals use it in
// place of a rotation matrix: far fewer Jet products than R(q) times R(q').
template <typename T, typename V>
Vec3T<T> Rotate(const T* q, const V& v, bool inverse = false) {
  const Vec3T<T> u(q[0], q[1], q[2]);
  const T w = inverse ? T(-q[3]) : q[3];
  const Vec3T<T> vt = v.template cast<T>();
  const Vec3T<T> t = T(2.0) * u.cross(vt);
  return vt + w * t + u.cross(t);
}

// A data transform lifted to T.
template <typename T>
RigidT<T> Lift(const Rigid& a_from_b) {
  return {a_from_b.linear().cast<T>(), a_from_b.translation().cast<T>()};
}

// Euclidean norm with a finite derivative at zero: the value 0 there gets the
// zero subgradient (sqrt's derivative 1 / (2 sqrt(0)) would give 0 * inf).
template <typename T, int N>
T SafeNorm(const Eigen::Matrix<T, N, 1>& v) {
  const T squared = v.squaredNorm();
  if (!(squared > T(0.0))) return T(0.0);  // compares the scalar part of a Jet
  using std::sqrt;
  return sqrt(squared);
}

// The released n(E) = 1 + |e| of E = [D e; 0 0]; D does not enter (see the
// top of this file). The solvers minimise it as e with ReleasedNormLoss.
template <typename T>
T ReleasedNorm(const Vec3T<T>& e) {
  return T(1.0) + SafeNorm(e);
}

// n(E) = 1 + |e| handed to Ceres as the residual e (Aggregation::
// kTranslation) with this loss: rho(s) = (1 + sqrt(s))^2 of s = |e|^2, so
// that Ceres' cost 1/2 rho(|e|^2) is 1/2 n(E)^2, the released cost itself.
// LM then weights each block's J^T J by rho'(s) = 1 + 1 / |e| (Ceres skips
// the curvature correction where rho'' < 0, as here), the iteratively
// reweighted least squares of a sum of norms: the curvature of |e| that
// the single residual 1 + |e| hides from Gauss-Newton. rho' and rho'' are
// taken at |e| >= 1e-15 (m): infinite at e = 0, where the cost is kinked.
class ReleasedNormLoss final : public ceres::LossFunction {
 public:
  void Evaluate(double s, double rho[3]) const override {
    const double norm = std::sqrt(s);
    rho[0] = 1.0 + 2.0 * norm + s;
    const double r = std::max(norm, 1e-15);
    rho[1] = 1.0 + 1.0 / r;
    rho[2] = -0.5 / (r * r * r);
  }
};

// log(cosh(x)) = |x| + log1p(exp(-2|x|)) - log 2, without overflow. Its
// derivative is sign(x) (1 - 2 e / (1 + e)) = tanh(x) with e = exp(-2|x|);
// at x = 0 both factors are evaluated on one side of |x| (Jet abs takes +x),
// and the bracket vanishes, so autodiff gets the exact derivative 0 there.
template <typename T>
T LogCosh(const T& x) {
  using std::abs;
  using std::exp;
  using std::log1p;
  const T a = abs(x);
  return a + log1p(exp(T(-2.0) * a)) - T(0.69314718055994530942);
}

enum class Residual {
  kXc1,  // motions: A_ij X - X B_ij                   (paper eq. 5)
  kXc2,  // motions: A_ij - X B_ij inv(X)              (eq. 6)
  kZc1,  // views:   inv(A_i) Z - X B_i                (Tabb c1, eq. 10)
  kZc2,  // views:   inv(A_i) - X B_i inv(Z)           (Tabb c2, eq. 11)
};

enum class Aggregation { kTranslation, kBlock };

template <Aggregation kAggregation>
constexpr int NumResiduals() {
  return kAggregation == Aggregation::kTranslation ? 3 : 12;
}

// Writes the aggregated difference [D e] into residuals.
template <Aggregation kAggregation, typename T>
void Aggregate(const Mat3T<T>& D, const Vec3T<T>& e, double inv_length_scale, T* residuals) {
  if (kAggregation == Aggregation::kTranslation) {
    for (int r = 0; r < 3; ++r) residuals[r] = e(r);
    return;
  }
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) residuals[3 * c + r] = D(r, c);
  for (int r = 0; r < 3; ++r) residuals[9 + r] = e(r) * inv_length_scale;
}

// The block residuals' difference of two transforms, aggregated: of the
// first kind (xc1, zc1) L Y - X B, of the second (xc2, zc2) L - X B inv(Y),
// with L the data's left factor (A_ij, inv(A_i)), B the camera's data (B_ij,
// B_i) with its translation times the board scale s, and Y the unknown on
// the left (X for motions, Z for views).
template <bool kSecondKind, Aggregation kAggregation, typename T>
void AggregateDifference(const Rigid& l_data, const RigidT<T>& y, const RigidT<T>& x,
                         const Rigid& b_data, const T& s, double inv_length_scale, T* residuals) {
  const RigidT<T> l = Lift<T>(l_data);
  RigidT<T> b = Lift<T>(b_data);
  b.t *= s;
  RigidT<T> lhs, rhs;
  if (!kSecondKind) {
    lhs = l * y;
    rhs = x * b;
  } else {
    lhs = l;
    rhs = x * b * y.Inverse();
  }
  Aggregate<kAggregation>(Mat3T<T>(lhs.R - rhs.R), Vec3T<T>(lhs.t - rhs.t), inv_length_scale,
                          residuals);
}

// Xc1 / Xc2 for one motion: parameters (q_x, t_x).
template <Residual kResidual, Aggregation kAggregation>
struct MotionCost {
  static_assert(kResidual == Residual::kXc1 || kResidual == Residual::kXc2, "motion residual");
  static constexpr int kNumResiduals = NumResiduals<kAggregation>();

  MotionCost(const Rigid& tool_j_from_tool_i, const Rigid& cam_j_from_cam_i,
             double length_scale = 1.0)
      : a(tool_j_from_tool_i), b(cam_j_from_cam_i), inv_length_scale(1.0 / length_scale) {}

  template <typename T>
  bool operator()(const T* q_x, const T* t_x, T* residuals) const {
    return Scaled(T(1.0), q_x, t_x, residuals);
  }

  // The residual with B_ij's translation times the board scale s (the
  // motion of cameras whose translations are all s times larger).
  template <typename T>
  bool Scaled(const T& s, const T* q_x, const T* t_x, T* residuals) const {
    if constexpr (kAggregation == Aggregation::kTranslation) {
      // The translation column only (n(E) reads nothing else):
      //   xc1: e = R_A t_X + t_A - R_X s t_B - t_X
      //   xc2: e = t_A - (R_X (s t_B - R_B R_X^T t_X) + t_X)
      const Eigen::Map<const Vec3T<T>> tx(t_x);
      const Vec3T<T> tb = s * b.translation().cast<T>();
      Vec3T<T> e;
      if (kResidual == Residual::kXc1) {
        e = a.linear().cast<T>() * tx + a.translation().cast<T>() - Rotate(q_x, tb) - tx;
      } else {
        const Vec3T<T> back = Rotate(q_x, tx, true);
        e = a.translation().cast<T>() -
            (Rotate(q_x, Vec3T<T>(tb - b.linear().cast<T>() * back)) + tx);
      }
      for (int r = 0; r < 3; ++r) residuals[r] = e(r);
      return true;
    }
    // xc1: A_ij X - X B_ij; xc2: A_ij - X B_ij inv(X).
    const RigidT<T> x = FromParameters(q_x, t_x);
    AggregateDifference<kResidual == Residual::kXc2, kAggregation>(a, x, x, b, s, inv_length_scale,
                                                                   residuals);
    return true;
  }

  Rigid a, b;
  double inv_length_scale;
};

// Zc1 / Zc2 for one view: parameters (q_x, t_x, q_z, t_z).
template <Residual kResidual, Aggregation kAggregation>
struct ViewCost {
  static_assert(kResidual == Residual::kZc1 || kResidual == Residual::kZc2, "view residual");
  static constexpr int kNumResiduals = NumResiduals<kAggregation>();

  ViewCost(const Rigid& base_from_tool, const Rigid& cam_from_target, double length_scale = 1.0)
      : tool_from_base(base_from_tool.inverse()),
        b(cam_from_target),
        inv_length_scale(1.0 / length_scale) {}

  template <typename T>
  bool operator()(const T* q_x, const T* t_x, const T* q_z, const T* t_z, T* residuals) const {
    return Scaled(T(1.0), q_x, t_x, q_z, t_z, residuals);
  }

  // The residual with B_i's translation times the board scale s.
  template <typename T>
  bool Scaled(const T& s, const T* q_x, const T* t_x, const T* q_z, const T* t_z,
              T* residuals) const {
    if constexpr (kAggregation == Aggregation::kTranslation) {
      // The translation column only (n(E) reads nothing else), with
      // inv(A_i) = (R_a, t_a):
      //   zc1: e = R_a t_Z + t_a - (R_X s t_B + t_X)
      //   zc2: e = t_a - (R_X (s t_B - R_B R_Z^T t_Z) + t_X)
      const Eigen::Map<const Vec3T<T>> tx(t_x), tz(t_z);
      const Vec3T<T> tb = s * b.translation().cast<T>();
      const Vec3T<T> ta = tool_from_base.translation().cast<T>();
      Vec3T<T> e;
      if (kResidual == Residual::kZc1) {
        e = tool_from_base.linear().cast<T>() * tz + ta - (Rotate(q_x, tb) + tx);
      } else {
        const Vec3T<T> back = Rotate(q_z, tz, true);
        e = ta - (Rotate(q_x, Vec3T<T>(tb - b.linear().cast<T>() * back)) + tx);
      }
      for (int r = 0; r < 3; ++r) residuals[r] = e(r);
      return true;
    }
    // zc1: inv(A_i) Z - X B_i; zc2: inv(A_i) - X B_i inv(Z).
    AggregateDifference<kResidual == Residual::kZc2, kAggregation>(
        tool_from_base, FromParameters(q_z, t_z), FromParameters(q_x, t_x), b, s, inv_length_scale,
        residuals);
    return true;
  }

  Rigid tool_from_base, b;
  double inv_length_scale;
};

// zc2's n(E) residual e = t_a - (R_X (s t_B + R_B p) + t_X) for one view,
// inv(A_i) = (R_a, t_a), on the only part of Z it depends on: p = -R_Z^T t_Z,
// the base origin in the target frame (the translation of inv(Z)). The
// same cost as ViewCost<kZc2, kTranslation> over (X, Z), without the three
// directions of Z it cannot see, which left LM's Jacobian rank-deficient and
// its end in X loose to ~1e-6 m. Parameters (q_x, t_x, p).
struct Zc2OriginCost {
  static constexpr int kNumResiduals = 3;

  Zc2OriginCost(const Rigid& base_from_tool, const Rigid& cam_from_target)
      : tool_from_base(base_from_tool.inverse()), b(cam_from_target) {}

  template <typename T>
  bool operator()(const T* q_x, const T* t_x, const T* p, T* residuals) const {
    return Scaled(T(1.0), q_x, t_x, p, residuals);
  }
  template <typename T>
  bool Scaled(const T& s, const T* q_x, const T* t_x, const T* p, T* residuals) const {
    const Eigen::Map<const Vec3T<T>> tx(t_x), origin(p);
    const Vec3T<T> in_cam = s * b.translation().cast<T>() + b.linear().cast<T>() * origin;
    const Vec3T<T> e = tool_from_base.translation().cast<T>() - (Rotate(q_x, in_cam) + tx);
    for (int r = 0; r < 3; ++r) residuals[r] = e(r);
    return true;
  }

  Rigid tool_from_base, b;
};

// A pose cost (MotionCost, ViewCost) with the board scale s as a first
// parameter block of size 1: parameters (s, then the cost's own).
template <class Cost>
struct BoardScaled {
  static constexpr int kNumResiduals = Cost::kNumResiduals;
  template <typename T, typename... Rest>
  bool operator()(const T* s, Rest... rest) const {
    return cost.Scaled(s[0], rest...);
  }
  Cost cost;
};

// m * p for a data point p: Jet-times-double products only (half the work
// of lifting p to T).
template <typename T>
Vec3T<T> Apply(const RigidT<T>& m, const Vec3& p) {
  Vec3T<T> out;
  for (int r = 0; r < 3; ++r) {
    out(r) = m.R(r, 0) * p.x() + m.R(r, 1) * p.y() + m.R(r, 2) * p.z() + m.t(r);
  }
  return out;
}

// Pinhole projection through K (any K, skew included). Returns false for a
// point at or behind the camera.
template <typename T>
bool ProjectPinhole(const Mat3& K, const Vec3T<T>& p_cam, T* uv) {
  if (!(p_cam.z() > T(1e-9))) return false;
  const T h0 = K(0, 0) * p_cam.x() + K(0, 1) * p_cam.y() + K(0, 2) * p_cam.z();
  const T h1 = K(1, 0) * p_cam.x() + K(1, 1) * p_cam.y() + K(1, 2) * p_cam.z();
  const T h2 = K(2, 0) * p_cam.x() + K(2, 1) * p_cam.y() + K(2, 2) * p_cam.z();
  uv[0] = h0 / h2;
  uv[1] = h1 / h2;
  return true;
}

// Board corners of one residual block: points in a frame fixed by the data,
// and the pixels they should project to.
struct Corners {
  std::vector<Vec3> points;
  std::vector<Vec2> pixels;
  int NumResiduals() const { return 2 * static_cast<int>(points.size()); }
};

// What a reprojection block does with each pixel difference e: kPlain
// keeps it (rp1, RX, rp1_ml), kLogCosh takes log(cosh(e)) of each
// coordinate (RZ; Ceres squares it again, as the paper's least-squares
// solver did).
enum class Penalty { kPlain, kLogCosh };

// The residuals of corners seen through one transform cam_from_points:
// scale * penalty(pixel - project(K, cam_from_points * (board_scale *
// point))), 2 per corner. False for a point at or behind the camera.
template <typename T>
bool CornerResiduals(const Mat3& K, const RigidT<T>& cam_from_points, const Corners& corners,
                     Penalty penalty, double scale, T* residuals, double board_scale = 1.0) {
  for (size_t k = 0; k < corners.points.size(); ++k) {
    T uv[2];
    const Vec3 point = board_scale * corners.points[k];
    if (!ProjectPinhole(K, Apply(cam_from_points, point), uv)) return false;
    for (int c = 0; c < 2; ++c) {
      const T e = corners.pixels[k](c) - uv[c];
      residuals[2 * k + c] = scale * (penalty == Penalty::kLogCosh ? LogCosh(e) : e);
    }
  }
  return true;
}

// RX for one motion i -> j: p_j - project(K, inv(X) A_ij X B_i W), with
// corners.points = B_i W (cam_i frame) and corners.pixels = p_j, paired by id.
// Parameters (q_x, t_x); residuals 2 per corner.
struct MotionReprojectionCost {
  static constexpr std::array<int, 2> kBlockSizes = {4, 3};

  MotionReprojectionCost(const Mat3& K, const Rigid& tool_j_from_tool_i, Corners corners)
      : K(K), a(tool_j_from_tool_i), corners(std::move(corners)) {}

  // cam_j_from_cam_i = inv(X) A_ij X, from the parameter blocks.
  template <typename T>
  RigidT<T> CamFromPoints(const T* const* p) const {
    const RigidT<T> x = FromParameters(p[0], p[1]);
    return x.Inverse() * Lift<T>(a) * x;
  }
  template <typename T>
  bool operator()(const T* q_x, const T* t_x, T* residuals) const {
    const T* p[] = {q_x, t_x};
    return CornerResiduals(K, CamFromPoints(p), corners, penalty, scale, residuals);
  }

  Mat3 K;
  Rigid a;
  Corners corners;
  Penalty penalty = Penalty::kPlain;
  double scale = 1.0;
};

// rp1 for one view: p_i - project(K, inv(X) inv(A_i) Z W); with log_cosh,
// RZ: log(cosh(.)) of each coordinate of that residual. corners.points = W.
// Parameters (q_x, t_x, q_z, t_z); residuals 2 per corner.
struct ViewReprojectionCost {
  static constexpr std::array<int, 4> kBlockSizes = {4, 3, 4, 3};

  ViewReprojectionCost(const Mat3& K, const Rigid& base_from_tool, Corners corners, bool log_cosh)
      : K(K),
        tool_from_base(base_from_tool.inverse()),
        corners(std::move(corners)),
        penalty(log_cosh ? Penalty::kLogCosh : Penalty::kPlain) {}

  // cam_from_target = inv(X) inv(A_i) Z.
  template <typename T>
  RigidT<T> CamFromPoints(const T* const* p) const {
    return FromParameters(p[0], p[1]).Inverse() * Lift<T>(tool_from_base) *
           FromParameters(p[2], p[3]);
  }
  template <typename T>
  bool operator()(const T* q_x, const T* t_x, const T* q_z, const T* t_z, T* residuals) const {
    const T* p[] = {q_x, t_x, q_z, t_z};
    return CornerResiduals(K, CamFromPoints(p), corners, penalty, scale, residuals);
  }

  Mat3 K;
  Rigid tool_from_base;
  Corners corners;
  Penalty penalty;
  double scale = 1.0;
};

// Rz(yaw) Ry(pitch) Rx(roll) over T, as rwhe::RotationFromYawPitchRoll
// (angles in radians, in that order).
template <typename T>
Mat3T<T> YawPitchRollRotation(const T* ypr) {
  using std::cos;
  using std::sin;
  const T cy = cos(ypr[0]), sy = sin(ypr[0]);
  const T cp = cos(ypr[1]), sp = sin(ypr[1]);
  const T cr = cos(ypr[2]), sr = sin(ypr[2]);
  Mat3T<T> r;
  r << cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,  //
      sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,   //
      -sp, cp * sr, cp * cr;
  return r;
}

// The robot pose noise N of one view, 6 parameters: ZYX angles (yaw, pitch,
// roll; radians) and translation (x, y, z; metres), the parameters the noise
// model draws (the study's noise model; rwhe/noise.h).
template <typename T>
RigidT<T> NoiseTransform(const T* n) {
  return {YawPitchRollRotation(n), Eigen::Map<const Vec3T<T>>(n + 3)};
}

// rp1_ml for one view: (p_i - project(K, inv(X) inv(A_true_i) Z W)) / sigma_px
// with the true robot pose recovered from the measured A_i through the view's
// noise N_i (NoiseTransform):
//   eye-in-hand, measured A_i = N_i A_true_i:        inv(A_true_i) = inv(A_i) N_i
//   inverse (eye-to-hand), A_i = A_true_i inv(N_i):  inv(A_true_i) = inv(N_i) inv(A_i)
// corners.points = W. Parameters (q_x, t_x, q_z, t_z, n_i); residuals 2 per
// corner (ceres::DYNAMIC). N_i = I gives rp1's residual divided by sigma_px.
struct NoisyRobotReprojectionCost {
  static constexpr std::array<int, 5> kBlockSizes = {4, 3, 4, 3, 6};

  NoisyRobotReprojectionCost(const Mat3& K, const Rigid& base_from_tool, Corners corners,
                             bool inverse, double sigma_px)
      : K(K),
        tool_from_base(base_from_tool.inverse()),
        corners(std::move(corners)),
        inverse(inverse),
        scale(1.0 / sigma_px) {}

  // cam_from_target = inv(X) inv(A_true_i) Z, inv(A_true_i) through N_i.
  template <typename T>
  RigidT<T> CamFromPoints(const T* const* p) const {
    const RigidT<T> noise = NoiseTransform(p[4]);
    const RigidT<T> true_tool_from_base =
        inverse ? noise.Inverse() * Lift<T>(tool_from_base) : Lift<T>(tool_from_base) * noise;
    return FromParameters(p[0], p[1]).Inverse() * true_tool_from_base * FromParameters(p[2], p[3]);
  }
  template <typename T>
  bool operator()(const T* q_x, const T* t_x, const T* q_z, const T* t_z, const T* n,
                  T* residuals) const {
    const T* p[] = {q_x, t_x, q_z, t_z, n};
    return CornerResiduals(K, CamFromPoints(p), corners, penalty, scale, residuals);
  }

  Mat3 K;
  Rigid tool_from_base;
  Corners corners;
  bool inverse;
  Penalty penalty = Penalty::kPlain;
  double scale;
};

// The Gaussian prior of one view's noise parameters n_i (NoiseTransform):
// (n_i - mean) * inv_sigma, per parameter (an axis with inv_sigma 0 is held
// at its mean by the solver instead). Parameters (n_i); 6 residuals.
struct RobotNoisePrior {
  RobotNoisePrior(const Eigen::Matrix<double, 6, 1>& mean,
                  const Eigen::Matrix<double, 6, 1>& inv_sigma)
      : mean(mean), inv_sigma(inv_sigma) {}

  template <typename T>
  bool operator()(const T* n, T* residuals) const {
    for (int k = 0; k < 6; ++k) residuals[k] = (n[k] - mean(k)) * inv_sigma(k);
    return true;
  }

  Eigen::Matrix<double, 6, 1> mean, inv_sigma;
};

// The camera block of rp1k: intrinsics (fx, fy, cx, cy) divided by a fixed
// scale f0 (so that every parameter is of order 1), and OpenCV's distortion
// (k1, k2, p1, p2, k3). The skew K(0, 1) stays fixed (OpenCV estimates none).
struct CameraModel {
  double f0 = 1.0;
  double skew = 0.0;

  // OpenCV's projection (cv::projectPoints with k1 k2 p1 p2 k3), the
  // distortion of camera_model.h.
  template <typename T>
  bool Project(const T* intrinsics, const T* dist, const Vec3T<T>& p_cam, T* uv) const {
    Eigen::Matrix<T, 2, 1> d;
    if (!DistortedNormalised(dist, false, p_cam, &d)) return false;
    uv[0] = f0 * (intrinsics[0] * d.x() + intrinsics[2]) + skew * d.y();
    uv[1] = f0 * (intrinsics[1] * d.y() + intrinsics[3]);
    return true;
  }

  // Project's values (bit for bit) and its derivatives by the camera point
  // and by the camera's 9 parameters (intrinsics, then dist).
  bool ProjectWithJacobian(const double* intrinsics, const double* dist, const Vec3& p_cam,
                           double* uv, Eigen::Matrix<double, 2, 3>* duv_dp,
                           Eigen::Matrix<double, 2, 9>* duv_dcamera) const {
    if (!Project(intrinsics, dist, p_cam, uv)) return false;
    const double inv_z = 1.0 / p_cam.z();
    const double x = p_cam.x() * inv_z, y = p_cam.y() * inv_z;
    // (xd, yd) and d(xd, yd) / d(x, y).
    Eigen::Matrix2d dd;
    const Eigen::Vector2d xy(x, y);
    const Eigen::Vector2d d = Distortion(dist, false, xy, &dd);
    // d(u, v) / d(xd, yd).
    Eigen::Matrix2d dpix;
    dpix << f0 * intrinsics[0], skew, 0.0, f0 * intrinsics[1];
    Eigen::Matrix<double, 2, 3> dxy_dp;
    dxy_dp << inv_z, 0.0, -x * inv_z, 0.0, inv_z, -y * inv_z;
    *duv_dp = dpix * dd * dxy_dp;
    // By fx, fy, cx, cy (in units of f0), then k1 k2 p1 p2 k3.
    duv_dcamera->leftCols<4>() << f0 * d.x(), 0.0, f0, 0.0,  //
        0.0, f0 * d.y(), 0.0, f0;
    duv_dcamera->rightCols<5>() = dpix * DistortionByCoefficients(xy);
    return true;
  }
};

// rp1k for one view: raw_p_i - project_distorted(camera, inv(X) inv(A_i) Z W).
// Parameters (q_x, t_x, q_z, t_z, intrinsics[4], dist[5]); corners.pixels are
// the raw (distorted) detections.
struct ViewCameraReprojectionCost {
  static constexpr std::array<int, 6> kBlockSizes = {4, 3, 4, 3, 4, 5};
  static constexpr int kChainBlocks = 4;  // then the camera's: intrinsics, dist

  ViewCameraReprojectionCost(const CameraModel& model, const Rigid& base_from_tool, Corners corners)
      : model(model), tool_from_base(base_from_tool.inverse()), corners(std::move(corners)) {}

  // cam_from_target = inv(X) inv(A_i) Z, from the first kChainBlocks.
  template <typename T>
  RigidT<T> CamFromPoints(const T* const* p) const {
    return FromParameters(p[0], p[1]).Inverse() * Lift<T>(tool_from_base) *
           FromParameters(p[2], p[3]);
  }
  template <typename T>
  bool operator()(const T* q_x, const T* t_x, const T* q_z, const T* t_z, const T* intrinsics,
                  const T* dist, T* residuals) const {
    const T* p[] = {q_x, t_x, q_z, t_z};
    return CameraResiduals(CamFromPoints(p), intrinsics, dist, residuals);
  }
  // The residuals of the corners (board_scale times the board's) seen
  // through cam_from_target and the camera; false behind it.
  template <typename T>
  bool CameraResiduals(const RigidT<T>& cam_from_target, const T* intrinsics, const T* dist,
                       T* residuals, double board_scale = 1.0) const {
    for (size_t k = 0; k < corners.points.size(); ++k) {
      T uv[2];
      const Vec3 point = board_scale * corners.points[k];
      if (!model.Project(intrinsics, dist, Apply(cam_from_target, point), uv)) return false;
      residuals[2 * k] = corners.pixels[k].x() - uv[0];
      residuals[2 * k + 1] = corners.pixels[k].y() - uv[1];
    }
    return true;
  }

  CameraModel model;
  Rigid tool_from_base;
  Corners corners;
  Penalty penalty = Penalty::kPlain;
  double scale = 1.0;
};

// ---------------------------------------------------------------------------
// The reprojection blocks' Jacobian, by hand where it pays.
//
// All corners of a block pass through one transform T = cam_from_points of
// the parameters (Functor::CamFromPoints). Automatic differentiation of the
// whole functor carries a Jet of every parameter through each corner's
// transform and projection (kuka_1's rp1: 14-wide Jets through 476 corners
// per view, most of its solve time). Here T and dT/dparameters come from one
// Jet evaluation per block, and each corner's chain is written out in
// doubles: c = R W + t, dc = sum_j W_j dR(:, j) + dt, and the projection's
// derivative d(K c / (K c)_z) / dc. The values are the functor's own, bit
// for bit; the tests hold the Jacobians against numeric differences.
// With fit_board_scale, one more block of size 1 after the functor's: the
// board scale s, points s W (RX: s B_i W, since B_i's translation scales
// with W), dc/ds = R W.
// rp1k's functor projects through its CameraModel (intrinsics and
// distortion as parameters); the others through a fixed pinhole K.
template <class Functor>
constexpr bool kProjectsThroughModel = std::is_same_v<Functor, ViewCameraReprojectionCost>;
template <class Functor>
constexpr int ChainBlocksOf() {
  if constexpr (kProjectsThroughModel<Functor>) {
    return Functor::kChainBlocks;
  } else {
    return static_cast<int>(Functor::kBlockSizes.size());
  }
}

template <class Functor>
class CornerReprojectionCost final : public ceres::CostFunction {
 public:
  static constexpr int kBlocks = static_cast<int>(Functor::kBlockSizes.size());
  // The chain's parameters (the first kChainBlocks blocks), and the camera's
  // after them (rp1k's intrinsics and distortion; none for a pinhole K).
  static constexpr int kChainBlocks = ChainBlocksOf<Functor>();
  static constexpr int kChain = [] {
    int n = 0;
    for (int b = 0; b < kChainBlocks; ++b) n += Functor::kBlockSizes[b];
    return n;
  }();
  static constexpr int kCamera = kProjectsThroughModel<Functor> ? 9 : 0;
  static constexpr int kParameters = kChain + kCamera;

  explicit CornerReprojectionCost(Functor functor, bool fit_board_scale = false)
      : f_(std::move(functor)), fit_board_scale_(fit_board_scale) {
    set_num_residuals(f_.corners.NumResiduals());
    mutable_parameter_block_sizes()->assign(Functor::kBlockSizes.begin(),
                                            Functor::kBlockSizes.end());
    if (fit_board_scale_) mutable_parameter_block_sizes()->push_back(1);
  }

  bool Evaluate(const double* const* parameters, double* residuals,
                double** jacobians) const override {
    if (!jacobians) return EvaluateResiduals(parameters, residuals);
    // RZ: LM evaluates the residuals alone at each trial step, then, when it
    // takes the step, the Jacobian at the same point: its log(cosh(.))
    // values (a log1p each, a fifth of RZ's time) are those just computed.
    const bool remembered = f_.penalty == Penalty::kLogCosh && !fit_board_scale_ && !HasCamera() &&
                            Remembers(parameters);
    const double board_scale = fit_board_scale_ ? parameters[kBlocks][0] : 1.0;
    const Chain chain = ChainOf(parameters);
    const std::vector<Vec3>& points = f_.corners.points;
    Eigen::Matrix<double, 2, kParameters> row;
    Eigen::Matrix<double, 2, 3> duv_dc;
    Eigen::Vector2d duv_ds = Eigen::Vector2d::Zero();  // by the board scale
    for (size_t k = 0; k < points.size(); ++k) {
      const Vec3 w = board_scale * points[k];
      const Vec3 c = Apply(chain.t, w);
      double uv[2];
      if (!ProjectCorner(parameters, c, uv, &duv_dc, &row)) return false;
      const Eigen::Matrix<double, 3, kChain> dc =
          w.x() * chain.dR[0] + w.y() * chain.dR[1] + w.z() * chain.dR[2] + chain.dt;
      row.template leftCols<kChain>().noalias() = -duv_dc * dc;
      if (fit_board_scale_) duv_ds = -duv_dc * (chain.t.R * points[k]);
      PenaltyOf(k, uv, remembered, residuals, &row, &duv_ds);
      WriteJacobianRows(k, row, duv_ds, jacobians);
    }
    return true;
  }

 private:
  static constexpr bool HasCamera() { return kProjectsThroughModel<Functor>; }

  // The residuals alone: the functor's own, or with the board scale its
  // points scaled (RZ's are remembered for the Jacobian's evaluation).
  bool EvaluateResiduals(const double* const* parameters, double* residuals) const {
    if (fit_board_scale_) {
      const double board_scale = parameters[kBlocks][0];
      const RigidT<double> t = f_.CamFromPoints(parameters);
      if constexpr (HasCamera()) {
        return f_.CameraResiduals(t, parameters[kChainBlocks], parameters[kChainBlocks + 1],
                                  residuals, board_scale);
      } else {
        return CornerResiduals(f_.K, t, f_.corners, f_.penalty, f_.scale, residuals, board_scale);
      }
    }
    if constexpr (HasCamera()) {
      return f_(parameters[0], parameters[1], parameters[2], parameters[3], parameters[4],
                parameters[5], residuals);
    } else {
      const bool ok = CornerResiduals(f_.K, f_.CamFromPoints(parameters), f_.corners, f_.penalty,
                                      f_.scale, residuals);
      if (f_.penalty == Penalty::kLogCosh) Remember(ok, parameters, residuals);
      return ok;
    }
  }

  // T = cam_from_points and its derivatives by the chain's parameters: the
  // values from the double chain, as without Jacobians (bit for bit); the
  // derivatives from one Jet evaluation: dR(:, j) and dt, a row of kChain
  // per coordinate.
  struct Chain {
    RigidT<double> t;
    Eigen::Matrix<double, 3, kChain> dR[3], dt;
  };
  Chain ChainOf(const double* const* parameters) const {
    using Jet = ceres::Jet<double, kChain>;
    std::array<Jet, kChain> jets;
    std::array<const Jet*, kChainBlocks> blocks;
    for (int b = 0, offset = 0; b < kChainBlocks; offset += Functor::kBlockSizes[b++]) {
      for (int k = 0; k < Functor::kBlockSizes[b]; ++k) {
        jets[offset + k] = Jet(parameters[b][k], offset + k);
      }
      blocks[b] = jets.data() + offset;
    }
    Chain chain;
    chain.t = f_.CamFromPoints(parameters);
    const RigidT<Jet> t_jet = f_.CamFromPoints(blocks.data());
    for (int r = 0; r < 3; ++r) {
      chain.dt.row(r) = t_jet.t(r).v.transpose();
      for (int j = 0; j < 3; ++j) chain.dR[j].row(r) = t_jet.R(r, j).v.transpose();
    }
    return chain;
  }

  // The pixel uv of the camera point c and d uv / dc; through rp1k's
  // camera also the camera parameters' columns of row (negated, as the
  // residual is pixel - uv). False behind the camera.
  bool ProjectCorner(const double* const* parameters, const Vec3& c, double uv[2],
                     Eigen::Matrix<double, 2, 3>* duv_dc,
                     Eigen::Matrix<double, 2, kParameters>* row) const {
    if constexpr (HasCamera()) {
      Eigen::Matrix<double, 2, 9> duv_dcamera;
      if (!f_.model.ProjectWithJacobian(parameters[kChainBlocks], parameters[kChainBlocks + 1], c,
                                        uv, duv_dc, &duv_dcamera)) {
        return false;
      }
      row->template rightCols<kCamera>() = -duv_dcamera;
    } else {
      if (!ProjectPinhole(f_.K, c, uv)) return false;
      // d uv / dc = (K(a, :) - uv_a K(2, :)) / (K c)_z.
      const Mat3& K = f_.K;
      const double inv_z = 1.0 / K.row(2).dot(c);
      duv_dc->row(0) = (K.row(0) - uv[0] * K.row(2)) * inv_z;
      duv_dc->row(1) = (K.row(1) - uv[1] * K.row(2)) * inv_z;
    }
    return true;
  }

  // Corner k's two residuals scale * penalty(pixel - uv), and its rows of
  // the Jacobian (row, and duv_ds by the board scale) times the penalty's
  // derivative.
  void PenaltyOf(size_t k, const double uv[2], bool remembered, double* residuals,
                 Eigen::Matrix<double, 2, kParameters>* row, Eigen::Vector2d* duv_ds) const {
    for (int a = 0; a < 2; ++a) {
      const double e = f_.corners.pixels[k](a) - uv[a];
      double factor = f_.scale;
      if (f_.penalty == Penalty::kPlain) {
        residuals[2 * k + a] = f_.scale * e;
      } else {
        // LogCosh(e), and its derivative tanh(e) from the same exponential.
        const double s = std::exp(-2.0 * std::abs(e));
        residuals[2 * k + a] =
            remembered ? remembered_residuals_[2 * k + a]
                       : f_.scale * (std::abs(e) + std::log1p(s) - 0.69314718055994530942);
        factor *= std::copysign((1.0 - s) / (1.0 + s), e);
      }
      row->row(a) *= factor;
      (*duv_ds)(a) *= factor;
    }
  }

  // Corner k's two rows into each parameter block's Jacobian Ceres asks for.
  void WriteJacobianRows(size_t k, const Eigen::Matrix<double, 2, kParameters>& row,
                         const Eigen::Vector2d& duv_ds, double** jacobians) const {
    if (fit_board_scale_ && jacobians[kBlocks]) {
      jacobians[kBlocks][2 * k] = duv_ds(0);
      jacobians[kBlocks][2 * k + 1] = duv_ds(1);
    }
    for (int b = 0, offset = 0; b < kBlocks; offset += Functor::kBlockSizes[b++]) {
      if (!jacobians[b]) continue;
      const int size = Functor::kBlockSizes[b];
      for (int a = 0; a < 2; ++a) {
        double* out = jacobians[b] + (2 * k + a) * size;
        for (int col = 0; col < size; ++col) out[col] = row(a, offset + col);
      }
    }
  }

  // The last residual-only evaluation (RZ's): its chain parameters and
  // residuals. Each residual block owns its cost function, and Ceres
  // evaluates a block from one thread at a time.
  void Remember(bool ok, const double* const* parameters, const double* residuals) const {
    remembered_ok_ = ok;
    if (!ok) return;
    for (int b = 0, offset = 0; b < kChainBlocks; offset += Functor::kBlockSizes[b++]) {
      std::copy(parameters[b], parameters[b] + Functor::kBlockSizes[b],
                remembered_parameters_.begin() + offset);
    }
    remembered_residuals_.assign(residuals, residuals + num_residuals());
  }
  bool Remembers(const double* const* parameters) const {
    if (!remembered_ok_) return false;
    for (int b = 0, offset = 0; b < kChainBlocks; offset += Functor::kBlockSizes[b++]) {
      if (!std::equal(parameters[b], parameters[b] + Functor::kBlockSizes[b],
                      remembered_parameters_.begin() + offset)) {
        return false;
      }
    }
    return true;
  }

  Functor f_;
  bool fit_board_scale_;
  mutable bool remembered_ok_ = false;
  mutable std::array<double, kChain> remembered_parameters_{};
  mutable std::vector<double> remembered_residuals_;
};

// ---------------------------------------------------------------------------
// RZ's cost of one pixel coordinate e, for its Newton solve (the solvers'
// RzObjective): Gauss-Newton on the residual log cosh(e) sees the curvature
// tanh^2(e) of 1/2 (log cosh e)^2, not tanh^2(e) + log cosh(e) sech^2(e),
// half of it near e = 0 where the cost is quartic, and LM then converges
// only linearly.

// psi(e) = 1/2 (log cosh e)^2 and its first two derivatives in e: RZ's
// cost of one pixel coordinate. psi' = L tanh, psi'' = tanh^2 + L sech^2 >
// 0 with L = log cosh e. From one exponential, accurate near 0 as well: with
// a = |e|, p = exp(-a) and m = p - 1 (expm1 below a = 1), cosh a - 1 = m^2 / (2 (1 + m)) and
// tanh a = -m (2 + m) / (1 + (1 + m)^2), without cancellation; beyond a =
// 20, tanh a is 1 in double, sech^2 a under 2e-17 and L = a - log 2.
struct LogCoshSquared {
  double value, first, second;
};
inline LogCoshSquared LogCoshSquaredOf(double e) {
  const double a = std::abs(e);
  if (!(a < 20.0)) {
    const double l = a - 0.69314718055994530942;
    return {0.5 * l * l, std::copysign(l, e), 1.0};
  }
  // p = exp(-a) and m = p - 1, each from the other where that is exact.
  double m, p;
  if (a < 1.0) {
    m = std::expm1(-a);
    p = 1.0 + m;
  } else {
    p = std::exp(-a);
    m = p - 1.0;
  }
  const double l = std::log1p(m * m / (2.0 * p));
  const double inv = 1.0 / (1.0 + p * p);
  const double t = -m * (2.0 + m) * inv;  // tanh a
  const double sech = 2.0 * p * inv;
  return {0.5 * l * l, std::copysign(l * t, e), t * t + l * sech * sech};
}

// ---------------------------------------------------------------------------
// The cost functions, caller owns: automatic differentiation but for the
// reprojection blocks of rp1, RZ, RX and rp1_ml (CornerReprojectionCost).
// The non-template factories are compiled once, in ceres_costs.cc.

template <Residual kResidual, Aggregation kAggregation>
ceres::CostFunction* NewMotionCost(const Rigid& tool_j_from_tool_i, const Rigid& cam_j_from_cam_i,
                                   double length_scale = 1.0) {
  using Cost = MotionCost<kResidual, kAggregation>;
  return new ceres::AutoDiffCostFunction<Cost, Cost::kNumResiduals, 4, 3>(
      new Cost(tool_j_from_tool_i, cam_j_from_cam_i, length_scale));
}

// The same with the board scale s as a first parameter block of size 1.
template <Residual kResidual, Aggregation kAggregation>
ceres::CostFunction* NewScaledMotionCost(const Rigid& tool_j_from_tool_i,
                                         const Rigid& cam_j_from_cam_i, double length_scale = 1.0) {
  using Cost = BoardScaled<MotionCost<kResidual, kAggregation>>;
  return new ceres::AutoDiffCostFunction<Cost, Cost::kNumResiduals, 1, 4, 3>(
      new Cost{{tool_j_from_tool_i, cam_j_from_cam_i, length_scale}});
}

template <Residual kResidual, Aggregation kAggregation>
ceres::CostFunction* NewViewCost(const Rigid& base_from_tool, const Rigid& cam_from_target,
                                 double length_scale = 1.0) {
  using Cost = ViewCost<kResidual, kAggregation>;
  return new ceres::AutoDiffCostFunction<Cost, Cost::kNumResiduals, 4, 3, 4, 3>(
      new Cost(base_from_tool, cam_from_target, length_scale));
}

// The same with the board scale s as a first parameter block of size 1.
template <Residual kResidual, Aggregation kAggregation>
ceres::CostFunction* NewScaledViewCost(const Rigid& base_from_tool, const Rigid& cam_from_target,
                                       double length_scale = 1.0) {
  using Cost = BoardScaled<ViewCost<kResidual, kAggregation>>;
  return new ceres::AutoDiffCostFunction<Cost, Cost::kNumResiduals, 1, 4, 3, 4, 3>(
      new Cost{{base_from_tool, cam_from_target, length_scale}});
}

ceres::CostFunction* NewZc2OriginCost(const Rigid& base_from_tool, const Rigid& cam_from_target,
                                      bool scaled);

// The reprojection costs below take the board scale s as a last parameter
// block of size 1 when fit_board_scale is set.
ceres::CostFunction* NewMotionReprojectionCost(const Mat3& K, const Rigid& tool_j_from_tool_i,
                                               Corners corners, bool fit_board_scale = false);

ceres::CostFunction* NewViewReprojectionCost(const Mat3& K, const Rigid& base_from_tool,
                                             Corners corners, bool log_cosh,
                                             bool fit_board_scale = false);

ceres::CostFunction* NewNoisyRobotReprojectionCost(const Mat3& K, const Rigid& base_from_tool,
                                                   Corners corners, bool inverse, double sigma_px,
                                                   bool fit_board_scale = false);

ceres::CostFunction* NewRobotNoisePrior(const Eigen::Matrix<double, 6, 1>& mean,
                                        const Eigen::Matrix<double, 6, 1>& inv_sigma);

ceres::CostFunction* NewViewCameraReprojectionCost(const CameraModel& model,
                                                   const Rigid& base_from_tool, Corners corners,
                                                   bool fit_board_scale = false);

}  // namespace ceres_costs
}  // namespace rwhe
