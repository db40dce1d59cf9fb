#include "rwhe/arm.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace rwhe {
namespace {

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using JointVector = std::vector<double>;

// Angles closer than this to a special value (alpha = pi/2, ...) count as it.
constexpr double kGeometryTol = 1e-12;

bool Near(double a, double b) { return std::abs(WrapAngle(a - b)) < kGeometryTol; }
bool IsZero(double x) { return std::abs(x) < kGeometryTol; }

// Position error (m) and rotation error (axis-angle, rad) of the arm at q,
// both in the base frame: target minus reached.
Vec6 PoseError(const Arm& arm, const JointVector& q, const Rigid& base_from_tcp) {
  const Rigid reached = arm.BaseFromTcp(q);
  Vec6 e;
  e.head<3>() = base_from_tcp.translation() - reached.translation();
  e.tail<3>() = AxisAngleFromRotation(base_from_tcp.linear() * reached.linear().transpose());
  return e;
}

bool Converged(const Vec6& e, double tol) {
  return e.head<3>().norm() < tol && e.tail<3>().norm() < tol;
}

// Geometric Jacobian of the TCP (linear velocity of the TCP point, angular
// velocity) in the base frame; one column per joint.
Eigen::Matrix<double, 6, Eigen::Dynamic> Jacobian(const Arm& arm, const JointVector& q) {
  const int n = arm.Dof();
  Eigen::Matrix<double, 6, Eigen::Dynamic> jac(6, n);
  const Vec3 tcp = arm.BaseFromTcp(q).translation();
  Rigid base_from_prev = Rigid::Identity();
  for (int i = 0; i < n; ++i) {
    const Vec3 z = base_from_prev.linear().col(2);
    const Vec3 o = base_from_prev.translation();
    jac.block<3, 1>(0, i) = z.cross(tcp - o);
    jac.block<3, 1>(3, i) = z;
    base_from_prev = base_from_prev * arm.joints[i].Transform(q[i]);
  }
  return jac;
}

// Levenberg-Marquardt on the 6-dof pose error from one start; true when it
// converged to options.tolerance.
bool RefineNumeric(const Arm& arm, const Rigid& base_from_tcp, const IkOptions& options,
                   JointVector* q) {
  const int n = arm.Dof();
  Vec6 e = PoseError(arm, *q, base_from_tcp);
  double cost = e.squaredNorm();
  double lambda = 1e-2;
  for (int it = 0; it < options.numeric_iterations; ++it) {
    if (Converged(e, options.tolerance)) return true;
    const auto jac = Jacobian(arm, *q);
    // Damped least squares: dq = J^T (J J^T + lambda^2 I)^-1 e (any dof count).
    const Mat6 jjt = jac * jac.transpose() + lambda * lambda * Mat6::Identity();
    const Eigen::VectorXd dq = jac.transpose() * jjt.ldlt().solve(e);
    JointVector trial = *q;
    for (int i = 0; i < n; ++i) trial[i] += dq[i];
    const Vec6 e_trial = PoseError(arm, trial, base_from_tcp);
    if (e_trial.squaredNorm() < cost) {
      *q = trial;
      e = e_trial;
      cost = e.squaredNorm();
      lambda = std::max(lambda / 3.0, 1e-12);
    } else {
      lambda *= 4.0;
      if (lambda > 1e6) return false;
    }
  }
  return Converged(e, options.tolerance);
}

// The closed form of an arm that passes HasClosedForm(): up to two shoulder,
// two elbow and two wrist solutions. Returns raw candidates (checked later).
std::vector<JointVector> SolveClosedForm(const Arm& arm, const Rigid& base_from_tcp) {
  const std::vector<DhJoint>& j = arm.joints;
  std::vector<JointVector> out;
  const Rigid base_from_flange = base_from_tcp * arm.flange_from_tcp.inverse();
  // Wrist centre: joints 4, 5, 6 axes meet at the origin of frames 4 and 5,
  // d6 behind the flange along its z axis.
  const Vec3 w = base_from_flange.translation() - j[5].d * base_from_flange.linear().col(2);

  // Shoulder: in frame 1, the wrist centre has z = d2 + d3 cos(alpha2) (the
  // shoulder offset, 0 for the KR5: d2 = d3 with alpha2 = pi). With
  // cos(alpha1) = 0 that z is -sin(alpha1) (cos(t1) wy - sin(t1) wx).
  const double sigma2 = std::cos(j[1].alpha) > 0 ? 1.0 : -1.0;  // alpha2 in {0, pi}
  const double shoulder_offset = j[1].d + sigma2 * j[2].d;
  const double h = -shoulder_offset / std::sin(j[0].alpha);
  const double r = std::hypot(w.x(), w.y());
  if (r < std::abs(h) || r < kGeometryTol) return out;  // out of reach, or on the shoulder axis
  const double phi = std::atan2(w.y(), w.x());
  const double s = std::asin(h / r);
  // Elbow: with cos(alpha3) = 0 the wrist centre in frame 2 is
  // Rz(t3) (a3, e, 0) + (0, 0, d3), e = -sin(alpha3) d4, so its distance from
  // joint 2's axis fixes cos(t3 + beta).
  const double e = -std::sin(j[2].alpha) * j[3].d;
  const double rho = std::hypot(j[2].a, e);
  const double beta = std::atan2(e, j[2].a);
  const double a2 = j[1].a;
  const double s4 = std::sin(j[3].alpha) > 0 ? 1.0 : -1.0;  // alpha4 = -alpha5 = s4 pi/2

  for (const double t1 : {phi - s, phi - kPi + s}) {
    const Vec3 p1 = j[0].Transform(t1 - j[0].offset).inverse() * w;
    const double l2 = p1.x() * p1.x() + p1.y() * p1.y();
    double c = (l2 - a2 * a2 - rho * rho) / (2.0 * a2 * rho);
    if (std::abs(c) > 1.0 + 1e-12) continue;  // this shoulder cannot reach
    c = std::clamp(c, -1.0, 1.0);
    for (const double sign3 : {1.0, -1.0}) {
      const double t3 = sign3 * std::acos(c) - beta;
      const double u = a2 + rho * std::cos(t3 + beta);
      const double v = sigma2 * rho * std::sin(t3 + beta);
      const double t2 = std::atan2(p1.y(), p1.x()) - std::atan2(v, u);
      JointVector q = {t1 - j[0].offset, t2 - j[1].offset, t3 - j[2].offset, 0, 0, 0};
      // Wrist: R36 = Rz(t4) Rx(alpha4) Rz(t5) Rx(-alpha4) Rz(t6)
      //            = Rz(t4) Ry(b) Rz(t6) with b = -s4 t5 (ZYZ Euler angles).
      Rigid base_from_3 = Rigid::Identity();
      for (int i = 0; i < 3; ++i) base_from_3 = base_from_3 * j[i].Transform(q[i]);
      const Mat3 r36 = base_from_3.linear().transpose() * base_from_flange.linear();
      const double sb = std::hypot(r36(0, 2), r36(1, 2));
      for (const double flip : {1.0, -1.0}) {
        double t4 = 0.0;  // at the wrist singularity (sin b = 0) only t4 + t6 matters
        if (sb > 1e-12) t4 = std::atan2(flip * r36(1, 2), flip * r36(0, 2));
        const double b = std::atan2(flip * sb, r36(2, 2));
        const Mat3 m = (Eigen::AngleAxisd(t4, Vec3::UnitZ()) * Eigen::AngleAxisd(b, Vec3::UnitY()))
                           .toRotationMatrix()
                           .transpose() *
                       r36;  // = Rz(t6)
        const double t6 = std::atan2(m(1, 0), m(0, 0));
        q[3] = t4 - j[3].offset;
        q[4] = -s4 * b - j[4].offset;
        q[5] = t6 - j[5].offset;
        out.push_back(q);
        if (sb <= 1e-12) break;  // one representative at the singularity
      }
    }
  }
  return out;
}

std::vector<JointVector> SolveNumeric(const Arm& arm, const Rigid& base_from_tcp,
                                      const IkOptions& options) {
  std::vector<JointVector> out;
  NoiseRng rng(options.numeric_seed, 0x1c);
  for (int start = 0; start < options.numeric_starts; ++start) {
    JointVector q(arm.Dof());
    for (double& qi : q) qi = kPi * (2.0 * rng.Uniform() - 1.0);
    if (RefineNumeric(arm, base_from_tcp, options, &q)) out.push_back(q);
  }
  return out;
}

bool SameJoints(const JointVector& a, const JointVector& b, double tol) {
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::abs(WrapAngle(a[i] - b[i])) > tol) return false;
  }
  return true;
}

