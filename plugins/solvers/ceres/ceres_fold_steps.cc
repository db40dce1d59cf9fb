// The held-out folds of rp1, rp1k and rp1_ml by their plan (rwhe/holdout.h:
// one Gauss-Newton step from the full estimate) without a Ceres solve per
// fold. Their residual blocks are per view, so at the full estimate theta
// the Gauss-Newton system of the fold without views F is the full data's
// less those views' shares:
//   (sum_{v not in F} J_v^T J_v) delta = -sum_{v not in F} J_v^T r_v,
// J_v, r_v view v's rows (rp1_ml: its pixels and its N_i's prior; the
// columns of the N_i of views in F are then empty and dropped). Prepare
// evaluates the Jacobian once, at theta, and keeps each view's J_v^T J_v and
// J_v^T r_v over the columns it touches; a fold sums them, solves by
// Cholesky and moves theta by delta through the blocks' manifolds. That is
// the step LM's one capped iteration took (Ceres' LM from a radius of 1e12
// regularises J^T J by 1e-12 of its diagonal, the only difference; a step
// it would have refused, a cost increase, is taken here), at one Jacobian
// evaluation for all folds instead of a problem, two cost evaluations and
// a Jacobian per fold. Measured on kuka_1's 10 folds (bench_folds, CPU,
// load 4): rp1 75 -> 10 ms, rp1k 106 -> 18 ms, rp1_ml 120 -> 18 ms; fold X
// and Z within 3e-10 rad and 1.2e-9 m of the capped LM's, held-out error
// and jackknife sigmas unchanged (tests/ceres_fold_steps_test.cc).
//
// The replica declines (the folds then run through the method) unless the
// fold plan is one step with the iteration limit accepted, and it declines
// a fold whose normal equations do not factor or whose step is not finite.
#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "ceres_costs.h"
#include "ceres_solver_internal.h"
#include "rwhe/fold_replica.h"
#include "rwhe/solver.h"

namespace rwhe {
namespace ceres_solver {
namespace {

// A free parameter block of the problem: its place in the tangent vector
// and how a step moves it.
struct FreeBlock {
  double* values = nullptr;  // in the replica's Unknowns or corrections
  int ambient = 0, tangent = 0, column = 0;
  bool quaternion = false;  // EigenQuaternionManifold; else the step adds
};

// One view's share of the normal equations over the columns it touches.
struct ViewShare {
  std::vector<int> columns;  // ascending
  Eigen::MatrixXd jtj;       // columns x columns
  Eigen::VectorXd jtr;
};

template <Method kMethod>
class GaussNewtonFolds final : public FoldReplica {
 public:
  bool Prepare(const Problem& problem, const Estimate& /*full*/, const SolverOptions& options,
               std::string* note) override {
    const MethodInfo info = Info(kMethod);
    if (options.max_iterations != 1 || !options.accept_iteration_limit || !options.initial) {
      *note = "not one capped step from the full estimate: the method's own folds";
      return false;
    }
    data_ = &problem;
    u_ = StartUnknowns(options, problem);
    ceres::Problem ceres_problem;
    std::vector<int> block_views;
    SolverSummary summary;
    const bool built = kMethod == Method::kRP1ML
                           ? BuildNoiseMlProblem(options, problem, &u_, &corrections_,
                                                 &ceres_problem, &block_views, &summary)
                           : BuildProblem(kMethod, options, problem, &u_, &camera_model_,
                                          &ceres_problem, &block_views, &summary);
    if (!built) {
      *note = summary.message;
      return false;
    }
    std::vector<ceres::ResidualBlockId> residual_blocks;
    ceres_problem.GetResidualBlocks(&residual_blocks);
    if (residual_blocks.size() != block_views.size()) {
      *note = std::string(info.name) + ": residual blocks not per view";
      return false;
    }
    // The free blocks in the problem's order, and their tangent columns.
    std::vector<double*> all;
    ceres_problem.GetParameterBlocks(&all);
    ceres::Problem::EvaluateOptions evaluate;
    evaluate.residual_blocks = residual_blocks;
    for (double* b : all) {
      if (ceres_problem.IsParameterBlockConstant(b)) continue;
      FreeBlock f;
      f.values = b;
      f.ambient = ceres_problem.ParameterBlockSize(b);
      f.tangent = ceres_problem.ParameterBlockTangentSize(b);
      f.column = columns_;
      f.quaternion = dynamic_cast<const ceres::EigenQuaternionManifold*>(
                         ceres_problem.GetManifold(b)) != nullptr;
      columns_ += f.tangent;
      blocks_.push_back(f);
      evaluate.parameter_blocks.push_back(b);
    }
    std::vector<double> residuals;
    ceres::CRSMatrix jacobian;
    if (!ceres_problem.Evaluate(evaluate, nullptr, &residuals, nullptr, &jacobian) ||
        jacobian.num_cols != columns_) {
      *note = std::string(info.name) + ": the Jacobian at the full estimate cannot be evaluated";
      return false;
    }
    // Each view's rows, block by block.
    shares_.assign(problem.views.size(), ViewShare());
    std::vector<std::vector<int>> rows(problem.views.size());
    for (size_t b = 0, row = 0; b < residual_blocks.size(); ++b) {
      const int m =
          ceres_problem.GetCostFunctionForResidualBlock(residual_blocks[b])->num_residuals();
      for (int k = 0; k < m; ++k) rows[block_views[b]].push_back(static_cast<int>(row++));
    }
    std::vector<int> local(columns_, -1);  // column -> index in the view's share
    for (size_t v = 0; v < rows.size(); ++v) {
      ViewShare& share = shares_[v];
      for (int r : rows[v]) {
        for (int a = jacobian.rows[r]; a < jacobian.rows[r + 1]; ++a) {
          if (local[jacobian.cols[a]] < 0) {
            local[jacobian.cols[a]] = 0;
            share.columns.push_back(jacobian.cols[a]);
          }
        }
      }
      std::sort(share.columns.begin(), share.columns.end());
      for (size_t k = 0; k < share.columns.size(); ++k) {
        local[share.columns[k]] = static_cast<int>(k);
      }
      const int n = static_cast<int>(share.columns.size());
      share.jtj = Eigen::MatrixXd::Zero(n, n);
      share.jtr = Eigen::VectorXd::Zero(n);
      for (int r : rows[v]) {
        for (int a = jacobian.rows[r]; a < jacobian.rows[r + 1]; ++a) {
          const int ca = local[jacobian.cols[a]];
          const double va = jacobian.values[a];
          share.jtr(ca) += va * residuals[r];
          for (int b = a; b < jacobian.rows[r + 1]; ++b) {
            const int cb = local[jacobian.cols[b]];
            share.jtj(std::max(ca, cb), std::min(ca, cb)) += va * jacobian.values[b];
          }
        }
      }
      share.jtj.triangularView<Eigen::StrictlyUpper>() = share.jtj.transpose();
      for (int c : share.columns) local[c] = -1;
    }
    *note =
        "each fold 1 Gauss-Newton step from the full estimate, from the full data's "
        "per-view normal equations";
    return true;
  }

