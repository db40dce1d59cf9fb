#include "rwhe/study.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <map>
#include <sstream>
#include <utility>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "rwhe/prepare.h"
#include "rwhe/recommend.h"

namespace rwhe {

const std::vector<std::string>& StudyMethods() {
  // The paper's methods as rwhe implements them (issue 23): its closed forms
  // in Eigen, guarded where OpenCV 4.6's break; opencv.* stay selectable.
  static const std::vector<std::string> methods = {
      "rwhe.tsai", "rwhe.horaud", "rwhe.park", "rwhe.li",  "rwhe.shah", "ceres.xc1",
      "ceres.xc2", "ceres.zc1",   "ceres.zc2", "ceres.rx", "ceres.rp1", "ceres.rz"};
  return methods;
}

const char* NoiseSideName(NoiseSide side) { return side == NoiseSide::kBase ? "base" : "tool"; }

std::string StudyOptions::Check() const {
  if (methods.empty()) return "no methods to run";
  if (trials <= 0) return "trials must be positive";
  if (pixel_sigmas.empty()) return "no pixel sigma given";
  for (double s : pixel_sigmas) {
    if (!std::isfinite(s) || s < 0) return "a pixel sigma must be finite and >= 0";
  }
  if (const std::string why = robot_noise.Check(); !why.empty()) return why;
  if (threads < 0) return "threads must be >= 0";
  if (run.max_folds < 0) return "folds must be >= 0";
  if (shard_count <= 0 || shard_index < 0 || shard_index >= shard_count) {
    return "shard must be K/N with 1 <= K <= N";
  }
  // Bounded up front: the outcomes are kept until the end.
  const double pages = static_cast<double>(::sysconf(_SC_PHYS_PAGES));
  const double machine = pages > 0 ? pages * static_cast<double>(::sysconf(_SC_PAGE_SIZE)) : 0.0;
  const double need = StudyMemoryBytes(*this);
  if (machine > 0 && need > 0.5 * machine) {
    const double per_trial = need / trials;
    const long long fit = static_cast<long long>(0.5 * machine / per_trial);
    std::ostringstream s;
    s.precision(3);
    s << trials << " trials x " << pixel_sigmas.size() << " pixel sigmas x " << methods.size()
      << " methods keep about " << need / 1e9 << " GB of outcomes in memory, more than half of "
      << "this machine's " << machine / 1e9 << " GB: give at most " << fit
      << " trials, or fewer pixel sigmas or methods";
    return s.str();
  }
  return "";
}

double StudyMemoryBytes(const StudyOptions& o) {
  const double shards = std::max(1, o.shard_count);
  const double trials = std::ceil(std::max(0, o.trials) / shards);
  const double jobs = trials * static_cast<double>(o.pixel_sigmas.size());
  // Per (trial, level): the job, its outcome map and its noise time. Per
  // outcome: a map node with its key, twice (the trials' maps and the
  // levels' vectors while they are filled), and a shard's JSON row (six
  // numbers and the trial as nlohmann::json values, about 250 bytes).
  const double per_job =
      sizeof(std::pair<int, int>) + sizeof(std::map<std::string, TrialOutcome>) + sizeof(double);
  const double per_outcome =
      2.0 * (sizeof(TrialOutcome) + 96.0) + (o.shard_count > 1 || o.shard_index > 0 ? 250.0 : 0.0);
  return jobs * (per_job + per_outcome * static_cast<double>(o.methods.size()));
}

Problem NoisyProblem(const Problem& clean, double pixel_sigma, const StudyOptions& options,
                     NoiseRng* rng) {
  Problem p = clean;
  const PixelNoise pixel_noise{pixel_sigma};
  for (View& v : p.views) {
    if (v.pixels.empty() || !p.camera) continue;
    const Mat3& K = p.camera->K;
    for (size_t k = 0; k < v.pixels.size(); ++k) {
      v.pixels[k] += pixel_noise.Draw(rng);
      // The raw (distorted) corner that undistorts to the noisy pixel.
      const Vec2 xy((v.pixels[k].x() - K(0, 2)) / K(0, 0), (v.pixels[k].y() - K(1, 2)) / K(1, 1));
      const Vec2 d = p.camera->Distort(xy);
      if (k < v.raw_pixels.size()) {
        v.raw_pixels[k] = Vec2(K(0, 0) * d.x() + K(0, 2), K(1, 1) * d.y() + K(1, 2));
      }
    }
    // From the clean pose; OpenCV's IPPE + LM when that does not converge.
    Rigid pose = v.cam_from_target;
    if (RefinePoseFromPixels(v.target_points, v.pixels, K, &pose) ||
        PoseFromPixels(v.target_points, v.pixels, K, &pose)) {
      v.cam_from_target = pose;
    }
  }
  if (!options.robot_noise.IsZero()) {
    for (View& v : p.views) {
      const Rigid n = options.robot_noise.Draw(rng);
      // v.base_from_tool holds the problem's A_i.
      v.base_from_tool = NoisyRobotPose(v.base_from_tool, n, options.setup, options.noise_side);
    }
  }
  return p;
}

Rigid NoisyRobotPose(const Rigid& a, const Rigid& n, Setup setup, NoiseSide side) {
  const bool base = side == NoiseSide::kBase;
  if (setup == Setup::kEyeInHand) return base ? n * a : a * n;
  return base ? a * n.inverse() : n.inverse() * a;  // a = tool_from_base_i
}

namespace {

bool AllFinite(const Metrics& m, bool with_truth) {
  // rrmse is NaN for pose-only data; the pose errors must be numbers.
  if (!std::isfinite(m.e_rR_deg) || !std::isfinite(m.e_rt_mm)) return false;
  return !with_truth || (std::isfinite(m.e_aR_deg) && std::isfinite(m.e_at_mm));
}

// d_k and s_k of one unknown, when the covariance gives finite error bars.
std::optional<ErrorAndSigma> Check(const Rigid& estimate, const Rigid& truth,
                                   const Mat6& covariance, UncertaintySource source) {
  ErrorAndSigma c;
  c.source = source;
  c.error = ErrorDegMm(estimate, truth);
  c.sigma = SigmaDegMm(covariance);
  if (!c.error.allFinite() || !c.sigma.allFinite()) return std::nullopt;
  return c;
}

}  // namespace

std::string PixelNoiseProblem(const Problem& clean, const StudyOptions& options) {
  if (clean.HasPixels()) return "";
  for (double sigma : options.pixel_sigmas) {
    if (sigma > 0) {
      std::ostringstream s;
      s << "a pixel sigma of " << sigma
        << " px on camera poses only (no image corners to add it to) would be a level without "
           "pixel noise: give pixel sigma 0 with robot pose noise, or a dataset with images";
      return s.str();
    }
  }
  return "";
}

std::map<std::string, TrialOutcome> RunTrial(const Problem& clean,
                                             const std::optional<GroundTruth>& truth,
                                             const StudyOptions& options, int level, int trial,
                                             double* noise_ms) {
  const auto start = std::chrono::steady_clock::now();
  NoiseRng rng(options.seed, static_cast<uint64_t>(level), static_cast<uint64_t>(trial));
  const Problem noisy = NoisyProblem(clean, options.pixel_sigmas[level], options, &rng);
  if (noise_ms) {
    *noise_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  }
  RunOptions run = options.run;
  // The methods' own Jacobian error bars are read only by the uncertainty
  // check (rp1, RX and RZ spent a fifth of their solve on them).
  run.solver.uncertainty = run.solver.uncertainty && options.uncertainty;
  if (options.uncertainty) {
    run.holdout =
        options.jackknife_all ? RunOptions::Holdout::kAll : RunOptions::Holdout::kUncertainty;
  }
  if (options.tell_methods_the_noise && !options.robot_noise.IsZero()) {
    run.solver.robot_noise = options.robot_noise;
    run.solver.robot_noise_inverse = options.setup == Setup::kEyeToHand;
  }
  std::map<std::string, TrialOutcome> out;
  for (const MethodResult& r : RunMethods(options.methods, noisy, truth, run)) {
    TrialOutcome o;
    o.trial = trial;
    o.metrics = r.OwnMetrics();
    o.time_ms = r.time_ms + (r.holdout ? r.holdout->time_ms : 0.0);
    if (r.status != rwhe::MethodStatus::kOk) {
      o.failure = std::string(MethodStatusName(r.status)) + ": " + r.message.substr(0, 120);
    } else if (!AllFinite(o.metrics, truth.has_value())) {
      o.failure = "non-finite error metrics";
    } else {
      o.ok = true;
    }
    if (!o.ok) o.metrics = Metrics();
    if (o.ok && options.uncertainty && truth && r.uncertainty && r.estimate) {
      const Uncertainty& u = *r.uncertainty;
      o.tool_from_cam =
          Check(r.estimate->tool_from_cam, truth->tool_from_cam, u.tool_from_cam, u.source);
      if (u.base_from_target && r.estimate->base_from_target) {
        o.base_from_target = Check(*r.estimate->base_from_target, truth->base_from_target,
                                   *u.base_from_target, u.source);
      }
    }
    out[r.method] = o;
  }
  return out;
}

StudyRun RunStudy(const Problem& clean, const std::optional<GroundTruth>& truth,
                  const StudyOptions& options) {
  if (const std::string why = options.Check(); !why.empty()) {
    throw InputError("study: " + why);
  }
  if (const std::string why = PixelNoiseProblem(clean, options); !why.empty()) {
    throw InputError("study: " + why);
  }
  std::vector<std::pair<int, int>> jobs;  // (level, trial)
  for (int l = 0; l < static_cast<int>(options.pixel_sigmas.size()); ++l) {
    for (int t = options.shard_index; t < options.trials; t += options.shard_count) {
      jobs.emplace_back(l, t);
    }
  }
  std::vector<std::map<std::string, TrialOutcome>> results(jobs.size());
  StudyRun run;
  run.samples.resize(options.pixel_sigmas.size());
  for (const std::string& m : options.methods) {
    run.forms[m] = SolverRegistry().Create(m)->Traits().formulation;
  }
  std::vector<double> noise_ms(jobs.size(), 0.0);
  const auto start = std::chrono::steady_clock::now();
  size_t done = 0;
  if (options.progress) options.progress("trials", 0, jobs.size());
  const int n = static_cast<int>(jobs.size());
  // An exception must not leave the parallel region (that ends the
  // process): the first is kept, the remaining trials are skipped, and it
  // is rethrown after the loop.
  std::exception_ptr failure;
  bool failure_seen = false;
#ifdef _OPENMP
  const int threads = options.threads > 0 ? options.threads : omp_get_num_procs();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
#endif
  for (int k = 0; k < n; ++k) {
    bool failed = false;
#ifdef _OPENMP
#pragma omp atomic read
#endif
    failed = failure_seen;
    if (failed) continue;
    try {
      results[k] = RunTrial(clean, truth, options, jobs[k].first, jobs[k].second, &noise_ms[k]);
    } catch (...) {
#ifdef _OPENMP
#pragma omp critical(rwhe_study_failure)
#endif
      if (!failure) failure = std::current_exception();
#ifdef _OPENMP
#pragma omp atomic write
#endif
      failure_seen = true;
      continue;
    }
#ifdef _OPENMP
#pragma omp critical(rwhe_study_progress)
#endif
    {
      ++done;
      if (options.progress) options.progress("trials", done, jobs.size());
    }
  }
  if (failure) std::rethrow_exception(failure);
  run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (size_t k = 0; k < jobs.size(); ++k) {
    run.noise_ms += noise_ms[k];
    for (auto& [method, outcome] : results[k]) {
      run.samples[jobs[k].first][method].push_back(std::move(outcome));
    }
  }
  return run;
}

Stat Statistics(std::vector<double> values) {
  values.erase(
      std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }),
      values.end());
  Stat s;
  s.n = static_cast<int>(values.size());
  if (values.empty()) return s;
  double sum = 0.0;
  for (double v : values) sum += v;
  s.mean = sum / s.n;
  double ss = 0.0;
  for (double v : values) ss += (v - s.mean) * (v - s.mean);
  s.std = s.n > 1 ? std::sqrt(ss / (s.n - 1)) : 0.0;
  std::sort(values.begin(), values.end());
  // Linear interpolation between order statistics (R's type 7).
  auto quantile = [&](double q) {
    const double h = q * (s.n - 1);
    const size_t lo = static_cast<size_t>(std::floor(h));
    const size_t hi = std::min(lo + 1, values.size() - 1);
    return values[lo] + (h - lo) * (values[hi] - values[lo]);
  };
  s.median = quantile(0.5);
  s.p5 = quantile(0.05);
  s.p95 = quantile(0.95);
  return s;
}

