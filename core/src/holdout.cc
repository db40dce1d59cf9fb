#include "rwhe/holdout.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <utility>

#include "rwhe/cancel.h"
#include "rwhe/fold_replica.h"
#include "rwhe/metrics.h"
#include "rwhe/solve.h"
#include "rwhe/view_pose.h"

namespace rwhe {

Registry<FoldReplica>& FoldReplicaRegistry() {
  static Registry<FoldReplica> registry("fold replica");
  return registry;
}

namespace {

// Sums behind a PredictionError.
struct Sums {
  double px_sq = 0, mm_sq = 0, rad_sq = 0;
  size_t px_count = 0, mm_count = 0, predictions = 0;

  void Add(const Sums& o) {
    px_sq += o.px_sq;
    mm_sq += o.mm_sq;
    rad_sq += o.rad_sq;
    px_count += o.px_count;
    mm_count += o.mm_count;
    predictions += o.predictions;
  }
  PredictionError Finish() const {
    PredictionError e;
    if (px_count > 0) e.rrmse_px = std::sqrt(px_sq / px_count);
    if (mm_count > 0) e.mm = 1e3 * std::sqrt(mm_sq / mm_count);
    if (predictions > 0) e.deg = Deg(std::sqrt(rad_sq / predictions));
    e.corners = px_count;
    e.predictions = predictions;
    return e;
  }
};

// View `target`'s board predicted as cam_from_target `predicted`, scored at
// the corners of `source` that target also saw (by id).
void Accumulate(const Problem& problem, const View& source, const View& target,
                const Rigid& predicted, Sums* s) {
  ++s->predictions;
  s->rad_sq += std::pow(GeodesicAngle(predicted.linear(), target.cam_from_target.linear()), 2);
  if (source.corner_ids.empty() || !problem.HasPixels()) {
    s->mm_sq += (predicted.translation() - target.cam_from_target.translation()).squaredNorm();
    ++s->mm_count;
    return;
  }
  const Mat3& K = problem.camera->K;
  const double focal = 0.5 * (K(0, 0) + K(1, 1));
  const auto score = [&](const Vec3& p, const Vec2& pixel) {
    const Vec3 h = K * p;
    if (!(h.z() > 0)) return;  // behind the camera: not a pixel
    const double px_sq = (pixel - h.head<2>() / h.z()).squaredNorm();
    s->px_sq += px_sq;
    ++s->px_count;
    // The same miss at the corner's depth, in metres across the line of sight.
    s->mm_sq += px_sq * std::pow(p.z() / focal, 2);
    ++s->mm_count;
  };
  if (source.corner_ids == target.corner_ids) {
    // The same corners in the same order (the view itself, or a whole board
    // in both): paired by position, as ForEachPairedCorner would by id.
    for (size_t k = 0; k < source.corner_ids.size(); ++k) {
      score(predicted * source.target_points[k], target.pixels[k]);
    }
    return;
  }
  ForEachPairedCorner(source, target, predicted, score);
}

// The fold's predictions of view i of `problem` (AXZB) and of the motions
// that involve it (AXXB).
void Predict(const Problem& problem, size_t i, const Rigid& X, const Rigid& Z, Sums* axzb,
             Sums* axxb) {
  const View& v = problem.views[i];
  Accumulate(problem, v, v, X.inverse() * v.base_from_tool.inverse() * Z, axzb);
  const auto motion = [&](size_t from, size_t to) {
    const View& a = problem.views[from];
    const View& b = problem.views[to];
    const Rigid tool_b_from_tool_a = b.base_from_tool.inverse() * a.base_from_tool;
    Accumulate(problem, a, b, X.inverse() * tool_b_from_tool_a * X * a.cam_from_target, axxb);
  };
  if (i > 0) motion(i - 1, i);
  if (i + 1 < problem.views.size()) motion(i, i + 1);
}

}  // namespace

Problem WithoutView(const Problem& problem, size_t left_out) {
  return WithoutFold(problem, left_out, problem.views.size());
}

Mat6 JackknifeCovariance(const Rigid& center, const std::vector<Rigid>& folds) {
  const size_t n = folds.size();
  if (n < 2) return Mat6::Constant(kNaN);
  Eigen::Matrix<double, 6, Eigen::Dynamic> d(6, n);
  for (size_t i = 0; i < n; ++i) d.col(i) = PerturbationOf(center, folds[i]);
  const Eigen::Matrix<double, 6, 1> mean = d.rowwise().mean();
  d.colwise() -= mean;
  return (static_cast<double>(n - 1) / n) * (d * d.transpose());
}

Problem WithoutFold(const Problem& problem, size_t fold, size_t folds) {
  Problem p;
  p.camera = problem.camera;
  p.views.reserve(problem.views.size());
  for (size_t k = 0; k < problem.views.size(); ++k) {
    if (k % folds != fold) p.views.push_back(problem.views[k]);
  }
  return p;
}

FoldPlan PlanFolds(const std::string& method, size_t views, int max_folds, FoldSolve solve) {
  FoldPlan plan;
  const size_t asked =
      max_folds <= 0 || static_cast<size_t>(max_folds) >= views ? views : max_folds;
  plan.folds = static_cast<int>(asked);
  if (solve == FoldSolve::kExact) return plan;
  // The method's own word (SolverTraits::fold_steps): the Ceres methods with
  // a smooth cost, visp.handeye on its VVS cost.
  const SolverTraits traits = SolverRegistry().Create(method)->Traits();
  if (traits.fold_steps <= 0) return plan;
  plan.max_steps = traits.fold_steps;
  plan.note = !traits.fold_steps_note.empty()
                  ? traits.fold_steps_note
                  : "each fold " + std::to_string(traits.fold_steps) +
                        (traits.fold_steps == 1 ? " Gauss-Newton step" : " Gauss-Newton steps") +
                        " from the full estimate";
  return plan;
}

namespace {

// One method's folds: set up before the parallel loop, each fold solved
// into its own slots, finished after it.
class MethodFolds {
 public:
  MethodFolds(const HoldoutJob& job, const Problem& problem, const SolverOptions& options,
              int max_folds, FoldSolve solve)
      : job_(job), problem_(problem) {
    const size_t n = problem.views.size();
    const FoldPlan plan = PlanFolds(job.method, n, max_folds, solve);
    folds_ = static_cast<size_t>(plan.folds);
    out_.folds = plan.folds;
    out_.folds_asked = PlanFolds(job.method, n, max_folds, FoldSolve::kExact).folds;
    out_.max_steps = plan.max_steps;
    out_.note = plan.note;
    out_.views.resize(n);
    axzb_.resize(n);
    axxb_.resize(n);
    fold_.resize(folds_);
    fold_ms_.resize(folds_);
    options_ = options;
    options_.uncertainty = false;  // the folds' spread is the error bar
    // Iterative methods start from the full solve, its refined camera
    // included, and hold the pixel noise it settled at (rp1_ml): each fold
    // then takes a few steps to its own optimum rather than the whole path.
    // A closed form with capped steps (visp.handeye) starts there too.
    if (SolverRegistry().Create(job.method)->Traits().needs_initial_guess || plan.max_steps > 0) {
      options_.initial = job.full;
      options_.initial->uncertainty.reset();
      if (job.full.pixel_sigma) options_.pixel_sigma = job.full.pixel_sigma;
      // A few steps from there, kept where they stop (the plan's), or the
      // fold's own convergence.
      if (plan.max_steps > 0) {
        options_.max_iterations = plan.max_steps;
        options_.accept_iteration_limit = true;
      }
    }
    // A closed form with an exact replica (fold_replica.h) that equals it
    // on all views: the replica solves the folds, the fold note says so.
    if (solve == FoldSolve::kPlanned && FoldReplicaRegistry().Has(job.method)) {
      const auto start = std::chrono::steady_clock::now();
      std::unique_ptr<FoldReplica> replica = FoldReplicaRegistry().Create(job.method);
      std::string note;
      if (replica->Prepare(problem, job.full, options_, &note)) {
        replica_ = std::move(replica);
        out_.note = note;
      }
      prepare_ms_ =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count();
    }
  }

