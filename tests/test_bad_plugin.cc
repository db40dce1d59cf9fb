// Solvers that misbehave, loaded with --plugin to prove that one bad method
// cannot take the run down: the others and the JSON carry on.
//   test.throws      Solve throws a std::runtime_error
//   test.throws_int  Solve throws an int (not a std::exception)
//   test.nan         Solve reports success with a NaN transform
#include <limits>
#include <stdexcept>

#include "rwhe/solver.h"

namespace {

class ThrowingSolver : public rwhe::Solver {
 public:
  rwhe::SolverTraits Traits() const override { return rwhe::SolverTraits(); }
  void Solve(const rwhe::SolverOptions&, const rwhe::Problem&, rwhe::Estimate*,
             rwhe::SolverSummary*) const override {
    throw std::runtime_error("test plugin: deliberate failure");
  }
};

class IntThrowingSolver : public rwhe::Solver {
 public:
  rwhe::SolverTraits Traits() const override { return rwhe::SolverTraits(); }
  void Solve(const rwhe::SolverOptions&, const rwhe::Problem&, rwhe::Estimate*,
             rwhe::SolverSummary*) const override {
    throw 42;
  }
};

class NanSolver : public rwhe::Solver {
 public:
  rwhe::SolverTraits Traits() const override { return rwhe::SolverTraits(); }
  void Solve(const rwhe::SolverOptions&, const rwhe::Problem&, rwhe::Estimate* estimate,
             rwhe::SolverSummary* summary) const override {
    estimate->tool_from_cam = rwhe::Rigid::Identity();
    estimate->tool_from_cam.translation().x() = std::numeric_limits<double>::quiet_NaN();
    estimate->base_from_target.reset();
    summary->success = true;
    summary->message = "test plugin: NaN";
  }
};

}  // namespace

RWHE_REGISTER_SOLVER(ThrowingSolver, "test.throws");
RWHE_REGISTER_SOLVER(IntThrowingSolver, "test.throws_int");
RWHE_REGISTER_SOLVER(NanSolver, "test.nan");