// Welford's running mean and variance of 3-vectors, mergeable (Chan et al.).
struct Moments {
  long n = 0;
  Vec3 mean = Vec3::Zero();
  Vec3 m2 = Vec3::Zero();
  void Add(const Vec3& x) {
    ++n;
    const Vec3 d = x - mean;
    mean += d / static_cast<double>(n);
    m2 += d.cwiseProduct(x - mean);
  }
  void Merge(const Moments& o) {
    if (o.n == 0) return;
    const long total = n + o.n;
    const Vec3 d = o.mean - mean;
    mean += d * (static_cast<double>(o.n) / total);
    m2 += o.m2 + d.cwiseProduct(d) * (static_cast<double>(n) * o.n / total);
    n = total;
  }
  Vec3 SampleSigma() const {
    if (n < 2) return Vec3::Constant(kNaN);
    return (m2 / static_cast<double>(n - 1)).cwiseSqrt();
  }
};

}  // namespace

double WrapAngle(double rad) {
  double r = std::remainder(rad, 2.0 * kPi);  // [-pi, pi]
  if (r <= -kPi) r += 2.0 * kPi;
  return r;
}

Rigid DhJoint::Transform(double theta) const {
  Rigid t = Rigid::Identity();
  t.rotate(Eigen::AngleAxisd(theta + offset, Vec3::UnitZ()));
  t.translate(Vec3(a, 0, d));  // Tz(d) Tx(a) commute
  t.rotate(Eigen::AngleAxisd(alpha, Vec3::UnitX()));
  return t;
}

