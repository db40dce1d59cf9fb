// The iterative methods of the study (../shared/reference/methods.md) on
// Ceres 2.1: Levenberg-Marquardt over unit quaternions (EigenQuaternionManifold)
// and translations, costs in ceres_costs.h (automatic differentiation, but
// the reprojection costs' Jacobians written out: CornerReprojectionCost).
//
//   name                 form  unknowns  residual                          default start
//   ceres.xc1            AXXB  X         n(A_ij X - X B_ij)                opencv.li
//   ceres.xc2            AXXB  X         n(A_ij - X B_ij inv(X))           opencv.li
//   ceres.zc1            AXXB  X (Z)     n(inv(A_i) Z - X B_i)             opencv.li
//   ceres.zc2            AXZB  X (Z)     n(inv(A_i) - X B_i inv(Z))        opencv.li
//   ceres.rx             AXXB  X         p_j - proj(inv(X) A_ij X B_i W)   ceres.zc2
//   ceres.rp1            AXZB  X, Z      p_i - proj(inv(X) inv(A_i) Z W)   ceres.zc2
//   ceres.rz             AXZB  X, Z      log(cosh(.)) of rp1's residual    ceres.zc2
//   ceres.rp1k           AXZB  X, Z, K   rp1 on raw pixels, refining K     ceres.zc2
//                                        (and the distortion when asked)
//   ceres.rp1_ml         AXZB  X, Z, N_i rp1 / sigma_px through the robot   ceres.rp1
//                                        poses corrected by N_i, plus the
//                                        robot noise model's prior on N_i
//   ceres.{xc1,xc2,zc1,zc2}_block        the 12 entries of the 3x4 error
//                                        block instead of n(E)             as their twins
// (core replaces the closed-form root of the chain with RunOptions::init.)
//
// rz is not handed to Ceres' minimiser (RunRzNewton). Its cost, the
// paper's, is 1/2 sum over corner coordinates of (log cosh e)^2, e rp1's
// pixel residual (methods.md: the least-squares solver squares log cosh
// again). Given to LM as the residual log cosh(e), Gauss-Newton's J^T J
// weighs each row by tanh^2(e), where the cost's second derivative in e is
// tanh^2(e) + log cosh(e) sech^2(e): about half of it at the study's
// sub-pixel residuals, and LM converged linearly at a rate near 1/2 (kuka_1:
// 11 iterations, CS_synthetic_3's noisy trials 12.7 on average). Ceres can
// see that curvature only through a loss on one-dimensional residual blocks
// (the element-wise estimator; a loss on a view's block would take the
// norm), two blocks per corner: measured on kuka_1, 5 iterations but 130 ms
// against 68 ms, the blocks' overhead. So rz runs Levenberg-Marquardt on the
// exact Newton matrix in e itself, from Ceres' per-view rp1 costs (their
// residuals and analytic Jacobians) and the quaternions' Ceres manifold:
// the same minimum (costs within the 1e-12 tolerance) in 5-6 iterations,
// kuka_1 28 ms, a study trial 3.6 ms (was 9.5).
//
// n(E), as the study released it (ProposedAXXB.m, AXZB.m; methods.md), is
// 1 + |e| for E = [D e; 0 0]: its quaternion term is the constant 1, so
// only the translation column e of each difference counts, one residual per
// motion or view, Ceres' cost 1/2 sum n(E)^2. What that implies:
//  - The rotations are fitted only through the translations they multiply.
//    xc1: e = R_Aij t_X + t_Aij - R_X t_Bij - t_X; xc2: e = t_Aij - R_X t_Bij
//    - (I - R_X R_Bij R_X^T) t_X; both fix X.
//  - zc1: inv(A_i) Z has the translation R_Ai^T (t_Z - t_Ai), so Z's rotation
//    does not enter at all (held at its start here); t_Z does, and is a
//    robust mean of the translations of A_i X B_i. zc2: the translation of
//    X B_i inv(Z) is R_X (t_Bi - R_Bi R_Z^T t_Z) + t_X, so Z enters only
//    through the 3-vector R_Z^T t_Z (minus the base origin in the target
//    frame): 3 of its 6 degrees of freedom are unobservable, and LM's end
//    along them depends on the path (kuka_1: the AXZB rrmse of LM's own Z
//    was 4.88 px from one start and 6.67 px from another, at costs 4e-9
//    apart, X 0.002 mm apart). So zc1 and zc2 report X only
//    (Traits().estimates_base_from_target false) and core gives them the
//    chordal average of A_i X B_i, as for every AX=XB method; that is how
//    the paper can score Zc1 in the AXXB form, and Zc2's AXZB figures rest
//    on a Z the cost does not determine. zc2 is solved on that 3-vector
//    itself (ceres_costs::Zc2OriginCost: X and p = -R_Z^T t_Z, 9 free
//    parameters, a full-rank Jacobian): the same cost, at a third of the
//    time of the 12 with 3 null directions (the four shared datasets' X
//    within 6e-10 m of the earlier end). The n(E) residuals compute the
//    translation column only (ceres_costs::Rotate), which is all they read.
//  - n is 1 at the truth, not 0, and kinked there: 1 + |e| is not
//    differentiable at e = 0, the minimum on exact data. Handed to LM as that
//    one residual, Gauss-Newton's model J^T J misses |e|'s curvature
//    (I - u u^T) / |e|, steps overshoot, LM shrinks its region and crawls:
//    measured from 10 deg / 50 mm starts on 20 exact scenes, zc1 and zc2 ran
//    out of 1000 iterations in 19 and 20 of them, and on kuka_1 zc1 did too.
//    So each n(E) is handed to Ceres as the residual e with the loss
//    rho(s) = (1 + sqrt(s))^2 (ceres_costs::ReleasedNormLoss): the same
//    cost, 1/2 rho(|e|^2) = 1/2 n(E)^2, which LM now minimises by
//    reweighted least squares (J^T J times rho' = 1 + 1 / |e|). One run from
//    the start then reaches exact data's truth to 1e-11 rad in 4-5
//    iterations, and on kuka_1 the ends from the initial guess and from the
//    _block twin's optimum agree to 1e-9 in cost and 3e-4 mm in X: the
//    earlier two-starts remedy (for the trace-based quaternion variant of n,
//    which neither the paper's text nor its code has, now retired) is not
//    needed.
// The ends still sit at kinks where some e vanishes, so the success message
// gives the final |gradient|, which does not vanish there.
//
// The _block variants are smooth and vanish at the truth: the 12 entries of
// [D e / L], L the RMS camera-to-board distance |t(B_i)| over the views
// (kuka_1: 1.40 m). The least certain measurement is the board pose from PnP,
// whose position error is about its angular error times that distance, so
// e / L and D are errors of the same size (radians) when the data are noisy,
// and the cost does not depend on the unit of length. (Measured on kuka_1:
// the motion-translation RMS, 0.40 m, as L gives xc1_block 2.87 px against
// 2.56 px with this L; 1 m gives 2.60 px.)
//
// Uncertainty (Estimate::uncertainty, problem.h's convention: R = R_est
// Exp(dtheta) about the estimate's own axes, t = t_est + dt) from the
// Jacobian at the optimum, sigma^2 (J^T J)^-1 (JacobianUncertainty; left
// empty when J is rank-deficient or the computation fails; the solve
// stands), for the methods with a zero-mean least-squares residual:
//  - the _block variants, rx (X only for xc*_block and rx), rp1 and rp1k
//    (X's and Z's blocks of the joint covariance with the camera), with
//    sigma^2 = 2 cost / (residuals - free parameters): the residuals are
//    unweighted, their variance is estimated from the fit;
//  - rz: its log(cosh(e)) residuals are not Gaussian and their Gauss-Newton
//    matrix is not an inverse covariance; the covariance is rp1's (plain
//    pixel residuals, scaled as above) at RZ's optimum;
//  - rp1_ml: unscaled, its residuals being whitened already (the pixels by
//    the sigma_px re-estimated from them, the N_i by the prior's given
//    sigmas, which a common scale would wrongly stretch).
// n(E) methods get none: 1 + |e| is not a zero-mean residual (core
// jackknifes them). Measured on 12 generated views with 0.5 px noise (80
// trials): rp1's predicted sigma of the 6 components of X within 0.97-1.14
// of the Monte-Carlo spread (Z 0.88-1.18), 95% intervals covering 96% (Z 95%).
//
// rp1_ml (not in the study) is the maximum-likelihood form of rp1 under the
// study's robot pose noise (../shared/reference/noise_model.md): each
// measured A_i is N_i A_true_i, N_i a small rigid transform with Gaussian ZYX
// angles and translation. rp1 takes A_i as exact, so a rotation error of
// ~0.016 deg about the base origin, with the tool metres away, lands in the
// fit as a mm-scale error weighted like a pixel. rp1_ml adds per view the six
// parameters of N_i (yaw, pitch, roll in radians, x, y, z in metres; the
// model's own parameters, so the prior is exactly Gaussian in them) and
// minimises
//   sum_i sum_k |p_ik - project(K, inv(X) inv(A_i) N_i Z W_k)|^2 / sigma_px^2
//     + sum_i sum_axes ((n_i - mean) / sigma)^2
// (with SolverOptions::robot_noise_inverse, eye-to-hand data whose A_i is
// A_true_i inv(N_i): inv(X) inv(N_i) inv(A_i) Z). The model is
// SolverOptions::robot_noise; absent, the study's sigmas with zero means. An
// axis of sigma 0 is held at its mean. The pixel sigma is unknown: the first
// round uses the residual rms at the initial guess (rp1's optimum by default,
// which overestimates it, since the robot noise is in it too); after every
// round sigma_px is re-estimated as the rms of the joint solution's pixel
// residuals over 2 * corners - (12 + 6 * views) degrees of freedom (floor
// 1e-3 px, so that exact data work), until it changes by under 1% (at most
// 4 rounds). X and Z are global and each N_i touches one view, so LM solves
// with DENSE_SCHUR, the N_i eliminated first. On exact data with a zero-mean
// prior, N_i = I and the truth give zero cost: the contract holds.
//
// The board scale (SolverOptions::fit_board_scale, issue 22): a board
// printed at another scale, or a square size measured wrongly, makes every
// PnP translation t(B_i) the true one divided by s (true size = s x the
// manifest's): a camera at (R, t) sees R (s W) + t = s (R W + t / s), so PnP
// on the nominal W gives (R, t / s). Every method then takes s as one more
// parameter (a block of size 1, started at initial->board_scale, else 1):
// the pose costs use s t(B_i) (and s t(B_ij), the translation of a relative
// motion scaling with its views'), the reprojection costs the points s W
// (RX: s B_i W). Robot translations fix the metric, so s is observable from
// any two motions with distinct rotation axes; its variance is the last
// column of the Jacobian covariance (Uncertainty::board_scale_variance).
//
// Every method needs SolverOptions::initial (core runs Traits().default_init
// first). Summaries start as failure; a solve that does not converge, or
// converges to a non-finite or non-rigid result, fails with the reason.
#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "ceres_costs.h"
#include "rwhe/cancel.h"
#include "rwhe/solver.h"

