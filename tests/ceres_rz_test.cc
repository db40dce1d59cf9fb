// ceres.rz's own solve (plugins/solvers/ceres/ceres_rz.cc): its Newton
// iterations end at the minimum Ceres' LM finds on the same log cosh
// residuals.
// Ceres (through glog) defines CHECK, as Catch does: Ceres first, its CHECK
// dropped, then Catch, so that every CHECK below is Catch's.
#include <ceres/ceres.h>
#undef CHECK

#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "ceres_costs.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/solver.h"
#include "test_util.h"

using namespace rwhe;
namespace cc = rwhe::ceres_costs;

namespace {

using Point = rwhe_test::CeresPoint;
using rwhe_test::PerturbedStart;
using rwhe_test::RotationError;
using rwhe_test::Run;
using rwhe_test::TranslationError;
using rwhe_test::WithPixelNoise;
using rwhe_test::WithStart;

}  // namespace

TEST_CASE("ceres.rz's Newton solve ends at the minimum of Ceres' LM on the log cosh residuals",
          "[solver][ceres][rz]") {
  // RZ's estimator as the paper states it: the residuals log cosh(e), squared
  // again by the least-squares solver. Ceres' LM on that problem, started at
  // ceres.rz's end, finds no lower cost and does not move it; rz gets there
  // from the registry contract's start in a few Newton steps.
  SceneSpec spec;
  const Problem exact = MakeSyntheticProblem(spec);
  std::mt19937_64 rng(23);
  for (const double sigma : {0.3, 2.0}) {
    for (const bool fit_scale : {false, true}) {
      INFO("sigma " << sigma << " px, fit_board_scale " << fit_scale);
      const Problem noisy = WithPixelNoise(exact, sigma, &rng);
      SolverOptions options = WithStart(PerturbedStart(spec));
      options.fit_board_scale = fit_scale;
      Estimate estimate;
      const SolverSummary summary = Run("ceres.rz", options, noisy, &estimate);
      INFO(summary.message);
      REQUIRE(summary.success);
      REQUIRE(estimate.base_from_target);
      CHECK(summary.iterations <= 15);
      CHECK(estimate.board_scale.has_value() == fit_scale);

      Point at(estimate.tool_from_cam, *estimate.base_from_target);
      double scale[1] = {fit_scale ? *estimate.board_scale : 1.0};
      ceres::Problem problem;
      for (double* q : {at.q_x, at.q_z}) {
        problem.AddParameterBlock(q, 4, new ceres::EigenQuaternionManifold);
      }
      std::vector<double*> blocks = {at.q_x, at.t_x, at.q_z, at.t_z};
      if (fit_scale) blocks.push_back(scale);
      for (const View& v : noisy.views) {
        problem.AddResidualBlock(
            cc::NewViewReprojectionCost(noisy.camera->K, v.base_from_tool,
                                        cc::Corners{v.target_points, v.pixels}, true, fit_scale),
            nullptr, blocks);
      }
      double cost_at_rz = 0;
      REQUIRE(problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost_at_rz, nullptr, nullptr,
                               nullptr));
      CHECK(cost_at_rz == Approx(summary.final_cost).epsilon(1e-12));  // the same cost
      ceres::Solver::Options o;
      o.linear_solver_type = ceres::DENSE_QR;
      o.max_num_iterations = 200;
      o.function_tolerance = 1e-15;
      o.gradient_tolerance = 1e-20;
      o.parameter_tolerance = 1e-15;
      ceres::Solver::Summary lm;
      ceres::Solve(o, &problem, &lm);
      INFO(lm.BriefReport());
      CHECK(lm.final_cost >= cost_at_rz * (1 - 1e-12));
      const auto read = [](const double* q, const double* t) {
        return MakeRigid(Eigen::Quaterniond(Eigen::Map<const Eigen::Quaterniond>(q)),
                         Vec3(Eigen::Map<const Vec3>(t)));
      };
      CHECK(RotationError(read(at.q_x, at.t_x), estimate.tool_from_cam) < 1e-7);
      CHECK(TranslationError(read(at.q_x, at.t_x), estimate.tool_from_cam) < 1e-7);
      CHECK(RotationError(read(at.q_z, at.t_z), *estimate.base_from_target) < 1e-7);
      CHECK(TranslationError(read(at.q_z, at.t_z), *estimate.base_from_target) < 1e-7);
      if (fit_scale) CHECK(scale[0] == Approx(*estimate.board_scale).epsilon(1e-9));
    }
  }
}
