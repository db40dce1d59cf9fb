// study: the study's noisy experiments (Table 5, Figure 7): Monte-Carlo
// trials of every method under robot pose noise and pixel noise, from one
// prepared dataset (rwhe/study.h has the protocol).
//
//   study --dataset ../shared/datasets/CS_synthetic_3/dataset.yaml --trials 100
//     --pixel-sigma 0.25,0.5 --robot-noise study --json table5.json  (one line)
//   study --dataset D --trials 1000 --pixel-sigma 0,0.5,1,1.5,2 --shard 3/8 --json s3.json
//   study merge s1.json ... s8.json --json all.json --csv all.csv --plot fig7.svg
//   study --dataset D --methods opencv.park,ceres.rp1 --pixel-sigma 0.5 --robot-noise none
//     --uncertainty --json check.json  (can the error bars be believed?)
//
// Exit 0 on success, 2 on bad input with one line on stderr.
#include "rwhe/study.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "rwhe/arm.h"
#include "rwhe/dataset.h"
#include "rwhe/noise.h"
#include "rwhe/output_file.h"
#include "rwhe/pipeline.h"
#include "rwhe/report/html.h"
#include "rwhe/solver.h"
#include "study_output.h"
#include "tool_main.h"

namespace {

using rwhe_study::json;

std::vector<double> ParseSigmas(const std::string& arg) {
  std::vector<double> out;
  for (const std::string& item : rwhe_tools::SplitList(arg)) {
    size_t used = 0;
    double v = rwhe::kNaN;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || !std::isfinite(v) || v < 0) {
      throw rwhe::InputError("--pixel-sigma: '" + item +
                             "' is not a pixel sigma (a number >= 0, e.g. 0,0.25,0.5)");
    }
    out.push_back(v);
  }
  if (out.empty()) throw rwhe::InputError("--pixel-sigma names no sigma (e.g. 0,0.25,0.5)");
  return out;
}

void ParseShard(const std::string& arg, int* index, int* count) {
  const size_t slash = arg.find('/');
  try {
    if (slash != std::string::npos) {
      size_t a = 0, b = 0;
      const int k = std::stoi(arg.substr(0, slash), &a);
      const int n = std::stoi(arg.substr(slash + 1), &b);
      if (a == slash && b == arg.size() - slash - 1 && n >= 1 && k >= 1 && k <= n) {
        *index = k - 1;
        *count = n;
        return;
      }
    }
  } catch (const std::exception&) {
  }
  throw rwhe::InputError("--shard " + arg + ": give K/N with 1 <= K <= N, e.g. --shard 2/8");
}

// Output files are checked before hours of trials, not after
// (rwhe::CheckOutputPath: the folder exists and is writable, no folder
// where a file goes, no device, ...), and a plot is .svg or .png.
void CheckOutputs(const std::string& json_path, const std::string& csv_path,
                  const std::string& plot_path, const std::string& report_dir = "") {
  rwhe::CheckOutputPath("--json", json_path);
  rwhe::CheckOutputPath("--csv", csv_path);
  rwhe::CheckOutputPath("--plot", plot_path);
  rwhe::CheckOutputPath("--report", report_dir, rwhe::OutputKind::kFolder, "report.html");
  if (!plot_path.empty()) {
    const std::string ext = std::filesystem::path(plot_path).extension().string();
    if (ext != ".svg" && ext != ".png") {
      throw rwhe::InputError("--plot " + plot_path + ": name a .svg or a .png file");
    }
  }
}

void WriteOutputs(const json& run, const std::string& json_path, const std::string& csv_path,
                  const std::string& plot_path, bool print_table,
                  const std::string& report_dir = "") {
  if (print_table) std::cout << rwhe_study::SummaryTable(run);
  if (!json_path.empty()) rwhe::WriteFileAtomically(json_path, run.dump(1) + "\n");
  if (!csv_path.empty()) rwhe::WriteFileAtomically(csv_path, rwhe_study::SummaryCsv(run));
  if (!plot_path.empty()) rwhe_study::PlotFigure7(run, plot_path);
  if (!report_dir.empty()) {
    const std::string path = rwhe::WriteReportPage(report_dir, rwhe_study::StudyReportHtml(run));
    if (print_table) std::fprintf(stderr, "study: report written to %s\n", path.c_str());
  }
}

