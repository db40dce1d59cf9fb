// bench_folds: the held-out folds as planned (rwhe/holdout.h, PlanFolds:
// capped LM steps from the full estimate; for visp.handeye Gauss-Newton
// steps on ViSP's VVS cost instead of ViSP's calibrate) against exact folds
// (each solved to convergence, as many as asked), per dataset and method:
// held-out px, mm and deg, the jackknife sigmas of X, the folds' time, and
// the ratios planned / exact; for visp.handeye also each fold's X against
// ViSP's own on the fold's views (the largest angle and distance).
//
//   bench_folds                                   (the four study datasets, 10 folds)
//   bench_folds --datasets ../shared/datasets/kuka_1/dataset.yaml --folds 0
//   bench_folds --methods ceres.rp1,ceres.rz --threads 2
//
// Each dataset is prepared as calibrate prepares it (detection, the camera,
// outlier screening), every method solved once on all views, then both
// kinds of folds run from those estimates. A ratio outside [1 - tol, 1 + tol]
// (--tol, default 0.05) is marked '!' and makes the exit status 1, for the
// methods whose plan differs from exact folds (same folds, capped steps);
// a method with fewer folds than asked would be shown, not judged: its
// grouped jackknife is another estimate. The times are the folds' process
// CPU time (with --threads 1, the default, one fold at a time), each
// method's folds run alone.
//
// The opencv.* methods whose folds are solved by rwhe's replica of OpenCV
// 4.6 (plugins/solvers/opencv/opencv_hand_eye_replica.h; the plan's note
// says so) should give the exact folds' numbers, not merely near them: they
// are judged at --replica-tol (default 1e-6 relative) and their worst ratio
// is printed in full.
//
//   bench_folds --methods opencv.tsai,opencv.park,opencv.horaud,opencv.andreff,opencv.daniilidis
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench_util.h"
#include "rwhe/calibration.h"
#include "rwhe/holdout.h"
#include "rwhe/pipeline.h"
#include "tool_main.h"