namespace rwhe {
namespace {

using ceres_costs::Aggregation;
using ceres_costs::CameraModel;
using ceres_costs::Corners;
using ceres_costs::Residual;

// Ends a solve (USER_FAILURE) once the caller cancels (rwhe/cancel.h): a
// rp1_ml solve takes about a second, longer than Ctrl-C may wait. Runs on
// the thread calling ceres::Solve (num_threads 1), inside the caller's scope.
class CancelCallback : public ceres::IterationCallback {
 public:
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return CancelRequested() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }
};

enum class Method {
  kXc1,
  kXc2,
  kZc1,
  kZc2,
  kXc1Block,
  kXc2Block,
  kZc1Block,
  kZc2Block,
  kRX,
  kRP1,
  kRZ,
  kRP1K,
  kRP1ML,
};

struct MethodInfo {
  const char* name;
  Formulation form;
  bool needs_pixels;
  bool z_in_cost;    // Z = base_from_target is a parameter of the cost
  bool estimates_z;  // ... and the method reports it (zc1: not, see the top)
  bool nE;           // the released n(E) = 1 + |e| (xc1, xc2, zc1, zc2)
  bool jacobian;     // fills Estimate::uncertainty from its Jacobian
  const char* default_init;
};

MethodInfo Info(Method method) {
  constexpr Formulation kAXXB = Formulation::kAXXB;
  constexpr Formulation kAXZB = Formulation::kAXZB;
  // clang-format off
  //                                                  pixels Z cost Z out n(E)  Jacobian
  switch (method) {
    case Method::kXc1: return {"ceres.xc1", kAXXB, false, false, false, true, false, "opencv.li"};
    case Method::kXc2: return {"ceres.xc2", kAXXB, false, false, false, true, false, "opencv.li"};
    case Method::kZc1: return {"ceres.zc1", kAXXB, false, true, false, true, false, "opencv.li"};
    case Method::kZc2: return {"ceres.zc2", kAXZB, false, true, false, true, false, "opencv.li"};
    case Method::kXc1Block: return {"ceres.xc1_block", kAXXB, false, false, false, false, true, "opencv.li"};
    case Method::kXc2Block: return {"ceres.xc2_block", kAXXB, false, false, false, false, true, "opencv.li"};
    case Method::kZc1Block: return {"ceres.zc1_block", kAXXB, false, true, true, false, true, "opencv.li"};
    case Method::kZc2Block: return {"ceres.zc2_block", kAXZB, false, true, true, false, true, "opencv.li"};
    case Method::kRX: return {"ceres.rx", kAXXB, true, false, false, false, true, "ceres.zc2"};
    case Method::kRP1: return {"ceres.rp1", kAXZB, true, true, true, false, true, "ceres.zc2"};
    case Method::kRZ: return {"ceres.rz", kAXZB, true, true, true, false, true, "ceres.zc2"};
    case Method::kRP1K: return {"ceres.rp1k", kAXZB, true, true, true, false, true, "ceres.zc2"};
    case Method::kRP1ML: return {"ceres.rp1_ml", kAXZB, true, true, true, false, true, "ceres.rp1"};
  }
  // clang-format on
  throw std::logic_error("unknown ceres Method");  // programmer error
}

// ---------------------------------------------------------------------------
// The unknowns as Ceres parameter blocks.

struct Unknowns {
  double q_x[4], t_x[3];  // X = tool_from_cam: Eigen quaternion (x, y, z, w), metres
  double q_z[4], t_z[3];  // Z = base_from_target
  double intrinsics[4];   // rp1k: fx, fy, cx, cy divided by CameraModel::f0
  double dist[5];         // rp1k: k1 k2 p1 p2 k3
  // SolverOptions::fit_board_scale: the board scale s is a parameter block
  // of every residual (see the top of this file).
  bool fit_board_scale = false;
  double board_scale[1] = {1.0};
  // zc2: the base origin in the target frame, -R_Z^T t_Z, its only unknown
  // of Z (ceres_costs::Zc2OriginCost).
  double target_origin[3];

  static void Write(const Rigid& a_from_b, double* q, double* t) {
    const Eigen::Quaterniond quaternion = CanonicalQuaternion(a_from_b.linear());
    Eigen::Map<Eigen::Quaterniond> q_map(q);
    Eigen::Map<Vec3> t_map(t);
    q_map = quaternion;
    t_map = a_from_b.translation();
  }
  static Rigid Read(const double* q, const double* t) {
    return MakeRigid(Eigen::Quaterniond(Eigen::Map<const Eigen::Quaterniond>(q)),
                     Vec3(Eigen::Map<const Vec3>(t)));
  }
  static bool Finite(const double* v, int n) {
    return std::all_of(v, v + n, [](double x) { return std::isfinite(x); });
  }
};

void AddRigidBlock(double* q, double* t, ceres::Problem* problem) {
  problem->AddParameterBlock(q, 4, new ceres::EigenQuaternionManifold);
  problem->AddParameterBlock(t, 3);
}

// ---------------------------------------------------------------------------
// Shared checks and reporting.

void Fail(const MethodInfo& info, const std::string& why, SolverSummary* summary) {
  summary->success = false;
  summary->message = std::string(info.name) + ": " + why;
}

// Finite, orthonormal to 1e-6 (core's tolerance for results), det +1.
bool IsRigid(const Rigid& t) { return IsRigidMatrix(t.matrix(), 1e-6, nullptr); }

// Checks the inputs every method needs; on failure fills the summary.
bool CheckInputs(const MethodInfo& info, const SolverOptions& options, const Problem& problem,
                 SolverSummary* summary) {
  if (options.max_iterations < 1) {
    Fail(info, "max_iterations must be at least 1, got " + std::to_string(options.max_iterations),
         summary);
    return false;
  }
  if (problem.views.size() < 3) {
    Fail(info, "needs at least 3 views, got " + std::to_string(problem.views.size()), summary);
    return false;
  }
  if (!options.initial) {
    Fail(info,
         std::string("needs an initial guess (SolverOptions::initial; the study's chain "
                     "starts it from ") +
             info.default_init + ")",
         summary);
    return false;
  }
  if (!IsRigid(options.initial->tool_from_cam) ||
      (options.initial->base_from_target && !IsRigid(*options.initial->base_from_target))) {
    Fail(info, "the initial guess is not a finite rigid transform", summary);
    return false;
  }
  if (info.needs_pixels && !problem.HasPixels()) {
    Fail(info, "needs board corners and intrinsics; this problem has camera poses only", summary);
    return false;
  }
  for (size_t i = 0; i < problem.views.size(); ++i) {
    const View& v = problem.views[i];
    if (!IsRigid(v.base_from_tool) || !IsRigid(v.cam_from_target)) {
      Fail(info, "view " + std::to_string(i + 1) + " has a non-rigid or non-finite pose", summary);
      return false;
    }
    if (v.target_points.size() != v.corner_ids.size() || v.pixels.size() != v.corner_ids.size()) {
      Fail(info, "view " + std::to_string(i + 1) + " has corner lists of different lengths",
           summary);
      return false;
    }
  }
  return true;
}

// The block variants' length scale: the RMS camera-to-board distance; 1 m
// when it vanishes (no board in front of any camera: not a real problem).
double ViewingDistance(const Problem& problem) {
  double sum = 0;
  for (const View& v : problem.views) sum += v.cam_from_target.translation().squaredNorm();
  const double rms = problem.views.empty() ? 0.0 : std::sqrt(sum / problem.views.size());
  return rms > 1e-9 ? rms : 1.0;
}

// "Function tolerance reached. |cost_change|/cost: ..." -> "function tolerance reached".
std::string Reason(const std::string& ceres_message) {
  std::string reason = ceres_message.substr(0, ceres_message.find(". "));
  if (!reason.empty() && reason.back() == '.') reason.pop_back();
  if (!reason.empty()) reason[0] = static_cast<char>(std::tolower(reason[0]));
  for (char& c : reason)
    if (c == '\n') c = ' ';
  return reason;
}

std::string Sci(double v, int digits = 3) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.*g", digits, v);
  return buffer;
}

