// A standard Denavit-Hartenberg serial arm (forward and inverse kinematics)
// and the study's derivation of the robot orientation noise from it
// (Ali et al. 2019, section 3.3): joint noise pushed
// through the KUKA KR5's kinematics at two targets, in every configuration
// that reaches them, keeping the samples whose TCP stays inside the measured
// position window.
//
//   const rwhe::Arm arm = rwhe::Arm::KukaKr5();
//   const rwhe::Rigid base_from_tcp = arm.BaseFromTcp({0, -1.2, 0.3, 0, 0.8, 0});
//   for (const std::vector<double>& q : arm.Solve(base_from_tcp)) {
//     // arm.BaseFromTcp(q) reproduces base_from_tcp (8 such q for a generic
//     // pose of the KR5: shoulder front/back x elbow up/down x wrist flip).
//   }
//   rwhe::DeriveNoiseOptions options;  // the study's targets and noise
//   const rwhe::DerivedNoise derived = rwhe::DeriveRobotPoseNoise(options);
//   // derived.model.rot_sigma_deg ~ RobotPoseNoise::Study().rot_sigma_deg
//
// Frames: base (DH frame 0), flange (DH frame 6), tcp (flange * flange_from_tcp).
// Joint angles are radians, lengths metres.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rwhe/noise.h"
#include "rwhe/rigid.h"

namespace rwhe {

// One standard DH row: T_i = Rz(theta_i + offset) Tz(d) Tx(a) Rx(alpha), with
// theta_i the joint variable.
struct DhJoint {
  double d = 0.0;
  double a = 0.0;
  double alpha = 0.0;
  double offset = 0.0;
  // The link transform (frame i-1 from frame i) at joint value theta.
  Rigid Transform(double theta) const;
};

// How Arm::Solve finds the joint solutions.
struct IkOptions {
  enum class Method {
    kAuto,        // closed form when the geometry allows it, else numeric
    kClosedForm,  // closed form only (no solutions if the geometry does not allow it)
    kNumeric,     // damped least squares from many deterministic starts
  };
  Method method = Method::kAuto;
  int numeric_starts = 400;      // NoiseRng-uniform starts over (-pi, pi]^n
  uint64_t numeric_seed = 1;     // seeds the starts
  int numeric_iterations = 200;  // per start
  double tolerance = 1e-10;      // converged: |position error| m and |rotation error| rad
  double duplicate_rad = 1e-6;   // same solution: every joint within this, modulo 2 pi
};

struct Arm {
  std::vector<DhJoint> joints;
  Rigid flange_from_tcp = Rigid::Identity();

  // The KUKA KR5 of noise_model.md: six joints, tool 0.115 m along flange z.
  static Arm KukaKr5();

  int Dof() const { return static_cast<int>(joints.size()); }
  // Forward kinematics: base_from_tcp = T_1(q_1) ... T_n(q_n) flange_from_tcp.
  // q has Dof() entries (programmer error otherwise: throws).
  Rigid BaseFromTcp(const std::vector<double>& q) const;
  Rigid BaseFromFlange(const std::vector<double>& q) const;

  // True when the closed form applies: six joints, a spherical wrist
  // (a4 = a5 = d5 = 0, alpha4 = -alpha5 = +-pi/2), alpha1 = +-pi/2,
  // alpha2 in {0, pi}, alpha3 = +-pi/2 (an anthropomorphic arm with shoulder
  // offset d2 + d3 cos(alpha2) and elbow offset a3). Otherwise *why says which
  // condition fails (when given).
  bool HasClosedForm(std::string* why = nullptr) const;

  // Every joint vector that reaches base_from_tcp, angles wrapped to
  // (-pi, pi], duplicates (modulo 2 pi) removed, sorted lexicographically so
  // that the index of a configuration is stable. Each reproduces the target
  // by BaseFromTcp within options.tolerance (a candidate that does not is
  // dropped). Empty when the pose is out of reach. At a wrist singularity
  // (theta5 = 0) the closed form returns one representative with theta4 = 0
  // per arm configuration.
  std::vector<std::vector<double>> Solve(const Rigid& base_from_tcp,
                                         const IkOptions& options = IkOptions()) const;
};

// Wraps an angle to (-pi, pi].
double WrapAngle(double rad);

// The section 3.3 derivation. Defaults are the study's.
struct DeriveNoiseOptions {
  Arm arm = Arm::KukaKr5();
  // TCP targets, base_from_tcp: positions (-0.452, -0.150, 0.432) m and
  // (0.472, -0.150, 0.452) m with the identity orientation.
  std::vector<Rigid> targets;
  int samples_per_config = 100;
  double joint_mean_deg = 0.000572;
  double joint_sigma_deg = 0.012;
  // A sample is kept when |p_noisy - p_target| <= window_m on every axis.
  Vec3 window_m = Vec3(0.00022, 0.00018, 0.00017);
  uint64_t seed = 1;
  IkOptions ik;
  DeriveNoiseOptions();
  // "" when usable, else why not.
  std::string Check() const;
};

// One IK configuration of one target and what it contributed.
struct DerivedConfig {
  int target = 0;
  int config = 0;  // index into Arm::Solve(targets[target])
  std::vector<double> joints;
  int kept = 0;
  int drawn = 0;
  Vec3 mean_deg = Vec3::Zero();   // mean of the kept samples' (yaw, pitch, roll)
  Vec3 sigma_deg = Vec3::Zero();  // their sample standard deviation (NaN when kept < 2)
};

struct DerivedNoise {
  // Orientation: mean and sample standard deviation (n - 1) of the ZYX angles
  // of R_err = inv(R_noisy) * R_target over all kept samples; translation: the
  // measured values of RobotPoseNoise::Study() (the derivation is for the
  // orientation only).
  RobotPoseNoise model;
  int kept = 0;
  int drawn = 0;
  std::vector<DerivedConfig> configs;
  std::string error;  // "" on success; else why nothing was derived
};

// For each target and each of its IK configurations, draws
// samples_per_config joint-noise vectors (each joint independently
// Normal(joint_mean_deg, joint_sigma_deg), from NoiseRng(seed, target,
// config)), runs the forward kinematics, keeps the samples inside the window
// and pools their orientation errors.
DerivedNoise DeriveRobotPoseNoise(const DeriveNoiseOptions& options = DeriveNoiseOptions());

}  // namespace rwhe