json ReadJson(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw rwhe::InputError("cannot read " + path + ": check the path");
  try {
    return json::parse(f);
  } catch (const json::exception& e) {
    throw rwhe::InputError(path + " is not a study JSON file: " + e.what());
  }
}

// Which of `files` (parsed JSON, with their paths) lacks what a study run's
// JSON holds, after reading them failed with `e` (a key missing, a number
// where an object goes): "PATH is not a study run's JSON (key 'levels' not
// found)". The first file that fails alone is named; else all of them.
std::string NotAStudyFile(const std::vector<json>& files, const std::vector<std::string>& paths,
                          const json::exception& e) {
  const std::string why = e.what();
  const std::string reason = why.substr(why.find(']') == std::string::npos ? 0 : why.find(']') + 2);
  for (size_t k = 0; k < files.size() && files.size() > 1; ++k) {
    try {
      rwhe_study::SummaryCsv(files[k]);
      rwhe_study::MergeShards({files[k]}, {paths[k]});
    } catch (const json::exception& alone) {
      const std::string w = alone.what();
      return paths[k] + " is not a study run's JSON (" +
             w.substr(w.find(']') == std::string::npos ? 0 : w.find(']') + 2) + ")";
    } catch (const std::exception&) {  // a shard of several: fine alone
    }
  }
  std::string names;
  for (const std::string& p : paths) names += (names.empty() ? "" : ", ") + p;
  return names +
         (paths.size() > 1 ? " are not study runs' JSON (" : " is not a study run's JSON (") +
         reason + ")";
}

// The orientation noise of section 3.3, derived from the KR5 arm.
rwhe::DerivedNoise Derive(int samples, uint64_t seed) {
  rwhe::DeriveNoiseOptions o;
  o.samples_per_config = samples;
  o.seed = seed;
  rwhe::DerivedNoise d = rwhe::DeriveRobotPoseNoise(o);
  if (!d.error.empty()) throw rwhe::InputError("derive-noise: " + d.error);
  return d;
}

json NoiseJson(const rwhe::RobotPoseNoise& n) {
  auto v = [](const rwhe::Vec3& x) { return json::array({x[0], x[1], x[2]}); };
  return {{"rot_mean_deg", v(n.rot_mean_deg)},
          {"rot_sigma_deg", v(n.rot_sigma_deg)},
          {"trans_mean_m", v(n.trans_mean_m)},
          {"trans_sigma_m", v(n.trans_sigma_m)}};
}

int RunDeriveNoise(int samples, uint64_t seed, const std::string& json_path) {
  const rwhe::DerivedNoise d = Derive(samples, seed);
  const rwhe::RobotPoseNoise published = rwhe::RobotPoseNoise::Study();
  std::printf(
      "KUKA KR5, 2 targets, %zu arm configurations, %d joint-noise draws each: %d of %d "
      "samples inside the position window\n",
      d.configs.size(), samples, d.kept, d.drawn);
  std::printf("orientation noise, deg    %-28s %-28s %s\n", "derived", "published",
              "sigma derived/published");
  const char* axes[] = {"yaw", "pitch", "roll"};
  for (int k = 0; k < 3; ++k) {
    std::printf("  %-5s mean %+.5f sigma %.5f      mean %+.5f sigma %.5f      %+.1f%%\n", axes[k],
                d.model.rot_mean_deg[k], d.model.rot_sigma_deg[k], published.rot_mean_deg[k],
                published.rot_sigma_deg[k],
                100.0 * (d.model.rot_sigma_deg[k] / published.rot_sigma_deg[k] - 1.0));
  }
  if (!json_path.empty()) {
    json derived = NoiseJson(d.model);
    derived["kept"] = d.kept;
    derived["drawn"] = d.drawn;
    json configs = json::array();
    for (const rwhe::DerivedConfig& c : d.configs) {
      configs.push_back({{"target", c.target},
                         {"config", c.config},
                         {"joints_rad", c.joints},
                         {"kept", c.kept},
                         {"drawn", c.drawn},
                         {"rot_sigma_deg", {c.sigma_deg[0], c.sigma_deg[1], c.sigma_deg[2]}}});
    }
    derived["configurations"] = configs;
    const json out = {{"arm", "KUKA KR5 (noise_model.md)"},
                      {"samples_per_config", samples},
                      {"seed", seed},
                      {"derived", derived},
                      {"published", NoiseJson(published)}};
    rwhe::WriteFileAtomically(json_path, out.dump(1) + "\n");
  }
  return 0;
}

