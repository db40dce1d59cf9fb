// Cancelling a calibration (rwhe/cancel.h), as the Python module's Ctrl-C
// does: the flag reaches the stages' worker threads, a set flag ends the
// chain, the held-out folds and a Ceres solve with rwhe::Cancelled, and work
// without a scope (every tool) runs as before.
#include "rwhe/cancel.h"

#include <atomic>
#include <catch2/catch.hpp>
#include <thread>

#include "rwhe/holdout.h"
#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"

namespace {

rwhe::Problem Scene(int views, uint64_t seed) {
  rwhe::SceneSpec spec;
  spec.num_views = views;
  spec.seed = seed;
  return rwhe::MakeSyntheticProblem(spec);
}

}  // namespace

TEST_CASE("cancel: a scope sets this thread's flag and gives the previous one back", "[cancel]") {
  std::atomic<bool> outer{false}, inner{true};
  CHECK(rwhe::CancelFlag() == nullptr);
  CHECK_FALSE(rwhe::CancelRequested());
  {
    const rwhe::CancelScope a(&outer);
    CHECK(rwhe::CancelFlag() == &outer);
    CHECK_NOTHROW(rwhe::ThrowIfCancelled());
    {
      const rwhe::CancelScope b(&inner);
      CHECK_THROWS_AS(rwhe::ThrowIfCancelled(), rwhe::Cancelled);
      // Another thread has its own flag: none.
      bool other_sees = true;
      std::thread([&] { other_sees = rwhe::CancelFlag() != nullptr; }).join();
      CHECK_FALSE(other_sees);
    }
    CHECK(rwhe::CancelFlag() == &outer);
  }
  CHECK(rwhe::CancelFlag() == nullptr);
}

TEST_CASE("cancel: a set flag ends RunMethods, the folds included, with Cancelled", "[cancel]") {
  const rwhe::Problem p = Scene(10, 4);
  rwhe::RunOptions options;
  options.holdout = rwhe::RunOptions::Holdout::kAll;
  options.threads = 2;
  const std::vector<std::string> methods = {"rwhe.li", "ceres.rp1"};
  // Unset: the same results as without a scope.
  std::atomic<bool> flag{false};
  std::vector<rwhe::MethodResult> with_scope;
  {
    const rwhe::CancelScope scope(&flag);
    with_scope = rwhe::RunMethods(methods, p, std::nullopt, options);
  }
  const std::vector<rwhe::MethodResult> without =
      rwhe::RunMethods(methods, p, std::nullopt, options);
  REQUIRE(with_scope.size() == 2);
  for (size_t k = 0; k < 2; ++k) {
    REQUIRE(with_scope[k].status == rwhe::MethodStatus::kOk);
    CHECK(with_scope[k].estimate->tool_from_cam.matrix() ==
          without[k].estimate->tool_from_cam.matrix());
    CHECK(with_scope[k].holdout->folds_solved == without[k].holdout->folds_solved);
  }
  // Set: no result.
  flag = true;
  const rwhe::CancelScope scope(&flag);
  CHECK_THROWS_AS(rwhe::RunMethods(methods, p, std::nullopt, options), rwhe::Cancelled);
  const rwhe::Estimate full = *without[1].estimate;
  // A solver that sees the flag (ceres.*) stops with Cancelled, not as a failed method.
  rwhe::SolverOptions seeded;
  seeded.initial = full;
  CHECK_THROWS_AS(rwhe::RunMethod("ceres.rp1", p, std::nullopt, seeded), rwhe::Cancelled);
  CHECK_THROWS_AS(rwhe::LeaveOneViewOut("ceres.rp1", p, full, rwhe::SolverOptions(), 2),
                  rwhe::Cancelled);
}
