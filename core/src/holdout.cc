#include "rwhe/holdout.h"

#include <chrono>
#include <cmath>

#include "rwhe/metrics.h"
#include "rwhe/pipeline.h"
#include "rwhe/prepare.h"

namespace rwhe {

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
  ForEachPairedCorner(source, target, predicted, [&](const Vec3& p, const Vec2& pixel) {
    const Vec3 h = K * p;
    if (!(h.z() > 0)) return;  // behind the camera: not a pixel
    const double px_sq = (pixel - h.head<2>() / h.z()).squaredNorm();
    s->px_sq += px_sq;
    ++s->px_count;
    // The same miss at the corner's depth, in metres across the line of sight.
    s->mm_sq += px_sq * std::pow(p.z() / focal, 2);
    ++s->mm_count;
  });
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

HoldoutResult LeaveOneViewOut(const std::string& method, const Problem& problem,
                              const Estimate& full, const SolverOptions& options, int threads,
                              int max_folds) {
  const auto start = std::chrono::steady_clock::now();
  const size_t n = problem.views.size();
  const size_t folds =
      max_folds <= 0 || static_cast<size_t>(max_folds) >= n ? n : static_cast<size_t>(max_folds);
  HoldoutResult out;
  out.folds = static_cast<int>(folds);
  out.views.resize(n);
  std::vector<Sums> axzb(n), axxb(n);
  std::vector<std::optional<Estimate>> fold(folds);
  SolverOptions fold_options = options;
  if (SolverRegistry().Create(method)->Traits().needs_initial_guess) {
    fold_options.initial = full;
    fold_options.initial->refined_camera.reset();
    fold_options.initial->uncertainty.reset();
  }
#pragma omp parallel for schedule(dynamic) num_threads(threads > 0 ? threads : 1)
  for (long f = 0; f < static_cast<long>(folds); ++f) {
    const MethodResult r =
        RunMethod(method, WithoutFold(problem, f, folds), std::nullopt, fold_options);
    const bool ok = r.status == MethodStatus::kOk && r.estimate;
    if (ok) fold[f] = r.estimate;
    // A method that refined the camera predicts with it, as it is scored.
    const Problem rescored = ok && r.estimate->refined_camera
                                 ? WithCamera(problem, *r.estimate->refined_camera)
                                 : Problem();
    const Problem& scored = ok && r.estimate->refined_camera ? rescored : problem;
    for (size_t i = f; i < n; i += folds) {
      HeldOutView& h = out.views[i];
      h.view = static_cast<int>(i);
      if (!ok) {
        h.failure = r.message;
        continue;
      }
      h.solved = true;
      Predict(scored, i, r.estimate->tool_from_cam, *r.estimate->base_from_target, &axzb[i],
              &axxb[i]);
      h.axzb = axzb[i].Finish();
      h.axxb = axxb[i].Finish();
    }
  }
  Sums all_axzb, all_axxb;
  for (size_t i = 0; i < n; ++i) {
    if (!out.views[i].solved) continue;
    all_axzb.Add(axzb[i]);
    all_axxb.Add(axxb[i]);
  }
  std::vector<Rigid> folds_x, folds_z;
  for (const std::optional<Estimate>& e : fold) {
    if (!e) continue;
    ++out.folds_solved;
    folds_x.push_back(e->tool_from_cam);
    folds_z.push_back(*e->base_from_target);
  }
  out.axzb = all_axzb.Finish();
  out.axxb = all_axxb.Finish();
  if (out.folds_solved >= 3) {
    Uncertainty u;
    u.source = UncertaintySource::kJackknife;
    u.tool_from_cam = JackknifeCovariance(full.tool_from_cam, folds_x);
    if (full.base_from_target) {
      u.base_from_target = JackknifeCovariance(*full.base_from_target, folds_z);
    }
    out.jackknife = u;
  }
  out.time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace rwhe