// Runs Levenberg-Marquardt; fills the summary (success only on convergence
// to a finite cost). Costs are Ceres' 1/2 sum of squared residuals. With a
// Schur ordering (group 0 eliminated first), DENSE_SCHUR. Else the smooth
// costs take DENSE_NORMAL_CHOLESKY (12 to 21 free parameters over up to
// ~30000 residuals: J^T J is cheaper to form and factor than J's QR) and
// the n(E) costs DENSE_QR: their loss weights a block by 1 + 1 / |e|,
// without bound near the kinks where they end, and J^T J then fails to
// factor (seen thousands of times in CS_synthetic_3's noisy trials).
bool RunLevenbergMarquardt(
    const MethodInfo& info, const SolverOptions& options, ceres::Problem* problem,
    SolverSummary* summary,
    std::shared_ptr<ceres::ParameterBlockOrdering> schur_ordering = nullptr,
    bool from_optimum = false) {
  double initial_cost = 0;
  if (!problem->Evaluate(ceres::Problem::EvaluateOptions(), &initial_cost, nullptr, nullptr,
                         nullptr) ||
      !std::isfinite(initial_cost)) {
    Fail(info,
         "the cost cannot be evaluated at the initial guess (board corners behind the "
         "camera, or non-finite data)",
         summary);
    return false;
  }
  ceres::Solver::Options o;
  o.minimizer_type = ceres::TRUST_REGION;
  o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  o.linear_solver_type = schur_ordering ? ceres::DENSE_SCHUR
                         : info.nE      ? ceres::DENSE_QR
                                        : ceres::DENSE_NORMAL_CHOLESKY;
  o.linear_solver_ordering = std::move(schur_ordering);
  o.max_num_iterations = options.max_iterations;
  // Tight: the registry contract asks for 1e-9 on exact data. The gradient
  // test is all but off: with log cosh (RZ) the cost is quartic at a zero
  // residual, its gradient vanishes long before the parameters settle, and
  // LM converges only linearly there; the parameter test ends it instead.
  o.function_tolerance = 1e-12;
  o.gradient_tolerance = 1e-20;
  o.parameter_tolerance = 1e-12;
  // A few steps from (next to) the optimum, the held-out folds and rp1_ml's
  // later rounds (from_optimum): LM starts as Gauss-Newton. Ceres' default
  // radius (1e4) damps each direction by 1e-4 of its diagonal, which holds
  // back the weakly determined ones (rp1_ml's common robot pose correction,
  // rp1k's camera) for many steps.
  if (options.accept_iteration_limit || from_optimum) o.initial_trust_region_radius = 1e12;
  o.num_threads = 1;
  o.logging_type = options.verbose ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  o.minimizer_progress_to_stdout = options.verbose;
  std::string error;
  if (!o.IsValid(&error)) {
    Fail(info, "invalid Ceres options: " + error, summary);
    return false;
  }
  CancelCallback cancel;
  if (CancelFlag() != nullptr) o.callbacks.push_back(&cancel);
  ceres::Solver::Summary s;
  ThrowIfCancelled();
  ceres::Solve(o, problem, &s);
  ThrowIfCancelled();  // the result of an aborted solve is not one
  // s.iterations holds iteration 0 (the initial evaluation) and every step.
  summary->iterations = s.iterations.empty() ? 0 : static_cast<int>(s.iterations.size()) - 1;
  summary->initial_cost = s.initial_cost;
  summary->final_cost = s.final_cost;
  summary->termination = s.termination_type == ceres::CONVERGENCE      ? Termination::kConvergence
                         : s.termination_type == ceres::NO_CONVERGENCE ? Termination::kNoConvergence
                                                                       : Termination::kFailure;
  summary->reason = Reason(s.message);
  const std::string costs = ", cost " + Sci(s.initial_cost) + " -> " + Sci(s.final_cost);
  const std::string steps = std::to_string(summary->iterations) + " iterations";
  // n(E) is not differentiable where an e vanishes, where its minima sit:
  // LM ends with a gradient that does not vanish. Said, so that nobody
  // mistakes the end for a smooth stationary point.
  const std::string fold =
      info.nE && !s.iterations.empty()
          ? "; n(E) is non-smooth, final |gradient| " + Sci(s.iterations.back().gradient_max_norm)
          : "";
  if (s.termination_type == ceres::NO_CONVERGENCE && options.accept_iteration_limit &&
      s.IsSolutionUsable() && std::isfinite(s.final_cost)) {
    summary->success = true;  // asked for: a few steps from a good start (held-out folds)
    summary->message = std::string(info.name) + ": LM stopped at the iteration limit, as asked, " +
                       "after " + steps + costs;
    return true;
  }
  if (s.termination_type == ceres::NO_CONVERGENCE) {
    Fail(info, "LM did not converge in " + steps + costs + " (" + summary->reason + fold + ")",
         summary);
    return false;
  }
  if (s.termination_type != ceres::CONVERGENCE || !s.IsSolutionUsable()) {
    Fail(info, "LM failed after " + steps + " (" + summary->reason + ")", summary);
    return false;
  }
  if (!std::isfinite(s.final_cost)) {
    Fail(info, "LM ended at a non-finite cost after " + steps, summary);
    return false;
  }
  summary->success = true;
  summary->reason += fold;
  summary->message =
      std::string(info.name) + ": LM converged in " + steps + costs + " (" + summary->reason + ")";
  return true;
}

// Copies the solved unknowns into the estimate after checking them.
bool WriteEstimate(const MethodInfo& info, const Unknowns& u, Estimate* estimate,
                   SolverSummary* summary) {
  if (!Unknowns::Finite(u.q_x, 4) || !Unknowns::Finite(u.t_x, 3) ||
      (info.estimates_z && (!Unknowns::Finite(u.q_z, 4) || !Unknowns::Finite(u.t_z, 3)))) {
    Fail(info, "LM returned non-finite parameters", summary);
    return false;
  }
  const Rigid x = Unknowns::Read(u.q_x, u.t_x);
  if (!IsRigid(x)) {
    Fail(info, "LM returned a non-rigid tool_from_cam", summary);
    return false;
  }
  estimate->tool_from_cam = x;
  estimate->base_from_target.reset();
  estimate->refined_camera.reset();
  estimate->uncertainty.reset();
  if (info.estimates_z) {
    const Rigid z = Unknowns::Read(u.q_z, u.t_z);
    if (!IsRigid(z)) {
      Fail(info, "LM returned a non-rigid base_from_target", summary);
      return false;
    }
    estimate->base_from_target = z;
  }
  return true;
}

// ---------------------------------------------------------------------------
// Uncertainty from the Jacobian at the optimum (problem.h's Uncertainty).

// A (q, t) block pair's tangent covariance in problem.h's convention. Ceres
// 2.1's EigenQuaternionManifold::Plus(q, d) is [cos|d|, sin|d| d / |d|] * q
// (manifold.h; a left product): R(q + d) = Exp(2 d) R(q), a rotation of
// angle 2 |d| about d in the parent frame. problem.h perturbs R on the
// right, about its own axes: Exp(2 d) R = R Exp(2 R^T d), so dtheta = 2 R^T d
// (the translation's tangent is dt itself).
Mat6 ToOwnAxes(const Mat3& rotation, const Mat6& tangent) {
  Mat6 map = Mat6::Identity();
  map.topLeftCorner<3, 3>() = 2.0 * rotation.transpose();
  return map * tangent * map.transpose();
}

