// What the closed-form solver plugins (opencv.*, rwhe.*) share: their
// traits (no pixels, no initial guess; an AX = XB method estimates X alone,
// an AX = ZB one X and Z) and the view count checked before a method runs.
//
//   class ParkSolver : public ClosedFormSolver<Formulation::kAXXB> {
//     const char* Name() const override { return "rwhe.park"; }
//     void SolveViews(const Problem& problem, Estimate* estimate,
//                     SolverSummary* summary) const override { ... }
//   };
#pragma once

#include "rwhe/solver.h"

namespace rwhe {

template <Formulation kFormulation>
class ClosedFormSolver : public Solver {
 public:
  SolverTraits Traits() const final {
    SolverTraits traits;
    traits.formulation = kFormulation;
    traits.estimates_base_from_target = kFormulation == Formulation::kAXZB;
    return traits;
  }

  // The closed forms take no options.
  void Solve(const SolverOptions& /*options*/, const Problem& problem, Estimate* estimate,
             SolverSummary* summary) const final {
    if (!CheckViewCount(problem, Traits().min_views, Name(), summary)) return;
    SolveViews(problem, estimate, summary);
  }

 private:
  // The registered name, for messages.
  virtual const char* Name() const = 0;
  // Solve on a problem of enough views.
  virtual void SolveViews(const Problem& problem, Estimate* estimate,
                          SolverSummary* summary) const = 0;
};

}  // namespace rwhe
