// bench_plan: pose sets planned by rwhe::PlanPoses (rwhe/sim/plan.h) against
// random poses from the same reach and against easy_handeye's pattern, under
// the study's noise, by the error of ceres.rp1's X (issue 25).
//
//   bench_plan                              (N = 6, 10, 15; 100 seeds each)
//   bench_plan --views 10 --seeds 20 --mc 200
//   bench_plan --decompose                  (predicted variance by source, floor)
//   bench_plan --next-bench                 (plan --next on sim_chessboard's first 5 views)
//   --no-refine, --single-start, --random-starts K: the planner's parts, for ablations
//   (N = 10, seeds 1-10, predicted trace mm^2: all 0.181; --no-refine 0.186;
//   --single-start 0.258; both 0.422; --random-starts 16 0.181 at 5x the CPU)
//
// The scene is make_dataset's default eye-in-hand one (rwhe::GeneratorOptions:
// 1024 x 768 camera, f = 900 px, without its lens distortion; a 9 x 6
// chessboard of 30 mm; camera 0.35-0.6 m from the board, tilt up to 35 deg,
// roll up to 45 deg, every corner 20 px inside the image). For each N and
// seed s:
//  - planned: PlanPoses with seed s (1500 candidates from the reach);
//  - random: the first N poses of the sampler with seed s that show the
//    whole board (make_dataset's own poses);
//  - pattern: easy_handeye's (rqt_easy_handeye, rqt_calibrationmovements.py,
//    CalibrationMovements.compute_poses_around_current_state): from a start
//    pose, the tool turned about its own x, y, z axes by +-a, then by +-a/2
//    (interleaved: +x, -x, +y, -y, +z, -z), then moved along the base's x by
//    +-t/2, y by +-t and z by +t/3: 17 poses, the first N of them that show
//    the whole board. easy_handeye's defaults are a = 25 deg, t = 0.1 m; at
//    25 deg only 6 of the 17 keep this scene's board in view, so a is 15 deg
//    here (--pattern-deg; the "+-15 to 30 deg"). The start pose: the
//    camera looking straight at the board's centre from the middle distance
//    (0.475 m), its image axes along the board's. The same poses every seed.
// Each set's problem gets one draw of the noise (seed s): 0.5 px on every
// corner, the board poses by PnP, and the study's robot pose noise
// (noise_model.md) on the base side. ceres.rp1 (from rwhe.park) solves it,
// and e_at / e_aR of X against the truth are kept. Printed per N and set:
// the median and 95th percentile, and the planned set's ratios.
//
// --mc M: for the planned set of N = --views and seed 1, M noise draws: the
// spread of rp1's X (its 6 tangent components, problem.h's convention)
// against the predicted sigma (PosePrediction).
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/noise.h"
#include "rwhe/pipeline.h"
#include "rwhe/sim/plan.h"
#include "rwhe/study.h"
#include "tool_main.h"

namespace {

using rwhe::PlannedPose;
using rwhe::Rigid;
using rwhe::Vec3;

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double at = q * (v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(at));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (at - lo) * (v[hi] - v[lo]);
}

// Rotation about a unit axis by `deg` degrees.
rwhe::Mat3 Turn(const Vec3& axis, double deg) {
  return Eigen::AngleAxisd(rwhe::Rad(deg), axis).toRotationMatrix();
}

