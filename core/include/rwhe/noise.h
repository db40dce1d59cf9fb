// The study's noise models (Ali et al. 2019, section 3.3): robot pose
// noise, a rigid transform N drawn per view and applied as N * base_from_tool_i,
// and zero-mean Gaussian noise on undistorted corner pixels. Draws come from
// NoiseRng, which is seeded by a tuple of integers (a study's seed, level and
// trial) so that every trial's noise is fixed by its place in the sweep alone.
//
//   rwhe::NoiseRng rng(seed, level, trial);
//   const rwhe::RobotPoseNoise model = rwhe::RobotPoseNoise::Study();
//   rwhe::Rigid noisy = model.Draw(&rng) * base_from_tool;
//   rwhe::Vec2 pixel = clean + rwhe::PixelNoise{0.5}.Draw(&rng);
#pragma once

#include <cstdint>
#include <random>
#include <string>

#include "rwhe/rigid.h"

namespace rwhe {

// Deterministic Gaussian deviates: std::mt19937_64 seeded by a splitmix64 hash
// of (a, b, c), normals by Box-Muller (not a library distribution), so a seed
// gives the same numbers with any standard library.
class NoiseRng {
 public:
  explicit NoiseRng(uint64_t a, uint64_t b = 0, uint64_t c = 0);
  double Uniform();  // (0, 1)
  double Normal();   // mean 0, sigma 1
  double Normal(double mean, double sigma) { return mean + sigma * Normal(); }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// Robot pose noise: per axis mean and sigma of the ZYX angles (degrees) and of
// the translation (metres) of N. Applied as N * base_from_tool_i (a rotation
// about the base origin), a fresh draw per view.
struct RobotPoseNoise {
  Vec3 rot_mean_deg = Vec3::Zero();  // yaw, pitch, roll
  Vec3 rot_sigma_deg = Vec3::Zero();
  Vec3 trans_mean_m = Vec3::Zero();  // x, y, z
  Vec3 trans_sigma_m = Vec3::Zero();

  // The published model of the study (noise_model.md): orientation derived
  // from the KR5 arm, translation measured on a KR16 by laser tracker.
  static RobotPoseNoise Study();
  bool IsZero() const;
  // "" when every number is finite and every sigma >= 0, else why not.
  std::string Check() const;
  // One draw of N: Rz(yaw) Ry(pitch) Rx(roll) with each angle
  // Normal(mean, sigma), translation Normal(mean, sigma) per axis.
  Rigid Draw(NoiseRng* rng) const;
};

// Zero-mean Gaussian noise, independent per coordinate, on undistorted pixels.
struct PixelNoise {
  double sigma_px = 0.0;
  Vec2 Draw(NoiseRng* rng) const;
};

}  // namespace rwhe