  size_t folds() const { return folds_; }

  // Fold f's solve and its predictions; folds may run concurrently.
  void Solve(size_t f) {
    const auto start = std::chrono::steady_clock::now();
    // rp1_ml's robot pose corrections start at the full solve's, less the
    // left-out views'.
    std::optional<SolverOptions> own;
    const std::vector<Vec6>& corrections = job_.full.robot_pose_corrections;
    if (options_.initial && corrections.size() == problem_.views.size()) {
      own = options_;
      own->initial->robot_pose_corrections.clear();
      for (size_t k = 0; k < corrections.size(); ++k) {
        if (k % folds_ != f) own->initial->robot_pose_corrections.push_back(corrections[k]);
      }
    }
    const MethodResult r = replica_ ? SolveByReplica(f, own ? *own : options_)
                                    : SolveMethod(job_.method, WithoutFold(problem_, f, folds_),
                                                  own ? *own : options_);
    const bool ok = r.status == MethodStatus::kOk && r.estimate;
    if (ok) fold_[f] = r.estimate;
    // A method that refined the camera predicts with it, and one that
    // fitted the board scale on the board it found, as it is scored: the
    // views the fold predicts (the left-out ones and their neighbours in
    // the motions), the others left empty.
    const bool rescore = ok && (r.estimate->refined_camera || r.estimate->board_scale);
    Problem rescored;
    if (rescore) {
      const size_t n = problem_.views.size();
      std::vector<size_t> used;
      for (size_t i = f; i < n; i += folds_) {
        for (size_t j = i > 0 ? i - 1 : i; j <= i + 1 && j < n; ++j) {
          if (used.empty() || used.back() < j) used.push_back(j);
        }
      }
      Problem part;
      part.camera = problem_.camera;
      for (size_t j : used) part.views.push_back(problem_.views[j]);
      if (r.estimate->refined_camera) part = WithCamera(part, *r.estimate->refined_camera);
      if (r.estimate->board_scale) part = ScaleBoard(part, *r.estimate->board_scale);
      rescored.camera = part.camera;
      rescored.views.resize(n);
      for (size_t k = 0; k < used.size(); ++k) rescored.views[used[k]] = std::move(part.views[k]);
    }
    const Problem& scored = rescore ? rescored : problem_;
    for (size_t i = f; i < problem_.views.size(); i += folds_) {
      HeldOutView& h = out_.views[i];
      h.view = static_cast<int>(i);
      if (!ok) {
        h.failure = r.message;
        continue;
      }
      h.solved = true;
      Predict(scored, i, r.estimate->tool_from_cam, *r.estimate->base_from_target, &axzb_[i],
              &axxb_[i]);
      h.axzb = axzb_[i].Finish();
      h.axxb = axxb_[i].Finish();
    }
    fold_ms_[f] =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  }

