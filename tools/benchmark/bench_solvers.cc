// bench_solvers: solve time of every registered method on one dataset,
// detection and intrinsics excluded (they run once, before timing).
//
//   bench_solvers --dataset ../shared/datasets/kuka_1/dataset.yaml --repeat 20
//   bench_solvers --dataset ... --methods study      (the study's methods)
//   bench_solvers --dataset ... --methods ceres.rp1,ceres.rz
//   bench_solvers --dataset ../shared/datasets/CS_synthetic_3/dataset.yaml --methods study
//     --trials 200 --pixel-sigma 0.5 --robot-noise study --no-uncertainty
//                                   (the study's trials: its noisy problems, seed 1)
//
// Each method is timed alone, from its seed's estimate (the chain is run
// once, untimed, for the seeds), in wall time and in the thread's CPU time:
// the CPU time is what a loaded machine does not inflate. Prints each
// method's median (clean problem, --repeat times) or mean (--trials noisy
// problems) solve time, its Jacobian error bars included unless
// --no-uncertainty (the study's trials skip them); with --trials also the
// noisy problem's own time (noise and PnP); the sum over the study's
// methods; and the median of the whole RunMethods call (the named methods
// and their initialisation chain together, scoring included). --dump FILE
// writes every method's X and Z (and the metrics) at full precision, one
// line per problem and method, to compare builds. One thread: run it alone
// on the machine, or read the CPU columns.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>

#include "bench_util.h"
#include "rwhe/pipeline.h"
#include "rwhe/study.h"
#include "tool_main.h"

namespace {

using rwhe_bench::Mean;
using rwhe_bench::Median;
using rwhe_bench::ThreadCpuMs;
using rwhe_bench::WallMs;

// The method that seeds `name` in RunMethods' chain (options.init replacing
// a closed-form root), "" for a closed form.
std::string SeedOf(const std::string& name, const rwhe::RunOptions& options) {
  const rwhe::SolverTraits traits = rwhe::SolverRegistry().Create(name)->Traits();
  if (!traits.needs_initial_guess) return "";
  const std::string& seed = traits.default_init;
  if (options.init.empty() || name == options.init) return seed;
  const bool root = !rwhe::SolverRegistry().Create(seed)->Traits().needs_initial_guess;
  return root ? options.init : seed;
}

void DumpRigid(std::FILE* f, const rwhe::Rigid& t) {
  const rwhe::Mat4 m = t.matrix();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) std::fprintf(f, " %.17g", m(r, c));
}

struct Flags {
  std::string dataset_path, methods_arg = "all", noise_arg = "none", dump_path;
  int repeat = 10, trials = 0, solve_repeat = 1;
  double pixel_sigma = 0.0;
  bool no_uncertainty = false;
};

void AddFlags(CLI::App& app, Flags* f) {
  app.add_option("--dataset", f->dataset_path, "dataset manifest (dataset.yaml)")->required();
  app.add_option("--repeat", f->repeat, "timed repetitions of the clean problem")
      ->check(CLI::Range(1, 10000));
  app.add_option("--methods", f->methods_arg,
                 "comma-separated methods, 'all' (every registered one) or 'study' (the "
                 "study's methods)");
  app.add_option("--trials", f->trials,
                 "time the study's noisy problems of trials 0..N-1 (seed 1) instead of the "
                 "clean one")
      ->check(CLI::Range(0, 100000));
  app.add_option("--solve-repeat", f->solve_repeat,
                 "solve each method this many times per problem (the time is their mean)")
      ->check(CLI::Range(1, 10000));
  app.add_option("--pixel-sigma", f->pixel_sigma, "with --trials: the pixel noise, px")
      ->check(CLI::Range(0.0, 100.0));
  app.add_option("--robot-noise", f->noise_arg, "with --trials: robot pose noise, none or study")
      ->check(CLI::IsMember({"none", "study"}));
  app.add_flag("--no-uncertainty", f->no_uncertainty,
               "skip the Jacobian error bars (SolverOptions::uncertainty), as the study's "
               "trials do");
  app.add_option("--dump", f->dump_path, "write every estimate at full precision to this file");
}