// Where the time went, on stderr (never in the files: they must be the same
// bytes from run to run).
std::string TimeReport(const rwhe::StudyRun& run, const rwhe::StudyOptions& options) {
  std::map<std::string, double> ms;
  size_t trials = 0;
  for (const rwhe::LevelSamples& level : run.samples) {
    for (const auto& [method, outcomes] : level) {
      for (const rwhe::TrialOutcome& o : outcomes) ms[method] += o.time_ms;
      trials = std::max(trials, outcomes.size());
    }
  }
  trials *= run.samples.size();
  double total = run.noise_ms;
  for (const auto& [m, t] : ms) total += t;
  std::vector<std::pair<double, std::string>> order;
  for (const auto& [m, t] : ms) order.emplace_back(-t, m);
  std::sort(order.begin(), order.end());
  std::ostringstream s;
  s << "study: " << trials << " trials in " << rwhe_tools::Fixed(run.wall_s, 1) << " s wall on "
    << (options.threads > 0 ? options.threads : omp_get_num_procs()) << " threads, "
    << rwhe_tools::Fixed(total / 1000.0, 1) << " s of work; per trial: noise and PnP "
    << rwhe_tools::Fixed(run.noise_ms / std::max<size_t>(1, trials), 2) << " ms";
  for (const auto& [t, m] : order) {
    s << ", " << m << " " << rwhe_tools::Fixed(-t / std::max<size_t>(1, trials), 2) << " ms";
  }
  s << "\n";
  return s.str();
}

// The flags of a run of trials (study without a subcommand).
struct TrialFlags {
  std::string dataset_path, methods_arg = "study,ceres.rp1_ml", sigmas_arg = "0,0.25,0.5",
                            noise_arg = "study";
  std::string side_arg = "base", shard_arg, json_path, csv_path, plot_path, report_dir;
  std::string init = rwhe::RunOptions().init;
  int trials = 100, threads = 0, folds = 0;
  uint64_t seed = 1;
  bool quiet = false, keep_noise_from_methods = false, uncertainty = false, jackknife_all = false;
  const CLI::Option* sigmas_flag = nullptr;  // --pixel-sigma, to know whether it was given
};

// study merge SHARDS...
struct MergeFlags {
  CLI::App* command = nullptr;
  std::vector<std::string> shard_paths;
  std::string json, csv, plot, report;
  bool quiet = false;
};

// study plot RUN.json
struct ReplotFlags {
  CLI::App* command = nullptr;
  std::string run_json, plot, csv;
};

// study derive-noise
struct DeriveFlags {
  CLI::App* command = nullptr;
  int samples = 100;
  uint64_t seed = 1;
  std::string json;
};