namespace {

// sqrt of the trace of X's rotation (deg) and translation (mm) covariance
// blocks, and the six component sigmas.
struct Sigmas {
  double rot_deg = rwhe::kNaN, trans_mm = rwhe::kNaN;
  Eigen::Matrix<double, 6, 1> components = Eigen::Matrix<double, 6, 1>::Constant(rwhe::kNaN);
};

Sigmas SigmasOf(const rwhe::HoldoutResult& h) {
  Sigmas s;
  if (!h.jackknife) return s;
  s.components = rwhe::SigmaDegMm(h.jackknife->tool_from_cam);
  s.rot_deg = s.components.head<3>().norm();
  s.trans_mm = s.components.tail<3>().norm();
  return s;
}

double Ratio(double cheap, double exact) {
  if (!std::isfinite(cheap) && !std::isfinite(exact)) return 1.0;  // neither has it
  return cheap / exact;
}

std::string RatioText(double r, double tol, bool judged, bool* bad) {
  const bool off = !(std::abs(r - 1.0) <= tol);
  if (off && judged) *bad = true;
  return rwhe_tools::Fixed(r, 4) + (off && judged ? "!" : " ");
}

struct Flags {
  std::string datasets_arg;
  std::string methods_arg = "all";
  int folds = 10, threads = 1;
  double tol = 0.05, replica_tol = 1e-6;
};

void AddFlags(CLI::App& app, Flags* f) {
  const std::string root = std::string(RWHE_SOURCE_DIR) + "/../shared/datasets/";
  f->datasets_arg = root + "kuka_1/dataset.yaml," + root + "kuka_3/dataset.yaml," + root +
                    "CS_synthetic_1/dataset.yaml," + root + "CS_synthetic_3/dataset.yaml";
  app.add_option("--datasets", f->datasets_arg, "comma-separated dataset manifests");
  app.add_option("--methods", f->methods_arg, "all, or a comma-separated list of method names");
  app.add_option("--folds", f->folds, "folds asked (calibrate's default 10; 0: one per view)")
      ->check(CLI::Range(0, 1000000));
  app.add_option("--threads", f->threads, "threads for the solves and folds")
      ->check(CLI::Range(1, 1024));
  app.add_option("--tol", f->tol, "relative tolerance of the ratios")->check(CLI::Range(0.0, 1.0));
  app.add_option("--replica-tol", f->replica_tol,
                 "relative tolerance of the ratios of folds by a replica (opencv.*)")
      ->check(CLI::Range(0.0, 1.0));
}

// Both kinds of folds of every method solved on all views, each method's
// folds alone, timed in the process's CPU time.
struct FoldRuns {
  std::vector<rwhe::HoldoutJob> jobs;
  std::vector<rwhe::HoldoutResult> exact, planned;
  std::vector<double> exact_cpu, planned_cpu;
};

FoldRuns RunFolds(const rwhe::Calibration& c, const rwhe::SolverOptions& solver, int threads,
                  int folds) {
  FoldRuns runs;
  for (const rwhe::MethodResult& r : c.results) {
    if (r.status == rwhe::MethodStatus::kOk) {
      runs.jobs.push_back({r.method, *r.estimate, r.time_ms});
    }
  }
  for (const rwhe::HoldoutJob& job : runs.jobs) {
    for (const rwhe::FoldSolve solve : {rwhe::FoldSolve::kExact, rwhe::FoldSolve::kPlanned}) {
      const double start = rwhe_bench::ProcessCpuMs();
      rwhe::HoldoutResult h = rwhe::LeaveOneViewOut(job.method, c.data.problem, job.full, solver,
                                                    threads, folds, solve);
      const double cpu = rwhe_bench::ProcessCpuMs() - start;
      if (solve == rwhe::FoldSolve::kExact) {
        runs.exact.push_back(std::move(h));
        runs.exact_cpu.push_back(cpu);
      } else {
        runs.planned.push_back(std::move(h));
        runs.planned_cpu.push_back(cpu);
      }
    }
  }
  return runs;
}

// The largest |ratio - 1| of planned against exact over both forms' px, mm
// and deg and X's six sigmas (1e9 for a ratio that is not finite).
double WorstRatio(const rwhe::HoldoutResult& p, const rwhe::HoldoutResult& e) {
  const Sigmas se = SigmasOf(e), sp = SigmasOf(p);
  double worst = 0;
  for (const auto& [a, b] :
       std::vector<std::pair<double, double>>{{p.axzb.rrmse_px, e.axzb.rrmse_px},
                                              {p.axzb.mm, e.axzb.mm},
                                              {p.axzb.deg, e.axzb.deg},
                                              {p.axxb.rrmse_px, e.axxb.rrmse_px},
                                              {p.axxb.mm, e.axxb.mm},
                                              {p.axxb.deg, e.axxb.deg}}) {
    const double r = Ratio(a, b);
    worst = std::max(worst, std::isfinite(r) ? std::abs(r - 1.0) : 1e9);
  }
  for (int i = 0; i < 6; ++i) {
    const double r = Ratio(sp.components[i], se.components[i]);
    worst = std::max(worst, std::isfinite(r) ? std::abs(r - 1.0) : 1e9);
  }
  return worst;
}

// One row per method: planned held-out errors and sigmas with their ratios
// to the exact ones. True when a judged ratio is outside its tolerance.
bool PrintRatioTable(const rwhe::Dataset& dataset, const rwhe::Problem& problem,
                     const FoldRuns& runs, const Flags& f) {
  std::printf(
      "\n%s: %zu views, %d folds asked; held-out AXZB px / mm / deg and the jackknife sigma of "
      "X (rotation deg, translation mm: root sum of squares of the 3 axes), planned / exact; "
      "worst: the largest |ratio - 1| over both forms' px, mm, deg and X's 6 sigmas\n",
      dataset.name.c_str(), problem.views.size(), f.folds);
  std::printf("  %-18s %5s %5s %8s %8s %8s %8s %8s %8s %8s %8s %9s %9s %7s\n", "method", "folds",
              "steps", "px", "ratio", "mm", "ratio", "deg", "ratio", "sig.rot", "ratio", "sig.mm",
              "ratio", "worst");
  bool bad = false;
  for (size_t k = 0; k < runs.jobs.size(); ++k) {
    const rwhe::HoldoutResult& e = runs.exact[k];
    const rwhe::HoldoutResult& p = runs.planned[k];
    // Judged: the plans with the same folds (capped steps, or exact); a
    // replica's folds against the replica tolerance.
    const bool judged = p.folds == e.folds;
    const bool replica = p.note.rfind("folds by rwhe's replica", 0) == 0;
    const double row_tol = replica ? f.replica_tol : f.tol;
    const Sigmas se = SigmasOf(e), sp = SigmasOf(p);
    const double worst = WorstRatio(p, e);
    bool row_bad = false;
    std::printf(
        "  %-18s %2d/%-2d %5d %8s %8s %8s %8s %8s %8s %8s %8s %9s %9s %6.2f%%%s\n",
        runs.jobs[k].method.c_str(), p.folds, e.folds, p.max_steps,
        rwhe_tools::Fixed(p.axzb.rrmse_px, 4).c_str(),
        RatioText(Ratio(p.axzb.rrmse_px, e.axzb.rrmse_px), row_tol, judged, &row_bad).c_str(),
        rwhe_tools::Fixed(p.axzb.mm, 3).c_str(),
        RatioText(Ratio(p.axzb.mm, e.axzb.mm), row_tol, judged, &row_bad).c_str(),
        rwhe_tools::Fixed(p.axzb.deg, 4).c_str(),
        RatioText(Ratio(p.axzb.deg, e.axzb.deg), row_tol, judged, &row_bad).c_str(),
        rwhe_tools::Fixed(sp.rot_deg, 5).c_str(),
        RatioText(Ratio(sp.rot_deg, se.rot_deg), row_tol, judged, &row_bad).c_str(),
        rwhe_tools::Fixed(sp.trans_mm, 4).c_str(),
        RatioText(Ratio(sp.trans_mm, se.trans_mm), row_tol, judged, &row_bad).c_str(), 100 * worst,
        judged && worst > row_tol ? "!" : (judged ? "" : " (fewer folds)"));
    if (replica) std::printf("  %-18s replica folds: worst |ratio - 1| %.1e\n", "", worst);
    if (judged && worst > row_tol) bad = true;
    bad = bad || row_bad;
  }
  return bad;
}

// The folds' CPU time per method; adds the dataset's to the totals.
void PrintFoldTimes(const FoldRuns& runs, double* planned_ms, double* exact_ms) {
  std::printf(
      "  folds' CPU time (ms), planned / exact, and the full solve's (wall, ms); the plan:\n");
  double dataset_exact_ms = 0, dataset_planned_ms = 0;
  for (size_t k = 0; k < runs.jobs.size(); ++k) {
    std::printf("    %-18s %8.1f / %8.1f ms  (solve %7.1f ms)%s%s\n", runs.jobs[k].method.c_str(),
                runs.planned_cpu[k], runs.exact_cpu[k], runs.jobs[k].full_time_ms,
                runs.planned[k].note.empty() ? "" : "  ", runs.planned[k].note.c_str());
    dataset_planned_ms += runs.planned_cpu[k];
    dataset_exact_ms += runs.exact_cpu[k];
  }
  std::printf("    %-18s %8.1f / %8.1f ms\n", "all", dataset_planned_ms, dataset_exact_ms);
  *planned_ms += dataset_planned_ms;
  *exact_ms += dataset_exact_ms;
}

// visp.handeye's folds start from its full estimate although it is no
// iterative method: each planned fold's X against ViSP's calibrate on the
// same views, solved here again as LeaveOneViewOut solves them.
void CompareViSPFolds(const rwhe::HoldoutJob& job, const rwhe::Problem& problem,
                      const rwhe::SolverOptions& solver, int folds) {
  const rwhe::FoldPlan plan = rwhe::PlanFolds(job.method, problem.views.size(), folds);
  if (plan.max_steps == 0) return;
  rwhe::SolverOptions capped = solver;
  capped.uncertainty = false;
  capped.initial = job.full;
  capped.initial->uncertainty.reset();
  capped.max_iterations = plan.max_steps;
  capped.accept_iteration_limit = true;
  double worst_deg = 0, worst_mm = 0;
  int compared = 0, steps_max = 0;
  for (int f = 0; f < plan.folds; ++f) {
    const rwhe::Problem part = rwhe::WithoutFold(problem, f, plan.folds);
    const rwhe::MethodResult e = rwhe::SolveMethod(job.method, part, solver);
    const rwhe::MethodResult p = rwhe::SolveMethod(job.method, part, capped);
    if (e.status != rwhe::MethodStatus::kOk || p.status != rwhe::MethodStatus::kOk) continue;
    ++compared;
    steps_max = std::max(steps_max, p.summary.iterations);
    const rwhe::Rigid& xe = e.estimate->tool_from_cam;
    const rwhe::Rigid& xp = p.estimate->tool_from_cam;
    worst_deg = std::max(worst_deg, rwhe::Deg(rwhe::GeodesicAngle(xe.linear(), xp.linear())));
    worst_mm = std::max(worst_mm, 1e3 * (xe.translation() - xp.translation()).norm());
  }
  std::printf(
      "    %s: %d of %d folds compared, planned fold X from ViSP's own fold X at most "
      "%.3g deg, %.3g mm (steps taken at most %d)\n",
      job.method.c_str(), compared, plan.folds, worst_deg, worst_mm, steps_max);
}

// One dataset: prepared and solved as calibrate does, then both kinds of
// folds. True when a judged ratio is outside its tolerance.
bool BenchDataset(const std::string& path, const Flags& f, double* planned_ms, double* exact_ms) {
  const rwhe::Dataset dataset = rwhe::LoadDataset(path);
  rwhe::CalibrationOptions options;
  options.prepare.threads = f.threads;
  options.methods = rwhe_tools::ExpandMethods(f.methods_arg);
  options.methods_are_all = f.methods_arg == "all";
  options.run.threads = f.threads;
  options.run.holdout = rwhe::RunOptions::Holdout::kOff;
  const rwhe::Calibration c = rwhe::CalibrateDataset(dataset, options);
  // The folds' solver options as RunMethods passes them.
  rwhe::SolverOptions solver = options.run.solver;
  solver.robot_noise_inverse = dataset.setup == rwhe::Setup::kEyeToHand;
  solver.fit_board_scale = dataset.fit_board_scale;

  const FoldRuns runs = RunFolds(c, solver, f.threads, f.folds);
  const bool bad = PrintRatioTable(dataset, c.data.problem, runs, f);
  PrintFoldTimes(runs, planned_ms, exact_ms);
  for (const rwhe::HoldoutJob& job : runs.jobs) {
    if (job.method == "visp.handeye") CompareViSPFolds(job, c.data.problem, solver, f.folds);
  }
  return bad;
}

int Run(int argc, char** argv) {
  CLI::App app{"rwhe bench_folds: planned (cheap) held-out folds against exact ones"};
  Flags f;
  AddFlags(app, &f);
  if (const int code = rwhe_tools::Parse(app, argc, argv, "bench_folds"); code >= 0) return code;

  bool bad = false;
  double total_exact_ms = 0, total_planned_ms = 0;
  for (const std::string& path : rwhe_tools::SplitList(f.datasets_arg)) {
    if (BenchDataset(path, f, &total_planned_ms, &total_exact_ms)) bad = true;
  }
  std::printf("\nall datasets: folds %.1f ms planned, %.1f ms exact; %s (tolerance %.0f%%)\n",
              total_planned_ms, total_exact_ms,
              bad ? "SOME RATIOS OUTSIDE THE TOLERANCE" : "every judged ratio within the tolerance",
              100 * f.tol);
  return bad ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) { return rwhe_tools::Main("bench_folds", Run, argc, argv); }
