// RunMethods (pipeline.h): the asked methods along their initialisation
// chain, then their held-out folds.
#include "rwhe/pipeline.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <map>
#include <set>
#include <stdexcept>

#include "rwhe/cancel.h"

namespace rwhe {

namespace {

// Memoised runs along the initialisation chain.
class ChainRunner {
 public:
  ChainRunner(const Problem& problem, const std::optional<GroundTruth>& truth,
              const RunOptions& options)
      : problem_(problem), truth_(truth), options_(options) {}

  // Runs `names` and their seeds, each as soon as its seed is done, on
  // `threads` (OpenMP tasks with the seed as dependency): results do not
  // depend on `threads`. An exception in a method is rethrown here.
  void Run(const std::vector<std::string>& names, int threads) {
    std::map<std::string, int> depth;
    std::map<std::string, std::string> seed_of;
    std::set<std::string> in_progress;
    const std::function<int(const std::string&)> depth_of = [&](const std::string& name) {
      const auto known = depth.find(name);
      if (known != depth.end()) return known->second;
      if (!in_progress.insert(name).second) {
        throw std::invalid_argument("initialisation chain of '" + name + "' loops back to itself");
      }
      const SolverTraits traits = SolverRegistry().Create(name)->Traits();
      int d = 0;
      if (traits.needs_initial_guess) {
        seed_of[name] = SeedOf(name, traits);
        d = depth_of(seed_of[name]) + 1;
      }
      in_progress.erase(name);
      return depth[name] = d;
    };
    for (const std::string& name : names) depth_of(name);
    // Seeds before what they seed; the slots exist before the tasks, which
    // write their own and read their seed's while the map keeps its shape.
    std::vector<std::pair<int, std::string>> order;
    for (const auto& [name, d] : depth) order.emplace_back(d, name);
    std::sort(order.begin(), order.end());
    for (const auto& item : order) results_[item.second];
    std::exception_ptr failure;
    const MethodResult no_seed;  // what a root's task "waits" for: nothing writes it
    const std::atomic<bool>* cancel = CancelFlag();  // passed on to the tasks
#pragma omp parallel num_threads(threads > 0 ? threads : 1)
#pragma omp single
    for (const auto& item : order) {
      const std::string* name = &item.second;
      MethodResult* own = &results_.at(*name);
      const auto seed = seed_of.find(*name);
      const MethodResult* after = seed == seed_of.end() ? &no_seed : &results_.at(seed->second);
      // clang-format off
#pragma omp task firstprivate(name, own, after, cancel) shared(failure) depend(in: *after) depend(out: *own)
      // clang-format on
      {
        (void)after;  // only in the dependency
        try {
          const CancelScope scope(cancel);
          ThrowIfCancelled();
          *own = Compute(*name, SolverRegistry().Create(*name)->Traits());
        } catch (...) {
#pragma omp critical(rwhe_chain_failure)
          if (!failure) failure = std::current_exception();
        }
      }
    }
    if (failure) std::rethrow_exception(failure);
  }

  const MethodResult& Result(const std::string& name) const { return results_.at(name); }

 private:
  // One method, its seed (if any) already in results_.
  MethodResult Compute(const std::string& name, const SolverTraits& traits) const {
    SolverOptions solver_options = options_.solver;
    std::string init;
    MethodResult result;
    if (traits.needs_initial_guess) {
      init = SeedOf(name, traits);
      const MethodResult& seed = results_.at(init);
      if (seed.status != MethodStatus::kOk || !seed.estimate) {
        result.method = name;
        result.form = traits.formulation;
        result.status =
            seed.status == MethodStatus::kSkipped ? MethodStatus::kSkipped : MethodStatus::kFailed;
        result.message = "initial guess from " + init + " " + MethodStatusName(seed.status) + ": " +
                         seed.message;
      } else {
        solver_options.initial = *seed.estimate;
        solver_options.initial->refined_camera.reset();  // seeds give poses only
        solver_options.initial->uncertainty.reset();
        solver_options.initial->pixel_sigma.reset();
      }
    }
    if (result.method.empty()) result = RunMethod(name, problem_, truth_, solver_options);
    result.init = init;
    return result;
  }

  // The method seeding `name`: its default, with a closed-form root replaced
  // by the chosen one (not for the chosen root itself).
  std::string SeedOf(const std::string& name, const SolverTraits& traits) const {
    const std::string& seed = traits.default_init;
    if (seed.empty()) {
      throw std::logic_error("iterative method '" + name + "' names no default_init");
    }
    if (options_.init.empty() || name == options_.init) return seed;
    const bool seed_is_root = !SolverRegistry().Create(seed)->Traits().needs_initial_guess;
    return seed_is_root ? options_.init : seed;
  }

  const Problem& problem_;
  const std::optional<GroundTruth>& truth_;
  const RunOptions& options_;
  std::map<std::string, MethodResult> results_;
};

}  // namespace

std::vector<MethodResult> RunMethods(const std::vector<std::string>& names, const Problem& problem,
                                     const std::optional<GroundTruth>& truth,
                                     const RunOptions& options, const ProgressFn& progress) {
  // The chain's root is needed (and must be known) only when an iterative
  // method is asked for: closed-form methods alone run without it, e.g. in a
  // program that links one solver plugin.
  const bool seeded = std::any_of(names.begin(), names.end(), [](const std::string& name) {
    return SolverRegistry().Create(name)->Traits().needs_initial_guess;
  });
  if (seeded && !options.init.empty() && !SolverRegistry().Has(options.init)) {
    SolverRegistry().Create(options.init);  // throws, listing the known names
  }
  ChainRunner runner(problem, truth, options);
  std::vector<MethodResult> results;
  if (progress) progress("solving", 0, names.size());
  runner.Run(names, options.threads);
  ThrowIfCancelled();
  for (const std::string& name : names) results.push_back(runner.Result(name));
  if (progress) progress("solving", names.size(), names.size());
  if (options.holdout != RunOptions::Holdout::kOff) {
    std::vector<HoldoutJob> jobs;
    std::vector<size_t> of_job;
    for (size_t k = 0; k < results.size(); ++k) {
      const MethodResult& r = results[k];
      const bool wanted =
          options.holdout == RunOptions::Holdout::kAll || (r.estimate && !r.estimate->uncertainty);
      if (r.status == MethodStatus::kOk && wanted) {
        jobs.push_back({r.method, *r.estimate, r.time_ms});
        of_job.push_back(k);
      }
    }
    if (progress) progress("held-out views", 0, jobs.size());
    std::vector<HoldoutResult> held_out =
        LeaveViewsOut(jobs, problem, options.solver, options.threads, options.max_folds);
    ThrowIfCancelled();
    for (size_t j = 0; j < jobs.size(); ++j) results[of_job[j]].holdout = std::move(held_out[j]);
    if (progress) progress("held-out views", jobs.size(), jobs.size());
  }
  for (MethodResult& r : results) {
    if (r.estimate) r.uncertainty_jacobian = r.estimate->uncertainty;
    r.uncertainty =
        r.holdout && r.holdout->jackknife ? r.holdout->jackknife : r.uncertainty_jacobian;
  }
  return results;
}

}  // namespace rwhe