// The trials' noise and methods.
void AddTrialFlags(CLI::App& app, TrialFlags* f) {
  app.add_option("--dataset", f->dataset_path,
                 "dataset manifest (dataset.yaml), with ground truth");
  app.add_option("--methods", f->methods_arg,
                 "study (the study's 12), all (every registered), or a comma-separated list; "
                 "mix them: study,ceres.rp1_ml");
  app.add_option("--trials", f->trials, "trials per pixel sigma")->check(CLI::Range(1, 100000000));
  f->sigmas_flag = app.add_option(
      "--pixel-sigma", f->sigmas_arg,
      "pixel noise sigmas, px, comma-separated (default 0,0.25,0.5; 0 on camera poses only)");
  app.add_option("--robot-noise", f->noise_arg,
                 "robot pose noise: study (published), derived (from the KR5 arm), none")
      ->check(CLI::IsMember({"study", "derived", "none"}));
  app.add_option("--robot-noise-side", f->side_arg,
                 "where N acts: base (N * base_from_tool, the study) or tool (base_from_tool * N)")
      ->check(CLI::IsMember({"base", "tool"}));
  app.add_flag("--hide-noise-model", f->keep_noise_from_methods,
               "do not tell noise-modelling methods (ceres.rp1_ml) the model the trials use");
  app.add_option("--seed", f->seed, "trial t at level l draws from (seed, l, t)")
      ->check(rwhe_tools::Uint64());
  app.add_option("--threads", f->threads, "threads, 0: every core")->check(CLI::Range(0, 4096));
  app.add_option("--shard", f->shard_arg, "run every N-th trial, from the K-th: K/N (merge them)");
  app.add_option("--init", f->init, "closed-form root of the iterative methods' chain");
}

// The error-bar check and the outputs.
void AddCheckAndOutputFlags(CLI::App& app, TrialFlags* f) {
  CLI::Option* uncertainty_flag = app.add_flag(
      "--uncertainty", f->uncertainty,
      "check each method's error bars against the truth (uncertainty_check in the "
      "JSON: predicted and empirical 1-sigma, 95% coverage); methods without error bars "
      "of their own get the jackknife, at one extra solve per view (or fold) per trial");
  app.add_flag("--jackknife-all", f->jackknife_all,
               "with --uncertainty: every method's error bars from the jackknife (the ones "
               "calibrate prints), also where the method has Jacobian ones")
      ->needs(uncertainty_flag);
  app.add_option("--folds", f->folds,
                 "with --uncertainty: the jackknife's folds, 0: one view left out per fold")
      ->check(CLI::Range(0, 100000))
      ->needs(uncertainty_flag);
  app.add_option("--json", f->json_path, "write the results as JSON");
  app.add_option("--csv", f->csv_path, "write the summaries as CSV");
  app.add_option("--plot", f->plot_path, "draw Figure 7's five panels (.svg or .png, gnuplot)");
  app.add_option("--report", f->report_dir,
                 "write DIR/report.html: the run on one self-contained page (Figure 7's five "
                 "panels inline, the summary per level)");
  app.add_flag("--quiet", f->quiet, "no progress and no table");
}

void AddMergeCommand(CLI::App& app, MergeFlags* m) {
  CLI::App* merge = app.add_subcommand("merge", "merge the JSON of every shard of one run");
  merge->add_option("shards", m->shard_paths, "the shards' JSON files")->required();
  merge->add_option("--json", m->json, "write the merged run as JSON");
  merge->add_option("--csv", m->csv, "write the summaries as CSV");
  merge->add_option("--plot", m->plot, "draw Figure 7 (.svg or .png)");
  merge->add_flag("--quiet", m->quiet, "no table");
  merge->add_option("--report", m->report, "write DIR/report.html of the merged run");
  m->command = merge;
}

void AddReplotCommand(CLI::App& app, ReplotFlags* r) {
  CLI::App* replot = app.add_subcommand("plot", "draw a finished run's JSON again (and its CSV)");
  replot->add_option("run", r->run_json, "a run's JSON (study --json or study merge --json)")
      ->required();
  replot->add_option("--plot", r->plot, "Figure 7 (.svg or .png)")->required();
  replot->add_option("--csv", r->csv, "also write the summaries as CSV");
  r->command = replot;
}

void AddDeriveCommand(CLI::App& app, DeriveFlags* d) {
  CLI::App* derive = app.add_subcommand(
      "derive-noise", "derive the robot orientation noise from the KR5 arm (section 3.3)");
  derive->add_option("--samples", d->samples, "joint-noise draws per arm configuration")
      ->check(CLI::Range(1, 100000000));
  derive->add_option("--seed", d->seed, "seed")->check(rwhe_tools::Uint64());
  derive->add_option("--json", d->json, "write the derived and published models as JSON");
  d->command = derive;
}