// easy_handeye's 17 poses around the start pose (see the top of the file).
std::vector<PlannedPose> EasyHandeyePattern(const rwhe::GeneratorOptions& scene, double angle_deg,
                                            double translation_m) {
  const Vec3 centre(0.5 * (scene.board.cols - 1) * scene.board.square_size,
                    0.5 * (scene.board.rows - 1) * scene.board.square_size, 0.0);
  const double distance = 0.5 * (scene.min_distance + scene.max_distance);
  // Camera axes along the board's, optical axis +z into the board (the
  // board's z points away from the camera).
  const Rigid target_from_cam =
      rwhe::MakeRigid(rwhe::Mat3::Identity(), Vec3(centre - Vec3(0, 0, distance)));
  const Rigid start = rwhe::RobotPose(scene.setup, scene.x, scene.z, target_from_cam.inverse());
  std::vector<Rigid> tool;
  for (double scale : {1.0, 0.5}) {
    for (int axis = 0; axis < 3; ++axis) {
      for (double sign : {1.0, -1.0}) {
        Rigid t = start;
        t.linear() = start.linear() * Turn(Vec3::Unit(axis), sign * scale * angle_deg);
        tool.push_back(t);
      }
    }
  }
  const double moves[5][3] = {{translation_m / 2, 0, 0},
                              {-translation_m / 2, 0, 0},
                              {0, translation_m, 0},
                              {0, -translation_m, 0},
                              {0, 0, translation_m / 3}};
  for (const auto& m : moves) {
    Rigid t = start;
    t.translation() += Vec3(m[0], m[1], m[2]);
    tool.push_back(t);
  }
  std::vector<PlannedPose> out;
  for (const Rigid& base_from_tool : tool) {
    out.push_back(
        {base_from_tool, rwhe::CamFromTarget(scene.setup, scene.x, scene.z, base_from_tool)});
  }
  return out;
}

// The first n poses that show the whole board.
std::vector<PlannedPose> Visible(const rwhe::GeneratorOptions& scene,
                                 const std::vector<PlannedPose>& poses, size_t n) {
  std::vector<PlannedPose> out;
  for (const PlannedPose& p : poses) {
    if (out.size() == n) break;
    if (rwhe::BoardFullyVisible(scene.camera, scene.board, p.cam_from_target, scene.edge_margin)) {
      out.push_back(p);
    }
  }
  return out;
}

struct Errors {
  std::vector<double> at_mm, ar_deg;
  std::vector<double> predicted_mm;  // sqrt of the predicted trace of X's translation covariance
  int failed = 0;
};

// ceres.rp1's (solver "rp1") or ceres.rp1_ml's ("ml": the pixel sigma held
// at `noise`'s, its robot noise as the prior with zero means) estimate on
// p, from rwhe.park's X (the chain's zc2 start stalls at its n(E) kink on a
// few planned sets, LM's 1000 iterations); nullopt when a method failed.
std::optional<rwhe::Estimate> SolveFromPark(const rwhe::Problem& p, const rwhe::GroundTruth& truth,
                                            const std::string& solver, const rwhe::PlanNoise& noise,
                                            rwhe::Metrics* metrics) {
  const rwhe::MethodResult park = rwhe::RunMethod("rwhe.park", p, truth);
  if (park.status != rwhe::MethodStatus::kOk) return std::nullopt;
  rwhe::SolverOptions o;
  o.initial = park.estimate;
  o.initial->base_from_target = rwhe::AverageBaseFromTarget(p, park.estimate->tool_from_cam);
  if (solver == "ml") {
    o.pixel_sigma = noise.pixel_sigma;
    rwhe::RobotPoseNoise prior = noise.robot_noise;
    prior.rot_mean_deg.setZero();
    prior.trans_mean_m.setZero();
    o.robot_noise = prior;
  }
  const rwhe::MethodResult r =
      rwhe::RunMethod(solver == "ml" ? "ceres.rp1_ml" : "ceres.rp1", p, truth, o);
  if (r.status != rwhe::MethodStatus::kOk) return std::nullopt;
  if (metrics) *metrics = r.OwnMetrics();
  return r.estimate;
}

