// RunMethods (rwhe/pipeline.h), the initialisation chain of iterative
// methods: seeds run first, the root can be replaced (--init), failures
// propagate with the reason, loops are refused. Fixture solvers named test.*
// exist only in this test binary.
#include "rwhe/pipeline.h"

#include <catch2/catch.hpp>

#include "rwhe/sim/synthetic.h"

using namespace rwhe;

namespace {

// An "iterative" method that returns its initial guess unchanged, so the
// tests can see which seed reached it.
template <int kId>
class EchoSolver : public Solver {
 public:
  SolverTraits Traits() const override {
    SolverTraits t;
    t.needs_initial_guess = true;
    t.estimates_base_from_target = true;
    t.default_init = kId == 1   ? "opencv.li"
                     : kId == 2 ? "test.echo1"
                     : kId == 3 ? "test.fails"
                     : kId == 4 ? "test.loop5"
                                : "test.loop4";
    return t;
  }
  void Solve(const SolverOptions& options, const Problem&, Estimate* estimate,
             SolverSummary* summary) const override {
    if (!options.initial) {
      summary->message = "no initial guess";
      return;
    }
    *estimate = *options.initial;
    summary->success = true;
    summary->message = "echo";
  }
};

class FailingSolver : public Solver {
 public:
  SolverTraits Traits() const override { return SolverTraits(); }
  void Solve(const SolverOptions&, const Problem&, Estimate*,
             SolverSummary* summary) const override {
    summary->message = "always fails";
  }
};

RWHE_REGISTER_SOLVER(EchoSolver<1>, "test.echo1");
RWHE_REGISTER_SOLVER(EchoSolver<2>, "test.echo2");
RWHE_REGISTER_SOLVER(EchoSolver<3>, "test.echo_after_failure");
RWHE_REGISTER_SOLVER(EchoSolver<4>, "test.loop4");
RWHE_REGISTER_SOLVER(EchoSolver<5>, "test.loop5");
RWHE_REGISTER_SOLVER(FailingSolver, "test.fails");

bool SameX(const MethodResult& a, const MethodResult& b) {
  return a.estimate && b.estimate &&
         (a.estimate->tool_from_cam.matrix() - b.estimate->tool_from_cam.matrix()).norm() < 1e-15;
}

}  // namespace

TEST_CASE("iterative methods are seeded along the chain", "[core][chain]") {
  SceneSpec spec;
  spec.pixel_noise = 0.3;
  Problem p = MakeSyntheticProblem(spec);
  for (View& v : p.views) {  // noisy poses, so that the closed forms differ
    v.cam_from_target =
        MakeRigid(RotationFromAxisAngle(Vec3(1e-3, 0, 0)), Vec3(0, 1e-3, 0)) * v.cam_from_target;
  }
  RunOptions study;
  study.init = "";  // the chain exactly as the methods name it
  const std::vector<MethodResult> r =
      RunMethods({"test.echo2", "opencv.li", "opencv.park"}, p, std::nullopt, study);
  REQUIRE(r.size() == 3);
  CHECK(r[0].status == rwhe::MethodStatus::kOk);
  CHECK(r[0].init == "test.echo1");
  CHECK(SameX(r[0], r[1]));  // echo2 <- echo1 <- li
  CHECK_FALSE(SameX(r[0], r[2]));
  CHECK(RunMethods({"test.echo1"}, p, std::nullopt)[0].init == "rwhe.shah");  // the default root

  RunOptions options;
  options.init = "opencv.park";
  const std::vector<MethodResult> rp =
      RunMethods({"test.echo2", "opencv.park"}, p, std::nullopt, options);
  CHECK(rp[0].init == "test.echo1");  // not a root: kept
  CHECK(SameX(rp[0], rp[1]));         // echo2 <- echo1 <- park (root replaced)
  const std::vector<MethodResult> r1 = RunMethods({"test.echo1"}, p, std::nullopt, options);
  CHECK(r1[0].init == "opencv.park");
  // Park estimates X only: its Z reaches the seeded method as the chordal average.
  REQUIRE(r1[0].estimate->base_from_target.has_value());
  CHECK((r1[0].estimate->base_from_target->matrix() -
         AverageBaseFromTarget(p, r1[0].estimate->tool_from_cam).matrix())
            .norm() < 1e-12);
}

TEST_CASE("a failed seed fails the seeded method with the reason", "[core][chain]") {
  const Problem p = MakeSyntheticProblem(SceneSpec());
  RunOptions study;
  study.init = "";  // keep test.fails as the root
  const std::vector<MethodResult> r =
      RunMethods({"test.echo_after_failure"}, p, std::nullopt, study);
  CHECK(r[0].status == rwhe::MethodStatus::kFailed);
  CHECK_THAT(r[0].message, Catch::Contains("initial guess from test.fails failed: always fails"));
  CHECK_FALSE(r[0].estimate.has_value());
}

TEST_CASE("chain loops and unknown roots are refused", "[core][chain]") {
  const Problem p = MakeSyntheticProblem(SceneSpec());
  CHECK_THROWS_WITH(RunMethods({"test.loop4"}, p, std::nullopt), Catch::Contains("loops back"));
  RunOptions options;
  options.init = "opencv.nosuch";
  CHECK_THROWS_WITH(RunMethods({"test.echo1"}, p, std::nullopt, options),
                    Catch::Contains("unknown solver 'opencv.nosuch'"));
  // Closed-form methods alone need no root: a program that links only the
  // OpenCV solvers runs them with the default init (rwhe.shah) unknown to it.
  // Before, the unknown root was refused whatever the methods.
  const std::vector<MethodResult> closed = RunMethods({"opencv.park"}, p, std::nullopt, options);
  REQUIRE(closed.size() == 1);
  CHECK(closed[0].status == rwhe::MethodStatus::kOk);
}

TEST_CASE("the chain's levels on 2 threads give the results of 1", "[core][chain]") {
  SceneSpec spec;
  spec.pixel_noise = 0.3;
  const Problem p = MakeSyntheticProblem(spec);
  const std::vector<std::string> names = {"ceres.rz", "opencv.park", "ceres.rp1_ml", "ceres.rx",
                                          "rwhe.li",  "ceres.zc2",   "test.echo2",   "opencv.tsai"};
  RunOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const std::vector<MethodResult> a = RunMethods(names, p, std::nullopt, one);
  const std::vector<MethodResult> b = RunMethods(names, p, std::nullopt, two);
  REQUIRE(a.size() == names.size());
  REQUIRE(b.size() == names.size());
  for (size_t k = 0; k < names.size(); ++k) {
    INFO(names[k] << ": " << a[k].message);
    CHECK(a[k].method == names[k]);
    CHECK(b[k].method == names[k]);
    REQUIRE(a[k].status == rwhe::MethodStatus::kOk);
    CHECK(a[k].init == b[k].init);
    CHECK(a[k].message == b[k].message);
    REQUIRE(b[k].estimate);
    CHECK(a[k].estimate->tool_from_cam.matrix() == b[k].estimate->tool_from_cam.matrix());
    CHECK(a[k].metrics_axzb.rrmse_px == b[k].metrics_axzb.rrmse_px);
  }
  CHECK(a[0].init == "ceres.zc2");  // rz <- zc2 <- rwhe.shah, none of them named first
}
