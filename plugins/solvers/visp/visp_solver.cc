// ViSP's hand-eye calibration behind the rwhe::Solver interface:
//
//   visp.handeye   vpHandEyeCalibration::calibrate (AX = XB, estimates X only):
//                  Tsai and Procrustes closed forms, the best one refined by
//                  virtual visual servoing.
//
// With SolverOptions::initial and accept_iteration_limit (the held-out
// folds' way, rwhe/holdout.h) it does not call ViSP: it takes at most
// max_iterations Gauss-Newton steps on ViSP's VVS cost from the initial X
// (visp_vvs.h, Eigen), kept where they stop. Otherwise (every full solve)
// the result is ViSP's own calibrate, the initial estimate ignored.
//
// ViSP writes aMb for a_from_b: cMo = cam_from_target, rMe = base_from_tool,
// eMc = tool_from_cam. The frame translation happens once, in Solve.
//
// Built as the module librwhe_solvers_visp.so, loaded on first use by the
// registered "visp.handeye" (visp_loader.cc) through the one function below.
#include <fcntl.h>
#include <gsl/gsl_errno.h>
#include <unistd.h>
#include <visp3/core/vpException.h>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/vision/vpHandEyeCalibration.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <string>
#include <vector>

#include "rwhe/solver.h"
#include "visp_vvs.h"

namespace rwhe {
namespace {

vpHomogeneousMatrix ToVisp(const Rigid& a_from_b) {
  vpHomogeneousMatrix m;  // identity
  for (unsigned int r = 0; r < 3; ++r) {
    for (unsigned int c = 0; c < 3; ++c) m[r][c] = a_from_b.linear()(r, c);
    m[r][3] = a_from_b.translation()(r);
  }
  return m;
}

Mat4 FromVisp(const vpHomogeneousMatrix& m) {
  Mat4 out;
  for (unsigned int r = 0; r < 4; ++r) {
    for (unsigned int c = 0; c < 4; ++c) out(r, c) = m[r][c];
  }
  return out;
}

// Sends file descriptor 1 to /dev/null for its lifetime, so that ViSP's
// printf/std::cout diagnostics do not reach our CLI's stdout. Both streams
// are flushed on entry and exit so that nothing buffered crosses the switch.
// Process-wide: silencers in other threads (held-out folds, study trials)
// wait for this one, so ViSP runs one solve at a time; other writers of
// stdout must not run meanwhile.
class ScopedStdoutSilencer {
 public:
  ScopedStdoutSilencer() : lock_(Mutex()) {
    std::cout.flush();
    std::fflush(stdout);
    saved_fd_ = ::dup(STDOUT_FILENO);
    const int null_fd = ::open("/dev/null", O_WRONLY);
    if (saved_fd_ >= 0 && null_fd >= 0) ::dup2(null_fd, STDOUT_FILENO);
    if (null_fd >= 0) ::close(null_fd);
  }
  ~ScopedStdoutSilencer() {
    std::cout.flush();
    std::fflush(stdout);
    if (saved_fd_ >= 0) {
      ::dup2(saved_fd_, STDOUT_FILENO);
      ::close(saved_fd_);
    }
  }
  ScopedStdoutSilencer(const ScopedStdoutSilencer&) = delete;
  ScopedStdoutSilencer& operator=(const ScopedStdoutSilencer&) = delete;

 private:
  static std::mutex& Mutex() {
    static std::mutex mutex;
    return mutex;
  }
  std::unique_lock<std::mutex> lock_;
  int saved_fd_ = -1;
};

class VispHandEyeSolver : public Solver {
 public:
  SolverTraits Traits() const override {
    SolverTraits traits;
    traits.formulation = Formulation::kAXXB;
    traits.estimates_base_from_target = false;
    // Its solve stacks the rows of all n (n - 1) / 2 view pairs one pair at
    // a time, recopying them: time grows as about n^4 (bench_scaling.sh:
    // 0.06 s at 30 views, 2.6 s at 100, about 240 s at 300), and it solves
    // again in every held-out fold.
    traits.max_views_in_all = 60;
    traits.why_left_out = "ViSP's solve time grows as the 4th power of the views (minutes at 300)";
    // ViSP's calibrate refines its best closed form on its VVS cost to the
    // minimum; each held-out fold instead takes Gauss-Newton steps on that
    // cost from ViSP's full estimate (the Eigen copy of the cost, visp_vvs.h),
    // ViSP's calibrate not called.
    traits.fold_steps = 3;
    traits.fold_steps_note = "each fold at most " + std::to_string(traits.fold_steps) +
                             " Gauss-Newton steps on ViSP's VVS cost from ViSP's full estimate "
                             "(ViSP's calibrate gives the full result only)";
    return traits;
  }