// sigma^2 (J^T J)^-1 of X (and of Z with with_z) at the problem's current
// point, u's arrays being its parameter blocks. With residual_variance,
// sigma^2 = 2 cost / (residuals - free parameters); otherwise 1 (whitened
// residuals). Empty when J is rank-deficient (the smallest eigenvalue of
// J^T J, scaled to a unit diagonal, under 1e-14 of the largest: Ceres'
// DENSE_SVD test) or not finite: the solve itself stands.
//
// J^T J is formed densely from the Jacobian in the tangent spaces and
// Cholesky-solved for the columns of X and Z: these problems have 12 to
// ~200 free parameters (rp1_ml: 12 + 6 per view), and ceres::Covariance's
// sparse QR of the 28560-row J of kuka_1 cost more than rp1's whole solve.
std::optional<Uncertainty> JacobianUncertainty(ceres::Problem* problem, const Unknowns& u,
                                               bool with_z, bool residual_variance) {
  // Ceres names blocks by mutable pointers; Evaluate does not write them.
  std::vector<double*> wanted = {const_cast<double*>(u.q_x), const_cast<double*>(u.t_x)};
  if (with_z) {
    wanted.insert(wanted.end(), {const_cast<double*>(u.q_z), const_cast<double*>(u.t_z)});
  }
  // The board scale's column (a tangent of 1) after X's and Z's (3 each).
  const int rigid_columns = 3 * static_cast<int>(wanted.size());
  if (u.fit_board_scale) wanted.push_back(const_cast<double*>(u.board_scale));
  for (const double* b : wanted) {
    if (problem->IsParameterBlockConstant(b)) return std::nullopt;
  }
  // The free blocks, X's and Z's first, and their columns.
  ceres::Problem::EvaluateOptions evaluate;
  evaluate.parameter_blocks = wanted;
  std::vector<double*> all;
  problem->GetParameterBlocks(&all);
  for (double* b : all) {
    if (std::find(wanted.begin(), wanted.end(), b) == wanted.end() &&
        !problem->IsParameterBlockConstant(b)) {
      evaluate.parameter_blocks.push_back(b);
    }
  }
  double cost = 0;
  ceres::CRSMatrix jacobian;
  if (!problem->Evaluate(evaluate, &cost, nullptr, nullptr, &jacobian)) return std::nullopt;
  const int n = jacobian.num_cols;
  const int dof = jacobian.num_rows - n;
  if (residual_variance && dof <= 0) return std::nullopt;
  const double variance = residual_variance ? 2.0 * cost / dof : 1.0;

  // Accumulated into the lower triangle, column ca's entries contiguous
  // (Eigen's column-major storage), each entry's products in the same order
  // as before: the same sums, at a fraction of the strided writes' time.
  Eigen::MatrixXd jtj = Eigen::MatrixXd::Zero(n, n);  // lower triangle
  double* const jtj_data = jtj.data();
  for (int r = 0; r < jacobian.num_rows; ++r) {
    const int end = jacobian.rows[r + 1];
    for (int a = jacobian.rows[r]; a < end; ++a) {
      const double va = jacobian.values[a];
      const int ca = jacobian.cols[a];
      for (int b = a; b < end; ++b) {
        const int cb = jacobian.cols[b];
        jtj_data[static_cast<size_t>(std::min(ca, cb)) * n + std::max(ca, cb)] +=
            va * jacobian.values[b];
      }
    }
  }
  jtj.triangularView<Eigen::StrictlyUpper>() = jtj.transpose();
  if (!jtj.allFinite()) return std::nullopt;
  // Scaled to a unit diagonal, so that the rank test does not depend on the
  // units (radians against metres).
  const Eigen::VectorXd diagonal = jtj.diagonal();
  if (!(diagonal.minCoeff() > 0)) return std::nullopt;
  const Eigen::VectorXd scale = diagonal.cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd scaled = scale.asDiagonal() * jtj * scale.asDiagonal();
  const Eigen::VectorXd eigenvalues =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(scaled, Eigen::EigenvaluesOnly).eigenvalues();
  if (!(eigenvalues(0) > 1e-14 * eigenvalues(n - 1))) return std::nullopt;
  // The first m columns of (J^T J)^-1 = s S^-1 s (S the scaled matrix, s
  // the scale), X's and Z's tangents (and the board scale's).
  const int m = rigid_columns + (u.fit_board_scale ? 1 : 0);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, m);
  rhs.topRows(m) = scale.head(m).asDiagonal();
  const Eigen::MatrixXd columns = scale.asDiagonal() * scaled.llt().solve(rhs);
  const Eigen::MatrixXd tangent = variance * columns.topRows(m);
  if (!tangent.allFinite()) return std::nullopt;
  Uncertainty out;
  out.source = UncertaintySource::kJacobian;
  const Rigid x = Unknowns::Read(u.q_x, u.t_x);
  out.tool_from_cam = ToOwnAxes(x.linear(), tangent.topLeftCorner<6, 6>());
  if (with_z) {
    const Rigid z = Unknowns::Read(u.q_z, u.t_z);
    out.base_from_target = ToOwnAxes(z.linear(), tangent.block<6, 6>(6, 6));
  }
  if (u.fit_board_scale) out.board_scale_variance = tangent(rigid_columns, rigid_columns);
  return out;
}

// ---------------------------------------------------------------------------
// Residual blocks of each method.

// The loss of an aggregation: n(E)'s through the translation, none else.
// The problem owns it (one per block: Ceres' default ownership).
template <Aggregation kAggregation>
ceres::LossFunction* NewLoss() {
  if (kAggregation == Aggregation::kTranslation) return new ceres_costs::ReleasedNormLoss;
  return nullptr;
}

template <Residual kResidual, Aggregation kAggregation>
void AddMotionCosts(const Problem& data, Unknowns* u, ceres::Problem* problem) {
  const double length_scale = ViewingDistance(data);
  for (const Motion& m : ConsecutiveMotions(data)) {
    if (u->fit_board_scale) {
      problem->AddResidualBlock(ceres_costs::NewScaledMotionCost<kResidual, kAggregation>(
                                    m.tool_j_from_tool_i, m.cam_j_from_cam_i, length_scale),
                                NewLoss<kAggregation>(), u->board_scale, u->q_x, u->t_x);
      continue;
    }
    problem->AddResidualBlock(ceres_costs::NewMotionCost<kResidual, kAggregation>(
                                  m.tool_j_from_tool_i, m.cam_j_from_cam_i, length_scale),
                              NewLoss<kAggregation>(), u->q_x, u->t_x);
  }
}

template <Residual kResidual, Aggregation kAggregation>
void AddViewCosts(const Problem& data, Unknowns* u, ceres::Problem* problem) {
  const double length_scale = ViewingDistance(data);
  for (const View& v : data.views) {
    if (u->fit_board_scale) {
      problem->AddResidualBlock(ceres_costs::NewScaledViewCost<kResidual, kAggregation>(
                                    v.base_from_tool, v.cam_from_target, length_scale),
                                NewLoss<kAggregation>(), u->board_scale, u->q_x, u->t_x, u->q_z,
                                u->t_z);
      continue;
    }
    problem->AddResidualBlock(ceres_costs::NewViewCost<kResidual, kAggregation>(
                                  v.base_from_tool, v.cam_from_target, length_scale),
                              NewLoss<kAggregation>(), u->q_x, u->t_x, u->q_z, u->t_z);
  }
}

// The parameter blocks of a reprojection cost: `blocks`, then the board
// scale when it is fitted.
std::vector<double*> WithBoardScale(std::vector<double*> blocks, Unknowns* u) {
  if (u->fit_board_scale) blocks.push_back(u->board_scale);
  return blocks;
}

// RX: for each motion i -> j, view i's corners (in cam_i, through B_i) that
// view j also saw, paired by id, with view j's pixels. Returns the count.
size_t AddMotionReprojectionCosts(const Problem& data, Unknowns* u, ceres::Problem* problem) {
  size_t count = 0;
  for (const Motion& m : ConsecutiveMotions(data)) {
    const View& vi = data.views[m.i];
    const View& vj = data.views[m.j];
    std::unordered_map<int, size_t> index_j;
    for (size_t k = 0; k < vj.corner_ids.size(); ++k) index_j[vj.corner_ids[k]] = k;
    Corners corners;
    for (size_t k = 0; k < vi.corner_ids.size(); ++k) {
      const auto it = index_j.find(vi.corner_ids[k]);
      if (it == index_j.end()) continue;
      corners.points.push_back(vi.cam_from_target * vi.target_points[k]);
      corners.pixels.push_back(vj.pixels[it->second]);
    }
    if (corners.points.empty()) continue;
    count += corners.points.size();
    problem->AddResidualBlock(
        ceres_costs::NewMotionReprojectionCost(data.camera->K, m.tool_j_from_tool_i,
                                               std::move(corners), u->fit_board_scale),
        nullptr, WithBoardScale({u->q_x, u->t_x}, u));
  }
  return count;
}

// rp1's per-view costs (log_cosh = false; true gives the residuals log
// cosh(e), RZ's cost as a least-squares problem, which RunRzNewton
// minimises by Newton instead). Returns the number of corners.
size_t AddViewReprojectionCosts(const Problem& data, bool log_cosh, Unknowns* u,
                                ceres::Problem* problem) {
  size_t count = 0;
  for (const View& v : data.views) {
    if (v.corner_ids.empty()) continue;
    Corners corners{v.target_points, v.pixels};
    count += corners.points.size();
    problem->AddResidualBlock(
        ceres_costs::NewViewReprojectionCost(data.camera->K, v.base_from_tool, std::move(corners),
                                             log_cosh, u->fit_board_scale),
        nullptr, WithBoardScale({u->q_x, u->t_x, u->q_z, u->t_z}, u));
  }
  return count;
}

// ---------------------------------------------------------------------------
// RZ by damped Newton in the pixel residuals (see the top of this file).

