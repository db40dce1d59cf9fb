// The iterative methods of the study (Ali et al. 2019; README, Methods) on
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
// rz's Newton solve (ceres_rz.cc), rp1_ml's rounds (ceres_rp1_ml.cc) and the
// Jacobian error bars (ceres_uncertainty.cc) are described in their files;
// ceres_solver_internal.h is what the files share.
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
#include "ceres_solver_internal.h"
#include "rwhe/cancel.h"
#include "rwhe/solver.h"

namespace rwhe {
namespace ceres_solver {

// Ends a solve (USER_FAILURE) once the caller cancels (rwhe/cancel.h): a
// rp1_ml solve takes about a second, longer than Ctrl-C may wait. Runs on
// the thread calling ceres::Solve (num_threads 1), inside the caller's scope.
class CancelCallback : public ceres::IterationCallback {
 public:
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return CancelRequested() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }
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

std::string Sci(double v, int digits) {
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
bool RunLevenbergMarquardt(const MethodInfo& info, const SolverOptions& options,
                           ceres::Problem* problem, SolverSummary* summary,
                           std::shared_ptr<ceres::ParameterBlockOrdering> schur_ordering,
                           bool from_optimum) {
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
                                ceres::Problem* problem, std::vector<int>* block_views) {
  size_t count = 0;
  for (size_t i = 0; i < data.views.size(); ++i) {
    const View& v = data.views[i];
    if (v.corner_ids.empty()) continue;
    if (block_views) block_views->push_back(static_cast<int>(i));
    Corners corners{v.target_points, v.pixels};
    count += corners.points.size();
    problem->AddResidualBlock(
        ceres_costs::NewViewReprojectionCost(data.camera->K, v.base_from_tool, std::move(corners),
                                             log_cosh, u->fit_board_scale),
        nullptr, WithBoardScale({u->q_x, u->t_x, u->q_z, u->t_z}, u));
  }
  return count;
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
                                std::vector<int>* block_views, std::string* why) {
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
    if (block_views) block_views->push_back(static_cast<int>(i));
    problem->AddResidualBlock(
        ceres_costs::NewViewCameraReprojectionCost(model, v.base_from_tool, std::move(corners),
                                                   u->fit_board_scale),
        nullptr, WithBoardScale({u->q_x, u->t_x, u->q_z, u->t_z, u->intrinsics, u->dist}, u));
  }
  if (*count > 0 && !refine_dist) problem->SetParameterBlockConstant(u->dist);
  return true;
}

// ---------------------------------------------------------------------------
// One LM run.

bool BuildProblem(Method method, const SolverOptions& options, const Problem& data, Unknowns* u,
                  CameraModel* camera_model, ceres::Problem* problem_out,
                  std::vector<int>* block_views, SolverSummary* summary) {
  const MethodInfo info = Info(method);
  if (method == Method::kRZ) {
    throw std::logic_error("rz runs through RunRzNewton");  // programmer error
  }
  ceres::Problem& problem = *problem_out;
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
      corners = AddViewReprojectionCosts(data, false, u, &problem, block_views);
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
                                      &corners, block_views, &why)) {
        Fail(info, why, summary);
        return false;
      }
      break;
    }
  }
  if (info.needs_pixels && corners == 0) {
    Fail(info,
         method == Method::kRX ? "no board corner is seen in both views of any consecutive motion"
                               : "no view has board corners",
         summary);
    return false;
  }
  return true;
}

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
  if (!BuildProblem(method, options, data, u, camera_model, &problem, nullptr, summary)) return;
  if (!RunLevenbergMarquardt(info, options, &problem, summary) || !uncertainty || !info.jacobian) {
    return;
  }
  // rp1k: X's and Z's blocks of the joint covariance with the camera.
  *uncertainty = JacobianUncertainty(&problem, *u, info.estimates_z, true);
}

// ---------------------------------------------------------------------------
// The solve, shared by every method.

Unknowns StartUnknowns(const SolverOptions& options, const Problem& data) {
  Unknowns u{};
  const Rigid& x0 = options.initial->tool_from_cam;
  Unknowns::Write(x0, u.q_x, u.t_x);
  Unknowns::Write(options.initial->base_from_target ? *options.initial->base_from_target
                                                    : AverageBaseFromTarget(data, x0),
                  u.q_z, u.t_z);
  u.fit_board_scale = options.fit_board_scale;
  u.board_scale[0] =
      options.fit_board_scale && options.initial->board_scale ? *options.initial->board_scale : 1.0;
  return u;
}

bool WriteResult(Method method, const Unknowns& u, const CameraModel& camera_model,
                 const Problem& data, Estimate* estimate, SolverSummary* summary) {
  const MethodInfo info = Info(method);
  Estimate result;
  if (!WriteEstimate(info, u, &result, summary)) return false;
  if (u.fit_board_scale) {
    if (!std::isfinite(u.board_scale[0]) || !(u.board_scale[0] > 0)) {
      Fail(info,
           "LM returned a board scale that is not positive (" + Sci(u.board_scale[0]) +
               "): the motions do not determine it",
           summary);
      return false;
    }
    result.board_scale = u.board_scale[0];
    summary->message += "; board scale " + Sci(u.board_scale[0], 6);
  }
  if (method == Method::kRP1K) {
    if (!Unknowns::Finite(u.intrinsics, 4) || !Unknowns::Finite(u.dist, 5) ||
        u.intrinsics[0] <= 0 || u.intrinsics[1] <= 0) {
      Fail(info, "LM returned an invalid camera", summary);
      return false;
    }
    Camera camera = *data.camera;
    const double f0 = camera_model.f0;
    camera.K << f0 * u.intrinsics[0], camera_model.skew, f0 * u.intrinsics[2],  //
        0, f0 * u.intrinsics[1], f0 * u.intrinsics[3],                          //
        0, 0, 1;
    camera.dist.assign(u.dist, u.dist + 5);
    result.refined_camera = camera;
  }
  *estimate = std::move(result);
  return true;
}

void SolveMethod(Method method, const SolverOptions& options, const Problem& data,
                 Estimate* estimate, SolverSummary* summary) {
  const MethodInfo info = Info(method);
  *summary = SolverSummary();
  summary->success = false;
  if (!CheckInputs(info, options, data, summary)) return;

  Unknowns u = StartUnknowns(options, data);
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
  if (!WriteResult(method, u, camera_model, data, &result, summary)) return;
  result.uncertainty = uncertainty;
  if (method == Method::kRP1ML) {
    result.pixel_sigma = pixel_sigma;
    result.robot_pose_corrections = std::move(corrections);
  }
  *estimate = result;
}

}  // namespace ceres_solver

namespace {

using namespace ceres_solver;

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
    // The held-out folds: one Gauss-Newton step from the full estimate where
    // the cost is smooth and nearly quadratic at its minimum (not the
    // released n(E), not rz). rz's exact folds are a few Newton steps from
    // the full estimate; capped at 1 to 4 steps they kept kuka_1's, kuka_3's
    // and CS_synthetic_3's held-out error and jackknife sigma within 0.3%
    // (2 steps) but missed CS_synthetic_1's by 20% and 70-80% (bench_folds):
    // at its 0.07 px residuals (log cosh e)^2 is quartic, and a Newton step
    // covers about a third of the way.
    traits.fold_steps = info.nE || kMethod == Method::kRZ ? 0 : 1;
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