  // Fold f by the replica, as SolveMethod would give the method's (Z the
  // fold's chordal average for a method of X only); by the method, with
  // the fold's options, where the replica declines.
  MethodResult SolveByReplica(size_t f, const SolverOptions& fold_options) const {
    std::vector<char> keep(problem_.views.size());
    for (size_t k = 0; k < keep.size(); ++k) keep[k] = k % folds_ != f;
    Estimate e;
    std::string why;
    const Problem fold = WithoutFold(problem_, f, folds_);
    if (!replica_->Solve(keep, &e, &why)) return SolveMethod(job_.method, fold, fold_options);
    if (!e.base_from_target) e.base_from_target = AverageBaseFromTarget(fold, e.tool_from_cam);
    MethodResult r;
    r.method = job_.method;
    r.status = MethodStatus::kOk;
    r.estimate = std::move(e);
    return r;
  }

  HoldoutResult Finish() {
    Sums all_axzb, all_axxb;
    for (size_t i = 0; i < out_.views.size(); ++i) {
      if (!out_.views[i].solved) continue;
      all_axzb.Add(axzb_[i]);
      all_axxb.Add(axxb_[i]);
    }
    std::vector<Rigid> folds_x, folds_z;
    std::vector<double> folds_scale;
    for (const std::optional<Estimate>& e : fold_) {
      if (!e) continue;
      ++out_.folds_solved;
      folds_x.push_back(e->tool_from_cam);
      folds_z.push_back(*e->base_from_target);
      if (e->board_scale) folds_scale.push_back(*e->board_scale);
    }
    out_.axzb = all_axzb.Finish();
    out_.axxb = all_axxb.Finish();
    if (out_.folds_solved >= 3) {
      Uncertainty u;
      u.source = UncertaintySource::kJackknife;
      u.tool_from_cam = JackknifeCovariance(job_.full.tool_from_cam, folds_x);
      if (job_.full.base_from_target) {
        u.base_from_target = JackknifeCovariance(*job_.full.base_from_target, folds_z);
      }
      // The fitted board scale's: (n - 1) / n times the folds' spread.
      if (job_.full.board_scale && folds_scale.size() == folds_x.size()) {
        const double n = static_cast<double>(folds_scale.size());
        double mean = 0, squares = 0;
        for (double v : folds_scale) mean += v / n;
        for (double v : folds_scale) squares += (v - mean) * (v - mean);
        u.board_scale_variance = (n - 1) / n * squares;
      }
      out_.jackknife = u;
    }
    out_.time_ms = prepare_ms_;
    for (double ms : fold_ms_) out_.time_ms += ms;
    return out_;
  }

