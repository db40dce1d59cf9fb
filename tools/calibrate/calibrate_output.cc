#include "calibrate_output.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rwhe/output_file.h"
#include "tool_util.h"

namespace rwhe_calibrate {

json MatrixJson(const rwhe::Rigid& t) {
  json rows = json::array();
  const rwhe::Mat4 m = t.matrix();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

json NumberOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json MetricsJson(const rwhe::Metrics& m) {
  json j = json::object();
  for (const rwhe::MetricField& f : rwhe::MetricFields()) j[f.key] = NumberOrNull(m.*f.value);
  return j;
}

namespace {

// The 1-sigma of a fitted board scale: from the result's error bars, else
// its Jacobian's (the jackknife may not have it); NaN without either.
double BoardScaleSigma(const rwhe::MethodResult& r) {
  for (const std::optional<rwhe::Uncertainty>* u : {&r.uncertainty, &r.uncertainty_jacobian}) {
    if (*u && (*u)->board_scale_variance) return std::sqrt(*(*u)->board_scale_variance);
  }
  return rwhe::kNaN;
}

// "1.02998 +- 0.00012", or "1.02998" without a sigma.
std::string BoardScaleText(const rwhe::MethodResult& r) {
  const double sigma = BoardScaleSigma(r);
  return rwhe_tools::Fixed(*r.estimate->board_scale, 5) +
         (std::isfinite(sigma) ? " +- " + rwhe_tools::Fixed(sigma, 5) : "");
}

}  // namespace

void PrintTable(const std::vector<rwhe::MethodResult>& results, bool has_truth, int recommended) {
  std::printf("  %-20s %-5s %-7s", "method", "form", "status");
  for (const rwhe::MetricField& f : rwhe::MetricFields()) {
    if (!f.needs_truth || has_truth) std::printf(" %9s", f.header);
  }
  std::printf(" %9s %9s %9s %9s\n", "cv px", "cv mm", "time ms", "cv ms");
  for (size_t k = 0; k < results.size(); ++k) {
    const rwhe::MethodResult& r = results[k];
    const rwhe::Metrics& m = r.OwnMetrics();
    std::printf("%s %-20s %-5s %-7s", static_cast<int>(k) == recommended ? "*" : " ",
                r.method.c_str(), rwhe::FormulationName(r.form), rwhe::MethodStatusName(r.status));
    for (const rwhe::MetricField& f : rwhe::MetricFields()) {
      if (!f.needs_truth || has_truth)
        std::printf(" %9s", rwhe_tools::Fixed(m.*f.value, f.digits).c_str());
    }
    const rwhe::PredictionError cv = r.holdout ? r.holdout->axzb : rwhe::PredictionError();
    std::printf(" %9s %9s %9s %9s\n", rwhe_tools::Fixed(cv.rrmse_px, 4).c_str(),
                rwhe_tools::Fixed(cv.mm, 3).c_str(), rwhe_tools::Fixed(r.time_ms, 2).c_str(),
                r.holdout ? rwhe_tools::Fixed(r.holdout->time_ms, 0).c_str() : "-");
  }
  std::printf(
      "  (metrics in each method's own form; cv: held-out AXZB error at the board's "
      "corners, each view predicted through the robot by a solve without it; "
      "* recommended)\n");
  // How the folds were solved where not exactly as asked (rwhe/holdout.h,
  // PlanFolds), the methods with the same note on one line.
  std::vector<std::pair<std::string, std::string>> notes;  // note, methods
  for (const rwhe::MethodResult& r : results) {
    if (!r.holdout || r.holdout->note.empty()) continue;
    auto it = std::find_if(notes.begin(), notes.end(),
                           [&](const auto& n) { return n.first == r.holdout->note; });
    if (it == notes.end()) {
      notes.emplace_back(r.holdout->note, r.method);
    } else {
      it->second += ", " + r.method;
    }
  }
  for (const auto& [note, methods] : notes) {
    std::printf("  cv of %s: %s\n", methods.c_str(), note.c_str());
  }
  bool scale_header = false;
  for (const rwhe::MethodResult& r : results) {
    if (!r.estimate || !r.estimate->board_scale) continue;
    if (!scale_header) {
      std::printf("  board scale s fitted (true size = s x the manifest's; 1-sigma):\n");
      scale_header = true;
    }
    std::printf("    %-20s %s\n", r.method.c_str(), BoardScaleText(r).c_str());
  }
  for (const rwhe::MethodResult& r : results) {
    if (r.status != rwhe::MethodStatus::kOk) {
      std::printf("  %s: %s: %s\n", r.method.c_str(), rwhe::MethodStatusName(r.status),
                  r.message.c_str());
    } else if (const size_t at = r.message.find("OpenCV 4.6 defect"); at != std::string::npos) {
      // An opencv.* row keeps OpenCV's result; its note says where a defect bit.
      std::printf("  %s: note: %s\n", r.method.c_str(), r.message.substr(at).c_str());
    }
  }
}

namespace {

std::string Triple(const rwhe::Vec3& v, int digits) {
  return rwhe_tools::Fixed(v[0], digits) + " " + rwhe_tools::Fixed(v[1], digits) + " " +
         rwhe_tools::Fixed(v[2], digits);
}

void PrintPose(const std::string& name, const rwhe::Rigid& t,
               const std::optional<rwhe::Mat6>& covariance) {
  const rwhe::PoseReport p = rwhe::MakePoseReport(t, covariance);
  std::printf("  %s:\n", name.c_str());
  const rwhe::Mat4 m = t.matrix();
  for (int r = 0; r < 4; ++r) {
    std::printf("    [%12.8f %12.8f %12.8f %14.8f]\n", m(r, 0), m(r, 1), m(r, 2), m(r, 3));
  }
  const auto pm = [](const std::optional<rwhe::Vec3>& s, int digits) {
    return s ? "  +- " + Triple(*s, digits) : std::string("  (no error bars)");
  };
  std::printf("    translation mm        %s%s\n", Triple(p.translation_mm, 3).c_str(),
              pm(p.sigma_translation_mm, 3).c_str());
  std::printf("    quaternion x y z w    %.8f %.8f %.8f %.8f\n", p.quaternion.x(), p.quaternion.y(),
              p.quaternion.z(), p.quaternion.w());
  if (p.sigma_rotation_deg)
    std::printf("    rotation deg          +- %s (1-sigma about its own x y z axes)\n",
                Triple(*p.sigma_rotation_deg, 4).c_str());
  std::printf("    roll pitch yaw deg    %s%s\n", Triple(p.rpy_deg, 4).c_str(),
              pm(p.sigma_rpy_deg, 4).c_str());
}

}  // namespace

void PrintRecommendation(const std::vector<rwhe::MethodResult>& results,
                         const rwhe::Recommendation& rec, const std::string& hand_eye,
                         const std::string& robot_world) {
  if (rec.index < 0) {
    std::printf("\nno recommendation: %s\n", rec.note.c_str());
    return;
  }
  const rwhe::MethodResult& r = results[rec.index];
  std::printf("\nrecommended: %s (%s: %s %s)\n", r.method.c_str(), rec.rule.c_str(),
              rwhe_tools::Fixed(rec.value, 4).c_str(), rec.unit.c_str());
  if (r.holdout) {
    std::printf("  held-out error: %s px, %s mm at the board's corners (AXZB; %d of %d folds)\n",
                rwhe_tools::Fixed(r.holdout->axzb.rrmse_px, 3).c_str(),
                rwhe_tools::Fixed(r.holdout->axzb.mm, 3).c_str(), r.holdout->folds_solved,
                r.holdout->folds);
  }
  const std::optional<rwhe::Uncertainty>& u = r.uncertainty;
  std::printf(
      "  error bars: %s; 1-sigma; roll pitch yaw: R = Rz(yaw) Ry(pitch) Rx(roll), "
      "URDF's rpy\n",
      u ? (u->source == rwhe::UncertaintySource::kJacobian
               ? "from the Jacobian at the optimum (sigma^2 (J^T J)^-1)"
               : "jackknife over the held-out folds")
        : "none");
  if (r.uncertainty_jacobian && u && u->source != rwhe::UncertaintySource::kJacobian) {
    const Eigen::Matrix<double, 6, 1> s = rwhe::SigmaDegMm(r.uncertainty_jacobian->tool_from_cam);
    std::printf(
        "  (its Jacobian, which sees the pixels' spread alone, would give X +- %s mm, "
        "%s deg)\n",
        Triple(s.tail<3>(), 3).c_str(), Triple(s.head<3>(), 4).c_str());
  }
  if (r.estimate->board_scale) {
    std::printf("  board scale: %s (true size = s x the manifest's)\n", BoardScaleText(r).c_str());
  }
  PrintPose(hand_eye + " (X)", r.estimate->tool_from_cam,
            u ? std::optional<rwhe::Mat6>(u->tool_from_cam) : std::nullopt);
  PrintPose(robot_world + " (Z" + (r.base_from_target_estimated ? "" : ", chordal average") + ")",
            *r.estimate->base_from_target, u ? u->base_from_target : std::nullopt);
}

json Matrix3Json(const rwhe::Mat3& k) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({k(r, 0), k(r, 1), k(r, 2)});
  return rows;
}

json CameraJson(const rwhe::CameraCalibration& cal) {
  json j = {{"K", Matrix3Json(cal.camera.K)},
            {"dist", cal.camera.dist},
            {"width", cal.camera.width},
            {"height", cal.camera.height},
            {"source", cal.estimated ? "estimated" : "known"},
            {"from", cal.source},
            {"views", cal.views},
            {"rms_px", NumberOrNull(cal.rms_px)},
            {"notes", cal.notes}};
  if (cal.estimated) {
    json sd = json::object();
    for (size_t k = 0; k < cal.stddev.size() && k < rwhe::IntrinsicNames().size(); ++k) {
      sd[rwhe::IntrinsicNames()[k]] = cal.stddev[k];
    }
    j["stddev"] = sd;
    j["x_sensitivity"] = {{"deg", NumberOrNull(cal.x_sensitivity_deg)},
                          {"mm", NumberOrNull(cal.x_sensitivity_mm)}};
    j["weaknesses"] = cal.weaknesses;
    if (cal.reduced) {
      j["reduced_model"] = {{"K", Matrix3Json(cal.reduced->K)},
                            {"dist", cal.reduced->dist},
                            {"x_shift_deg", NumberOrNull(cal.model_shift_deg)},
                            {"x_shift_mm", NumberOrNull(cal.model_shift_mm)}};
    }
  }
  return j;
}

std::string CameraLine(const rwhe::CameraCalibration& cal) {
  char buf[512];
  if (!cal.estimated) {
    std::snprintf(buf, sizeof buf, "intrinsics known (%s), PnP rms %.4f px", cal.source.c_str(),
                  cal.rms_px);
    return buf;
  }
  std::snprintf(buf, sizeof buf, "intrinsics rms %.4f px (%s", cal.rms_px, cal.source.c_str());
  std::string out = buf;
  if (cal.stddev.size() >= 4) {
    std::snprintf(buf, sizeof buf, "; sigma fx %.2f fy %.2f cx %.2f cy %.2f px", cal.stddev[0],
                  cal.stddev[1], cal.stddev[2], cal.stddev[3]);
    out += buf;
  }
  return out + ")";
}

json PredictionJson(const rwhe::PredictionError& e) {
  return {{"rrmse_px", NumberOrNull(e.rrmse_px)},
          {"mm", NumberOrNull(e.mm)},
          {"deg", NumberOrNull(e.deg)},
          {"corners", e.corners},
          {"predictions", e.predictions}};
}

json HoldoutJson(const rwhe::HoldoutResult& h) {
  return {{"folds", h.folds},
          {"folds_asked", h.folds_asked},
          {"max_steps", h.max_steps},
          {"note", h.note},
          {"folds_solved", h.folds_solved},
          {"time_ms", h.time_ms},
          {"axzb", PredictionJson(h.axzb)},
          {"axxb", PredictionJson(h.axxb)}};
}

json CovarianceJson(const rwhe::Mat6& c) {
  // deg and mm: rows and columns rx ry rz (about the own axes) tx ty tz.
  const double scale[6] = {180 / rwhe::kPi, 180 / rwhe::kPi, 180 / rwhe::kPi, 1e3, 1e3, 1e3};
  json rows = json::array();
  for (int r = 0; r < 6; ++r) {
    json row = json::array();
    for (int k = 0; k < 6; ++k) row.push_back(NumberOrNull(c(r, k) * scale[r] * scale[k]));
    rows.push_back(row);
  }
  const Eigen::Matrix<double, 6, 1> s = rwhe::SigmaDegMm(c);
  json sigma = json::array();
  for (int k = 0; k < 6; ++k) sigma.push_back(NumberOrNull(s[k]));
  return {{"sigma", sigma}, {"covariance", rows}};
}

json UncertaintyJson(const rwhe::Uncertainty& u, const std::string& hand_eye,
                     const std::string& robot_world) {
  return {{"source", rwhe::UncertaintySourceName(u.source)},
          {"units",
           "rotation deg about the estimate's own x y z axes (R = R_est Exp(theta)), "
           "translation mm in the parent frame; sigma is 1-sigma, covariance in deg^2, "
           "deg mm, mm^2"},
          {hand_eye, CovarianceJson(u.tool_from_cam)},
          {robot_world, u.base_from_target ? CovarianceJson(*u.base_from_target) : json(nullptr)}};
}

json PoseJson(const rwhe::Rigid& t, const std::optional<rwhe::Mat6>& covariance) {
  const rwhe::PoseReport p = rwhe::MakePoseReport(t, covariance);
  const auto vec = [](const rwhe::Vec3& v) { return json::array({v[0], v[1], v[2]}); };
  const auto opt = [&](const std::optional<rwhe::Vec3>& v) { return v ? vec(*v) : json(nullptr); };
  return {
      {"matrix", MatrixJson(t)},
      {"translation_mm", vec(p.translation_mm)},
      {"quaternion_xyzw", {p.quaternion.x(), p.quaternion.y(), p.quaternion.z(), p.quaternion.w()}},
      {"rpy_deg", vec(p.rpy_deg)},
      {"rpy_convention", "R = Rz(yaw) Ry(pitch) Rx(roll) (URDF rpy, fixed axes x, y, z)"},
      {"sigma_translation_mm", opt(p.sigma_translation_mm)},
      {"sigma_rotation_deg", opt(p.sigma_rotation_deg)},
      {"sigma_rpy_deg", opt(p.sigma_rpy_deg)}};
}

json RecommendationJson(const std::vector<rwhe::MethodResult>& results,
                        const rwhe::Recommendation& rec, const std::string& hand_eye,
                        const std::string& robot_world) {
  if (rec.index < 0) return {{"method", nullptr}, {"rule", rec.rule}, {"note", rec.note}};
  const rwhe::MethodResult& r = results[rec.index];
  const std::optional<rwhe::Uncertainty>& u = r.uncertainty;
  return {{"method", r.method},
          {"rule", rec.rule},
          {"value", NumberOrNull(rec.value)},
          {"unit", rec.unit},
          {"uncertainty_source", u ? json(rwhe::UncertaintySourceName(u->source)) : json(nullptr)},
          {hand_eye, PoseJson(r.estimate->tool_from_cam,
                              u ? std::optional<rwhe::Mat6>(u->tool_from_cam) : std::nullopt)},
          {robot_world,
           PoseJson(*r.estimate->base_from_target, u ? u->base_from_target : std::nullopt)}};
}

json ScreenJson(const rwhe::ScreenResult& s) {
  json outliers = json::array();
  for (const rwhe::OutlierView& o : s.outliers) {
    outliers.push_back({{"image", o.name},
                        {"score", o.score},
                        {"median", o.median},
                        {"threshold", o.threshold},
                        {"reason", o.reason}});
  }
  json scores = json::array();
  for (double v : s.scores) scores.push_back(NumberOrNull(v));
  return {{"method", s.method.empty() ? json(nullptr) : json(s.method)},
          {"unit", s.unit},
          {"scores", scores},
          {"outliers", outliers},
          {"note", s.note}};
}

json PoseAdviceJson(const rwhe::PoseSetAdvice& a) {
  const auto spread = [](const rwhe::AngleSpread& s) {
    return json{{"count", s.count},
                {"min_deg", NumberOrNull(s.min_deg)},
                {"median_deg", NumberOrNull(s.median_deg)},
                {"max_deg", NumberOrNull(s.max_deg)}};
  };
  const auto vec = [](const rwhe::Vec3& v) {
    return json::array({NumberOrNull(v[0]), NumberOrNull(v[1]), NumberOrNull(v[2])});
  };
  json warnings = json::array();
  for (const rwhe::PoseWarning& w : a.warnings) {
    warnings.push_back({{"kind", rwhe::PoseWarningKindName(w.kind)},
                        {"message", w.message},
                        {"advice", w.advice}});
  }
  return {{"views", a.num_views},
          {"distinct_orientations", a.distinct_orientations},
          {"rotation_consecutive", spread(a.consecutive)},
          {"rotation_pairs", spread(a.pairs)},
          {"axis_singular_values", vec(a.axis_singular_values)},
          {"axis_score", NumberOrNull(a.axis_score)},
          {"dominant_camera_axis", rwhe::CameraAxisName(a.dominant_axis)},
          {"weakest_camera_axis", rwhe::CameraAxisName(a.weakest_axis)},
          {"condition_number", NumberOrNull(a.condition_number)},
          {"camera_span_mm", NumberOrNull(1e3 * a.camera_span_m)},
          {"board_distance_mm", NumberOrNull(1e3 * a.board_distance_m)},
          {"warnings", warnings}};
}

// The JSON's "warnings": every warning of the run, each with its stable code
// (rwhe::Warning, rwhe/pipeline.h, lists them) and the line printed: the
// prepared data's, one per dropped and per corrected view (with its image),
// and one per weakness of the pose set (with the advice's kind), so that a
// pipeline reading only "warnings" sees them all.
json WarningsJson(const rwhe::PreparedData& data, const rwhe::PoseSetAdvice& advice) {
  json out = json::array();
  for (const rwhe::Warning& w : data.warnings) {
    out.push_back({{"code", w.code}, {"message", w.message}});
  }
  for (const rwhe::DroppedView& d : data.dropped) {
    out.push_back({{"code", "view_dropped"},
                   {"message", "dropped " + d.image + ": " + d.reason},
                   {"image", d.image}});
  }
  for (const rwhe::CorrectedView& c : data.corrected) {
    out.push_back({{"code", "view_corrected"},
                   {"message", "corrected " + c.image + ": " + c.what},
                   {"image", c.image}});
  }
  for (const rwhe::PoseWarning& w : advice.warnings) {
    out.push_back({{"code", "weak_pose_set"},
                   {"message", "weak pose set: " + w.message + ": " + w.advice},
                   {"kind", rwhe::PoseWarningKindName(w.kind)}});
  }
  return out;
}

json CalibrationJson(const rwhe::Dataset& dataset, const rwhe::PreparedData& data,
                     const std::vector<rwhe::MethodResult>& results,
                     const rwhe::Recommendation& recommendation,
                     const std::optional<rwhe::ScreenResult>& screen,
                     const rwhe::PoseSetAdvice& advice) {
  const std::string hand_eye = rwhe::HandEyeName(dataset.setup);
  const std::string robot_world = rwhe::RobotWorldName(dataset.setup);
  json j;
  j["dataset"] = dataset.name;
  j["setup"] = rwhe::SetupName(dataset.setup);
  j["unknowns"] = {{"X", hand_eye}, {"Z", robot_world}};
  json dropped = json::array();
  for (const auto& d : data.dropped) dropped.push_back({{"image", d.image}, {"reason", d.reason}});
  json corrected = json::array();
  for (const auto& c : data.corrected) corrected.push_back({{"image", c.image}, {"what", c.what}});
  json list = json::array();
  for (size_t i = 0; i < data.views.size(); ++i) {
    const rwhe::ViewRecord& v = data.views[i];
    json e = {
        {"image", v.image},
        {"used", v.used},
        {"corners", v.corners},
        {"base_from_tool", MatrixJson(v.base_from_tool)},
        {"cam_from_target", v.cam_from_target ? MatrixJson(*v.cam_from_target) : json(nullptr)}};
    if (!v.used) e["reason"] = v.reason;
    json rrmse = json::object();
    for (const rwhe::MethodResult& r : results) {
      if (r.view_rrmse_px.empty()) continue;
      for (size_t k = 0; k < data.problem.views.size(); ++k) {
        if (data.problem.views[k].dataset_index == static_cast<int>(i)) {
          rrmse[r.method] = NumberOrNull(r.view_rrmse_px[k]);
        }
      }
    }
    e["rrmse_px"] = v.used ? rrmse : json(nullptr);
    json cv = json::object();
    for (const rwhe::MethodResult& r : results) {
      if (!r.holdout) continue;
      for (size_t k = 0; k < data.problem.views.size(); ++k) {
        if (data.problem.views[k].dataset_index != static_cast<int>(i)) continue;
        const rwhe::HeldOutView& h = r.holdout->views[k];
        cv[r.method] =
            h.solved ? NumberOrNull((r.form == rwhe::Formulation::kAXXB ? h.axxb : h.axzb).rrmse_px)
                     : json(nullptr);
      }
    }
    e["cv_rrmse_px"] = v.used ? cv : json(nullptr);
    list.push_back(e);
  }
  j["views"] = {{"total", data.total_views},
                {"used", data.problem.views.size()},
                {"dropped", dropped},
                {"corrected", corrected},
                {"list", list}};
  j["intrinsics"] = data.intrinsics ? CameraJson(*data.intrinsics) : json(nullptr);
  j["warnings"] = WarningsJson(data, advice);
  // The board's scale from the motions (rwhe::FitCameraScale): the camera's
  // translations are `factor` times the robot's; 1 within sigma when
  // board.square_size is right.
  const rwhe::ScaleFit& scale = data.board_scale;
  j["board_scale_from_motions"] = scale.valid
                                      ? json{{"factor", scale.factor},
                                             {"sigma", scale.sigma},
                                             {"pairs", scale.pairs},
                                             {"pairs_agreeing", scale.agree},
                                             {"pairs_agreeing_as_given", scale.agree_given},
                                             {"x_translation_shift_mm", 1e3 * scale.x_shift_m}}
                                      : json(nullptr);
  json rs = json::array();
  for (const rwhe::MethodResult& r : results) {
    json e;
    e["method"] = r.method;
    e["form"] = rwhe::FormulationName(r.form);
    e["status"] = rwhe::MethodStatusName(r.status);
    e["message"] = r.message;
    // The unknowns under the setup's own names (X, Z of the solvers' form).
    e[hand_eye] = r.estimate ? MatrixJson(r.estimate->tool_from_cam) : json(nullptr);
    e[robot_world] = r.estimate && r.estimate->base_from_target
                         ? MatrixJson(*r.estimate->base_from_target)
                         : json(nullptr);
    e[robot_world + "_source"] =
        !r.estimate ? json(nullptr)
                    : json(r.base_from_target_estimated ? "estimated" : "chordal_average");
    e["metrics"] = MetricsJson(r.OwnMetrics());
    e["metrics_axxb"] = MetricsJson(r.metrics_axxb);
    e["metrics_axzb"] = MetricsJson(r.metrics_axzb);
    e["time_ms"] = r.time_ms;
    e["cv_rrmse_px"] = NumberOrNull(r.CvRrmsePx());
    e["holdout"] = r.holdout ? HoldoutJson(*r.holdout) : json(nullptr);
    e["uncertainty"] =
        r.uncertainty ? UncertaintyJson(*r.uncertainty, hand_eye, robot_world) : json(nullptr);
    if (r.uncertainty_jacobian && r.uncertainty &&
        r.uncertainty->source != rwhe::UncertaintySource::kJacobian) {
      e["uncertainty_jacobian"] = UncertaintyJson(*r.uncertainty_jacobian, hand_eye, robot_world);
    }
    if (!r.init.empty()) {
      e["init"] = r.init;
      e["iterations"] = r.summary.iterations;
      e["initial_cost"] = r.summary.initial_cost;
      e["final_cost"] = r.summary.final_cost;
      e["termination"] = rwhe::TerminationName(r.summary.termination);
      e["termination_reason"] = r.summary.reason;
    }
    // The fitted board scale (true size = value x the manifest's), null when
    // not fitted (the fit off, or a closed form).
    e["board_scale"] =
        r.estimate && r.estimate->board_scale
            ? json{{"value", *r.estimate->board_scale}, {"sigma", NumberOrNull(BoardScaleSigma(r))}}
            : json(nullptr);
    if (r.estimate && r.estimate->refined_camera) {
      const rwhe::Camera& cam = *r.estimate->refined_camera;
      e["refined_intrinsics"] = {{"K", Matrix3Json(cam.K)}, {"dist", cam.dist}};
    }
    rs.push_back(e);
  }
  j["results"] = rs;
  j["recommended"] = RecommendationJson(results, recommendation, hand_eye, robot_world);
  j["outlier_screening"] = screen ? ScreenJson(*screen) : json(nullptr);
  j["pose_advice"] = PoseAdviceJson(advice);
  return j;
}

json VerdictJson(const rwhe::Verdict& v) {
  const auto number = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
  return {{"grade", v.grade},
          {"limit", v.limit},
          {"headline", v.headline},
          {"reason", v.reason},
          {"next", v.next},
          {"pnp_rms_px", number(v.pnp_rms_px)},
          {"chain_rms_px", number(v.chain_rms_px)},
          {"per_view_share", number(v.per_view_share)},
          {"error_mm", number(v.error_mm)},
          {"error_held_out", v.error_held_out}};
}

void WriteRos(const std::string& ros_path, const std::string& ros2_path, const std::string& method,
              const std::vector<rwhe::MethodResult>& results, const rwhe::Recommendation& rec,
              rwhe::Setup setup, const rwhe::RosFrames& frames) {
  const std::string option = ros_path.empty() ? "--ros2 " + ros2_path : "--ros " + ros_path;
  const rwhe::MethodResult* chosen = nullptr;
  for (const rwhe::MethodResult& r : results) {
    if (method.empty() ? rec.index >= 0 && &r == &results[rec.index] : r.method == method) {
      chosen = &r;
    }
  }
  if (!chosen && !method.empty()) {
    throw rwhe::InputError(option + ": --method " + method +
                           " did not run (left out of --methods all); name it in --methods");
  }
  if (!chosen) {
    throw rwhe::InputError(option + ": no method is recommended (" + rec.note +
                           "); choose one with --method NAME");
  }
  if (chosen->status != rwhe::MethodStatus::kOk || !chosen->estimate) {
    throw rwhe::InputError(option + ": " + chosen->method + " gave no result (" + chosen->message +
                           "); choose another with --method NAME");
  }
  const rwhe::Estimate& e = *chosen->estimate;
  const rwhe::Rigid* z = e.base_from_target ? &*e.base_from_target : nullptr;
  std::printf("\n");
  if (!ros_path.empty()) {
    rwhe::WriteFileAtomically(
        ros_path, rwhe::EasyHandeyeYaml(e.tool_from_cam, z, setup, frames, chosen->method,
                                        rwhe::RosCalibrationName("--ros", ros_path)));
    std::printf("ROS (%s, %s): easy_handeye's %s written\n", chosen->method.c_str(),
                rwhe::SetupName(setup), ros_path.c_str());
  }
  if (!ros2_path.empty()) {
    const std::string name = rwhe::RosCalibrationName("--ros2", ros2_path);
    rwhe::WriteFileAtomically(
        ros2_path, rwhe::EasyHandeye2Calib(e.tool_from_cam, setup, frames, chosen->method, name));
    std::printf(
        "ROS 2 (%s, %s): easy_handeye2's %s written; it loads "
        "~/.ros2/easy_handeye2/calibrations/%s.calib (ros2 launch easy_handeye2 "
        "publish.launch.py name:=%s)\n",
        chosen->method.c_str(), rwhe::SetupName(setup), ros2_path.c_str(), name.c_str(),
        name.c_str());
  }
  const rwhe::RosTransform x = rwhe::HandEyeTransform(e.tool_from_cam, setup, frames);
  std::printf("X = %s%s, %s -> %s:\n%s", rwhe::HandEyeName(setup),
              frames.camera_is_link ? " * inverse(link_from_optical)" : "", x.parent.c_str(),
              x.child.c_str(), rwhe::RosPublishLines(x).c_str());
  if (z) {
    const rwhe::RosTransform t = rwhe::RobotWorldTransform(*z, setup, frames);
    std::printf("Z = %s, %s -> %s:\n%s", rwhe::RobotWorldName(setup), t.parent.c_str(),
                t.child.c_str(), rwhe::RosPublishLines(t).c_str());
  }
}

}  // namespace rwhe_calibrate