// One noise draw on the set, ceres.rp1's estimate (nullopt when it failed).
std::optional<rwhe::Estimate> SolveNoisy(const rwhe::GeneratorOptions& scene,
                                         const std::vector<PlannedPose>& poses,
                                         const rwhe::StudyOptions& noise, double pixel_sigma,
                                         uint64_t seed, rwhe::Metrics* metrics) {
  rwhe::NoiseRng rng(seed, 25, 0);
  const rwhe::Problem noisy =
      rwhe::NoisyProblem(rwhe::ProblemAtPoses(scene, poses), pixel_sigma, noise, &rng);
  rwhe::PlanNoise plan_noise;
  plan_noise.pixel_sigma = pixel_sigma;
  return SolveFromPark(noisy, {scene.x, scene.z}, "rp1", plan_noise, metrics);
}

// The predicted trace of X's translation covariance split into its sources
// (the sandwich is linear in the noise's covariance, so the parts add):
// pixel noise, the robot's translation noise, its orientation noise; for
// the planned, random and pattern sets, and for sets planned against one
// source alone (pixel-only: the pixel noise, robot-only: the robot's, trans-
// only: its translation noise). Since every set's total is its pixel part
// plus its robot part, no set in the reach has a total below the
// pixel-only plan's pixel part plus the robot-only plan's robot part (the
// floor; to the planner's own optimality).
int Decompose(const rwhe::GeneratorOptions& scene, const rwhe::PlanNoise& noise,
              const std::vector<int>& views, int seeds, const rwhe::PlanOptions& base,
              const std::vector<PlannedPose>& pattern_all) {
  rwhe::PlanNoise pixel = noise, robot = noise, trans = noise, rot = noise;
  pixel.robot_noise = rwhe::RobotPoseNoise();
  robot.pixel_sigma = trans.pixel_sigma = rot.pixel_sigma = 0;
  trans.robot_noise.rot_sigma_deg.setZero();
  rot.robot_noise.trans_sigma_m.setZero();
  std::printf("predicted X translation variance by source, median over %d seeds (mm^2)\n", seeds);
  std::printf("  %3s %-12s %9s %9s %9s %9s %9s\n", "N", "set", "total", "pixel", "r.trans", "r.rot",
              "sqrt tot");
  constexpr int kSets = 6;
  for (int n : views) {
    std::vector<double> parts[kSets][4];  // set x (total, pixel, trans, rot)
    std::vector<double> floor, ratio, floor_ratio;
    for (int s = 1; s <= seeds; ++s) {
      rwhe::PlanOptions po = base;
      po.views = n;
      po.seed = static_cast<uint64_t>(s);
      const std::vector<PlannedPose> pool =
          rwhe::ReachablePoses(scene, 200 * n, static_cast<uint64_t>(s));
      const std::vector<PlannedPose> sets[kSets] = {
          rwhe::PlanPoses(scene, noise, po).poses,
          std::vector<PlannedPose>(pool.begin(), pool.begin() + std::min<size_t>(n, pool.size())),
          Visible(scene, pattern_all, n),
          rwhe::PlanPoses(scene, pixel, po).poses,
          rwhe::PlanPoses(scene, robot, po).poses,
          rwhe::PlanPoses(scene, trans, po).poses};
      for (int k = 0; k < kSets; ++k) {
        const rwhe::PlanNoise* ns[4] = {&noise, &pixel, &trans, &rot};
        for (int q = 0; q < 4; ++q) {
          const rwhe::PosePrediction p = rwhe::PredictPoseSet(scene, *ns[q], sets[k]);
          parts[k][q].push_back(p.ok ? 1e6 * p.criterion : NAN);
        }
      }
      const double f = parts[3][1].back() + parts[4][2].back() + parts[4][3].back();
      floor.push_back(f);
      ratio.push_back(std::sqrt(parts[0][0].back() / parts[1][0].back()));
      floor_ratio.push_back(std::sqrt(f / parts[1][0].back()));
    }
    const char* names[kSets] = {"planned",    "random",     "pattern",
                                "pixel-only", "robot-only", "trans-only"};
    for (int k = 0; k < kSets; ++k) {
      std::printf("  %3d %-12s %9.4f %9.4f %9.4f %9.4f %9.3f\n", n, names[k],
                  Quantile(parts[k][0], 0.5), Quantile(parts[k][1], 0.5),
                  Quantile(parts[k][2], 0.5), Quantile(parts[k][3], 0.5),
                  std::sqrt(Quantile(parts[k][0], 0.5)));
    }
    std::printf(
        "  %3d floor %.4f mm^2 (pixel-only's pixel + robot-only's robot part); sqrt(planned / "
        "random) %.3f, sqrt(floor / random) %.3f (medians over seeds)\n",
        n, Quantile(floor, 0.5), Quantile(ratio, 0.5), Quantile(floor_ratio, 0.5));
  }
  return 0;
}

