// A plugin that registers a name rwhe already has: loading it must be a
// clear error (exit 2), not a throw inside dlopen that ends the process.
#include "rwhe/solver.h"

namespace {

class DuplicateParkSolver : public rwhe::Solver {
 public:
  rwhe::SolverTraits Traits() const override { return rwhe::SolverTraits(); }
  void Solve(const rwhe::SolverOptions&, const rwhe::Problem&, rwhe::Estimate*,
             rwhe::SolverSummary* summary) const override {
    summary->success = false;
    summary->message = "never runs";
  }
};

}  // namespace

RWHE_REGISTER_SOLVER(DuplicateParkSolver, "opencv.park");
