// bench_solvers: solve time of every registered method on one dataset,
// detection and intrinsics excluded (they run once, before timing).
//
//   bench_solvers --dataset ../shared/datasets/kuka_1/dataset.yaml --repeat 20
//   bench_solvers --dataset ... --methods study      (the study's 12 methods)
//   bench_solvers --dataset ... --methods ceres.rp1,ceres.rz
//
// Prints each method's median solve time (its Jacobian error bars
// included), the sum over the study's 12 methods, and the median of the
// whole RunMethods call (the named methods and their initialisation chain
// together, scoring included). One thread: run it alone on the machine.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>

#include "rwhe/pipeline.h"
#include "rwhe/study.h"
#include "tool_main.h"

namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

int Run(int argc, char** argv) {
  CLI::App app{"rwhe bench_solvers: solve time of every method on a dataset"};
  std::string dataset_path, methods_arg = "all";
  int repeat = 10;
  app.add_option("--dataset", dataset_path, "dataset manifest (dataset.yaml)")->required();
  app.add_option("--repeat", repeat, "timed repetitions")->check(CLI::Range(1, 10000));
  app.add_option("--methods", methods_arg,
                 "comma-separated methods, 'all' (every registered one) or 'study' (the "
                 "study's 12)");
  if (const int code = rwhe_tools::Parse(app, argc, argv, "bench_solvers"); code >= 0) return code;
  const rwhe::Dataset dataset = rwhe::LoadDataset(dataset_path);
  const rwhe::PreparedData data = rwhe::PrepareProblem(dataset, rwhe::PrepareOptions());
  const std::vector<std::string>& study = rwhe::StudyMethods();
  const std::vector<std::string> methods = methods_arg == "all" ? rwhe::SolverRegistry().Names()
                                           : methods_arg == "study"
                                               ? study
                                               : rwhe_tools::SplitList(methods_arg);
  for (const std::string& m : methods) {
    if (!rwhe::SolverRegistry().Has(m)) rwhe::SolverRegistry().Create(m);  // throws, naming them
  }

  std::map<std::string, std::vector<double>> per_method;
  std::map<std::string, std::string> status;
  std::vector<double> totals;
  for (int k = 0; k < repeat; ++k) {
    const auto start = std::chrono::steady_clock::now();
    const std::vector<rwhe::MethodResult> results =
        rwhe::RunMethods(methods, data.problem, dataset.ground_truth);
    totals.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
            .count());
    for (const rwhe::MethodResult& r : results) {
      per_method[r.method].push_back(r.time_ms);
      status[r.method] = rwhe::MethodStatusName(r.status);
    }
  }
  std::printf("dataset %s: %zu views, %zu methods, %d repetitions (median times)\n",
              dataset.name.c_str(), data.problem.views.size(), methods.size(), repeat);
  double sum = 0, study_sum = 0;
  size_t study_count = 0;
  for (const std::string& m : methods) {
    const double t = Median(per_method[m]);
    sum += t;
    if (std::find(study.begin(), study.end(), m) != study.end()) {
      study_sum += t;
      ++study_count;
    }
    std::printf("  %-22s %9.3f ms  %s\n", m.c_str(), t, status[m].c_str());
  }
  std::printf("  %-22s %9.3f ms\n", "sum of solves", sum);
  if (study_count == study.size()) {
    std::printf("  %-22s %9.3f ms\n", "the study's 12", study_sum);
  }
  std::printf("  %-22s %9.3f ms  (RunMethods, scoring included)\n", "all together", Median(totals));
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return rwhe_tools::Main("bench_solvers", Run, argc, argv); }
