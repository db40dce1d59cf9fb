#include "rwhe/noise.h"

#include <cmath>
#include <sstream>

namespace rwhe {
namespace {

uint64_t SplitMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace

NoiseRng::NoiseRng(uint64_t a, uint64_t b, uint64_t c)
    : engine_(SplitMix64(SplitMix64(SplitMix64(a) ^ b) ^ c)) {}

double NoiseRng::Uniform() {
  // 53 random bits, shifted off 0.
  return (static_cast<double>(engine_() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

double NoiseRng::Normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double r = std::sqrt(-2.0 * std::log(Uniform()));
  const double phi = 2.0 * kPi * Uniform();
  spare_ = r * std::sin(phi);
  has_spare_ = true;
  return r * std::cos(phi);
}

RobotPoseNoise RobotPoseNoise::Study() {
  RobotPoseNoise n;
  n.rot_mean_deg = Vec3(0.0032, -0.0002, 0.0002);
  n.rot_sigma_deg = Vec3(0.0177, 0.0161, 0.0110);
  n.trans_mean_m = Vec3(0.00006, -0.00005, -0.00004);
  n.trans_sigma_m = Vec3(0.00022, 0.00018, 0.00017);
  return n;
}

bool RobotPoseNoise::IsZero() const {
  return rot_mean_deg.isZero(0) && rot_sigma_deg.isZero(0) && trans_mean_m.isZero(0) &&
         trans_sigma_m.isZero(0);
}

std::string RobotPoseNoise::Check() const {
  if (!rot_mean_deg.allFinite() || !rot_sigma_deg.allFinite() || !trans_mean_m.allFinite() ||
      !trans_sigma_m.allFinite()) {
    return "robot pose noise has a NaN or infinite number";
  }
  if ((rot_sigma_deg.array() < 0).any() || (trans_sigma_m.array() < 0).any()) {
    return "robot pose noise has a negative sigma";
  }
  return "";
}

Rigid RobotPoseNoise::Draw(NoiseRng* rng) const {
  Vec3 ypr, t;
  for (int k = 0; k < 3; ++k) ypr[k] = Rad(rng->Normal(rot_mean_deg[k], rot_sigma_deg[k]));
  for (int k = 0; k < 3; ++k) t[k] = rng->Normal(trans_mean_m[k], trans_sigma_m[k]);
  return MakeRigid(RotationFromYawPitchRoll(ypr), t);
}

Vec2 PixelNoise::Draw(NoiseRng* rng) const {
  const double u = rng->Normal(), v = rng->Normal();
  return Vec2(sigma_px * u, sigma_px * v);
}

}  // namespace rwhe
