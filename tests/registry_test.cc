// The registries and plugin loading (rwhe/registry.h): a duplicate name
// recorded instead of thrown inside static initialisers, and plugins that
// cannot be loaded named in an InputError.
#include "rwhe/registry.h"

#include <catch2/catch.hpp>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "rwhe/detector.h"
#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/solver.h"
#include "test_util.h"

TEST_CASE("registry: a duplicate name keeps the first entry and is reported once",
          "[core][registry][hardening]") {
  rwhe::Registry<int> registry("thing");
  registry.Register("a", [] { return std::make_unique<int>(1); });
  CHECK_NOTHROW(registry.Register("a", [] { return std::make_unique<int>(2); }));
  CHECK(*registry.Create("a") == 1);
  CHECK(registry.TakeConflicts() == std::vector<std::string>{"a"});
  CHECK(registry.TakeConflicts().empty());
  // An unknown name of any length is echoed cut short.
  try {
    registry.Create(std::string(5000, 'q'));
    FAIL("no throw");
  } catch (const std::invalid_argument& e) {
    CHECK(std::string(e.what()).size() < 200);
    CHECK_THAT(e.what(), Catch::Contains("qqq...") && Catch::Contains("(known: a)"));
  }
  // The built-in plugins register each name once.
  CHECK(rwhe::SolverRegistry().TakeConflicts().empty());
  CHECK(rwhe::DetectorRegistry().TakeConflicts().empty());
}

TEST_CASE("LoadPlugin: missing, not a library, duplicate names: InputError naming the file",
          "[core][registry][hardening]") {
  CHECK_INPUT_ERROR(rwhe::LoadPlugin("/nonexistent/plugin.so"), "cannot load plugin",
                    "/nonexistent/plugin.so");
  CHECK_INPUT_ERROR(rwhe::LoadPlugin(RWHE_TEST_DUP_PLUGIN), RWHE_TEST_DUP_PLUGIN,
                    "registers solver 'opencv.park'", "already registered");
  // The first opencv.park is the one that stays.
  const rwhe::Problem p = rwhe::MakeSyntheticProblem(rwhe::SceneSpec());
  const rwhe::MethodResult r = rwhe::RunMethod("opencv.park", p, std::nullopt);
  CHECK(r.status == rwhe::MethodStatus::kOk);
}