// RZ's cost, 1/2 sum over the corner coordinates of (log cosh e)^2 with e
// rp1's pixel residual, Ceres' cost of the residuals log cosh(e) (the same
// value), from rp1's per-view costs (CornerReprojectionCost, plain). The
// parameters are u's (q_x, t_x, q_z, t_z[, s]); the gradient and the Newton
// matrix sum psi'(e) J^T and psi''(e) J^T J (psi = 1/2 log cosh^2, psi'' =
// tanh^2 + log cosh sech^2 > 0: the exact second derivative in e, of which
// Gauss-Newton on the residual log cosh(e) sees only tanh^2), taken in the
// manifolds' tangent spaces (q's: ceres::EigenQuaternionManifold).
class RzObjective {
 public:
  RzObjective(const Problem& data, bool fit_board_scale)
      : ambient_(fit_board_scale ? 15 : 14), tangent_(fit_board_scale ? 13 : 12) {
    for (const View& v : data.views) {
      if (v.corner_ids.empty()) continue;
      corners_ += v.corner_ids.size();
      costs_.emplace_back(ceres_costs::NewViewReprojectionCost(data.camera->K, v.base_from_tool,
                                                               Corners{v.target_points, v.pixels},
                                                               false, fit_board_scale));
      rows_ = std::max(rows_, costs_.back()->num_residuals());
    }
    residuals_.resize(rows_);
    const int sizes[] = {4, 3, 4, 3, 1};
    for (int b = 0; b < (fit_board_scale ? 5 : 4); ++b) blocks_.emplace_back(rows_ * sizes[b]);
    for (std::vector<double>& block : blocks_) block_pointers_.push_back(block.data());
    jacobian_.resize(rows_, ambient_);
    weighted_.resize(rows_, ambient_);
    first_.resize(rows_);
    root_.resize(rows_);
    ambient_gradient_.resize(ambient_);
    ambient_hessian_.resize(ambient_, ambient_);
  }
  size_t corners() const { return corners_; }
  int tangent_size() const { return tangent_; }

  // The cost at u; with gradient (and hessian) when they are given. False
  // when a corner falls at or behind a camera, or the cost is not finite.
  bool Evaluate(const Unknowns& u, double* cost, Eigen::VectorXd* gradient,
                Eigen::MatrixXd* hessian) {
    const double* parameters[] = {u.q_x, u.t_x, u.q_z, u.t_z, u.board_scale};
    const bool derivatives = gradient != nullptr;
    Eigen::VectorXd& g = ambient_gradient_;
    Eigen::MatrixXd& h = ambient_hessian_;
    g.setZero();
    h.setZero();
    Eigen::VectorXd& first = first_;
    Eigen::VectorXd& root = root_;
    double sum = 0;
    for (const std::unique_ptr<ceres::CostFunction>& cost_function : costs_) {
      const int n = cost_function->num_residuals();
      if (!cost_function->Evaluate(parameters, residuals_.data(),
                                   derivatives ? block_pointers_.data() : nullptr)) {
        return false;
      }
      for (int k = 0; k < n; ++k) {
        const ceres_costs::LogCoshSquared psi = ceres_costs::LogCoshSquaredOf(residuals_[k]);
        sum += psi.value;
        first(k) = psi.first;
        root(k) = std::sqrt(psi.second);
      }
      if (!derivatives) continue;
      // The view's Jacobian, the blocks side by side.
      for (int b = 0, column = 0; b < static_cast<int>(blocks_.size()); ++b) {
        const int size = cost_function->parameter_block_sizes()[b];
        jacobian_.block(0, column, n, size) =
            Eigen::Map<const RowMatrix>(blocks_[b].data(), n, size);
        column += size;
      }
      const auto j = jacobian_.topRows(n);
      g.noalias() += j.transpose() * first.head(n);
      weighted_.topRows(n).noalias() = root.head(n).asDiagonal() * j;
      h.selfadjointView<Eigen::Lower>().rankUpdate(weighted_.topRows(n).transpose());
    }
    if (!std::isfinite(sum)) return false;
    *cost = sum;
    if (!derivatives) return true;
    h.triangularView<Eigen::StrictlyUpper>() = h.transpose();
    // Ambient -> tangent: q's PlusJacobian (4 x 3), identity elsewhere.
    Eigen::MatrixXd plus = Eigen::MatrixXd::Zero(ambient_, tangent_);
    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> q_plus;
    const ceres::EigenQuaternionManifold quaternion;
    quaternion.PlusJacobian(u.q_x, q_plus.data());
    plus.block<4, 3>(0, 0) = q_plus;
    plus.block<3, 3>(4, 3).setIdentity();
    quaternion.PlusJacobian(u.q_z, q_plus.data());
    plus.block<4, 3>(7, 6) = q_plus;
    plus.block<3, 3>(11, 9).setIdentity();
    if (ambient_ == 15) plus(14, 12) = 1.0;
    *gradient = plus.transpose() * g;
    *hessian = plus.transpose() * h * plus;
    return gradient->allFinite() && hessian->allFinite();
  }

  // u moved by a tangent step: the quaternions by their manifold's Plus.
  static Unknowns Plus(const Unknowns& u, const Eigen::VectorXd& step) {
    Unknowns out = u;
    const ceres::EigenQuaternionManifold quaternion;
    quaternion.Plus(u.q_x, step.data(), out.q_x);
    quaternion.Plus(u.q_z, step.data() + 6, out.q_z);
    for (int k = 0; k < 3; ++k) {
      out.t_x[k] += step(3 + k);
      out.t_z[k] += step(9 + k);
    }
    if (u.fit_board_scale) out.board_scale[0] += step(12);
    return out;
  }
  // The norm of u's parameters (ambient), as Ceres' parameter test takes it.
  static double Norm(const Unknowns& u) {
    double sum = 0;
    for (const double* block : {u.q_x, u.q_z})
      for (int k = 0; k < 4; ++k) sum += block[k] * block[k];
    for (const double* block : {u.t_x, u.t_z})
      for (int k = 0; k < 3; ++k) sum += block[k] * block[k];
    if (u.fit_board_scale) sum += u.board_scale[0] * u.board_scale[0];
    return std::sqrt(sum);
  }

 private:
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  int ambient_, tangent_;
  size_t corners_ = 0;
  int rows_ = 0;
  std::vector<std::unique_ptr<ceres::CostFunction>> costs_;
  std::vector<double> residuals_;
  std::vector<std::vector<double>> blocks_;
  std::vector<double*> block_pointers_;
  // Buffers of Evaluate, sized once.
  RowMatrix jacobian_, weighted_;
  Eigen::VectorXd first_, root_, ambient_gradient_;
  Eigen::MatrixXd ambient_hessian_;
};

// RZ's solve: Levenberg-Marquardt on RzObjective's Newton matrix, with
// Ceres' LM rules (the region radius 1e4 at the start, 1e12 for a few steps
// from an optimum; a step taken when it achieves 1e-3 of the model's
// decrease; the radius then scaled by 1 / max(1/3, 1 - (2 ratio - 1)^3),
// else halved, and halved again for each failure in a row) and
// RunLevenbergMarquardt's tolerances (function 1e-12 relative, parameter
// 1e-12, gradient 1e-20) and messages. u holds the start and gets the end.
void RunRzNewton(const SolverOptions& options, const Problem& data, Unknowns* u,
                 SolverSummary* summary) {
  const MethodInfo info = Info(Method::kRZ);
  RzObjective objective(data, u->fit_board_scale);
  if (objective.corners() == 0) return Fail(info, "no view has board corners", summary);
  double cost = 0;
  Eigen::VectorXd gradient;
  Eigen::MatrixXd hessian;
  if (!objective.Evaluate(*u, &cost, &gradient, &hessian)) {
    return Fail(info,
                "the cost cannot be evaluated at the initial guess (board corners behind the "
                "camera, or non-finite data)",
                summary);
  }
  constexpr double kFunctionTolerance = 1e-12, kParameterTolerance = 1e-12;
  constexpr double kGradientTolerance = 1e-20, kMinRadius = 1e-32;
  constexpr double kMinRelativeDecrease = 1e-3;
  constexpr int kMaxInvalidSteps = 5;
  double radius = options.accept_iteration_limit ? 1e12 : 1e4;
  double decrease_factor = 2.0;
  int iterations = 0, invalid_steps = 0;
  summary->initial_cost = cost;
  Termination termination = Termination::kNoConvergence;
  std::string reason = "maximum number of iterations reached";
  const int n = objective.tangent_size();
  bool stale = false;  // u moved; its gradient and Newton matrix not yet evaluated
  while (true) {
    if (stale && iterations < options.max_iterations) {
      if (!objective.Evaluate(*u, &cost, &gradient, &hessian)) {
        return Fail(info,
                    "the Newton matrix cannot be evaluated after " + std::to_string(iterations) +
                        " iterations",
                    summary);
      }
      stale = false;
    }
    if (!stale && gradient.lpNorm<Eigen::Infinity>() <= kGradientTolerance) {
      termination = Termination::kConvergence;
      reason = "gradient tolerance reached";
      break;
    }
    if (iterations >= options.max_iterations) break;
    ++iterations;
    // (H + D / radius) step = -g, D the diagonal of H clamped to [1e-6, 1e32].
    Eigen::MatrixXd damped = hessian;
    for (int k = 0; k < n; ++k) {
      damped(k, k) += std::clamp(hessian(k, k), 1e-6, 1e32) / radius;
    }
    const Eigen::LLT<Eigen::MatrixXd> llt(damped);
    Eigen::VectorXd step;
    bool valid = llt.info() == Eigen::Success;
    if (valid) {
      step = llt.solve(-gradient);
      valid = step.allFinite();
    }
    double candidate_cost = 0;
    Unknowns candidate;
    if (valid) {
      if (step.norm() <= kParameterTolerance * (RzObjective::Norm(*u) + kParameterTolerance)) {
        termination = Termination::kConvergence;
        reason = "parameter tolerance reached";
        break;
      }
      candidate = RzObjective::Plus(*u, step);
      valid = objective.Evaluate(candidate, &candidate_cost, nullptr, nullptr);
    }
    if (!valid) {
      if (++invalid_steps >= kMaxInvalidSteps) {
        termination = Termination::kFailure;
        reason = "too many consecutive invalid steps";
        break;
      }
      radius /= decrease_factor;
      decrease_factor *= 2.0;
      continue;
    }
    invalid_steps = 0;
    const double change = cost - candidate_cost;
    const double model = -(gradient.dot(step) + 0.5 * step.dot(hessian * step));
    // A Newton step that promises less than the function tolerance: the
    // cost's own rounding (a sum of ~1e4 terms) is of that order, and the
    // steps after it would be taken or refused by that noise.
    const bool settled = model >= 0 && model <= kFunctionTolerance * cost;
    if (options.verbose) {
      std::printf("ceres.rz %3d: cost %.12e -> %.12e, |step| %.3e, radius %.3e\n", iterations, cost,
                  candidate_cost, step.norm(), radius);
    }
    if (std::abs(change) <= kFunctionTolerance * cost || settled) {
      if (change > 0) {
        *u = candidate;
        cost = candidate_cost;
      }
      termination = Termination::kConvergence;
      reason = "function tolerance reached";
      break;
    }
    const double ratio = model > 0 ? change / model : -1.0;
    if (ratio > kMinRelativeDecrease) {
      *u = candidate;
      cost = candidate_cost;
      stale = true;  // evaluated at the next iteration, if there is one
      radius = std::min(1e16, radius / std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * ratio - 1.0, 3)));
      decrease_factor = 2.0;
    } else {
      radius /= decrease_factor;
      decrease_factor *= 2.0;
      if (radius < kMinRadius) {
        termination = Termination::kConvergence;
        reason = "minimum trust region radius reached";
        break;
      }
    }
  }
  summary->iterations = iterations;
  summary->final_cost = cost;
  summary->termination = termination;
  summary->reason = reason;
  const std::string costs = ", cost " + Sci(summary->initial_cost) + " -> " + Sci(cost);
  const std::string steps = std::to_string(iterations) + " iterations";
  if (termination == Termination::kNoConvergence && options.accept_iteration_limit) {
    summary->success = true;  // asked for: a few steps from a good start (held-out folds)
    summary->message = std::string(info.name) + ": LM stopped at the iteration limit, as asked, " +
                       "after " + steps + costs;
    return;
  }
  if (termination == Termination::kNoConvergence) {
    return Fail(info, "LM did not converge in " + steps + costs + " (" + reason + ")", summary);
  }
  if (termination == Termination::kFailure) {
    return Fail(info, "LM failed after " + steps + " (" + reason + ")", summary);
  }
  summary->success = true;
  summary->message = std::string(info.name) + ": LM converged in " + steps + costs + " (" + reason +
                     "; Newton in the pixel residuals)";
}

