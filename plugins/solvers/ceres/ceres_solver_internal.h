// What the Ceres methods' files share (ceres_solvers.cc is the plugin and
// its method table; ceres_rz.cc, ceres_rp1_ml.cc and ceres_uncertainty.cc
// hold rz's Newton solve, rp1_ml's rounds and the Jacobian covariance;
// ceres_fold_steps.cc the held-out folds' Gauss-Newton steps). Not a public
// header: the tests see ceres_costs.h only.
#pragma once

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ceres_costs.h"
#include "rwhe/solver.h"

namespace rwhe {
namespace ceres_solver {

using ceres_costs::Aggregation;
using ceres_costs::CameraModel;
using ceres_costs::Corners;
using ceres_costs::Residual;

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

// The unknowns as Ceres parameter blocks.
struct Unknowns {
  double q_x[4], t_x[3];  // X = tool_from_cam: Eigen quaternion (x, y, z, w), metres
  double q_z[4], t_z[3];  // Z = base_from_target
  double intrinsics[4];   // rp1k: fx, fy, cx, cy divided by CameraModel::f0
  double dist[5];         // rp1k: k1 k2 p1 p2 k3
  // SolverOptions::fit_board_scale: the board scale s is a parameter block
  // of every residual (see the top of ceres_solvers.cc).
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

MethodInfo Info(Method method);

// X's (q_x, t_x) or Z's blocks: the quaternion on Ceres' EigenQuaternionManifold.
void AddRigidBlock(double* q, double* t, ceres::Problem* problem);

// A failed summary with "name: why".
void Fail(const MethodInfo& info, const std::string& why, SolverSummary* summary);

// v with `digits` significant digits.
std::string Sci(double v, int digits = 3);

// Runs Levenberg-Marquardt (ceres_solvers.cc); fills the summary (success
// only on convergence to a finite cost, or at the iteration limit when
// options.accept_iteration_limit). With a Schur ordering (group 0
// eliminated first), DENSE_SCHUR. from_optimum: the start is (next to) an
// optimum, LM starts as Gauss-Newton.
bool RunLevenbergMarquardt(const MethodInfo& info, const SolverOptions& options,
                           ceres::Problem* problem, SolverSummary* summary,
                           std::shared_ptr<ceres::ParameterBlockOrdering> schur_ordering = nullptr,
                           bool from_optimum = false);

// The parameter blocks of a reprojection cost: `blocks`, then the board
// scale when it is fitted.
std::vector<double*> WithBoardScale(std::vector<double*> blocks, Unknowns* u);

// rp1's per-view costs (log_cosh: rz's residuals log cosh(e) instead).
// Returns the number of corners.
// block_views (may be null) gets the view index of each block added.
size_t AddViewReprojectionCosts(const Problem& data, bool log_cosh, Unknowns* u,
                                ceres::Problem* problem, std::vector<int>* block_views = nullptr);

// The unknowns at options.initial (Z: its chordal average where the
// initial guess has none; the board scale when fitted).
Unknowns StartUnknowns(const SolverOptions& options, const Problem& data);

// The problem a method's LM solves (not rz's, not rp1_ml's), on u (the
// start; for rp1k *camera_model is filled): what SolveMethod minimises.
// block_views (may be null) gets the view index of each residual block, in
// their order, for the methods whose blocks are per view (rp1, rp1k).
// False, with the summary's message, when it cannot be built.
bool BuildProblem(Method method, const SolverOptions& options, const Problem& data, Unknowns* u,
                  CameraModel* camera_model, ceres::Problem* problem, std::vector<int>* block_views,
                  SolverSummary* summary);

// The estimate from solved unknowns (X, Z, the board scale, rp1k's camera),
// checked; false with the summary's message when they are not valid.
bool WriteResult(Method method, const Unknowns& u, const CameraModel& camera_model,
                 const Problem& data, Estimate* estimate, SolverSummary* summary);

// sigma^2 (J^T J)^-1 of X (and of Z with with_z) at the problem's current
// point (ceres_uncertainty.cc).
std::optional<Uncertainty> JacobianUncertainty(ceres::Problem* problem, const Unknowns& u,
                                               bool with_z, bool residual_variance);

// rz (ceres_rz.cc): its damped Newton solve from u (which gets the end),
// and its covariance at u.
void RunRzNewton(const SolverOptions& options, const Problem& data, Unknowns* u,
                 SolverSummary* summary);
std::optional<Uncertainty> RzUncertainty(const Problem& data, const Unknowns& u);

// rp1_ml (ceres_rp1_ml.cc): its rounds from u (which gets the end);
// *sigma_px_out the last round's pixel sigma, *corrections_out the N_i.
void RunRobotNoiseMl(const SolverOptions& options, const Problem& data, Unknowns* u,
                     SolverSummary* summary,
                     std::optional<Uncertainty>* uncertainty /* null: none wanted */,
                     double* sigma_px_out, std::vector<Vec6>* corrections_out);
// rp1_ml's problem of one round at options.pixel_sigma (required) from
// options.initial: u's X, Z and *n, the N_i (from
// initial->robot_pose_corrections, else the prior's mean); block_views as
// BuildProblem's (two blocks per view: its pixels, its prior).
bool BuildNoiseMlProblem(const SolverOptions& options, const Problem& data, Unknowns* u,
                         std::vector<Vec6>* n, ceres::Problem* problem,
                         std::vector<int>* block_views, SolverSummary* summary);

}  // namespace ceres_solver
}  // namespace rwhe
