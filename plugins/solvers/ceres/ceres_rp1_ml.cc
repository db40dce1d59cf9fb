// rp1_ml (not in the study) is the maximum-likelihood form of rp1 under the
// study's robot pose noise (rwhe/noise.h): each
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
#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "ceres_costs.h"
#include "ceres_solver_internal.h"
#include "rwhe/solver.h"

namespace rwhe {
namespace ceres_solver {

namespace {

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

// rp1_ml's problem at one pixel sigma: X, Z (and the board scale) of u,
// and n[i], view i's N_i, for every view with corners (their residual
// blocks, the view's pixels then its prior, in view order; block_views gets
// the view of each). Returns the Schur ordering, the N_i eliminated first.
std::shared_ptr<ceres::ParameterBlockOrdering> AddNoiseMlCosts(
    const Problem& data, const NoisePrior& prior, bool inverse, double sigma_px, Unknowns* u,
    std::vector<Vec6>* n, ceres::Problem* problem, std::vector<int>* block_views) {
  const std::vector<int> fixed_axes = prior.FixedAxes();
  const Vec6 inv_sigma = prior.InverseSigma();
  AddRigidBlock(u->q_x, u->t_x, problem);
  AddRigidBlock(u->q_z, u->t_z, problem);
  if (u->fit_board_scale) problem->AddParameterBlock(u->board_scale, 1);
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (double* global : WithBoardScale({u->q_x, u->t_x, u->q_z, u->t_z}, u)) {
    ordering->AddElementToGroup(global, 1);
  }
  for (size_t i = 0; i < data.views.size(); ++i) {
    const View& v = data.views[i];
    if (v.corner_ids.empty()) continue;
    double* n_i = (*n)[i].data();
    problem->AddResidualBlock(
        ceres_costs::NewNoisyRobotReprojectionCost(data.camera->K, v.base_from_tool,
                                                   Corners{v.target_points, v.pixels}, inverse,
                                                   sigma_px, u->fit_board_scale),
        nullptr, WithBoardScale({u->q_x, u->t_x, u->q_z, u->t_z, n_i}, u));
    problem->AddResidualBlock(ceres_costs::NewRobotNoisePrior(prior.mean, inv_sigma), nullptr, n_i);
    if (block_views) block_views->insert(block_views->end(), 2, static_cast<int>(i));
    if (fixed_axes.size() == 6) {
      problem->SetParameterBlockConstant(n_i);
    } else if (!fixed_axes.empty()) {
      problem->SetManifold(n_i, new ceres::SubsetManifold(6, fixed_axes));
    }
    ordering->AddElementToGroup(n_i, 0);
  }
  return ordering;
}

// The N_i to start from: options.initial's, or the prior's mean.
std::vector<Vec6> StartCorrections(const SolverOptions& options, const Problem& data,
                                   const NoisePrior& prior) {
  std::vector<Vec6> n(data.views.size(), prior.mean);
  if (options.initial->robot_pose_corrections.size() == n.size()) {
    n = options.initial->robot_pose_corrections;  // a warm start (the held-out folds)
  }
  return n;
}

// "" when options.robot_noise is absent or valid, else the failure's text.
std::string RobotNoiseProblem(const SolverOptions& options) {
  if (!options.robot_noise) return "";
  const std::string why = options.robot_noise->Check();
  return why.empty() ? "" : "invalid robot_noise: " + why;
}

// Each view's pixel residuals at sigma_px 1 (none for a view without
// corners): the rounds' sigma_px comes from their squares.
std::vector<std::optional<ceres_costs::NoisyRobotReprojectionCost>> UnitPixelCosts(
    const Problem& data, bool inverse) {
  std::vector<std::optional<ceres_costs::NoisyRobotReprojectionCost>> pixel_costs(
      data.views.size());
  for (size_t i = 0; i < data.views.size(); ++i) {
    const View& v = data.views[i];
    if (v.corner_ids.empty()) continue;
    pixel_costs[i].emplace(data.camera->K, v.base_from_tool, Corners{v.target_points, v.pixels},
                           inverse, 1.0);
  }
  return pixel_costs;
}

// The summary of rp1_ml's rounds from the last one's: iterations over all,
// the initial guess's cost in the last round's weights, and the sigma_px
// trail.
void WriteNoiseMlSummary(const MethodInfo& info, const SolverOptions& options,
                         const SolverSummary& round, int iterations, double initial_squares,
                         const std::vector<double>& sigmas, bool settled,
                         const std::vector<Vec6>& n, SolverSummary* summary) {
  // The initial guess's cost (N_i at the prior's mean, so its prior terms
  // vanish) in the last round's weights, comparable with its final cost.
  const double last_sigma = sigmas[sigmas.size() - 2];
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

}  // namespace

bool BuildNoiseMlProblem(const SolverOptions& options, const Problem& data, Unknowns* u,
                         std::vector<Vec6>* n, ceres::Problem* problem,
                         std::vector<int>* block_views, SolverSummary* summary) {
  const MethodInfo info = Info(Method::kRP1ML);
  if (!options.pixel_sigma) {
    Fail(info, "the problem of one round needs the pixel sigma (SolverOptions::pixel_sigma)",
         summary);
    return false;
  }
  if (const std::string why = RobotNoiseProblem(options); !why.empty()) {
    Fail(info, why, summary);
    return false;
  }
  const NoisePrior prior = PriorOf(options);
  *n = StartCorrections(options, data, prior);
  AddNoiseMlCosts(data, prior, options.robot_noise_inverse, *options.pixel_sigma, u, n, problem,
                  block_views);
  return true;
}

// rp1_ml (see the top of this file): rounds of LM, each with a fixed
// sigma_px, re-estimated after each; one round when options.pixel_sigma
// gives it. u holds the start and gets the end; *sigma_px the last round's.
void RunRobotNoiseMl(const SolverOptions& options, const Problem& data, Unknowns* u,
                     SolverSummary* summary,
                     std::optional<Uncertainty>* uncertainty /* null: none wanted */,
                     double* sigma_px_out, std::vector<Vec6>* corrections_out) {
  const MethodInfo info = Info(Method::kRP1ML);
  if (const std::string why = RobotNoiseProblem(options); !why.empty()) {
    return Fail(info, why, summary);
  }
  const NoisePrior prior = PriorOf(options);
  const std::vector<int> fixed_axes = prior.FixedAxes();
  const bool inverse = options.robot_noise_inverse;

  size_t views_with_corners = 0;
  for (const View& v : data.views) views_with_corners += v.corner_ids.empty() ? 0 : 1;
  if (views_with_corners == 0) return Fail(info, "no view has board corners", summary);
  const size_t ml_parameters =
      12 + (u->fit_board_scale ? 1 : 0) + (6 - fixed_axes.size()) * views_with_corners;

  const std::vector<std::optional<ceres_costs::NoisyRobotReprojectionCost>> pixel_costs =
      UnitPixelCosts(data, inverse);
  std::vector<Vec6> n = StartCorrections(options, data, prior);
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
    std::shared_ptr<ceres::ParameterBlockOrdering> ordering =
        AddNoiseMlCosts(data, prior, inverse, sigma_px, &next, &n_next, &problem, nullptr);
    round = SolverSummary();
    // Every round after the first starts at the previous one's optimum
    // under weights a few percent to a factor ~16 apart: Gauss-Newton from
    // there (kuka_1: 5, 3, 2, 2 iterations where Ceres' default start took
    // 5, 8, 9, 8; X and Z within 5e-10 m, 310 -> 138 ms).
    RunLevenbergMarquardt(info, options, &problem, &round, std::move(ordering), sigmas.size() > 1);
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

  *sigma_px_out = sigmas[sigmas.size() - 2];
  *corrections_out = n;
  WriteNoiseMlSummary(info, options, round, iterations, initial_squares, sigmas, settled, n,
                      summary);
}

}  // namespace ceres_solver
}  // namespace rwhe