// --next-bench: plan --next's proposal against random extra poses. The
// scene of the dataset (sim_chessboard: make_dataset's defaults; its
// ground truth as X and Z, its camera's K without distortion), its first
// `have` views' robot poses; per seed s the `count` poses PlanNextPoses
// proposes (candidates drawn with seed s) and the first `count` poses of
// the sampler with seed s that show the whole board (make_dataset's own,
// the same reach). Both sets get the same noise on the `have` views
// (NoiseRng(s, 25, 2): 0.5 px, PnP, the study's robot noise) and their own
// on the added ones (NoiseRng(s, 25, 3)); ceres.rp1 (or with --estimator ml
// ceres.rp1_ml, the plan made for it) from rwhe.park. Counted: the seeds
// where the proposal's X is nearer the truth than the random extra's (e_at,
// and e_aR), and the count the linear model expects (per seed the chance
// that a draw of the proposal's predicted translation covariance is shorter
// than one of the random set's, the draws independent).
struct NextFlags {
  std::string dataset = "datasets/sim_chessboard";
  int have = 5, count = 3, first_seed = 1;
  bool verbose = false;
  std::string estimator = "rp1", solver;  // solver "": the estimator's
};

struct NextScene {
  std::string name;
  rwhe::GeneratorOptions scene;
  std::vector<PlannedPose> have;
};

std::optional<NextScene> LoadNextScene(const std::string& path, int have_views) {
  const rwhe::Dataset d = rwhe::LoadDataset(path);
  if (!d.ground_truth || !d.board || static_cast<int>(d.NumViews()) < have_views) {
    std::fprintf(stderr, "bench_plan: %s needs a board, a ground truth and %d views\n",
                 path.c_str(), have_views);
    return std::nullopt;
  }
  NextScene n;
  n.name = d.name;
  n.scene.camera.dist.clear();  // make_dataset's defaults: sim_chessboard's reach
  n.scene.setup = d.setup;
  n.scene.board = *d.board;
  n.scene.x = d.ground_truth->tool_from_cam;
  n.scene.z = d.ground_truth->base_from_target;
  for (int k = 0; k < have_views; ++k) {
    const Rigid& t = d.base_from_tool[k];
    n.have.push_back({t, rwhe::CamFromTarget(n.scene.setup, n.scene.x, n.scene.z, t)});
  }
  return n;
}

// The chance that a draw of N(0, a) is shorter than one of N(0, b) (4000
// pairs of draws, seeded).
double ShorterChance(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  const Eigen::Matrix3d la = Eigen::LLT<Eigen::Matrix3d>(a).matrixL();
  const Eigen::Matrix3d lb = Eigen::LLT<Eigen::Matrix3d>(b).matrixL();
  constexpr int kDraws = 4000;
  int shorter = 0;
  for (int t = 0; t < kDraws; ++t) {
    const Vec3 u(normal(rng), normal(rng), normal(rng)), v(normal(rng), normal(rng), normal(rng));
    shorter += (la * u).norm() < (lb * v).norm();
  }
  return static_cast<double>(shorter) / kDraws;
}

// Per set (the first views only, + the proposal, + random): the errors and
// the predictions over the seeds.
struct NextTally {
  std::vector<double> at[3], ar[3], predicted[3];
  int at_wins = 0, ar_wins = 0, failed = 0;
  double expected_wins = 0;
};