 private:
  const HoldoutJob& job_;
  const Problem& problem_;
  SolverOptions options_;
  size_t folds_ = 0;
  HoldoutResult out_;
  std::vector<Sums> axzb_, axxb_;
  std::vector<std::optional<Estimate>> fold_;
  std::vector<double> fold_ms_;
  std::unique_ptr<FoldReplica> replica_;  // set when it stands in for the method
  double prepare_ms_ = 0;                 // its check on all views
};

}  // namespace

std::vector<HoldoutResult> LeaveViewsOut(const std::vector<HoldoutJob>& jobs,
                                         const Problem& problem, const SolverOptions& options,
                                         int threads, int max_folds, FoldSolve solve) {
  std::vector<MethodFolds> methods;
  methods.reserve(jobs.size());
  for (const HoldoutJob& job : jobs) methods.emplace_back(job, problem, options, max_folds, solve);
  // Every (method, fold), the methods with the slowest full solve first, so
  // that the longest folds do not come last.
  std::vector<size_t> order(jobs.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return jobs[a].full_time_ms > jobs[b].full_time_ms; });
  std::vector<std::pair<size_t, size_t>> tasks;
  for (size_t k : order) {
    for (size_t f = 0; f < methods[k].folds(); ++f) tasks.emplace_back(k, f);
  }
  std::exception_ptr failure;                      // rethrown after the loop, which must not throw
  const std::atomic<bool>* cancel = CancelFlag();  // passed on to the workers
#pragma omp parallel for schedule(dynamic) num_threads(threads > 0 ? threads : 1)
  for (long t = 0; t < static_cast<long>(tasks.size()); ++t) {
    try {
      const CancelScope scope(cancel);
      ThrowIfCancelled();
      methods[tasks[t].first].Solve(tasks[t].second);
    } catch (...) {
#pragma omp critical(rwhe_holdout_failure)
      if (!failure) failure = std::current_exception();
    }
  }
  if (failure) std::rethrow_exception(failure);
  std::vector<HoldoutResult> out;
  out.reserve(methods.size());
  for (MethodFolds& m : methods) out.push_back(m.Finish());
  return out;
}

HoldoutResult LeaveOneViewOut(const std::string& method, const Problem& problem,
                              const Estimate& full, const SolverOptions& options, int threads,
                              int max_folds, FoldSolve solve) {
  return LeaveViewsOut({HoldoutJob{method, full, 0.0}}, problem, options, threads, max_folds, solve)
      .front();
}

}  // namespace rwhe