StudySummary Summarize(const std::vector<TrialOutcome>& outcomes) {
  StudySummary s;
  std::vector<double> rR, rt, rr, aR, at;
  for (const TrialOutcome& o : outcomes) {
    if (!o.ok) {
      ++s.failed;
      ++s.failures[o.failure];
      continue;
    }
    ++s.ok;
    rR.push_back(o.metrics.e_rR_deg);
    rt.push_back(o.metrics.e_rt_mm);
    rr.push_back(o.metrics.rrmse_px);
    aR.push_back(o.metrics.e_aR_deg);
    at.push_back(o.metrics.e_at_mm);
  }
  s.e_rR_deg = Statistics(rR);
  s.e_rt_mm = Statistics(rt);
  s.rrmse_px = Statistics(rr);
  s.e_aR_deg = Statistics(aR);
  s.e_at_mm = Statistics(at);
  return s;
}

Vec6 ErrorDegMm(const Rigid& estimate, const Rigid& truth) {
  Vec6 d = PerturbationOf(estimate, truth);
  for (int k = 0; k < 3; ++k) d[k] = Deg(d[k]);
  d.tail<3>() *= 1e3;
  return d;
}

UncertaintyCheck CheckUncertainty(const std::vector<TrialOutcome>& outcomes, Unknown unknown) {
  std::vector<const ErrorAndSigma*> trials;
  for (const TrialOutcome& o : outcomes) {
    const std::optional<ErrorAndSigma>& c =
        unknown == Unknown::kToolFromCam ? o.tool_from_cam : o.base_from_target;
    if (o.ok && c) trials.push_back(&*c);
  }
  UncertaintyCheck u;
  u.n = static_cast<int>(trials.size());
  if (trials.empty()) return u;
  Vec6 sum_d = Vec6::Zero(), sum_d2 = Vec6::Zero(), sum_s2 = Vec6::Zero();
  int covered = 0;
  for (const ErrorAndSigma* c : trials) {
    sum_d += c->error;
    sum_d2 += c->error.cwiseAbs2();
    sum_s2 += c->sigma.cwiseAbs2();
    for (int k = 0; k < 6; ++k) covered += std::abs(c->error[k]) < 1.96 * c->sigma[k];
    ++u.sources[c->source];
  }
  const double n = u.n;
  const Vec6 mean = sum_d / n;
  Vec6 ss = Vec6::Zero();
  for (const ErrorAndSigma* c : trials) ss += (c->error - mean).cwiseAbs2();
  u.predicted_sigma = (sum_s2 / n).cwiseSqrt();
  u.empirical_sigma = u.n > 1 ? Vec6((ss / (n - 1)).cwiseSqrt()) : Vec6::Constant(kNaN);
  u.empirical_rms = (sum_d2 / n).cwiseSqrt();
  u.coverage95 = covered / (6.0 * n);
  return u;
}

}  // namespace rwhe
