// The registries and the solver-side helpers of registry.cc (rwhe/registry.h,
// solver.h): a duplicate name recorded instead of thrown inside static
// initialisers, plugins that cannot be loaded named in an InputError, names
// listed in order, an unknown name refused with the known ones, the built-in
// registries' kinds and members, SolverOptions::Check, CheckViewCount,
// SetFailure and the enum names.
#include "rwhe/registry.h"

#include <catch2/catch.hpp>
#include <cmath>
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

using namespace rwhe;

namespace {

struct Thing {
  virtual ~Thing() = default;
  virtual int Id() const = 0;
};
template <int kId>
struct ThingOf : Thing {
  int Id() const override { return kId; }
};

}  // namespace

TEST_CASE("registry: names in order, each factory its own, an unknown name lists the known",
          "[registry]") {
  Registry<Thing> things("thing");
  things.Register("b.two", [] { return std::make_unique<ThingOf<2>>(); });
  things.Register("a.one", [] { return std::make_unique<ThingOf<1>>(); });
  CHECK(things.kind() == "thing");
  CHECK(things.Names() == std::vector<std::string>{"a.one", "b.two"});
  CHECK(things.Has("a.one"));
  CHECK_FALSE(things.Has("a"));
  CHECK(things.Create("a.one")->Id() == 1);
  CHECK(things.Create("b.two")->Id() == 2);
  CHECK(things.Create("b.two") != things.Create("b.two"));  // a new object per call
  CHECK_THROWS_WITH(things.Create("c.three"), "unknown thing 'c.three' (known: a.one, b.two)");
  // A long name is cut to 80 characters in the message.
  const std::string long_name(200, 'x');
  CHECK_THROWS_WITH(things.Create(long_name),
                    "unknown thing '" + std::string(77, 'x') + "...' (known: a.one, b.two)");
  CHECK(things.TakeConflicts().empty());

  // The built-in registries.
  CHECK(SolverRegistry().kind() == "solver");
  CHECK(DetectorRegistry().kind() == "detector");
  for (const std::string name : {"opencv.park", "rwhe.shah", "ceres.rp1", "visp.handeye"}) {
    INFO(name);
    CHECK(SolverRegistry().Has(name));
  }
  for (const std::string name : {"chessboard", "charuco", "apriltag"}) {
    INFO(name);
    CHECK(DetectorRegistry().Has(name));
  }
  CHECK_THROWS_AS(SolverRegistry().Create("opencv.nosuch"), std::invalid_argument);
}

TEST_CASE("SolverOptions::Check names the bad option, CheckViewCount and SetFailure the method",
          "[registry][solver]") {
  CHECK(SolverOptions().Check().empty());
  const auto why = [](const SolverOptions& o) { return o.Check(); };
  SolverOptions o;
  o.max_iterations = 0;
  CHECK(why(o) == "max_iterations must be positive");
  for (const double sigma : {0.0, -0.5, std::nan(""), HUGE_VAL}) {
    INFO(sigma);
    SolverOptions s;
    s.pixel_sigma = sigma;
    CHECK(why(s) == "pixel_sigma must be positive and finite");
  }
  SolverOptions noise;
  noise.robot_noise = RobotPoseNoise();
  CHECK(noise.Check().empty());
  noise.robot_noise->rot_sigma_deg.x() = -1.0;
  CHECK(why(noise) == "robot pose noise has a negative sigma");

  Problem p;
  p.views.resize(2);
  SolverSummary s;
  s.success = true;
  s.iterations = 7;
  CHECK_FALSE(CheckViewCount(p, 3, "test.method", &s));
  CHECK_FALSE(s.success);
  CHECK(s.iterations == 0);
  CHECK(s.message == "test.method: needs at least 3 views, got 2");
  SolverSummary enough;
  CHECK(CheckViewCount(p, 2, "test.method", &enough));
  CHECK_FALSE(enough.success);  // started as a failure: the solver sets success
  SolverSummary failed;
  failed.success = true;
  SetFailure("test.method", "rank deficient", &failed);
  CHECK_FALSE(failed.success);
  CHECK(failed.message == "test.method: rank deficient");

  CHECK(std::string(TerminationName(Termination::kNotIterative)) == "NOT_ITERATIVE");
  CHECK(std::string(TerminationName(Termination::kConvergence)) == "CONVERGENCE");
  CHECK(std::string(TerminationName(Termination::kNoConvergence)) == "NO_CONVERGENCE");
  CHECK(std::string(TerminationName(Termination::kFailure)) == "FAILURE");
  CHECK(std::string(FormulationName(Formulation::kAXXB)) == "AXXB");
  CHECK(std::string(FormulationName(Formulation::kAXZB)) == "AXZB");
}