  void Solve(const SolverOptions& options, const Problem& problem, Estimate* estimate,
             SolverSummary* summary) const override {
    summary->success = false;
    summary->iterations = 0;
    const int n = static_cast<int>(problem.views.size());
    if (n < Traits().min_views) {
      summary->message = "visp.handeye: needs at least " + std::to_string(Traits().min_views) +
                         " views, got " + std::to_string(n);
      return;
    }
    if (options.initial && options.accept_iteration_limit) {
      StepsFrom(options, problem, estimate, summary);
      return;
    }
    std::vector<vpHomogeneousMatrix> c_m_o, r_m_e;
    for (const View& v : problem.views) {
      c_m_o.push_back(ToVisp(v.cam_from_target));  // cMo = cam_from_target (B_i)
      r_m_e.push_back(ToVisp(v.base_from_tool));   // rMe = base_from_tool (A_i)
    }
    vpHomogeneousMatrix e_m_c;  // eMc = tool_from_cam (X)
    int status = 0;
    try {
      ScopedStdoutSilencer silence;
      // ViSP's SVD is GSL's, whose default error handler calls abort() (an
      // SVD that does not converge on absurd numbers): turned off, the
      // error comes back as a bad transform, refused below. Process-wide,
      // and set under the silencer's lock like every ViSP call.
      gsl_set_error_handler_off();
      status = vpHandEyeCalibration::calibrate(c_m_o, r_m_e, e_m_c);
    } catch (const vpException& e) {
      summary->message = std::string("visp.handeye: ViSP failed: ") + e.what();
      return;
    }
    if (status != 0) {
      summary->message = "visp.handeye: vpHandEyeCalibration::calibrate returned " +
                         std::to_string(status) + " (no method succeeded or VVS did not converge)";
      return;
    }
    const Mat4 m = FromVisp(e_m_c);
    std::string why;
    if (!IsRigidMatrix(m, 1e-6, &why)) {
      summary->message = "visp.handeye: ViSP returned an invalid transform: " + why;
      return;
    }
    estimate->tool_from_cam = RigidFromMatrix(m);
    estimate->base_from_target.reset();
    summary->success = true;
    summary->message = "visp.handeye: closed form + VVS on " + std::to_string(n) + " views";
  }

 private:
  // Gauss-Newton steps on ViSP's VVS cost from options.initial's X: ViSP's
  // calibrate of these views refines its best closed form on the same cost
  // to its minimum, and from an X near that minimum (the full estimate, for
  // a fold) a few steps reach it. No ViSP call, so no lock.
  static void StepsFrom(const SolverOptions& options, const Problem& problem, Estimate* estimate,
                        SolverSummary* summary) {
    const Rigid& start = options.initial->tool_from_cam;
    if (!start.matrix().allFinite()) {
      summary->message = "visp.handeye: the initial estimate is not finite";
      return;
    }
    const std::vector<visp_vvs::MotionPair> pairs = visp_vvs::MotionPairs(problem);
    const visp_vvs::StepsResult r =
        visp_vvs::Steps(pairs, start, /*gain=*/1.0, std::max(options.max_iterations, 0));
    summary->iterations = r.steps;
    summary->initial_cost = r.initial_cost;
    summary->final_cost = r.final_cost;
    if (r.rank_deficient) {
      summary->termination = Termination::kFailure;
      summary->message =
          "visp.handeye: the VVS Jacobian has rank below 6 on these views (ViSP's VVS fails "
          "there too)";
      return;
    }
    summary->termination = r.converged ? Termination::kConvergence : Termination::kNoConvergence;
    summary->reason = r.converged ? "step below 1e-7 (ViSP's VVS rule)" : "iteration limit";
    estimate->tool_from_cam = r.tool_from_cam;
    estimate->base_from_target.reset();
    summary->success = true;
    summary->message = "visp.handeye: " + std::to_string(r.steps) +
                       " Gauss-Newton steps on ViSP's VVS cost from the given X on " +
                       std::to_string(problem.views.size()) + " views (" +
                       (r.converged ? "converged" : "iteration limit, as asked") +
                       "; ViSP's calibrate not called)";
  }
};

}  // namespace
}  // namespace rwhe

// The module's entry point (visp_loader.cc): a new solver, owned by the
// caller. The module stays loaded for the process's life.
extern "C" __attribute__((visibility("default"))) rwhe::Solver* rwhe_create_visp_handeye_solver() {
  return new rwhe::VispHandEyeSolver();
}
