#include "rwhe/report/calibration_report.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "rwhe/report/gnuplot.h"
#include "rwhe/report/html.h"
#include "rwhe/report/view_image.h"
#include "rwhe/ros_export.h"
#include "rwhe/verdict.h"
#include "rwhe/version.h"

namespace rwhe {
namespace {

// What the sections read: the dataset and its calibration.
struct CalibrationRun {
  const Dataset& dataset;
  const Calibration& c;
};

// A number with `digits` decimals, or an en dash where it does not apply.
std::string Num(double v, int digits) {
  if (!std::isfinite(v)) return "&ndash;";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string Triple(const Vec3& v, int digits) {
  return Num(v[0], digits) + " " + Num(v[1], digits) + " " + Num(v[2], digits);
}

// " &plusmn; x y z" of a 1-sigma, or that there is none.
std::string PlusMinus(const std::optional<Vec3>& sigma, int digits) {
  return sigma ? " &plusmn; " + Triple(*sigma, digits) : std::string(" (no error bars)");
}

// A datablock line's first column: a quoted label gnuplot reads as one.
std::string Label(std::string name) {
  std::replace(name.begin(), name.end(), '"', '\'');
  return "\"" + name + "\"";
}

std::string G(double v) { return GnuplotNumber(v); }

// The method whose views and residuals the report shows.
int ShownMethod(const CalibrationRun& run) {
  if (run.c.recommendation.index >= 0) return run.c.recommendation.index;
  for (size_t k = 0; k < run.c.results.size(); ++k) {
    const MethodResult& r = run.c.results[k];
    if (r.status == MethodStatus::kOk && r.estimate && r.estimate->base_from_target) {
      return static_cast<int>(k);
    }
  }
  return -1;
}

// The first screen: the verdict with its reason and what to do next, X with
// its 1-sigma (mm and deg) and the held-out error.
std::string AnswerSection(const CalibrationRun& run) {
  const Verdict v = JudgeCalibration(run.c);
  std::string html = "<p class=\"verdict grade-" + HtmlEscape(v.grade) +
                     "\" data-key=\"verdict\"><b>" + HtmlEscape(v.headline) + "</b></p>\n";
  html += "<p>" + HtmlEscape(v.reason) + ".</p>\n";
  if (!v.next.empty()) {
    html += "<p>Next:</p><ul>\n";
    for (const std::string& n : v.next) html += "<li>" + HtmlEscape(n) + "</li>\n";
    html += "</ul>\n";
  }
  const Recommendation& rec = run.c.recommendation;
  if (rec.index < 0 || !run.c.results[rec.index].estimate) return html;
  const MethodResult& r = run.c.results[rec.index];
  const Setup s = run.dataset.setup;
  const PoseReport x = MakePoseReport(
      r.estimate->tool_from_cam,
      r.uncertainty ? std::optional<Mat6>(r.uncertainty->tool_from_cam) : std::nullopt);
  std::vector<std::vector<std::string>> rows = {
      {"translation mm (x y z)",
       Triple(x.translation_mm, 2) + PlusMinus(x.sigma_translation_mm, 2)},
      {"roll pitch yaw deg", Triple(x.rpy_deg, 3) + PlusMinus(x.sigma_rpy_deg, 3)},
      {"quaternion x y z w", Num(x.quaternion.x(), 6) + " " + Num(x.quaternion.y(), 6) + " " +
                                 Num(x.quaternion.z(), 6) + " " + Num(x.quaternion.w(), 6)}};
  html += "<div data-key=\"x\"><h3>X = " + std::string(HandEyeName(s)) + " (" +
          HtmlEscape(r.method) + ", recommended; 1-sigma)</h3>\n" + KeyValueTable(rows) +
          "</div>\n";
  std::string held = "held-out error: ";
  if (r.holdout) {
    held += Num(r.holdout->axzb.rrmse_px, 3) + " px, " + Num(r.holdout->axzb.mm, 3) +
            " mm at the board's corners (each view predicted through the robot by a solve "
            "without it; " +
            std::to_string(r.holdout->folds_solved) + " of " + std::to_string(r.holdout->folds) +
            " folds)";
  } else {
    held += "none (folds off)";
  }
  html += "<p data-key=\"heldout\">" + held +
          ". The matrix, Z, the ROS lines and every method "
          "are below.</p>\n";
  return html;
}

std::string SummarySection(const CalibrationRun& run) {
  const Dataset& d = run.dataset;
  std::vector<std::vector<std::string>> rows = {
      {"dataset", HtmlEscape(d.name)},
      {"manifest", HtmlEscape(d.manifest_path)},
      {"setup", std::string(SetupName(d.setup)) + " (X = " + HandEyeName(d.setup) +
                    ", Z = " + RobotWorldName(d.setup) + ")"},
      {"views used", std::to_string(run.c.data.problem.views.size()) + " of " +
                         std::to_string(run.c.data.total_views)},
  };
  if (d.board) rows.push_back({"board", HtmlEscape(d.board->Describe())});
  if (run.c.data.intrinsics) {
    const CameraCalibration& c = *run.c.data.intrinsics;
    const Camera& cam = c.camera;
    std::string line = "fx " + Num(cam.fx(), 2) + ", fy " + Num(cam.fy(), 2) + ", cx " +
                       Num(cam.cx(), 2) + ", cy " + Num(cam.cy(), 2) + " px; " +
                       std::to_string(cam.dist.size()) + " distortion coefficients; " +
                       std::to_string(cam.width) + " x " + std::to_string(cam.height);
    rows.push_back({"camera", line});
    std::string source = (c.estimated ? "estimated, " : "known, ") + HtmlEscape(c.source) +
                         "; rms " + Num(c.rms_px, 4) + " px";
    if (c.stddev.size() >= 4) {
      source += "; 1-sigma fx " + Num(c.stddev[0], 2) + ", fy " + Num(c.stddev[1], 2) + ", cx " +
                Num(c.stddev[2], 2) + ", cy " + Num(c.stddev[3], 2) + " px";
    }
    rows.push_back({"camera from", source});
  } else {
    rows.push_back({"camera", "none (pose-only data: the camera poses are given)"});
  }
  if (d.ground_truth) rows.push_back({"ground truth", "given (e_aR and e_at are against it)"});
  std::string html = KeyValueTable(rows);
  if (!run.c.data.warnings.empty()) {
    html += "<h3>Warnings</h3>\n<ul>\n";
    for (const Warning& w : run.c.data.warnings) {
      html += "<li class=\"warning\">" + HtmlEscape(w.message) + "</li>\n";
    }
    html += "</ul>\n";
  }
  if (!run.c.data.dropped.empty()) {
    html += "<h3>Views not used</h3>\n<ul>\n";
    for (const DroppedView& v : run.c.data.dropped) {
      html += "<li>" + HtmlEscape(v.image) + ": " + HtmlEscape(v.reason) + "</li>\n";
    }
    html += "</ul>\n";
  }
  if (!run.c.data.corrected.empty()) {
    html += "<h3>Views corrected</h3>\n<ul>\n";
    for (const CorrectedView& v : run.c.data.corrected) {
      html += "<li>" + HtmlEscape(v.image) + ": " + HtmlEscape(v.what) + "</li>\n";
    }
    html += "</ul>\n";
  }
  return html;
}

std::string MethodsSection(const CalibrationRun& run) {
  const bool truth = run.dataset.ground_truth.has_value();
  std::vector<std::string> header = {"method", "form", "status"};
  for (const MetricField& f : MetricFields()) {
    if (!f.needs_truth || truth) header.push_back(HtmlEscape(f.header));
  }
  // The main table fits a 1280 px window; the per-axis 1-sigma and the
  // error bars' source fold away below it.
  header.insert(header.end(),
                {"held-out px", "held-out mm", "1-sigma X deg", "1-sigma X mm", "time ms"});
  const std::vector<std::string> axes_header = {"method", "1-sigma X rotation deg (x y z)",
                                                "1-sigma X translation mm (x y z)", "error bars"};
  std::vector<std::vector<std::string>> rows, axes_rows;
  std::vector<std::string> classes;
  for (size_t k = 0; k < run.c.results.size(); ++k) {
    const MethodResult& r = run.c.results[k];
    const bool best = static_cast<int>(k) == run.c.recommendation.index;
    std::vector<std::string> row = {(best ? "&#9733; " : "") + HtmlEscape(r.method),
                                    FormulationName(r.form), MethodStatusName(r.status)};
    const Metrics& m = r.OwnMetrics();
    for (const MetricField& f : MetricFields()) {
      if (!f.needs_truth || truth) row.push_back(Num(m.*f.value, f.digits));
    }
    const PredictionError cv = r.holdout ? r.holdout->axzb : PredictionError();
    row.push_back(Num(cv.rrmse_px, 4));
    row.push_back(Num(cv.mm, 3));
    std::vector<std::string> axes = {HtmlEscape(r.method)};
    if (r.uncertainty) {
      const Eigen::Matrix<double, 6, 1> sd = SigmaDegMm(r.uncertainty->tool_from_cam);
      row.push_back(Num(sd.head<3>().norm(), 4));
      row.push_back(Num(sd.tail<3>().norm(), 3));
      axes.insert(axes.end(), {Triple(sd.head<3>(), 4), Triple(sd.tail<3>(), 3),
                               UncertaintySourceName(r.uncertainty->source)});
    } else {
      row.insert(row.end(), {"&ndash;", "&ndash;"});
      axes.insert(axes.end(), {"&ndash;", "&ndash;", "none"});
    }
    row.push_back(Num(r.time_ms, 2));
    rows.push_back(row);
    axes_rows.push_back(axes);
    classes.push_back(best                            ? "best"
                      : r.status == MethodStatus::kOk ? ""
                                                      : MethodStatusName(r.status));
  }
  std::string html =
      "<div class=\"scroll\" data-fit=\"methods\">" + HtmlTable(header, rows, classes) + "</div>\n";
  html +=
      "<p>Metrics in each method's own form (AXXB: consecutive motions; AXZB: absolute views); "
      "held out: the AXZB error at the board's corners of each view predicted through the "
      "robot by a solve without it. 1-sigma X: the length of X's rotation (deg) and "
      "translation (mm) 1-sigma vectors; per axis, and whether from the jackknife over the "
      "held-out folds or the Jacobian at the optimum, in the folded table. &#9733; "
      "recommended.</p>\n";
  html +=
      "<details><summary>1-sigma of X per axis, and where each method's error bars come "
      "from</summary>\n<div class=\"scroll\">" +
      HtmlTable(axes_header, axes_rows, classes) + "</div></details>\n";
  std::string notes;
  for (const MethodResult& r : run.c.results) {
    if (r.status != MethodStatus::kOk) {
      notes += "<li>" + HtmlEscape(r.method) + ": " + MethodStatusName(r.status) + ": " +
               HtmlEscape(r.message) + "</li>\n";
    }
  }
  if (!notes.empty()) html += "<ul>\n" + notes + "</ul>\n";
  return html;
}

std::string PoseBlock(const std::string& name, const Rigid& t,
                      const std::optional<Mat6>& covariance) {
  const PoseReport p = MakePoseReport(t, covariance);
  // In mm like every other figure of the page (the JSON and the ROS lines
  // are in metres).
  std::string html =
      "<h3>" + HtmlEscape(name) + "</h3>\n<p>4x4, translation column in mm:</p><pre>";
  const Mat4 m = t.matrix();
  for (int r = 0; r < 4; ++r) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "[%12.8f %12.8f %12.8f %14.5f]\n", m(r, 0), m(r, 1), m(r, 2),
                  r < 3 ? 1e3 * m(r, 3) : m(r, 3));
    html += buf;
  }
  html += "</pre>\n";
  std::vector<std::vector<std::string>> rows = {
      {"translation mm", Triple(p.translation_mm, 3) + PlusMinus(p.sigma_translation_mm, 3)},
      {"quaternion x y z w", Num(p.quaternion.x(), 8) + " " + Num(p.quaternion.y(), 8) + " " +
                                 Num(p.quaternion.z(), 8) + " " + Num(p.quaternion.w(), 8)},
      {"roll pitch yaw deg", Triple(p.rpy_deg, 4) + PlusMinus(p.sigma_rpy_deg, 4)},
  };
  if (p.sigma_rotation_deg) {
    rows.push_back({"rotation deg", "&plusmn; " + Triple(*p.sigma_rotation_deg, 4) +
                                        " (about its own x y z axes)"});
  }
  return html + KeyValueTable(rows);
}

std::string RecommendationSection(const CalibrationRun& run) {
  const Recommendation& rec = run.c.recommendation;
  if (rec.index < 0)
    return "<p class=\"warning\">No recommendation: " + HtmlEscape(rec.note) + "</p>";
  const MethodResult& r = run.c.results[rec.index];
  std::string html = "<p><b>" + HtmlEscape(r.method) + "</b> (" + HtmlEscape(rec.rule) + ": " +
                     Num(rec.value, 4) + " " + HtmlEscape(rec.unit) + ")";
  if (r.holdout) {
    html += "; held-out error " + Num(r.holdout->axzb.rrmse_px, 3) + " px, " +
            Num(r.holdout->axzb.mm, 3) + " mm at the board's corners (" +
            std::to_string(r.holdout->folds_solved) + " of " + std::to_string(r.holdout->folds) +
            " folds)";
  }
  html += ".</p>\n<p>Error bars: ";
  const std::optional<Uncertainty>& u = r.uncertainty;
  html += u ? (u->source == UncertaintySource::kJacobian ? "from the Jacobian at the optimum"
                                                         : "jackknife over the held-out folds")
            : "none";
  html += "; 1-sigma. Roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll), URDF's rpy.</p>\n";
  const Setup s = run.dataset.setup;
  html += PoseBlock(std::string("X = ") + HandEyeName(s), r.estimate->tool_from_cam,
                    u ? std::optional<Mat6>(u->tool_from_cam) : std::nullopt);
  html += PoseBlock(std::string("Z = ") + RobotWorldName(s) +
                        (r.base_from_target_estimated ? "" : " (chordal average)"),
                    *r.estimate->base_from_target, u ? u->base_from_target : std::nullopt);
  // What a ROS user pastes, in rwhe's default frame names (calibrate --ros
  // --frames writes easy_handeye's files with theirs).
  const RosFrames frames;
  html +=
      "<h3>ROS</h3>\n<p>X in ROS's default frame names (metres; calibrate --ros "
      "NAME.yaml / --ros2 NAME.calib with --frames writes easy_handeye's and easy_handeye2's "
      "files with yours):</p>\n<pre>" +
      HtmlEscape(RosPublishLines(HandEyeTransform(r.estimate->tool_from_cam, s, frames))) +
      "</pre>\n";
  return html;
}

// The reprojected corners of problem view k through inv(X) inv(A_k) Z, in
// the image's own (distorted) pixels, paired with the detected ones. Through
// the method's refined camera where it has one, as its metrics are.
std::vector<CornerPair> ViewCorners(const Problem& problem, size_t k, const Estimate& e) {
  std::vector<CornerPair> pairs;
  const View& v = problem.views[k];
  if (!problem.camera || !e.base_from_target) return pairs;
  const Camera& camera = e.refined_camera ? *e.refined_camera : *problem.camera;
  const Rigid cam_from_target =
      e.tool_from_cam.inverse() * v.base_from_tool.inverse() * *e.base_from_target;
  for (size_t j = 0; j < v.target_points.size() && j < v.raw_pixels.size(); ++j) {
    Vec2 pixel;
    if (camera.Project(cam_from_target * v.target_points[j], &pixel)) {
      pairs.push_back({v.raw_pixels[j], pixel});
    }
  }
  return pairs;
}

// Translation (mm) and rotation (deg) of inv(Z) A_k X B_k: how far view k's
// board pose, through the robot and X, lands from Z.
std::pair<double, double> PoseResidual(const View& v, const Estimate& e) {
  const Rigid d =
      e.base_from_target->inverse() * v.base_from_tool * e.tool_from_cam * v.cam_from_target;
  return {1e3 * d.translation().norm(), RotationAngle(d.rotation()) * 180 / kPi};
}

// Every drawn view's corners, detected and reprojected by the shown method.
struct Reprojection {
  std::vector<std::vector<CornerPair>> views;  // problem views 0 .. drawn - 1
  double scale = 1.0;                          // of the error vectors
};

Reprojection Reproject(const CalibrationRun& run, int shown, const ReportOptions& options) {
  Reprojection out;
  const Problem& p = run.c.data.problem;
  if (shown < 0 || !p.HasPixels()) return out;
  const Estimate& e = *run.c.results[shown].estimate;
  const size_t n = std::min<size_t>(p.views.size(), static_cast<size_t>(options.max_views));
  std::vector<double> lengths;
  for (size_t k = 0; k < n; ++k) {
    out.views.push_back(ViewCorners(p, k, e));
    for (const CornerPair& c : out.views.back()) {
      lengths.push_back((c.reprojected - c.detected).norm());
    }
  }
  // The 95th percentile error drawn at about the spacing of the corners in
  // the image (the median distance of a corner to its nearest neighbour),
  // at most 4% of the image's width: longer vectors would cross the next
  // corners'.
  std::vector<double> spacing;
  for (const std::vector<CornerPair>& view : out.views) {
    for (size_t a = 0; a < view.size(); ++a) {
      double nearest = HUGE_VAL;
      for (size_t b = 0; b < view.size(); ++b) {
        if (a != b) nearest = std::min(nearest, (view[a].detected - view[b].detected).norm());
      }
      if (std::isfinite(nearest)) spacing.push_back(nearest);
    }
  }
  double target = 0.04 * run.dataset.image_width;
  if (!spacing.empty()) {
    std::nth_element(spacing.begin(), spacing.begin() + spacing.size() / 2, spacing.end());
    target = std::min(target, spacing[spacing.size() / 2]);
  }
  out.scale = ErrorVectorScale(lengths, target);
  return out;
}

// Every corner's error vector in one plot: a bias (the cloud off centre) or
// a direction (an elongated cloud) shows here that rms figures hide.
std::string ErrorScatter(const Reprojection& rep, const std::string& method) {
  std::ostringstream data;
  double sum = 0;
  size_t count = 0;
  for (const std::vector<CornerPair>& view : rep.views) {
    for (const CornerPair& c : view) {
      const Vec2 d = c.reprojected - c.detected;
      data << G(d.x()) << " " << G(d.y()) << "\n";
      sum += d.squaredNorm();
      ++count;
    }
  }
  if (count == 0) return "";
  const double rms = std::sqrt(sum / count);
  std::ostringstream g;
  g << "set size ratio -1\nset grid\nset key below horizontal\nset yrange [*:*] reverse\n"
       "set xlabel 'x error (px, image right)'\nset ylabel 'y error (px, image down)'\n"
       "set parametric\nset trange [0:2*pi]\n";
  g << "set title " << GnuplotQuote(method + ": every corner's error, reprojected - detected")
    << "\n";
  g << "$e << EOD\n" << data.str() << "EOD\n";
  g << "plot $e using 1:2 with points pt 7 ps 0.25 lc rgb '#1f77b4' title '" << count
    << " corners', " << G(rms) << "*cos(t), " << G(rms) << "*sin(t) with lines lw 2 lc rgb "
    << "'#d62728' title 'rms " << Num(rms, 3) << " px'\n";
  return InlineImage(GnuplotPng(g.str(), 560, 520, "--report: the error scatter"),
                     "error vectors of " + method);
}

std::string ResidualsSection(const CalibrationRun& run, int shown, const Reprojection& rep) {
  if (shown < 0) return "<p>No method gave a result: there are no residuals to show.</p>";
  const MethodResult& r = run.c.results[shown];
  const Problem& p = run.c.data.problem;
  const bool pixels = p.HasPixels();
  const size_t n = p.views.size();
  std::ostringstream data;
  for (size_t k = 0; k < n; ++k) {
    double in = kNaN, out = kNaN;
    if (pixels) {
      if (k < r.view_rrmse_px.size()) in = r.view_rrmse_px[k];
      if (r.holdout && k < r.holdout->views.size() && r.holdout->views[k].solved) {
        out = r.holdout->views[k].axzb.rrmse_px;
      }
    } else {
      in = PoseResidual(p.views[k], *r.estimate).first;
      if (r.holdout && k < r.holdout->views.size() && r.holdout->views[k].solved) {
        out = r.holdout->views[k].axzb.mm;
      }
    }
    data << Label(p.views[k].name) << " " << G(in) << " " << G(out) << "\n";
  }
  const size_t every = std::max<size_t>(1, (n + 59) / 60);  // at most 60 labels
  const int width = static_cast<int>(std::clamp<size_t>(60 + 22 * n, 900, 2400));
  std::ostringstream g;
  g << "set datafile missing 'NaN'\n"
       "set style data histograms\nset style histogram clustered gap 1\n"
       "set style fill solid 0.85 border -1\nset boxwidth 0.9\nset grid ytics\n"
       "set key below horizontal\nset yrange [0:*]\nset xtics rotate by -60 scale 0 font ',8'\n"
       "set bmargin 7\n";
  g << "set ylabel "
    << GnuplotQuote(pixels ? "rms reprojection error (px)"
                           : "board position error |t(inv(Z) A X B)| (mm)")
    << "\nset title "
    << GnuplotQuote(r.method + (pixels ? ": each view's reprojection error, " +
                                             std::string(FormulationName(r.form)) +
                                             " form in-sample, AXZB held out"
                                       : ": each view's pose residual"))
    << "\n";
  g << "$views << EOD\n" << data.str() << "EOD\n";
  g << "plot $views using 2:xtic(int($0) % " << every
    << " == 0 ? stringcolumn(1) : '') title 'in-sample' lc rgb '#1f77b4', "
       "$views using 3 title 'held out (view left out of the solve)' lc rgb '#ff7f0e'\n";
  const std::string png = GnuplotPng(g.str(), width, 420, "--report: the residual bars");
  std::string html = InlineImage(png, "per-view residuals of " + r.method) + "<br>\n";
  html += ErrorScatter(rep, r.method);
  html += "<p>Bars per view of " + HtmlEscape(r.method) +
          (pixels ? ": the rms distance (px) between the detected corners and the board "
                    "reprojected by the calibration (in-sample, the method's own form), and the "
                    "same for the view predicted by a solve that left it out (AXZB)."
                  : ": the distance (mm) between Z and the board pose the view gives through "
                    "the robot and X (A_i X B_i), in-sample and held out.") +
          " A view far above the others is the first to check.</p>\n";
  if (run.c.screen && !run.c.screen->outliers.empty()) {
    html +=
        "<p>Dropped by the outlier screening (" + HtmlEscape(run.c.screen->method) + "):</p><ul>";
    for (const OutlierView& o : run.c.screen->outliers) {
      html += "<li>" + HtmlEscape(o.name) + ": " + HtmlEscape(o.reason) + "</li>";
    }
    html += "</ul>\n";
  }
  return html;
}

std::string ViewsSection(const CalibrationRun& run, int shown, const Reprojection& rep,
                         int image_width, int threads) {
  const Problem& p = run.c.data.problem;
  if (!run.dataset.HasImages() || !p.HasPixels()) {
    return "<p>Pose-only dataset: there are no images (the camera poses are given).</p>";
  }
  if (shown < 0) return "<p>No method gave a result: there is nothing to reproject.</p>";
  const MethodResult& r = run.c.results[shown];
  const size_t n = rep.views.size();
  const std::vector<std::vector<CornerPair>>& corners = rep.views;
  const double scale = rep.scale;
  char scale_text[32];
  std::snprintf(scale_text, sizeof scale_text, "%g", scale);
  std::string html =
      "<p class=\"legend\"><span><span class=\"swatch\" style=\"border:2px solid #3cc83c;"
      "border-radius:50%;width:0.7em\"></span>detected corner</span>"
      "<span><span class=\"swatch\" style=\"background:#e62828;height:2px\"></span>"
      "reprojected: inv(X) inv(A<sub>i</sub>) Z through the camera</span>"
      "<span><span class=\"swatch\" style=\"background:#ffe600\"></span>error vector, drawn " +
      std::string(scale_text) + "x its length</span></p>\n<p>" + HtmlEscape(r.method) +
      "'s X and Z" +
      (r.estimate->refined_camera ? std::string(" and its refined camera") : std::string()) +
      "; the same factor in every view (the scale bar in each image gives its "
      "length in pixels of error).</p>\n<div class=\"views\">\n";
  // Decoding, drawing and encoding each view is most of the report's time:
  // the views in parallel, each into its own string.
  std::vector<std::string> figures(n);
#pragma omp parallel for schedule(dynamic) num_threads(std::max(1, threads))
  for (size_t k = 0; k < n; ++k) {
    std::string& figure = figures[k];
    const View& v = p.views[k];
    const int index = v.dataset_index;
    const std::string file = index >= 0 && index < static_cast<int>(run.dataset.image_files.size())
                                 ? run.dataset.image_files[index]
                                 : "";
    const cv::Mat image = file.empty() ? cv::Mat() : cv::imread(file, cv::IMREAD_UNCHANGED);
    double sum = 0, worst = 0;
    for (const CornerPair& c : corners[k]) {
      const double e = (c.reprojected - c.detected).norm();
      sum += e * e;
      worst = std::max(worst, e);
    }
    const double rms = corners[k].empty() ? kNaN : std::sqrt(sum / corners[k].size());
    figure += "<figure>";
    if (image.empty()) {
      figure += "<p class=\"warning\">" + HtmlEscape(file) + ": cannot be read now</p>";
    } else {
      const cv::Mat drawn = DrawCornerErrors(image, corners[k], scale, image_width);
      figure += InlineImage(EncodeJpeg(drawn), v.name, std::min(drawn.cols, 580));
    }
    figure += "<figcaption>" + HtmlEscape(v.name) + ": " + std::to_string(corners[k].size()) +
              " corners, rms " + Num(rms, 3) + " px, largest " + Num(worst, 3) + " px</figcaption>";
    figure += "</figure>\n";
  }
  for (const std::string& f : figures) html += f;
  html += "</div>\n";
  if (p.views.size() > n) {
    html += "<p>" + std::to_string(p.views.size() - n) +
            " more views are not drawn (--report "
            "draws the first " +
            std::to_string(n) + ").</p>\n";
  }
  return html;
}

std::string PosesSection(const CalibrationRun& run, int shown) {
  if (shown < 0) return "<p>No method gave a result: there are no poses to draw.</p>";
  const MethodResult& r = run.c.results[shown];
  const bool eye_in_hand = run.dataset.setup == Setup::kEyeInHand;
  const std::string png = PosePlotPng(run.c.data.problem, run.dataset.setup, run.dataset.board,
                                      r.estimate->tool_from_cam, *r.estimate->base_from_target,
                                      std::string("robot base frame, ") + r.method +
                                          "'s X and Z (" + SetupName(run.dataset.setup) + ")",
                                      "--report: the pose plot");
  std::string html = InlineImage(png, "camera and board poses");
  html +=
      "<p class=\"legend\"><span><span class=\"swatch\" style=\"background:#888\"></span>"
      "tool (flange) positions</span><span><span class=\"swatch\" style=\"background:#1f77b4;"
      "height:2px\"></span>camera (its image's corners at a fixed depth)</span><span><span "
      "class=\"swatch\" style=\"background:#000;height:3px\"></span>board (Z)</span><span>"
      "<b style=\"color:#d62728\">+</b> board origin seen from each view</span><span>axes: "
      "<b style=\"color:#d62728\">x</b> <b style=\"color:#2ca02c\">y</b> <b "
      "style=\"color:#1f77b4\">z</b> (the base's twice as long)</span></p>\n";
  html += std::string("<p>The robot's base frame (mm). ") +
          (eye_in_hand ? "The camera at A<sub>i</sub> X in each view, the board at Z; "
                       : "The camera fixed at X, the board at A<sub>i</sub><sup>-1</sup> Z in "
                         "each view; ") +
          "the red crosses are the board's origin as each view sees it through the robot and "
          "X: a cross far from the board's corner is a view that does not fit.</p>\n";
  return html;
}

std::string AdviceSection(const CalibrationRun& run) {
  std::string html = "<pre>";
  for (const std::string& line : PoseAdviceLines(run.c.advice)) html += HtmlEscape(line) + "\n";
  html += "</pre>\n";
  if (run.c.advice.warnings.empty()) {
    html += "<p>No weakness found in the pose set.</p>\n";
  } else {
    html += "<ul>\n";
    for (const PoseWarning& w : run.c.advice.warnings) {
      html += "<li class=\"warning\"><b>" + HtmlEscape(w.message) +
              "</b>: " + HtmlEscape(w.advice) + "</li>\n";
    }
    html += "</ul>\n";
  }
  return html;
}

std::string UtcNow() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", &tm);
  return buf;
}

}  // namespace

