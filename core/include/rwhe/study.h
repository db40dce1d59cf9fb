// Monte-Carlo studies under noise, the study's protocol
// (Ali et al. 2019, section 3.3): from one prepared problem (boards
// detected and the camera calibrated once, on the clean images), each trial
// adds Gaussian noise to the undistorted corner pixels, re-estimates every
// view's camera pose by PnP with the fixed camera, perturbs every robot pose
// by a fresh draw of the robot pose noise, runs the methods and scores each in
// its own form: e_rR, e_rt and rrmse on the trial's noisy inputs, e_aR and
// e_at against the ground truth. Nothing is decoded or written per trial.
//
// Trial t at level l draws its noise from NoiseRng(seed, l, t) alone, so a
// trial's outcome does not depend on the threads, the shard or the order in
// which trials run.
//
// The uncertainty check (StudyOptions::uncertainty): can a method's error
// bars be believed? Per trial k and unknown (X = tool_from_cam and
// Z = base_from_target, the truth GroundTruth's, Z's estimate the method's
// base_from_target or, for the AXXB methods, the chordal average):
//   d_k = the truth as a perturbation of the estimate, [theta; dt] with
//         theta = Log(R_est^T R_true) (deg, about the estimate's own axes)
//         and dt = t_true - t_est (mm): the convention of problem.h's
//         Uncertainty;
//   s_k = the 1-sigma the method gave in that trial: SigmaDegMm of its
//         MethodResult::uncertainty (its own Jacobian error bars when it has
//         them, else the jackknife of the leave-one-view-out folds).
// Over the n trials in which the method succeeded and gave error bars for
// that unknown, per component (rotation x y z, then translation x y z):
//   predicted_sigma = sqrt(mean_k s_k^2)           (RMS of the 1-sigmas)
//   empirical_sigma = sqrt(sum_k (d_k - mean d)^2 / (n - 1))  (the spread)
//   empirical_rms   = sqrt(mean_k d_k^2)           (spread and bias)
//   coverage95      = fraction of the 6 n pairs (k, component) with
//                     |d_k| < 1.96 s_k             (0.95 for honest bars)
// Bars that can be believed have predicted_sigma near empirical_rms and
// coverage95 near 0.95.
//
//   rwhe::StudyOptions o;
//   o.methods = rwhe::StudyMethods();
//   o.trials = 100;  o.pixel_sigmas = {0.25, 0.5};
//   o.robot_noise = rwhe::RobotPoseNoise::Study();
//   rwhe::StudyRun run = rwhe::RunStudy(prepared.problem, dataset.ground_truth, o);
//   rwhe::StudySummary s = rwhe::Summarize(run.samples[1], "ceres.rp1");  // level 1
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/noise.h"
#include "rwhe/pipeline.h"
#include "rwhe/problem.h"