// rp1k's starting camera from Problem::camera. Fails (with *why) for a
// distortion model other than OpenCV's k1 k2 p1 p2 k3 (longer vectors are
// accepted when their extra terms are zero).
bool InitialCamera(const Camera& camera, CameraModel* model, Unknowns* u, std::string* why) {
  const Mat3& K = camera.K;
  if (!K.allFinite() || K(0, 0) <= 0 || K(1, 1) <= 0 || K(1, 0) != 0 || K(2, 0) != 0 ||
      K(2, 1) != 0 || K(2, 2) != 1) {
    *why = "the camera matrix K is not an upper-triangular pinhole matrix with K(2,2) = 1";
    return false;
  }
  const std::vector<double>& d = camera.dist;
  if (d.size() != 0 && d.size() != 4 && d.size() < 5) {
    *why = "unsupported distortion vector of " + std::to_string(d.size()) + " coefficients";
    return false;
  }
  for (size_t k = 5; k < d.size(); ++k) {
    if (d[k] != 0) {
      *why = "refines OpenCV's k1 k2 p1 p2 k3 model only; the camera's " +
             std::to_string(d.size()) + " distortion coefficients have non-zero terms past k3";
      return false;
    }
  }
  std::fill(u->dist, u->dist + 5, 0.0);
  std::copy(d.begin(), d.begin() + std::min<size_t>(d.size(), 5), u->dist);
  if (!Unknowns::Finite(u->dist, 5)) {
    *why = "the camera's distortion coefficients are not finite";
    return false;
  }
  model->f0 = K(0, 0);
  model->skew = K(0, 1);
  u->intrinsics[0] = K(0, 0) / model->f0;
  u->intrinsics[1] = K(1, 1) / model->f0;
  u->intrinsics[2] = K(0, 2) / model->f0;
  u->intrinsics[3] = K(1, 2) / model->f0;
  return true;
}

// rp1k: raw pixels through the full OpenCV model. Views without raw pixels
// (synthetic problems) use the undistorted ones, which is exact only when
// the camera has no distortion; otherwise fails (with *why). Returns the
// number of corners in *count.
bool AddCameraReprojectionCosts(const Problem& data, const CameraModel& model, bool refine_dist,
                                Unknowns* u, ceres::Problem* problem, size_t* count,
                                std::string* why) {
  const bool distorted = std::any_of(u->dist, u->dist + 5, [](double k) { return k != 0; });
  *count = 0;
  for (size_t i = 0; i < data.views.size(); ++i) {
    const View& v = data.views[i];
    if (v.corner_ids.empty()) continue;
    Corners corners{v.target_points, v.raw_pixels};
    if (v.raw_pixels.size() != v.corner_ids.size()) {
      if (distorted || !v.raw_pixels.empty()) {
        *why = "view " + std::to_string(i + 1) + " has no raw (distorted) pixels for its " +
               std::to_string(v.corner_ids.size()) + " corners";
        return false;
      }
      corners.pixels = v.pixels;  // no distortion: raw and undistorted pixels coincide
    }
    *count += corners.points.size();
    problem->AddResidualBlock(
        ceres_costs::NewViewCameraReprojectionCost(model, v.base_from_tool, std::move(corners),
                                                   u->fit_board_scale),
        nullptr, WithBoardScale({u->q_x, u->t_x, u->q_z, u->t_z, u->intrinsics, u->dist}, u));
  }
  if (*count > 0 && !refine_dist) problem->SetParameterBlockConstant(u->dist);
  return true;
}

// rz's covariance: log(cosh(e)) is not a zero-mean Gaussian residual, and
// its Newton matrix is not the inverse covariance: the covariance is that of
// rp1's plain pixel residuals, at RZ's optimum u.
std::optional<Uncertainty> RzUncertainty(const Problem& data, const Unknowns& u) {
  Unknowns at = u;
  ceres::Problem rp1;
  AddRigidBlock(at.q_x, at.t_x, &rp1);
  AddRigidBlock(at.q_z, at.t_z, &rp1);
  if (at.fit_board_scale) rp1.AddParameterBlock(at.board_scale, 1);
  AddViewReprojectionCosts(data, false, &at, &rp1);
  return JacobianUncertainty(&rp1, at, true, true);
}

// ---------------------------------------------------------------------------
// One LM run.