// One seed of --next-bench into the tally.
void NextSeed(const NextScene& ns, const NextFlags& f, uint64_t s, const rwhe::PlanNoise& noise,
              const rwhe::StudyOptions& study, const rwhe::PlanOptions& base, NextTally* t) {
  const rwhe::GeneratorOptions& scene = ns.scene;
  rwhe::PlanOptions po = base;
  po.seed = s;
  const rwhe::NextPoses next = rwhe::PlanNextPoses(scene, noise, ns.have, f.count, po);
  const std::vector<PlannedPose> pool = rwhe::ReachablePoses(scene, 200 * f.count, s);
  if (!next.ok() || static_cast<int>(pool.size()) < f.count) {
    ++t->failed;
    return;
  }
  const std::vector<PlannedPose> extra[3] = {
      {}, next.poses, std::vector<PlannedPose>(pool.begin(), pool.begin() + f.count)};
  const auto noisy = [&](const std::vector<PlannedPose>& poses, int stream) {
    rwhe::NoiseRng rng(s, 25, stream);
    return rwhe::NoisyProblem(rwhe::ProblemAtPoses(scene, poses), noise.pixel_sigma, study, &rng);
  };
  const rwhe::Problem common = noisy(ns.have, 2);
  const std::string solver = f.solver.empty() ? f.estimator : f.solver;
  rwhe::Metrics m[3];
  Eigen::Matrix3d translation[3];
  double predicted[3];
  bool ok = true;
  for (int k = 0; k < 3; ++k) {
    rwhe::Problem p = common;
    if (!extra[k].empty()) {
      const rwhe::Problem added = noisy(extra[k], 3);
      p.views.insert(p.views.end(), added.views.begin(), added.views.end());
    }
    for (size_t v = 0; v < p.views.size(); ++v) p.views[v].name = "view " + std::to_string(v + 1);
    std::vector<PlannedPose> all = ns.have;
    all.insert(all.end(), extra[k].begin(), extra[k].end());
    const rwhe::PosePrediction prediction = rwhe::PredictPoseSet(scene, noise, all);
    predicted[k] = 1e3 * std::sqrt(prediction.criterion);
    translation[k] = 1e6 * prediction.ToolFromCam().bottomRightCorner<3, 3>();
    ok = ok && SolveFromPark(p, {scene.x, scene.z}, solver, noise, &m[k]);
  }
  if (!ok) {
    ++t->failed;
    return;
  }
  const double chance = ShorterChance(translation[1], translation[2], s);
  for (int k = 0; k < 3; ++k) {
    t->at[k].push_back(m[k].e_at_mm);
    t->ar[k].push_back(m[k].e_aR_deg);
    t->predicted[k].push_back(predicted[k]);
  }
  if (f.verbose) {
    std::printf("  seed %3d: e_at %.3f %.3f %.3f mm, predicted %.3f %.3f %.3f, P(win) %.3f\n",
                static_cast<int>(s), m[0].e_at_mm, m[1].e_at_mm, m[2].e_at_mm, predicted[0],
                predicted[1], predicted[2], chance);
  }
  t->at_wins += m[1].e_at_mm < m[2].e_at_mm;
  t->ar_wins += m[1].e_aR_deg < m[2].e_aR_deg;
  t->expected_wins += chance;
}