namespace rwhe {

// The twelve methods of the study's tables, in the tables' order.
const std::vector<std::string>& StudyMethods();

// Where the robot pose noise N acts: on the left of base_from_tool (the
// study: a rotation about the base origin) or on its right (about the TCP).
enum class NoiseSide { kBase, kTool };
const char* NoiseSideName(NoiseSide side);  // "base" | "tool"
// A problem's robot pose `a` (the solvers' A_i) as measured under the noise
// draw n on `side` (NoisyProblem's rule): eye-in-hand n a (base) or a n
// (tool); eye-to-hand, a = tool_from_base, a inv(n) or inv(n) a.
Rigid NoisyRobotPose(const Rigid& a, const Rigid& n, Setup setup, NoiseSide side);

struct StudyOptions {
  std::vector<std::string> methods;
  int trials = 100;
  std::vector<double> pixel_sigmas = {0.0};
  RobotPoseNoise robot_noise;  // zero: robot poses exact
  NoiseSide noise_side = NoiseSide::kBase;
  Setup setup = Setup::kEyeInHand;  // how the problem's A_i relate to base_from_tool
  // Methods that model the robot pose noise (SolverOptions::robot_noise) are
  // given the model the trials draw from.
  bool tell_methods_the_noise = true;
  uint64_t seed = 1;
  int threads = 0;  // 0: every core
  // Runs the trials t with t % shard_count == shard_index (0-based).
  int shard_index = 0;
  int shard_count = 1;
  // The uncertainty check (above): sets run.holdout to kUncertainty, so that
  // the methods without error bars of their own get the jackknife of
  // leave-one-view-out folds (run.max_folds of them, 0: one per view), at
  // one solve per fold and trial for those methods.
  bool uncertainty = false;
  // With `uncertainty`: every method's folds run (kAll), so every method's
  // error bars are its jackknife, the ones calibrate prints.
  bool jackknife_all = false;
  RunOptions run;
  ProgressFn progress;  // ("trials", done, total), from one thread at a time
  // "" when valid, else a message naming the option; among them a run whose
  // outcomes would not fit in this machine's memory (StudyMemoryBytes).
  std::string Check() const;
};

// What RunStudy holds for `options` until its end (every trial's outcome per
// method and level, kept for the medians, with the JSON of a shard's
// samples), bytes: an estimate from trials x levels x methods, so that a run
// that cannot fit is refused before it starts rather than ending in
// std::bad_alloc after hours.
double StudyMemoryBytes(const StudyOptions& options);

// "" unless options.pixel_sigmas has a level above 0 and `clean` has no
// image corners (camera poses only), where pixel noise cannot be applied
// (every such level would repeat the robot-noise-only one); RunStudy
// refuses it.
std::string PixelNoiseProblem(const Problem& clean, const StudyOptions& options);

// One unknown in one trial of the uncertainty check: the error d_k and the
// predicted 1-sigma s_k (above), [rotation deg x y z, translation mm x y z],
// and where s_k came from.
struct ErrorAndSigma {
  Vec6 error = Vec6::Zero();
  Vec6 sigma = Vec6::Zero();
  UncertaintySource source = UncertaintySource::kJacobian;
};

// One method's outcome in one trial.
struct TrialOutcome {
  int trial = 0;
  bool ok = false;
  std::string failure;  // why not ok
  Metrics metrics;      // in the method's own form, with e_aR / e_at when there is a truth
  // The method's solve and its held-out folds, if any (not part of any
  // output that must be reproducible).
  double time_ms = 0.0;
  // StudyOptions::uncertainty, with a truth, in an ok trial whose method gave
  // error bars for the unknown.
  std::optional<ErrorAndSigma> tool_from_cam;
  std::optional<ErrorAndSigma> base_from_target;
};

// The outcomes of one level: per method, in trial order.
using LevelSamples = std::map<std::string, std::vector<TrialOutcome>>;

struct StudyRun {
  std::vector<LevelSamples> samples;  // one per pixel sigma
  std::map<std::string, Formulation> forms;
  // Where the time went (varies from run to run): the noisy problems (noise
  // and PnP), in CPU ms summed over trials, and the wall time of the trials.
  double noise_ms = 0.0;
  double wall_s = 0.0;
};

// The noisy problem of one trial (pixels, PnP poses and robot poses
// perturbed), drawn from `rng`. Views whose PnP fails keep their clean pose.
Problem NoisyProblem(const Problem& clean, double pixel_sigma, const StudyOptions& options,
                     NoiseRng* rng);

// Runs one trial of level `level` (pixel sigma options.pixel_sigmas[level]).
// *noise_ms (when given) gets the time spent making the noisy problem.
std::map<std::string, TrialOutcome> RunTrial(const Problem& clean,
                                             const std::optional<GroundTruth>& truth,
                                             const StudyOptions& options, int level, int trial,
                                             double* noise_ms = nullptr);

// Every trial of the shard at every level, in parallel (OpenMP).
StudyRun RunStudy(const Problem& clean, const std::optional<GroundTruth>& truth,
                  const StudyOptions& options);

// Statistics of one metric over the ok trials (NaN values left out).
struct Stat {
  int n = 0;
  double mean = kNaN, median = kNaN, std = kNaN, p5 = kNaN, p95 = kNaN;
};
Stat Statistics(std::vector<double> values);

struct StudySummary {
  int ok = 0;
  int failed = 0;
  std::map<std::string, int> failures;  // reason -> count
  Stat e_rR_deg, e_rt_mm, rrmse_px, e_aR_deg, e_at_mm;
};
StudySummary Summarize(const std::vector<TrialOutcome>& outcomes);

// The uncertainty check of one unknown over a level's trials (definitions
// above); n = 0 and NaN everywhere when no trial gave error bars for it.
struct UncertaintyCheck {
  int n = 0;
  Vec6 predicted_sigma = Vec6::Constant(kNaN);
  Vec6 empirical_sigma = Vec6::Constant(kNaN);
  Vec6 empirical_rms = Vec6::Constant(kNaN);
  double coverage95 = kNaN;
  std::map<UncertaintySource, int> sources;  // trials per source of the error bars
};
enum class Unknown { kToolFromCam, kBaseFromTarget };
UncertaintyCheck CheckUncertainty(const std::vector<TrialOutcome>& outcomes, Unknown unknown);

// The truth as a perturbation of the estimate, in deg and mm (d_k above).
Vec6 ErrorDegMm(const Rigid& estimate, const Rigid& truth);

}  // namespace rwhe
