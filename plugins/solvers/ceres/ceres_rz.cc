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
#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ceres_costs.h"
#include "ceres_solver_internal.h"
#include "rwhe/solver.h"

namespace rwhe {
namespace ceres_solver {

namespace {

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

}  // namespace

namespace {

// The LM step of the Newton matrix H and gradient g in a trust region of
// `radius`: (H + D / radius) step = -g, D the diagonal of H clamped to
// [1e-6, 1e32]. False when the damped matrix is not positive definite or
// the step is not finite.
bool DampedNewtonStep(const Eigen::MatrixXd& hessian, const Eigen::VectorXd& gradient,
                      double radius, Eigen::VectorXd* step) {
  Eigen::MatrixXd damped = hessian;
  for (int k = 0; k < damped.rows(); ++k) {
    damped(k, k) += std::clamp(hessian(k, k), 1e-6, 1e32) / radius;
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(damped);
  if (llt.info() != Eigen::Success) return false;
  *step = llt.solve(-gradient);
  return step->allFinite();
}

// Ceres' LM trust region: scaled by 1 / max(1/3, 1 - (2 ratio - 1)^3) after
// a step taken, else halved, and halved again for each failure in a row.
struct TrustRegion {
  double radius;
  double decrease_factor = 2.0;

  void Grow(double ratio) {
    radius = std::min(1e16, radius / std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * ratio - 1.0, 3)));
    decrease_factor = 2.0;
  }
  void Shrink() {
    radius /= decrease_factor;
    decrease_factor *= 2.0;
  }
};

// How RZ's LM ended.
struct RzEnd {
  int iterations = 0;
  double cost = 0;
  Termination termination = Termination::kNoConvergence;
  std::string reason = "maximum number of iterations reached";
};

// The summary of RZ's solve from how its LM ended (initial_cost is set).
void WriteRzSummary(const MethodInfo& info, const SolverOptions& options, const RzEnd& end,
                    SolverSummary* summary) {
  summary->iterations = end.iterations;
  summary->final_cost = end.cost;
  summary->termination = end.termination;
  summary->reason = end.reason;
  const std::string costs = ", cost " + Sci(summary->initial_cost) + " -> " + Sci(end.cost);
  const std::string steps = std::to_string(end.iterations) + " iterations";
  if (end.termination == Termination::kNoConvergence && options.accept_iteration_limit) {
    summary->success = true;  // asked for: a few steps from a good start (held-out folds)
    summary->message = std::string(info.name) + ": LM stopped at the iteration limit, as asked, " +
                       "after " + steps + costs;
    return;
  }
  if (end.termination == Termination::kNoConvergence) {
    return Fail(info, "LM did not converge in " + steps + costs + " (" + end.reason + ")", summary);
  }
  if (end.termination == Termination::kFailure) {
    return Fail(info, "LM failed after " + steps + " (" + end.reason + ")", summary);
  }
  summary->success = true;
  summary->message = std::string(info.name) + ": LM converged in " + steps + costs + " (" +
                     end.reason + "; Newton in the pixel residuals)";
}

}  // namespace

// RZ's solve: Levenberg-Marquardt on RzObjective's Newton matrix, with
// Ceres' LM rules (the region radius 1e4 at the start, 1e12 for a few steps
// from an optimum; a step taken when it achieves 1e-3 of the model's
// decrease; TrustRegion) and RunLevenbergMarquardt's tolerances (function
// 1e-12 relative, parameter 1e-12, gradient 1e-20) and messages. u holds
// the start and gets the end.
void RunRzNewton(const SolverOptions& options, const Problem& data, Unknowns* u,
                 SolverSummary* summary) {
  const MethodInfo info = Info(Method::kRZ);
  RzObjective objective(data, u->fit_board_scale);
  if (objective.corners() == 0) return Fail(info, "no view has board corners", summary);
  RzEnd end;
  double& cost = end.cost;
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
  TrustRegion region{options.accept_iteration_limit ? 1e12 : 1e4};
  int& iterations = end.iterations;
  int invalid_steps = 0;
  summary->initial_cost = cost;
  const auto stop = [&](Termination termination, const char* reason) {
    end.termination = termination;
    end.reason = reason;
  };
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
      stop(Termination::kConvergence, "gradient tolerance reached");
      break;
    }
    if (iterations >= options.max_iterations) break;
    ++iterations;
    Eigen::VectorXd step;
    bool valid = DampedNewtonStep(hessian, gradient, region.radius, &step);
    double candidate_cost = 0;
    Unknowns candidate;
    if (valid) {
      if (step.norm() <= kParameterTolerance * (RzObjective::Norm(*u) + kParameterTolerance)) {
        stop(Termination::kConvergence, "parameter tolerance reached");
        break;
      }
      candidate = RzObjective::Plus(*u, step);
      valid = objective.Evaluate(candidate, &candidate_cost, nullptr, nullptr);
    }
    if (!valid) {
      if (++invalid_steps >= kMaxInvalidSteps) {
        stop(Termination::kFailure, "too many consecutive invalid steps");
        break;
      }
      region.Shrink();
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
                  candidate_cost, step.norm(), region.radius);
    }
    if (std::abs(change) <= kFunctionTolerance * cost || settled) {
      if (change > 0) {
        *u = candidate;
        cost = candidate_cost;
      }
      stop(Termination::kConvergence, "function tolerance reached");
      break;
    }
    const double ratio = model > 0 ? change / model : -1.0;
    if (ratio > kMinRelativeDecrease) {
      *u = candidate;
      cost = candidate_cost;
      stale = true;  // evaluated at the next iteration, if there is one
      region.Grow(ratio);
    } else {
      region.Shrink();
      if (region.radius < kMinRadius) {
        stop(Termination::kConvergence, "minimum trust region radius reached");
        break;
      }
    }
  }
  WriteRzSummary(info, options, end, summary);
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

}  // namespace ceres_solver
}  // namespace rwhe