int NextBench(const NextFlags& f, int seeds, rwhe::PlanNoise noise, const rwhe::StudyOptions& study,
              const rwhe::PlanOptions& base) {
  const std::optional<NextScene> ns = LoadNextScene(f.dataset, f.have);
  if (!ns) return 1;
  if (f.estimator == "ml") noise.estimator = rwhe::PlanEstimator::kMaximumLikelihood;
  NextTally t;
  for (int s = f.first_seed; s < f.first_seed + seeds; ++s) {
    NextSeed(*ns, f, static_cast<uint64_t>(s), noise, study, base, &t);
  }
  std::printf(
      "bench_plan --next-bench: %s's first %d views + %d poses, seeds %d-%d, %.2f px, robot "
      "noise %s; planned for %s, %s's X against the truth\n",
      ns->name.c_str(), f.have, f.count, f.first_seed, f.first_seed + seeds - 1, noise.pixel_sigma,
      study.robot_noise.IsZero() ? "none" : "study", f.estimator.c_str(),
      (f.solver.empty() ? f.estimator : f.solver).c_str());
  std::printf("  %-22s %10s %10s %10s %10s %10s\n", "set", "e_at med", "e_at p95", "e_aR med",
              "e_aR p95", "pred. mm");
  const char* names[3] = {"first views only", "+ plan --next", "+ random"};
  for (int k = 0; k < 3; ++k) {
    std::printf("  %-22s %10.3f %10.3f %10.4f %10.4f %10.3f\n", names[k], Quantile(t.at[k], 0.5),
                Quantile(t.at[k], 0.95), Quantile(t.ar[k], 0.5), Quantile(t.ar[k], 0.95),
                Quantile(t.predicted[k], 0.5));
  }
  std::printf(
      "  plan --next's X nearer the truth than random's: e_at in %d of %d seeds, e_aR in %d "
      "(%d failed); the linear model expects e_at in %.1f\n",
      t.at_wins, seeds, t.ar_wins, t.failed, t.expected_wins);
  return 0;
}

// The planned, random and pattern sets of each size, one noise draw per
// seed: the table of e_at and e_aR.
void CompareSets(const rwhe::GeneratorOptions& scene, const rwhe::PlanNoise& plan_noise,
                 const rwhe::StudyOptions& noise, const rwhe::PlanOptions& base,
                 const std::vector<PlannedPose>& pattern_all, int n, int seeds) {
  Errors planned, random, pattern;
  double planned_views = 0, pattern_views = 0;
  const std::vector<PlannedPose> pattern_set = Visible(scene, pattern_all, n);
  for (int s = 1; s <= seeds; ++s) {
    rwhe::PlanOptions po = base;
    po.views = n;
    po.seed = static_cast<uint64_t>(s);
    const rwhe::PosePlan plan = rwhe::PlanPoses(scene, plan_noise, po);
    const std::vector<PlannedPose> random_set =
        rwhe::ReachablePoses(scene, 200 * n, static_cast<uint64_t>(s));
    const std::pair<Errors*, std::vector<PlannedPose>> sets[] = {
        {&planned, plan.poses},
        {&random,
         std::vector<PlannedPose>(random_set.begin(),
                                  random_set.begin() + std::min<size_t>(n, random_set.size()))},
        {&pattern, pattern_set}};
    planned_views += plan.poses.size();
    pattern_views += pattern_set.size();
    for (const auto& [errors, set] : sets) {
      const rwhe::PosePrediction p = rwhe::PredictPoseSet(scene, plan_noise, set);
      if (p.ok) errors->predicted_mm.push_back(1e3 * std::sqrt(p.criterion));
      rwhe::Metrics m;
      if (set.size() < 3 || !SolveNoisy(scene, set, noise, plan_noise.pixel_sigma, s, &m)) {
        ++errors->failed;
        continue;
      }
      errors->at_mm.push_back(m.e_at_mm);
      errors->ar_deg.push_back(m.e_aR_deg);
    }
  }
  const auto row = [&](const char* name, const Errors& e, double set_views) {
    std::printf("  %3d %-8s %6.1f %10.3f %10.3f %10.4f %10.4f %9d %10.3f\n", n, name, set_views,
                Quantile(e.at_mm, 0.5), Quantile(e.at_mm, 0.95), Quantile(e.ar_deg, 0.5),
                Quantile(e.ar_deg, 0.95), e.failed, Quantile(e.predicted_mm, 0.5));
  };
  row("planned", planned, planned_views / seeds);
  row("random", random, n);
  row("pattern", pattern, pattern_views / seeds);
  std::printf(
      "      planned / random: e_at median %.2fx, p95 %.2fx; planned / pattern: median "
      "%.2fx, p95 %.2fx\n",
      Quantile(planned.at_mm, 0.5) / Quantile(random.at_mm, 0.5),
      Quantile(planned.at_mm, 0.95) / Quantile(random.at_mm, 0.95),
      Quantile(planned.at_mm, 0.5) / Quantile(pattern.at_mm, 0.5),
      Quantile(planned.at_mm, 0.95) / Quantile(pattern.at_mm, 0.95));
}