int RunMerge(const MergeFlags& m) {
  CheckOutputs(m.json, m.csv, m.plot, m.report);
  std::vector<json> shards;
  for (const std::string& p : m.shard_paths) shards.push_back(ReadJson(p));
  json run;
  try {
    run = rwhe_study::MergeShards(shards, m.shard_paths);
    WriteOutputs(run, m.json, m.csv, m.plot, !m.quiet, m.report);
  } catch (const json::exception& e) {
    throw rwhe::InputError(NotAStudyFile(shards, m.shard_paths, e) +
                           ": give the files study --shard K/N --json wrote");
  }
  return 0;
}

int RunReplot(const ReplotFlags& r) {
  CheckOutputs("", r.csv, r.plot);
  const json run = ReadJson(r.run_json);
  try {
    WriteOutputs(run, "", r.csv, r.plot, false);
  } catch (const json::exception& e) {
    throw rwhe::InputError(NotAStudyFile({run}, {r.run_json}, e) +
                           ": give the file study --json or study merge --json wrote");
  }
  return 0;
}

// The study's options from the flags (before the dataset is read).
rwhe::StudyOptions StudyOptionsOf(const TrialFlags& f) {
  rwhe::StudyOptions options;
  options.methods = rwhe_tools::ExpandMethods(f.methods_arg);
  options.trials = f.trials;
  options.pixel_sigmas = ParseSigmas(f.sigmas_arg);
  options.seed = f.seed;
  options.threads = f.threads;
  if (!f.shard_arg.empty()) ParseShard(f.shard_arg, &options.shard_index, &options.shard_count);
  options.noise_side = f.side_arg == "base" ? rwhe::NoiseSide::kBase : rwhe::NoiseSide::kTool;
  options.tell_methods_the_noise = !f.keep_noise_from_methods;
  if (f.noise_arg == "study") options.robot_noise = rwhe::RobotPoseNoise::Study();
  if (f.noise_arg == "derived") options.robot_noise = Derive(100, 1).model;
  if (!f.init.empty() && !rwhe::SolverRegistry().Has(f.init)) {
    rwhe::SolverRegistry().Create(f.init);
  }
  options.run.init = f.init;
  if (f.folds == 1 || f.folds == 2) {
    throw rwhe::InputError("--folds " + std::to_string(f.folds) +
                           ": the jackknife needs at least 3 folds; give 0 (one per view) or >= 3");
  }
  options.uncertainty = f.uncertainty;
  options.jackknife_all = f.jackknife_all;
  options.run.max_folds = f.folds;
  return options;
}

// Pixel noise on camera poses, where it cannot be applied: only the 0 px
// level (the default without --pixel-sigma), else an error.
void FitPixelSigmasToDataset(const TrialFlags& f, const rwhe::Dataset& dataset,
                             rwhe::StudyOptions* options) {
  if (dataset.board) return;
  if (f.sigmas_flag->count() == 0) options->pixel_sigmas = {0.0};
  for (double sigma : options->pixel_sigmas) {
    if (sigma == 0) continue;
    std::ostringstream level;
    level << sigma;
    throw rwhe::InputError(
        "--pixel-sigma " + f.sigmas_arg + ": " + f.dataset_path +
        " gives camera poses only (no images), so the " + level.str() +
        " px level would show robot noise alone: give --pixel-sigma 0 with --robot-noise "
        "study or derived, or a dataset with images");
  }
}

void CheckOutputsAreNotInputs(const TrialFlags& f, const rwhe::Dataset& dataset) {
  for (const auto& [flag, path] :
       {std::pair{"--json", f.json_path},
        {"--csv", f.csv_path},
        {"--plot", f.plot_path},
        {"--report", f.report_dir.empty()
                         ? std::string()
                         : (std::filesystem::path(f.report_dir) / "report.html").string()}}) {
    rwhe::CheckOutputIsNotInput(flag, path, rwhe::DatasetInputs(dataset));
  }
}