// Builds the method's problem on u (which holds the start) and runs LM; u
// gets the end. For rp1k, *camera_model is filled. With uncertainty, a
// method with a Jacobian covariance (MethodInfo::jacobian) gets it there
// (left empty when it cannot be computed).
void RunFrom(Method method, const SolverOptions& options, const Problem& data, Unknowns* u,
             CameraModel* camera_model, SolverSummary* summary,
             std::optional<Uncertainty>* uncertainty = nullptr) {
  const MethodInfo info = Info(method);
  if (method == Method::kRZ) {
    RunRzNewton(options, data, u, summary);
    if (summary->success && uncertainty) *uncertainty = RzUncertainty(data, *u);
    return;
  }
  ceres::Problem problem;
  AddRigidBlock(u->q_x, u->t_x, &problem);
  // zc2 sees Z only through the base origin in the target frame (below).
  if (info.z_in_cost && method != Method::kZc2) AddRigidBlock(u->q_z, u->t_z, &problem);
  if (u->fit_board_scale) problem.AddParameterBlock(u->board_scale, 1);
  // zc1's residual does not depend on Z's rotation (see the top of this
  // file): held at its start rather than left to LM's damping alone.
  if (method == Method::kZc1) problem.SetParameterBlockConstant(u->q_z);

  size_t corners = 0;
  switch (method) {
    case Method::kXc1:
      AddMotionCosts<Residual::kXc1, Aggregation::kTranslation>(data, u, &problem);
      break;
    case Method::kXc2:
      AddMotionCosts<Residual::kXc2, Aggregation::kTranslation>(data, u, &problem);
      break;
    case Method::kZc1:
      AddViewCosts<Residual::kZc1, Aggregation::kTranslation>(data, u, &problem);
      break;
    case Method::kZc2: {
      // The origin of the base in the target frame from the start's Z.
      const Rigid z = Unknowns::Read(u->q_z, u->t_z);
      Eigen::Map<Vec3>(u->target_origin) = -(z.linear().transpose() * z.translation());
      problem.AddParameterBlock(u->target_origin, 3);
      for (const View& v : data.views) {
        if (u->fit_board_scale) {
          problem.AddResidualBlock(
              ceres_costs::NewZc2OriginCost(v.base_from_tool, v.cam_from_target, true),
              NewLoss<Aggregation::kTranslation>(), u->board_scale, u->q_x, u->t_x,
              u->target_origin);
        } else {
          problem.AddResidualBlock(
              ceres_costs::NewZc2OriginCost(v.base_from_tool, v.cam_from_target, false),
              NewLoss<Aggregation::kTranslation>(), u->q_x, u->t_x, u->target_origin);
        }
      }
      break;
    }
    case Method::kXc1Block:
      AddMotionCosts<Residual::kXc1, Aggregation::kBlock>(data, u, &problem);
      break;
    case Method::kXc2Block:
      AddMotionCosts<Residual::kXc2, Aggregation::kBlock>(data, u, &problem);
      break;
    case Method::kZc1Block:
      AddViewCosts<Residual::kZc1, Aggregation::kBlock>(data, u, &problem);
      break;
    case Method::kZc2Block:
      AddViewCosts<Residual::kZc2, Aggregation::kBlock>(data, u, &problem);
      break;
    case Method::kRX:
      corners = AddMotionReprojectionCosts(data, u, &problem);
      break;
    case Method::kRP1:
      corners = AddViewReprojectionCosts(data, false, u, &problem);
      break;
    case Method::kRZ:
      throw std::logic_error("rz runs through RunRzNewton");  // programmer error
    case Method::kRP1ML:
      throw std::logic_error("rp1_ml runs through RunRobotNoiseMl");  // programmer error
    case Method::kRP1K: {
      std::string why;
      // The camera starts from the initial guess's refined one when it has
      // one (the held-out folds pass the full solve's), else the problem's.
      const Camera& start =
          options.initial->refined_camera ? *options.initial->refined_camera : *data.camera;
      if (!InitialCamera(start, camera_model, u, &why) ||
          !AddCameraReprojectionCosts(data, *camera_model, options.refine_distortion, u, &problem,
                                      &corners, &why)) {
        return Fail(info, why, summary);
      }
      break;
    }
  }
  if (info.needs_pixels && corners == 0) {
    return Fail(info,
                method == Method::kRX
                    ? "no board corner is seen in both views of any consecutive motion"
                    : "no view has board corners",
                summary);
  }
  if (!RunLevenbergMarquardt(info, options, &problem, summary) || !uncertainty || !info.jacobian) {
    return;
  }
  // rp1k: X's and Z's blocks of the joint covariance with the camera.
  *uncertainty = JacobianUncertainty(&problem, *u, info.estimates_z, true);
}

// ---------------------------------------------------------------------------
// rp1_ml: rp1 with the robot pose noise N_i of every view as unknowns.

constexpr int kMaxNoiseRounds = 4;
constexpr double kSigmaSettled = 0.01;  // relative change of sigma_px that ends the rounds
constexpr double kMinSigmaPx = 1e-3;

// The prior on a view's noise parameters (yaw, pitch, roll, x, y, z; radians
// and metres): SolverOptions::robot_noise, or the study's sigmas with zero
// means.
struct NoisePrior {
  Vec6 mean = Vec6::Zero();
  Vec6 sigma = Vec6::Zero();
  std::vector<int> FixedAxes() const {
    std::vector<int> fixed;
    for (int k = 0; k < 6; ++k)
      if (!(sigma(k) > 0)) fixed.push_back(k);
    return fixed;
  }
  Vec6 InverseSigma() const {
    Vec6 inv;
    for (int k = 0; k < 6; ++k) inv(k) = sigma(k) > 0 ? 1.0 / sigma(k) : 0.0;
    return inv;
  }
};

NoisePrior PriorOf(const SolverOptions& options) {
  RobotPoseNoise model = RobotPoseNoise::Study();
  if (options.robot_noise) {
    model = *options.robot_noise;
  } else {
    model.rot_mean_deg.setZero();
    model.trans_mean_m.setZero();
  }
  NoisePrior prior;
  prior.mean << model.rot_mean_deg * (kPi / 180.0), model.trans_mean_m;
  prior.sigma << model.rot_sigma_deg * (kPi / 180.0), model.trans_sigma_m;
  return prior;
}

// The (unweighted) pixel residuals of every view at (u, n): their sum of
// squares and count. False when a corner falls at or behind a camera.
// `costs` holds each view's cost at sigma_px 1 (views without corners: none),
// built once per solve: no copy of the corners, one residual buffer.
bool PixelResiduals(
    const Problem& data,
    const std::vector<std::optional<ceres_costs::NoisyRobotReprojectionCost>>& costs,
    const Unknowns& u, const std::vector<Vec6>& n, double* sum_squares, size_t* count) {
  *sum_squares = 0;
  *count = 0;
  std::vector<double> r;
  for (size_t i = 0; i < data.views.size(); ++i) {
    if (!costs[i]) continue;
    const ceres_costs::NoisyRobotReprojectionCost& cost = *costs[i];
    r.resize(2 * cost.corners.points.size());
    const double* p[] = {u.q_x, u.t_x, u.q_z, u.t_z, n[i].data()};
    if (!ceres_costs::CornerResiduals(data.camera->K, cost.CamFromPoints(p), cost.corners,
                                      cost.penalty, cost.scale, r.data(), u.board_scale[0])) {
      return false;
    }
    for (double e : r) *sum_squares += e * e;
    *count += r.size();
  }
  return std::isfinite(*sum_squares);
}

// The pixel sigma from a sum of squared residuals over its degrees of freedom.
double PixelSigma(double sum_squares, size_t residuals, size_t parameters) {
  const double dof = residuals > parameters ? static_cast<double>(residuals - parameters)
                                            : static_cast<double>(residuals);
  return std::max(kMinSigmaPx, std::sqrt(sum_squares / std::max(dof, 1.0)));
}

// The rms rotation angle (deg) and translation (mm) of the noise corrections.
std::string CorrectionRms(const std::vector<Vec6>& n) {
  double angle = 0, shift = 0;
  for (const Vec6& v : n) {
    const Vec3 ypr = v.head<3>();
    angle += std::pow(GeodesicAngle(RotationFromYawPitchRoll(ypr), Mat3::Identity()), 2);
    shift += v.tail<3>().squaredNorm();
  }
  const double m = std::max<size_t>(n.size(), 1);
  return Sci(Deg(std::sqrt(angle / m))) + " deg, " + Sci(1e3 * std::sqrt(shift / m)) + " mm";
}