// --mc: the planned set of n views (seed 1) under mc noise draws, the
// spread of rp1's X against the predicted sigma.
int PredictedAgainstSpread(const rwhe::GeneratorOptions& scene, const rwhe::PlanNoise& plan_noise,
                           const rwhe::StudyOptions& noise, const rwhe::PlanOptions& base, int n,
                           int mc) {
  rwhe::PlanOptions po = base;
  po.views = n;
  const rwhe::PosePlan plan = rwhe::PlanPoses(scene, plan_noise, po);
  if (!plan.ok()) {
    std::fprintf(stderr, "bench_plan: %s\n", plan.error.c_str());
    return 1;
  }
  Eigen::Matrix<double, 6, Eigen::Dynamic> d(6, mc);
  int solved = 0;
  for (int t = 0; t < mc; ++t) {
    const std::optional<rwhe::Estimate> e =
        SolveNoisy(scene, plan.poses, noise, plan_noise.pixel_sigma, 1000 + t, nullptr);
    if (e) d.col(solved++) = rwhe::PerturbationOf(scene.x, e->tool_from_cam);
  }
  d.conservativeResize(6, solved);
  const Eigen::Matrix<double, 6, 1> mean = d.rowwise().mean();
  const Eigen::Matrix<double, 6, 6> cov =
      (d.colwise() - mean) * (d.colwise() - mean).transpose() / std::max(1, solved - 1);
  std::printf(
      "predicted sigma of X against %d noise draws (N = %d, seed 1; rotation deg about "
      "X's own axes, translation mm):\n",
      solved, n);
  std::printf("  %-10s %10s %10s %8s\n", "component", "predicted", "spread", "ratio");
  const char* names[] = {"rot x", "rot y", "rot z", "trans x", "trans y", "trans z"};
  const rwhe::Mat6 predicted = plan.prediction.ToolFromCam();
  for (int k = 0; k < 6; ++k) {
    const double unit = k < 3 ? 180.0 / rwhe::kPi : 1e3;
    const double p = std::sqrt(predicted(k, k)) * unit, e = std::sqrt(cov(k, k)) * unit;
    std::printf("  %-10s %10.4f %10.4f %8.3f\n", names[k], p, e, p / e);
  }
  return 0;
}

struct Flags {
  std::vector<int> views = {6, 10, 15};
  int seeds = 100, mc = 0, candidates = 1500, random_starts = rwhe::PlanOptions().random_starts;
  double pixel_sigma = 0.5, pattern_deg = 15.0, pattern_m = 0.1, length_m = 0;
  std::string robot_noise = "study";
  bool decompose = false, no_refine = false, single_start = false, next_bench = false;
  NextFlags next;
};

