// ViSP 3.5's virtual-visual-servoing (VVS) cost of vpHandEyeCalibration,
// in Eigen (our own code, written from the method as ViSP documents and
// implements it), for visp.handeye's held-out folds: a few Gauss-Newton
// steps on that cost from ViSP's full estimate land where ViSP's own
// calibrate of the fold's views lands, at a small fraction of its time and
// without ViSP's stdout lock.
//
// The cost, over every pair of views i < j (ViSP's frames: A = base_from_tool
// = rMe, B = cam_from_target = cMo, X = tool_from_cam = eMc):
//   E = inv(A_j) A_i (ejMei), C = B_j inv(B_i) (cjMci), and the 6 residuals
//   rotation     R_X u(C) - u(E)                 (u: the theta-u vector)
//   translation  (R_E - I) t_X - R_X t_C + t_E
// minimised over X perturbed on the right, X Exp(v), v = (v_t, omega) with
// Exp ViSP's vpExponentialMap::direct (the SE(3) exponential). Its Jacobian
// (exact for this parameterisation):
//   rotation     [0, -R_X [u(C)]x]
//   translation  [(R_E - I) R_X, R_X [t_C]x]
// ViSP's calibrationVVS steps v = -0.9 L^+ e (gain 0.9) until the RMS of v
// is below 1e-7, at most 30 steps, and fails when L's pseudo-inverse has
// rank below 6 (singular values under 1e-6 of the largest).
#pragma once

#include <vector>

#include "rwhe/problem.h"

namespace rwhe {
namespace visp_vvs {

// One pair i < j of views, as the cost uses it.
struct MotionPair {
  Mat3 e_rotation;  // R_E
  Vec3 e_translation;
  Vec3 e_theta_u;  // u(E)
  Vec3 c_translation;
  Vec3 c_theta_u;  // u(C)
};

// Every pair i < j of the problem's views, in ViSP's order.
std::vector<MotionPair> MotionPairs(const Problem& problem);

// Half the sum of the squared residuals at `tool_from_cam`.
double Cost(const std::vector<MotionPair>& pairs, const Rigid& tool_from_cam);

struct StepsResult {
  Rigid tool_from_cam = Rigid::Identity();
  int steps = 0;                // steps taken
  bool converged = false;       // the last step's RMS fell below the tolerance
  bool rank_deficient = false;  // L of rank below 6: no step (ViSP fails there)
  double initial_cost = 0.0, final_cost = 0.0;
};

// Steps v = -gain L^+ e from `start`, at most `max_steps` of them, until the
// RMS of v is below `tolerance` (ViSP's rule). gain 1 is Gauss-Newton;
// ViSP's calibrationVVS is gain 0.9, 30 steps, tolerance 1e-7.
StepsResult Steps(const std::vector<MotionPair>& pairs, const Rigid& start, double gain,
                  int max_steps, double tolerance = 1e-7);

// The SE(3) exponential of v = (translation, rotation) as ViSP's
// vpExponentialMap::direct(v) (delta_t 1).
Rigid Exp(const Vec6& v);

}  // namespace visp_vvs
}  // namespace rwhe
