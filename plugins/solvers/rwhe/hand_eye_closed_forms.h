// rwhe's own AX = XB closed forms on the motion pairs, in Eigen: Tsai-Lenz,
// Park-Martin, Horaud-Dornaika and Daniilidis (the solvers rwhe.tsai,
// rwhe.park, rwhe.horaud, rwhe.daniilidis of hand_eye_closed_forms.cc).
// Declared here so that the tests can call a method with its options, e.g.
// Tsai without the motion-pair filter against OpenCV 4.6's:
//
//   const std::vector<PairMotion> pairs = AllPairMotions(problem);
//   HandEyeResult r;
//   std::string why;
//   TsaiOptions raw;
//   raw.filter_pairs = false;
//   raw.turn_near_180 = false;
//   if (!Tsai(pairs, raw, &r, &why)) ... why says what failed
//
// Each returns false with *why (one line) on data that do not determine X.
#pragma once

#include <string>
#include <vector>

#include "rwhe/problem.h"

namespace rwhe {
namespace hand_eye {

// One motion pair i < j, as cv::calibrateHandEye forms them:
//   A_ij = inv(A_j) A_i (tool_j_from_tool_i), B_ij = B_j inv(B_i) (cam_j_from_cam_i).
struct PairMotion {
  Mat3 r_a;  // rotation of A_ij
  Vec3 t_a;
  Mat3 r_b;  // rotation of B_ij
  Vec3 t_b;
};
// Every pair i < j of the problem's views, in OpenCV's order.
std::vector<PairMotion> AllPairMotions(const Problem& problem);

struct HandEyeResult {
  Rigid tool_from_cam = Rigid::Identity();
  int pairs_used = 0;
  // What the method did beyond its paper's steps (empty: nothing), e.g.
  // "113 of 435 motion pairs left out (rotation under 17.3 or over 116.4 deg)".
  std::string note;
};

struct TsaiOptions {
  // OpenCV 4.10's filter (PR 24897): keep the pairs whose tool and camera
  // rotations both have 2 sin(angle / 2) in [0.3, 1.7], i.e. turn between
  // 17.3 and 116.4 degrees. Small motions carry little rotation and much
  // noise; past 120 degrees the sign of a quaternion's vector part becomes
  // a matter of the conversion's branch.
  bool filter_pairs = true;
  // Tsai's unknown is tan(angle / 2) * axis of X's rotation: singular at
  // 180 degrees and an amplifier of noise near it. When a first, sign-free
  // estimate turns more than 90 degrees, Tsai is solved for X' = X * C with
  // the camera frame turned by C = R_estimate^T (X' ~ I), and C is undone.
  bool turn_near_180 = true;
};

bool Tsai(const std::vector<PairMotion>& pairs, const TsaiOptions& options, HandEyeResult* result,
          std::string* why);
bool Park(const std::vector<PairMotion>& pairs, HandEyeResult* result, std::string* why);
bool Horaud(const std::vector<PairMotion>& pairs, HandEyeResult* result, std::string* why);
bool Daniilidis(const std::vector<PairMotion>& pairs, HandEyeResult* result, std::string* why);

}  // namespace hand_eye
}  // namespace rwhe
