// One interface for every hand-eye method, in the Ceres shape: traits, options,
// and a summary that starts as failure. Bad data and numerical failure come
// back in the summary, never as an abort or exception.
//
//   auto solver = rwhe::SolverRegistry().Create("opencv.park");
//   rwhe::Estimate estimate;
//   rwhe::SolverSummary summary;
//   solver->Solve(rwhe::SolverOptions(), problem, &estimate, &summary);
//   if (summary.IsSolutionUsable()) use(estimate.tool_from_cam);
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "rwhe/noise.h"
#include "rwhe/problem.h"
#include "rwhe/registry.h"

namespace rwhe {

enum class Formulation { kAXXB, kAXZB };
const char* FormulationName(Formulation f);  // "AXXB" / "AXZB"

struct SolverTraits {
  Formulation formulation = Formulation::kAXXB;  // the form it is scored in
  bool needs_pixels = false;                     // uses corners and K (reprojection costs)
  bool needs_initial_guess = false;              // iterative: needs SolverOptions::initial
  bool estimates_base_from_target = false;
  int min_views = 3;
  // Iterative methods: the method whose estimate seeds this one by default
  // (the study's chain, e.g. "ceres.zc2" for ceres.rp1); core runs it first.
  std::string default_init;
  // "all" (rwhe/method_list.h) leaves the method out of problems with more
  // views than this, with a warning (method_left_out) that gives
  // why_left_out; 0: no limit. Named in a method list, it runs on any number
  // of views.
  int max_views_in_all = 0;
  std::string why_left_out;  // e.g. "its solve time grows as the 4th power of the views"
  // The held-out folds (rwhe/holdout.h, FoldSolve::kPlanned): each fold takes
  // at most this many iterations from the full estimate, kept where they stop
  // (SolverOptions::accept_iteration_limit), instead of its own solve; 0:
  // every fold solved to convergence. For methods whose cost is nearly
  // quadratic at its minimum, where one or a few Gauss-Newton steps land on
  // the fold's optimum.
  int fold_steps = 0;
  // How such folds are solved, for the output; empty: "each fold N
  // Gauss-Newton step(s) from the full estimate".
  std::string fold_steps_note;
};

struct SolverOptions {
  std::optional<Estimate> initial;  // for iterative methods
  // The study's n(E) costs crawl (hundreds of iterations); a smooth cost
  // converges in a few.
  int max_iterations = 1000;
  // Iterative methods that honour it (ceres.*): reaching max_iterations
  // ends the solve as a usable one at the point it reached (summary
  // termination kNoConvergence, success true) instead of failing. The
  // held-out folds take a few steps from the full estimate this way
  // (rwhe/holdout.h); a method that ignores it fails there as before.
  bool accept_iteration_limit = false;
  bool refine_distortion = false;  // methods that refine the camera
  // The robot pose noise of the data, for methods that model it (the others
  // ignore it): each measured A_i is N_i * A_i with N_i drawn from this model
  // (eye-in-hand: N * base_from_tool_i). With robot_noise_inverse the data
  // are of the eye-to-hand kind, A_i = inv(N_i * inv(A_i)) = A_i * inv(N_i).
  // Absent: such a method assumes the study's sigmas with zero mean.
  std::optional<RobotPoseNoise> robot_noise;
  bool robot_noise_inverse = false;
  // Methods that estimate the pixel noise (ceres.rp1_ml) hold it at this
  // sigma, in pixels, instead (the held-out folds pass the full solve's).
  std::optional<double> pixel_sigma;
  // Methods that can fill Estimate::uncertainty (from their Jacobian) do so;
  // false skips it (the held-out folds, which need the estimate only).
  bool uncertainty = true;
  // The board's scale s as one more unknown (a board printed at the wrong
  // scale, a square size measured wrongly): the methods that can (ceres.*)
  // solve with target points s W and camera translations s t(B_i), start s
  // from initial->board_scale (else 1) and report it in
  // Estimate::board_scale; the closed forms cannot and ignore it.
  bool fit_board_scale = false;
  bool verbose = false;
  // Empty when the options are usable, else why not (the convention of
  // rwhe's value types: std::string Check() const).
  std::string Check() const;
};

// How an iterative solve ended (Ceres' TerminationType, less its
// user-callback cases); closed forms stay kNotIterative.
enum class Termination {
  kNotIterative,
  kConvergence,    // a tolerance was met
  kNoConvergence,  // the iteration limit came first
  kFailure,        // the minimiser gave up (numerical failure)
};
// "NOT_ITERATIVE" / "CONVERGENCE" / "NO_CONVERGENCE" / "FAILURE" (Ceres' names)
const char* TerminationName(Termination t);

struct SolverSummary {
  bool success = false;
  std::string message = "Solve was not called";
  int iterations = 0;  // iterative methods only
  double initial_cost = 0.0;
  double final_cost = 0.0;
  Termination termination = Termination::kNotIterative;
  // Iterative methods: which test ended the run, e.g. "function tolerance
  // reached" (the message repeats it with the numbers).
  std::string reason;
  bool IsSolutionUsable() const { return success; }
};

class Solver {
 public:
  virtual ~Solver() = default;
  Solver() = default;
  Solver(const Solver&) = delete;
  Solver& operator=(const Solver&) = delete;

  virtual SolverTraits Traits() const = 0;
  virtual void Solve(const SolverOptions& options, const Problem& problem, Estimate* estimate,
                     SolverSummary* summary) const = 0;
};

Registry<Solver>& SolverRegistry();

// For solvers: starts *summary as failure (no iterations) and returns whether
// the problem has at least min_views views; when not, the message says so
// ("<method>: needs at least 3 views, got 2").
bool CheckViewCount(const Problem& problem, int min_views, const std::string& method,
                    SolverSummary* summary);
// For solvers: the summary fails with "<method>: <why>".
void SetFailure(const std::string& method, const std::string& why, SolverSummary* summary);

// Self-registration from a plugin's .cc file (linked as an OBJECT library or
// loaded as a shared module):
//   RWHE_REGISTER_SOLVER(ParkSolver, "opencv.park");
#define RWHE_REGISTER_SOLVER(Class, name) \
  RWHE_REGISTER_IN(::rwhe::SolverRegistry(), ::rwhe::Solver, Class, name)

}  // namespace rwhe