Arm Arm::KukaKr5() {
  Arm arm;
  arm.joints = {
      {0.400, 0.180, kPi / 2, 0.0},   //
      {0.135, 0.600, kPi, 0.0},       //
      {0.135, 0.120, -kPi / 2, 0.0},  //
      {0.620, 0.0, kPi / 2, 0.0},     //
      {0.0, 0.0, -kPi / 2, 0.0},      //
      {0.0, 0.0, 0.0, 0.0},           //
  };
  arm.flange_from_tcp = Rigid::Identity();
  arm.flange_from_tcp.translation() = Vec3(0, 0, 0.115);
  return arm;
}

Rigid Arm::BaseFromFlange(const std::vector<double>& q) const {
  if (static_cast<int>(q.size()) != Dof()) {
    throw std::invalid_argument("Arm: " + std::to_string(q.size()) + " joint values for " +
                                std::to_string(Dof()) + " joints");
  }
  Rigid base_from_flange = Rigid::Identity();
  for (int i = 0; i < Dof(); ++i) base_from_flange = base_from_flange * joints[i].Transform(q[i]);
  return base_from_flange;
}

Rigid Arm::BaseFromTcp(const std::vector<double>& q) const {
  return BaseFromFlange(q) * flange_from_tcp;
}

bool Arm::HasClosedForm(std::string* why) const {
  auto fail = [&](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  if (Dof() != 6) return fail("the closed form needs six joints");
  const DhJoint& j1 = joints[0];
  const DhJoint& j2 = joints[1];
  const DhJoint& j3 = joints[2];
  const DhJoint& j4 = joints[3];
  const DhJoint& j5 = joints[4];
  if (!IsZero(j4.a) || !IsZero(j5.a) || !IsZero(j5.d)) {
    return fail("the wrist is not spherical (a4, a5 and d5 must be 0)");
  }
  if (!(Near(j4.alpha, kPi / 2) || Near(j4.alpha, -kPi / 2)) || !Near(j5.alpha, -j4.alpha)) {
    return fail("the wrist needs alpha4 = -alpha5 = +-pi/2");
  }
  if (!Near(j1.alpha, kPi / 2) && !Near(j1.alpha, -kPi / 2)) return fail("alpha1 must be +-pi/2");
  if (!Near(j2.alpha, 0) && !Near(j2.alpha, kPi)) {
    return fail("alpha2 must be 0 or pi (joints 2 and 3 parallel)");
  }
  if (!Near(j3.alpha, kPi / 2) && !Near(j3.alpha, -kPi / 2)) return fail("alpha3 must be +-pi/2");
  if (IsZero(j2.a) || IsZero(std::hypot(j3.a, j4.d))) return fail("a zero-length arm link");
  if (why) why->clear();
  return true;
}

std::vector<std::vector<double>> Arm::Solve(const Rigid& base_from_tcp,
                                            const IkOptions& options) const {
  std::vector<JointVector> candidates;
  const bool closed = HasClosedForm();
  if (options.method == IkOptions::Method::kClosedForm ||
      (options.method == IkOptions::Method::kAuto && closed)) {
    if (closed) candidates = SolveClosedForm(*this, base_from_tcp);
  } else {
    candidates = SolveNumeric(*this, base_from_tcp, options);
  }
  std::vector<JointVector> out;
  for (JointVector& q : candidates) {
    for (double& qi : q) qi = WrapAngle(qi);
    if (!Converged(PoseError(*this, q, base_from_tcp), options.tolerance)) continue;
    const bool duplicate = std::any_of(out.begin(), out.end(), [&](const JointVector& o) {
      return SameJoints(o, q, options.duplicate_rad);
    });
    if (!duplicate) out.push_back(q);
  }
  std::sort(out.begin(), out.end());
  return out;
}

DeriveNoiseOptions::DeriveNoiseOptions() {
  Rigid t = Rigid::Identity();
  t.translation() = Vec3(-0.452, -0.150, 0.432);
  targets.push_back(t);
  t.translation() = Vec3(0.472, -0.150, 0.452);
  targets.push_back(t);
}

std::string DeriveNoiseOptions::Check() const {
  if (arm.Dof() == 0) return "the arm has no joints";
  if (targets.empty()) return "no target poses";
  if (samples_per_config < 1) return "samples_per_config must be at least 1";
  if (!std::isfinite(joint_mean_deg) || !std::isfinite(joint_sigma_deg) || joint_sigma_deg < 0) {
    return "the joint noise needs a finite mean and a finite sigma >= 0";
  }
  if (!window_m.allFinite() || (window_m.array() <= 0).any()) {
    return "the acceptance window must be positive on every axis";
  }
  return "";
}

DerivedNoise DeriveRobotPoseNoise(const DeriveNoiseOptions& options) {
  DerivedNoise result;
  result.error = options.Check();
  if (!result.error.empty()) return result;
  const Arm& arm = options.arm;
  Moments pooled;
  for (int t = 0; t < static_cast<int>(options.targets.size()); ++t) {
    const Rigid& target = options.targets[t];
    const std::vector<JointVector> configs = arm.Solve(target, options.ik);
    if (configs.empty()) {
      std::ostringstream why;
      why << "target " << t << " (" << target.translation().transpose()
          << " m) is out of the arm's reach";
      result.error = why.str();
      return result;
    }
    for (int c = 0; c < static_cast<int>(configs.size()); ++c) {
      NoiseRng rng(options.seed, t, c);
      Moments moments;
      JointVector noisy(arm.Dof());
      for (int s = 0; s < options.samples_per_config; ++s) {
        for (int i = 0; i < arm.Dof(); ++i) {
          noisy[i] =
              configs[c][i] + Rad(rng.Normal(options.joint_mean_deg, options.joint_sigma_deg));
        }
        const Rigid reached = arm.BaseFromTcp(noisy);
        const Vec3 dp = reached.translation() - target.translation();
        if ((dp.cwiseAbs().array() > options.window_m.array()).any()) continue;
        const Mat3 r_err = reached.linear().transpose() * target.linear();
        moments.Add(YawPitchRollFromRotation(r_err) * (180.0 / kPi));
      }
      DerivedConfig info;
      info.target = t;
      info.config = c;
      info.joints = configs[c];
      info.kept = static_cast<int>(moments.n);
      info.drawn = options.samples_per_config;
      info.mean_deg = moments.mean;
      info.sigma_deg = moments.SampleSigma();
      result.configs.push_back(info);
      result.kept += info.kept;
      result.drawn += info.drawn;
      pooled.Merge(moments);
    }
  }
  if (pooled.n < 2) {
    result.error = "fewer than two samples fell inside the acceptance window";
    return result;
  }
  const RobotPoseNoise study = RobotPoseNoise::Study();
  result.model.rot_mean_deg = pooled.mean;
  result.model.rot_sigma_deg = pooled.SampleSigma();
  result.model.trans_mean_m = study.trans_mean_m;
  result.model.trans_sigma_m = study.trans_sigma_m;
  return result;
}

}  // namespace rwhe