// The run's header in the JSON: what was asked.
rwhe_study::Header HeaderOf(const TrialFlags& f, const rwhe::Dataset& dataset,
                            const rwhe::StudyOptions& options) {
  rwhe_study::Header h;
  h.dataset = dataset.name;
  h.methods = options.methods;
  h.trials = f.trials;
  h.seed = f.seed;
  h.pixel_sigmas = options.pixel_sigmas;
  h.robot_noise_model = f.noise_arg;
  h.robot_noise = options.robot_noise;
  h.noise_side = options.noise_side;
  h.told = options.tell_methods_the_noise;
  h.init = f.init;
  h.uncertainty = f.uncertainty;
  h.jackknife_all = f.jackknife_all;
  h.folds = f.folds;
  return h;
}

// The dataset's views, prepared once for every trial.
rwhe::PreparedData PrepareOnce(const TrialFlags& f, const rwhe::Dataset& dataset,
                               rwhe::StudyOptions* options) {
  rwhe::PrepareOptions prep;
  prep.intrinsics_sensitivity = false;
  prep.progress = rwhe_tools::MakeProgress("study", f.quiet);
  rwhe::PreparedData data = rwhe::PrepareProblem(dataset, prep);
  rwhe_tools::ClearProgressLine();
  for (const rwhe::Warning& w : data.warnings)
    std::fprintf(stderr, "study: warning: %s\n", w.message.c_str());
  options->progress = prep.progress;
  return data;
}

// study --dataset D: the trials.
int RunTrials(const TrialFlags& f) {
  if (f.dataset_path.empty()) {
    std::fprintf(stderr, "study: --dataset PATH/dataset.yaml is required (see --help)\n");
    return 2;
  }
  rwhe::StudyOptions options = StudyOptionsOf(f);
  CheckOutputs(f.json_path, f.csv_path, f.plot_path, f.report_dir);
  // Before the detection: a run too large for the memory, ...
  if (const std::string why = options.Check(); !why.empty()) throw rwhe::InputError(why);
  const rwhe::Dataset dataset = rwhe::LoadDataset(f.dataset_path);
  // ... and pixel noise on camera poses, where it cannot be applied.
  FitPixelSigmasToDataset(f, dataset, &options);
  CheckOutputsAreNotInputs(f, dataset);
  options.setup = dataset.setup;
  if (!dataset.ground_truth && !f.quiet) {
    std::fprintf(stderr,
                 "study: warning: %s has no ground_truth: e_aR and e_at stay empty (null)\n",
                 f.dataset_path.c_str());
  }
  const rwhe::PreparedData data = PrepareOnce(f, dataset, &options);
  const rwhe::StudyRun run = rwhe::RunStudy(data.problem, dataset.ground_truth, options);
  rwhe_tools::FinishProgress();

  const rwhe_study::Header h = HeaderOf(f, dataset, options);
  if (!f.quiet) std::fputs(TimeReport(run, options).c_str(), stderr);
  const json out = rwhe_study::RunJson(rwhe_study::HeaderJson(h), run, options.pixel_sigmas,
                                       options.shard_index, options.shard_count);
  WriteOutputs(out, f.json_path, f.csv_path, f.plot_path, !f.quiet, f.report_dir);
  return 0;
}

int Run(int argc, char** argv) {
  CLI::App app{"rwhe study: every method under the study's robot pose and pixel noise"};
  TrialFlags trial;
  MergeFlags merge;
  ReplotFlags replot;
  DeriveFlags derive;
  AddTrialFlags(app, &trial);
  AddCheckAndOutputFlags(app, &trial);
  AddMergeCommand(app, &merge);
  AddReplotCommand(app, &replot);
  AddDeriveCommand(app, &derive);
  app.require_subcommand(0, 1);
  if (const int code = rwhe_tools::Parse(app, argc, argv, "study"); code >= 0) return code;

  if (merge.command->parsed()) return RunMerge(merge);
  if (replot.command->parsed()) return RunReplot(replot);
  if (derive.command->parsed()) {
    rwhe::CheckOutputPath("--json", derive.json);
    return RunDeriveNoise(derive.samples, derive.seed, derive.json);
  }
  return RunTrials(trial);
}

}  // namespace

int main(int argc, char** argv) { return rwhe_tools::Main("study", Run, argc, argv); }