  bool Solve(const std::vector<char>& keep, Estimate* estimate, std::string* why) const override {
    Eigen::MatrixXd jtj = Eigen::MatrixXd::Zero(columns_, columns_);
    Eigen::VectorXd jtr = Eigen::VectorXd::Zero(columns_);
    int views = 0;
    for (size_t v = 0; v < shares_.size(); ++v) {
      if (!keep[v]) continue;
      views += data_->views[v].corner_ids.empty() ? 0 : 1;
      const ViewShare& share = shares_[v];
      for (size_t a = 0; a < share.columns.size(); ++a) {
        jtr(share.columns[a]) += share.jtr(a);
        for (size_t b = 0; b < share.columns.size(); ++b) {
          jtj(share.columns[a], share.columns[b]) += share.jtj(a, b);
        }
      }
    }
    if (views < 3) {
      *why = "fewer than 3 views with corners";
      return false;
    }
    // The columns the fold's views touch (the left-out views' N_i drop out).
    std::vector<int> used;
    for (int c = 0; c < columns_; ++c) {
      if (jtj(c, c) > 0) used.push_back(c);
    }
    const int n = static_cast<int>(used.size());
    Eigen::MatrixXd a(n, n);
    Eigen::VectorXd b(n);
    for (int i = 0; i < n; ++i) {
      b(i) = -jtr(used[i]);
      for (int j = 0; j < n; ++j) a(i, j) = jtj(used[i], used[j]);
    }
    const Eigen::LLT<Eigen::MatrixXd> llt(a);
    if (llt.info() != Eigen::Success) {
      *why = "the fold's normal equations do not factor";
      return false;
    }
    Eigen::VectorXd delta = Eigen::VectorXd::Zero(columns_);
    const Eigen::VectorXd step = llt.solve(b);
    if (!step.allFinite()) {
      *why = "the fold's Gauss-Newton step is not finite";
      return false;
    }
    for (int i = 0; i < n; ++i) delta(used[i]) = step(i);
    // theta moved by delta: the blocks in u_ (X, Z, the board scale, the
    // camera), on a copy; the N_i are not part of the estimate.
    Unknowns u = u_;
    const auto* base = reinterpret_cast<const char*>(&u_);
    for (const FreeBlock& f : blocks_) {
      const auto* at = reinterpret_cast<const char*>(f.values);
      if (at < base || at >= base + sizeof(Unknowns)) continue;  // an N_i
      double* out = reinterpret_cast<double*>(reinterpret_cast<char*>(&u) + (at - base));
      const double* d = delta.data() + f.column;
      if (f.quaternion) {
        ceres::EigenQuaternionManifold().Plus(f.values, d, out);
      } else {
        for (int k = 0; k < f.ambient; ++k) out[k] = f.values[k] + d[k];
      }
    }
    SolverSummary summary;
    if (!WriteResult(kMethod, u, camera_model_, *data_, estimate, &summary)) {
      *why = summary.message;
      return false;
    }
    return true;
  }

 private:
  const Problem* data_ = nullptr;
  Unknowns u_{};
  CameraModel camera_model_;
  std::vector<Vec6> corrections_;
  std::vector<FreeBlock> blocks_;
  int columns_ = 0;
  std::vector<ViewShare> shares_;
};

}  // namespace
}  // namespace ceres_solver

RWHE_REGISTER_FOLD_REPLICA(ceres_solver::GaussNewtonFolds<ceres_solver::Method::kRP1>, "ceres.rp1");
RWHE_REGISTER_FOLD_REPLICA(ceres_solver::GaussNewtonFolds<ceres_solver::Method::kRP1K>,
                           "ceres.rp1k");
RWHE_REGISTER_FOLD_REPLICA(ceres_solver::GaussNewtonFolds<ceres_solver::Method::kRP1ML>,
                           "ceres.rp1_ml");

}  // namespace rwhe
