// The registry contract: every registered solver recovers the truth on a
// noise-free synthetic problem, scored in both formulations.
#include <catch2/catch.hpp>
#include <fstream>
#include <string>

#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

using namespace rwhe;

TEST_CASE("every registered solver recovers the truth on noise-free data", "[solver][contract]") {
  SceneSpec spec;
  spec.num_views = 12;
  const Problem problem = MakeSyntheticProblem(spec);
  const GroundTruth truth{spec.tool_from_cam, spec.base_from_target};
  REQUIRE(SolverRegistry().Names().size() >= 8);
  // Closed forms are exact to rounding; iterative methods to their tolerances.
  for (const std::string& name : rwhe_test::ProjectSolvers()) {
    SolverOptions options;
    if (SolverRegistry().Create(name)->Traits().needs_initial_guess) {
      // Iterative methods start from a perturbed truth (10 deg, 50 mm).
      options.initial = rwhe_test::PerturbedStart(spec);
    }
    const MethodResult r = RunMethod(name, problem, truth, options);
    const double tol = options.initial ? 1e-6 : 1e-9;
    INFO(name << ": " << rwhe::MethodStatusName(r.status) << " " << r.message);
    REQUIRE(r.status == rwhe::MethodStatus::kOk);
    const Estimate& e = *r.estimate;
    CHECK(GeodesicAngle(e.tool_from_cam.linear(), spec.tool_from_cam.linear()) < tol);
    CHECK((e.tool_from_cam.translation() - spec.tool_from_cam.translation()).norm() < tol);
    REQUIRE(e.base_from_target.has_value());
    CHECK(GeodesicAngle(e.base_from_target->linear(), spec.base_from_target.linear()) < tol);
    CHECK((e.base_from_target->translation() - spec.base_from_target.translation()).norm() < tol);
    for (const Metrics* m : {&r.metrics_axxb, &r.metrics_axzb}) {
      // Scaled from tol (rad, m): degrees, millimetres, pixels at f = 1000 px.
      CHECK(m->e_rR_deg < 100 * tol);
      CHECK(m->e_rt_mm < 1000 * tol);
      CHECK(m->rrmse_px < 1000 * tol);
      CHECK(m->e_aR_deg < 100 * tol);
      CHECK(m->e_at_mm < 1000 * tol);
    }
  }
}

namespace {
// Whether a shared object whose path contains `name` is loaded in this process.
bool Loaded(const std::string& name) {
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    if (line.find(name) != std::string::npos) return true;
  }
  return false;
}
}  // namespace

TEST_CASE("visp.handeye loads ViSP's vision library on its first use only", "[solver][visp]") {
  // Each test case runs in its own process (ctest), so nothing has created
  // visp.handeye yet: its name is registered, ViSP's vision library (and the
  // hundred libraries it brings) is not loaded.
  REQUIRE(SolverRegistry().Has("visp.handeye"));
  CHECK_FALSE(Loaded("libvisp_vision"));
  CHECK_FALSE(Loaded("librwhe_solvers_visp"));
  SceneSpec spec;
  spec.num_views = 8;
  const Problem problem = MakeSyntheticProblem(spec);
  const MethodResult r =
      RunMethod("visp.handeye", problem, GroundTruth{spec.tool_from_cam, spec.base_from_target});
  INFO(r.message);
  REQUIRE(r.status == MethodStatus::kOk);
  CHECK((r.estimate->tool_from_cam.translation() - spec.tool_from_cam.translation()).norm() < 1e-6);
  CHECK(Loaded("librwhe_solvers_visp"));
  CHECK(Loaded("libvisp_vision"));
}