void AddFlags(CLI::App& app, Flags* f) {
  app.add_option("--views", f->views, "pose set sizes")->delimiter(',');
  app.add_option("--seeds", f->seeds, "seeds per size (1..N)")->check(CLI::Range(1, 100000));
  app.add_option("--candidates", f->candidates, "planner candidates")
      ->check(CLI::Range(10, 100000));
  app.add_option("--pixel-sigma", f->pixel_sigma, "pixel noise, px")->check(CLI::Range(0.0, 10.0));
  app.add_option("--robot-noise", f->robot_noise, "robot pose noise: study or none")
      ->check(CLI::IsMember({"study", "none"}));
  app.add_option("--pattern-deg", f->pattern_deg, "easy_handeye's rotation_delta_degrees");
  app.add_option("--pattern-m", f->pattern_m, "easy_handeye's translation_delta_meters");
  app.add_option("--length", f->length_m, "the criterion's length L, m (0: the planner's default)");
  NextFlags& n = f->next;
  app.add_flag("--next-bench", f->next_bench,
               "plan --next's poses against random extra poses on --next-dataset's first "
               "--next-have views");
  app.add_option("--next-dataset", n.dataset, "dataset of --next-bench");
  app.add_flag("--next-verbose", n.verbose, "--next-bench: a line per seed");
  app.add_option("--next-have", n.have, "its views kept")->check(CLI::Range(1, 1000));
  app.add_option("--next-count", n.count, "poses added")->check(CLI::Range(1, 1000));
  app.add_option("--estimator", n.estimator,
                 "--next-bench: the calibration planned for and run: rp1 or ml (ceres.rp1_ml)")
      ->check(CLI::IsMember({"rp1", "ml"}));
  app.add_option("--solver", n.solver, "--next-bench: the calibration run (default: --estimator's)")
      ->check(CLI::IsMember({"rp1", "ml"}));
  app.add_option("--first-seed", n.first_seed, "--next-bench: the first seed")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--random-starts", f->random_starts, "the planner's random starts")
      ->check(CLI::Range(0, 1000));
  app.add_flag("--no-refine", f->no_refine, "the planner without its continuous refinement");
  app.add_flag("--single-start", f->single_start,
               "the planner's exchange from its greedy start only (no other starts)");
  app.add_flag("--decompose", f->decompose,
               "only the predicted X translation variance split by noise source (no solves)");
  app.add_option("--mc", f->mc, "noise draws for the predicted-sigma check (0: none)")
      ->check(CLI::Range(0, 100000));
}

int Run(int argc, char** argv) {
  CLI::App app{
      "rwhe bench_plan: planned pose sets against random poses and easy_handeye's pattern"};
  Flags f;
  AddFlags(app, &f);
  if (const int code = rwhe_tools::Parse(app, argc, argv, "bench_plan"); code >= 0) return code;

  rwhe::GeneratorOptions scene;
  scene.camera.dist.clear();
  scene.SetDefaultTruth();
  rwhe::PlanNoise plan_noise;
  plan_noise.pixel_sigma = f.pixel_sigma;
  rwhe::StudyOptions noise;
  if (f.robot_noise == "study") {
    noise.robot_noise = rwhe::RobotPoseNoise::Study();
  } else {
    plan_noise.robot_noise = rwhe::RobotPoseNoise();
  }
  const std::vector<PlannedPose> pattern_all =
      EasyHandeyePattern(scene, f.pattern_deg, f.pattern_m);
  rwhe::PlanOptions base;
  base.candidates = f.candidates;
  base.length_m = f.length_m;
  base.refine = !f.no_refine;
  base.random_starts = f.random_starts;
  if (f.single_start) base.random_starts = 0, base.part_starts = false;
  if (f.next_bench) return NextBench(f.next, f.seeds, plan_noise, noise, base);
  if (f.decompose) return Decompose(scene, plan_noise, f.views, f.seeds, base, pattern_all);
  std::printf("bench_plan: %d seeds, %.2f px, robot noise %s; ceres.rp1's X against the truth\n",
              f.seeds, f.pixel_sigma, f.robot_noise.c_str());
  std::printf("  %3s %-8s %6s %10s %10s %10s %10s %9s %10s\n", "N", "set", "views", "e_at med",
              "e_at p95", "e_aR med", "e_aR p95", "failed", "pred. mm");
  for (int n : f.views) CompareSets(scene, plan_noise, noise, base, pattern_all, n, f.seeds);
  if (f.mc > 0) {
    return PredictedAgainstSpread(scene, plan_noise, noise, base, f.views.front(), f.mc);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return rwhe_tools::Main("bench_plan", Run, argc, argv); }