const std::vector<std::string>& CalibrationReportSections() {
  static const std::vector<std::string> ids = {"answer",    "summary", "methods", "recommendation",
                                               "residuals", "views",   "poses",   "advice"};
  return ids;
}

std::string CalibrationReportHtml(const Dataset& dataset, const Calibration& calibration,
                                  const ReportOptions& options) {
  const CalibrationRun run{dataset, calibration};
  const int shown = ShownMethod(run);
  HtmlPage page(run.dataset.name + ": calibration report");
  page.SetSubtitle("rwhe " + std::string(Version()) + ", " + UtcNow() + "; " +
                   std::to_string(run.c.data.problem.views.size()) + " views, " +
                   std::to_string(run.c.results.size()) + " methods");
  const std::vector<std::string>& ids = CalibrationReportSections();
  page.AddSection(ids[0], "The answer", AnswerSection(run));
  page.AddSection(ids[1], "Summary", SummarySection(run));
  page.AddSection(ids[2], "Methods", MethodsSection(run));
  page.AddSection(ids[3], "Recommendation", RecommendationSection(run));
  const Reprojection rep = Reproject(run, shown, options);
  page.AddSection(ids[4], "Residuals per view", ResidualsSection(run, shown, rep));
  page.AddSection(ids[5], "Views: detected and reprojected corners",
                  ViewsSection(run, shown, rep, options.image_width, options.threads));
  page.AddSection(ids[6], "Poses", PosesSection(run, shown));
  page.AddSection(ids[7], "Pose-set advice", AdviceSection(run));
  return page.Render();
}

std::string WriteCalibrationReport(const std::string& dir, const Dataset& dataset,
                                   const Calibration& calibration, const ReportOptions& options) {
  return WriteReportPage(dir, CalibrationReportHtml(dataset, calibration, options), options.flag);
}

}  // namespace rwhe