// The named methods and every seed they need (RunMethods' chain).
std::vector<std::string> ChainOf(const std::vector<std::string>& methods,
                                 const rwhe::RunOptions& run) {
  std::vector<std::string> chain = methods;
  for (size_t k = 0; k < chain.size(); ++k) {
    const std::string seed = SeedOf(chain[k], run);
    if (!seed.empty() && std::find(chain.begin(), chain.end(), seed) == chain.end()) {
      chain.push_back(seed);
    }
  }
  return chain;
}

// One --dump line: problem k's estimate of method m at full precision.
void DumpResult(std::FILE* dump, int k, const std::string& m, const rwhe::MethodResult& full) {
  std::fprintf(dump, "%d %s %s", k, m.c_str(), rwhe::MethodStatusName(full.status));
  if (full.estimate) {
    DumpRigid(dump, full.estimate->tool_from_cam);
    if (full.estimate->base_from_target) DumpRigid(dump, *full.estimate->base_from_target);
    const rwhe::Metrics& own = full.OwnMetrics();
    std::fprintf(dump, " | %.17g %.17g %.17g %.17g %.17g %d", own.e_rR_deg, own.e_rt_mm,
                 own.rrmse_px, own.e_aR_deg, own.e_at_mm, full.summary.iterations);
  }
  std::fprintf(dump, "\n");
}

// What was measured: per method its solves' wall and CPU times and its
// status; per problem RunMethods' wall time and the noise's CPU time.
struct Times {
  std::map<std::string, std::vector<double>> wall, cpu;
  std::map<std::string, std::string> status;
  std::vector<double> totals, noise_cpu;
};

// Each method solved alone on `problem` from its seed's estimate in
// `by_name`, `solve_repeat` times.
void TimeSolves(const std::vector<std::string>& methods, const rwhe::Problem& problem,
                const std::map<std::string, const rwhe::MethodResult*>& by_name,
                const rwhe::RunOptions& run, int solve_repeat, int k, std::FILE* dump,
                Times* times) {
  for (const std::string& m : methods) {
    rwhe::SolverOptions options = run.solver;
    const std::string seed = SeedOf(m, run);
    if (!seed.empty()) {
      const rwhe::MethodResult& s = *by_name.at(seed);
      if (s.status != rwhe::MethodStatus::kOk || !s.estimate) continue;
      options.initial = *s.estimate;
      options.initial->refined_camera.reset();
      options.initial->uncertainty.reset();
      options.initial->pixel_sigma.reset();
    }
    const double w0 = WallMs(), c0 = ThreadCpuMs();
    for (int s = 0; s < solve_repeat; ++s) rwhe::SolveMethod(m, problem, options);
    times->cpu[m].push_back((ThreadCpuMs() - c0) / solve_repeat);
    times->wall[m].push_back((WallMs() - w0) / solve_repeat);
    times->status[m] = rwhe::MethodStatusName(by_name.at(m)->status);
    if (dump) DumpResult(dump, k, m, *by_name.at(m));
  }
}