// rp1_ml (see the top of this file): rounds of LM, each with a fixed
// sigma_px, re-estimated after each; one round when options.pixel_sigma
// gives it. u holds the start and gets the end; *sigma_px the last round's.
void RunRobotNoiseMl(const SolverOptions& options, const Problem& data, Unknowns* u,
                     SolverSummary* summary,
                     std::optional<Uncertainty>* uncertainty /* null: none wanted */,
                     double* sigma_px_out, std::vector<Vec6>* corrections_out) {
  const MethodInfo info = Info(Method::kRP1ML);
  if (options.robot_noise) {
    const std::string why = options.robot_noise->Check();
    if (!why.empty()) return Fail(info, "invalid robot_noise: " + why, summary);
  }
  const NoisePrior prior = PriorOf(options);
  const std::vector<int> fixed_axes = prior.FixedAxes();
  const Vec6 inv_sigma = prior.InverseSigma();
  const bool inverse = options.robot_noise_inverse;

  size_t views_with_corners = 0;
  for (const View& v : data.views) views_with_corners += v.corner_ids.empty() ? 0 : 1;
  if (views_with_corners == 0) return Fail(info, "no view has board corners", summary);
  const size_t ml_parameters =
      12 + (u->fit_board_scale ? 1 : 0) + (6 - fixed_axes.size()) * views_with_corners;

  std::vector<std::optional<ceres_costs::NoisyRobotReprojectionCost>> pixel_costs(
      data.views.size());
  for (size_t i = 0; i < data.views.size(); ++i) {
    const View& v = data.views[i];
    if (v.corner_ids.empty()) continue;
    pixel_costs[i].emplace(data.camera->K, v.base_from_tool, Corners{v.target_points, v.pixels},
                           inverse, 1.0);
  }
  std::vector<Vec6> n(data.views.size(), prior.mean);
  if (options.initial->robot_pose_corrections.size() == n.size()) {
    n = options.initial->robot_pose_corrections;  // a warm start (the held-out folds)
  }
  double initial_squares = 0;
  size_t residuals = 0;
  if (!PixelResiduals(data, pixel_costs, *u, n, &initial_squares, &residuals)) {
    return Fail(info,
                "the cost cannot be evaluated at the initial guess (board corners behind "
                "the camera, or non-finite data)",
                summary);
  }
  std::vector<double> sigmas = {options.pixel_sigma ? *options.pixel_sigma
                                                    : PixelSigma(initial_squares, residuals, 12)};

  int iterations = 0;
  bool settled = false;
  SolverSummary round;
  while (!settled && static_cast<int>(sigmas.size()) <= kMaxNoiseRounds) {
    const double sigma_px = sigmas.back();
    Unknowns next = *u;
    std::vector<Vec6> n_next = n;
    ceres::Problem problem;
    AddRigidBlock(next.q_x, next.t_x, &problem);
    AddRigidBlock(next.q_z, next.t_z, &problem);
    if (next.fit_board_scale) problem.AddParameterBlock(next.board_scale, 1);
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (double* global : WithBoardScale({next.q_x, next.t_x, next.q_z, next.t_z}, &next)) {
      ordering->AddElementToGroup(global, 1);
    }
    for (size_t i = 0; i < data.views.size(); ++i) {
      const View& v = data.views[i];
      if (v.corner_ids.empty()) continue;
      double* n_i = n_next[i].data();
      problem.AddResidualBlock(
          ceres_costs::NewNoisyRobotReprojectionCost(data.camera->K, v.base_from_tool,
                                                     pixel_costs[i]->corners, inverse, sigma_px,
                                                     next.fit_board_scale),
          nullptr, WithBoardScale({next.q_x, next.t_x, next.q_z, next.t_z, n_i}, &next));
      problem.AddResidualBlock(ceres_costs::NewRobotNoisePrior(prior.mean, inv_sigma), nullptr,
                               n_i);
      if (fixed_axes.size() == 6) {
        problem.SetParameterBlockConstant(n_i);
      } else if (!fixed_axes.empty()) {
        problem.SetManifold(n_i, new ceres::SubsetManifold(6, fixed_axes));
      }
      ordering->AddElementToGroup(n_i, 0);
    }
    round = SolverSummary();
    // Every round after the first starts at the previous one's optimum
    // under weights a few percent to a factor ~16 apart: Gauss-Newton from
    // there (kuka_1: 5, 3, 2, 2 iterations where Ceres' default start took
    // 5, 8, 9, 8; X and Z within 5e-10 m, 310 -> 138 ms).
    RunLevenbergMarquardt(info, options, &problem, &round, std::move(ordering),
                          sigmas.size() > 1);
    iterations += round.iterations;
    const std::string which =
        "round " + std::to_string(sigmas.size()) + " (sigma_px " + Sci(sigma_px) + "): ";
    if (!round.success) {
      *summary = round;
      summary->iterations = iterations;
      summary->message = std::string(info.name) + ": " + which +
                         round.message.substr(std::string(info.name).size() + 2);
      return;
    }
    double squares = 0;
    if (!PixelResiduals(data, pixel_costs, next, n_next, &squares, &residuals)) {
      return Fail(info, which + "the solution puts board corners behind the camera", summary);
    }
    *u = next;
    n = n_next;
    sigmas.push_back(PixelSigma(squares, residuals, ml_parameters));
    settled = options.pixel_sigma || std::abs(sigmas.back() - sigma_px) <= kSigmaSettled * sigma_px;
    // The last round's residuals are whitened by sigma_px (within 1% of its
    // re-estimate when settled) and by the prior's sigmas, which are given,
    // not fitted: (J^T J)^-1 is the covariance as it stands, unscaled.
    if (uncertainty && (settled || static_cast<int>(sigmas.size()) > kMaxNoiseRounds)) {
      *uncertainty = JacobianUncertainty(&problem, next, true, false);
    }
  }

  // The initial guess's cost (N_i at the prior's mean, so its prior terms
  // vanish) in the last round's weights, comparable with its final cost.
  const double last_sigma = sigmas[sigmas.size() - 2];
  *sigma_px_out = last_sigma;
  *corrections_out = n;
  *summary = round;
  summary->iterations = iterations;
  summary->initial_cost = 0.5 * initial_squares / (last_sigma * last_sigma);
  const int rounds = static_cast<int>(sigmas.size()) - 1;
  std::string trail;
  for (size_t k = 0; k < sigmas.size(); ++k) trail += (k ? " -> " : "") + Sci(sigmas[k]);
  summary->message =
      std::string(info.name) + ": LM converged in " + std::to_string(iterations) +
      " iterations over " + std::to_string(rounds) + (rounds == 1 ? " round" : " rounds") +
      ", cost " + Sci(summary->initial_cost) + " -> " + Sci(summary->final_cost) + " (" +
      round.reason + ")" + "; sigma_px " + trail +
      (options.pixel_sigma ? " (sigma_px given, held)"
       : settled           ? " (settled)"
                 : " (not settled after " + std::to_string(kMaxNoiseRounds) + " rounds)") +
      "; robot pose corrections rms " + CorrectionRms(n) +
      (options.robot_noise ? "" : " (no robot_noise given: the study's sigmas, zero means)");
}

// ---------------------------------------------------------------------------
// The solve, shared by every method.

void SolveMethod(Method method, const SolverOptions& options, const Problem& data,
                 Estimate* estimate, SolverSummary* summary) {
  const MethodInfo info = Info(method);
  *summary = SolverSummary();
  summary->success = false;
  if (!CheckInputs(info, options, data, summary)) return;

  Unknowns u{};
  const Rigid& x0 = options.initial->tool_from_cam;
  Unknowns::Write(x0, u.q_x, u.t_x);
  Unknowns::Write(options.initial->base_from_target ? *options.initial->base_from_target
                                                    : AverageBaseFromTarget(data, x0),
                  u.q_z, u.t_z);
  u.fit_board_scale = options.fit_board_scale;
  u.board_scale[0] =
      options.fit_board_scale && options.initial->board_scale ? *options.initial->board_scale : 1.0;

  CameraModel camera_model;
  std::optional<Uncertainty> uncertainty;
  std::optional<Uncertainty>* wanted = options.uncertainty ? &uncertainty : nullptr;
  double pixel_sigma = 0;
  std::vector<Vec6> corrections;
  if (method == Method::kRP1ML) {
    RunRobotNoiseMl(options, data, &u, summary, wanted, &pixel_sigma, &corrections);
  } else {
    RunFrom(method, options, data, &u, &camera_model, summary, wanted);
  }
  if (!summary->success) return;
  Estimate result;
  if (!WriteEstimate(info, u, &result, summary)) return;
  result.uncertainty = uncertainty;
  if (u.fit_board_scale) {
    if (!std::isfinite(u.board_scale[0]) || !(u.board_scale[0] > 0)) {
      return Fail(info,
                  "LM returned a board scale that is not positive (" + Sci(u.board_scale[0]) +
                      "): the motions do not determine it",
                  summary);
    }
    result.board_scale = u.board_scale[0];
    summary->message += "; board scale " + Sci(u.board_scale[0], 6);
  }
  if (method == Method::kRP1ML) {
    result.pixel_sigma = pixel_sigma;
    result.robot_pose_corrections = std::move(corrections);
  }
  if (method == Method::kRP1K) {
    if (!Unknowns::Finite(u.intrinsics, 4) || !Unknowns::Finite(u.dist, 5) ||
        u.intrinsics[0] <= 0 || u.intrinsics[1] <= 0) {
      return Fail(info, "LM returned an invalid camera", summary);
    }
    Camera camera = *data.camera;
    const double f0 = camera_model.f0;
    camera.K << f0 * u.intrinsics[0], camera_model.skew, f0 * u.intrinsics[2],  //
        0, f0 * u.intrinsics[1], f0 * u.intrinsics[3],                          //
        0, 0, 1;
    camera.dist.assign(u.dist, u.dist + 5);
    result.refined_camera = camera;
  }
  *estimate = result;
}

template <Method kMethod>
class CeresSolver final : public Solver {
 public:
  SolverTraits Traits() const override {
    const MethodInfo info = Info(kMethod);
    SolverTraits traits;
    traits.formulation = info.form;
    traits.needs_pixels = info.needs_pixels;
    traits.needs_initial_guess = true;
    traits.estimates_base_from_target = info.estimates_z;
    traits.min_views = 3;
    traits.default_init = info.default_init;
    return traits;
  }

  void Solve(const SolverOptions& options, const Problem& problem, Estimate* estimate,
             SolverSummary* summary) const override {
    SolveMethod(kMethod, options, problem, estimate, summary);
  }
};

}  // namespace

RWHE_REGISTER_SOLVER(CeresSolver<Method::kXc1>, "ceres.xc1");
RWHE_REGISTER_SOLVER(CeresSolver<Method::kXc2>, "ceres.xc2");
RWHE_REGISTER_SOLVER(CeresSolver<Method::kZc1>, "ceres.zc1");
RWHE_REGISTER_SOLVER(CeresSolver<Method::kZc2>, "ceres.zc2");
RWHE_REGISTER_SOLVER(CeresSolver<Method::kXc1Block>, "ceres.xc1_block");
RWHE_REGISTER_SOLVER(CeresSolver<Method::kXc2Block>, "ceres.xc2_block");
RWHE_REGISTER_SOLVER(CeresSolver<Method::kZc1Block>, "ceres.zc1_block");
RWHE_REGISTER_SOLVER(CeresSolver<Method::kZc2Block>, "ceres.zc2_block");
RWHE_REGISTER_SOLVER(CeresSolver<Method::kRX>, "ceres.rx");
RWHE_REGISTER_SOLVER(CeresSolver<Method::kRP1>, "ceres.rp1");
RWHE_REGISTER_SOLVER(CeresSolver<Method::kRZ>, "ceres.rz");
RWHE_REGISTER_SOLVER(CeresSolver<Method::kRP1K>, "ceres.rp1k");
RWHE_REGISTER_SOLVER(CeresSolver<Method::kRP1ML>, "ceres.rp1_ml");

}  // namespace rwhe