// The table: per method its median (clean problem) or mean (noisy trials)
// times, their sums, and RunMethods' median. A method never solved (its
// seed failed) shows 0 and no status: `times` is a copy, read with [].
void PrintTimes(const Flags& f, const rwhe::Dataset& dataset, const rwhe::PreparedData& data,
                const std::vector<std::string>& methods, Times times) {
  const std::vector<std::string>& study = rwhe::StudyMethods();
  const bool noisy = f.trials > 0;
  std::printf("dataset %s: %zu views, %zu methods, %s (%s times per %s)\n", dataset.name.c_str(),
              data.problem.views.size(), methods.size(),
              noisy ? (std::to_string(f.trials) + " noisy trials").c_str()
                    : (std::to_string(f.repeat) + " repetitions").c_str(),
              noisy ? "mean" : "median", noisy ? "trial" : "solve");
  const auto stat = [&](const std::vector<double>& v) { return noisy ? Mean(v) : Median(v); };
  std::printf("  %-22s %10s %10s\n", "", "wall ms", "cpu ms");
  if (noisy) std::printf("  %-22s %10s %10.3f\n", "noise and PnP", "", Mean(times.noise_cpu));
  double sum = 0, sum_cpu = 0, study_sum = 0, study_cpu = 0;
  size_t study_count = 0;
  for (const std::string& m : methods) {
    const double t = stat(times.wall[m]), c = stat(times.cpu[m]);
    sum += t;
    sum_cpu += c;
    if (std::find(study.begin(), study.end(), m) != study.end()) {
      study_sum += t;
      study_cpu += c;
      ++study_count;
    }
    std::printf("  %-22s %10.3f %10.3f  %s\n", m.c_str(), t, c, times.status[m].c_str());
  }
  std::printf("  %-22s %10.3f %10.3f\n", "sum of solves", sum, sum_cpu);
  if (study_count == study.size()) {
    std::printf("  %-22s %10.3f %10.3f\n", "the study's methods", study_sum, study_cpu);
  }
  std::printf("  %-22s %10.3f %10s  (RunMethods with the seeds, scoring included)\n",
              "all together", Median(times.totals), "");
}

int Run(int argc, char** argv) {
  CLI::App app{"rwhe bench_solvers: solve time of every method on a dataset"};
  Flags f;
  AddFlags(app, &f);
  if (const int code = rwhe_tools::Parse(app, argc, argv, "bench_solvers"); code >= 0) return code;
  const rwhe::Dataset dataset = rwhe::LoadDataset(f.dataset_path);
  rwhe::PrepareOptions prepare;
  prepare.intrinsics_sensitivity = f.trials == 0;
  const rwhe::PreparedData data = rwhe::PrepareProblem(dataset, prepare);
  const std::vector<std::string> methods = rwhe_tools::ExpandMethods(f.methods_arg);

  rwhe::RunOptions run;
  run.solver.uncertainty = !f.no_uncertainty;
  rwhe::StudyOptions noise;
  noise.methods = methods;
  noise.pixel_sigmas = {f.pixel_sigma};
  if (f.noise_arg == "study") noise.robot_noise = rwhe::RobotPoseNoise::Study();
  noise.setup = dataset.setup;
  if (f.trials > 0) {
    run.solver.robot_noise = noise.robot_noise;  // as the study tells the methods
    run.solver.robot_noise_inverse = noise.setup == rwhe::Setup::kEyeToHand;
    if (noise.robot_noise.IsZero()) run.solver.robot_noise.reset();
  }
  const std::vector<std::string> chain = ChainOf(methods, run);

  std::FILE* dump = f.dump_path.empty() ? nullptr : std::fopen(f.dump_path.c_str(), "w");
  if (!f.dump_path.empty() && !dump) throw rwhe::InputError("--dump: cannot write " + f.dump_path);
  Times times;
  const int problems = f.trials > 0 ? f.trials : f.repeat;
  for (int k = 0; k < problems; ++k) {
    rwhe::Problem noisy;
    if (f.trials > 0) {
      const double c0 = ThreadCpuMs();
      rwhe::NoiseRng rng(noise.seed, 0, static_cast<uint64_t>(k));
      noisy = rwhe::NoisyProblem(data.problem, f.pixel_sigma, noise, &rng);
      times.noise_cpu.push_back(ThreadCpuMs() - c0);
    }
    const rwhe::Problem& problem = f.trials > 0 ? noisy : data.problem;
    const double t0 = WallMs();
    const std::vector<rwhe::MethodResult> results =
        rwhe::RunMethods(chain, problem, dataset.ground_truth, run);
    times.totals.push_back(WallMs() - t0);
    std::map<std::string, const rwhe::MethodResult*> by_name;
    for (const rwhe::MethodResult& r : results) by_name[r.method] = &r;
    TimeSolves(methods, problem, by_name, run, f.solve_repeat, k, dump, &times);
  }
  if (dump) std::fclose(dump);
  PrintTimes(f, dataset, data, methods, times);
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return rwhe_tools::Main("bench_solvers", Run, argc, argv); }
