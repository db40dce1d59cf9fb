#include "rwhe/calibration_json.h"

#include <cmath>

namespace rwhe {

using nlohmann::json;

json MatrixJson(const Rigid& t) {
  json rows = json::array();
  const Mat4 m = t.matrix();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

json Matrix3Json(const Mat3& k) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({k(r, 0), k(r, 1), k(r, 2)});
  return rows;
}

json MetricsJson(const Metrics& m) {
  json j = json::object();
  for (const MetricField& f : MetricFields()) j[f.key] = m.*f.value;
  return j;
}

json PredictionJson(const PredictionError& e) {
  return {{"rrmse_px", e.rrmse_px},
          {"mm", e.mm},
          {"deg", e.deg},
          {"corners", e.corners},
          {"predictions", e.predictions}};
}

json HoldoutJson(const HoldoutResult& h) {
  return {{"folds", h.folds},
          {"folds_asked", h.folds_asked},
          {"max_steps", h.max_steps},
          {"note", h.note},
          {"folds_solved", h.folds_solved},
          {"time_ms", h.time_ms},
          {"axzb", PredictionJson(h.axzb)},
          {"axxb", PredictionJson(h.axxb)}};
}

json CovarianceJson(const Mat6& c) {
  // deg and mm: rows and columns rx ry rz (about the own axes) tx ty tz.
  const double scale[6] = {180 / kPi, 180 / kPi, 180 / kPi, 1e3, 1e3, 1e3};
  json rows = json::array();
  for (int r = 0; r < 6; ++r) {
    json row = json::array();
    for (int k = 0; k < 6; ++k) row.push_back(c(r, k) * scale[r] * scale[k]);
    rows.push_back(row);
  }
  const Eigen::Matrix<double, 6, 1> s = SigmaDegMm(c);
  json sigma = json::array();
  for (int k = 0; k < 6; ++k) sigma.push_back(s[k]);
  return {{"sigma", sigma}, {"covariance", rows}};
}

json UncertaintyJson(const Uncertainty& u, const std::string& hand_eye,
                     const std::string& robot_world) {
  return {{"source", UncertaintySourceName(u.source)},
          {"units",
           "rotation deg about the estimate's own x y z axes (R = R_est Exp(theta)), "
           "translation mm in the parent frame; sigma is 1-sigma, covariance in deg^2, "
           "deg mm, mm^2"},
          {hand_eye, CovarianceJson(u.tool_from_cam)},
          {robot_world, u.base_from_target ? CovarianceJson(*u.base_from_target) : json(nullptr)}};
}

json PoseJson(const Rigid& t, const std::optional<Mat6>& covariance) {
  const PoseReport p = MakePoseReport(t, covariance);
  const auto vec = [](const Vec3& v) { return json::array({v[0], v[1], v[2]}); };
  const auto opt = [&](const std::optional<Vec3>& v) { return v ? vec(*v) : json(nullptr); };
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

json CameraJson(const CameraCalibration& cal) {
  json j = {{"K", Matrix3Json(cal.camera.K)},
            {"dist", cal.camera.dist},
            {"width", cal.camera.width},
            {"height", cal.camera.height},
            {"source", cal.estimated ? "estimated" : "known"},
            {"from", cal.source},
            {"views", cal.views},
            {"rms_px", cal.rms_px},
            {"notes", cal.notes}};
  if (cal.estimated) {
    json sd = json::object();
    for (size_t k = 0; k < cal.stddev.size() && k < IntrinsicNames().size(); ++k) {
      sd[IntrinsicNames()[k]] = cal.stddev[k];
    }
    j["stddev"] = sd;
    j["x_sensitivity"] = {{"deg", cal.x_sensitivity_deg}, {"mm", cal.x_sensitivity_mm}};
    j["weaknesses"] = cal.weaknesses;
    if (cal.reduced) {
      j["reduced_model"] = {{"K", Matrix3Json(cal.reduced->K)},
                            {"dist", cal.reduced->dist},
                            {"x_shift_deg", cal.model_shift_deg},
                            {"x_shift_mm", cal.model_shift_mm}};
    }
  }
  return j;
}

json PoseAdviceJson(const PoseSetAdvice& a) {
  const auto spread = [](const AngleSpread& s) {
    return json{{"count", s.count},
                {"min_deg", s.min_deg},
                {"median_deg", s.median_deg},
                {"max_deg", s.max_deg}};
  };
  const auto vec = [](const Vec3& v) { return json::array({v[0], v[1], v[2]}); };
  json warnings = json::array();
  for (const PoseWarning& w : a.warnings) {
    warnings.push_back(
        {{"kind", PoseWarningKindName(w.kind)}, {"message", w.message}, {"advice", w.advice}});
  }
  return {{"views", a.num_views},
          {"distinct_orientations", a.distinct_orientations},
          {"rotation_consecutive", spread(a.consecutive)},
          {"rotation_pairs", spread(a.pairs)},
          {"axis_singular_values", vec(a.axis_singular_values)},
          {"axis_score", a.axis_score},
          {"dominant_camera_axis", CameraAxisName(a.dominant_axis)},
          {"weakest_camera_axis", CameraAxisName(a.weakest_axis)},
          {"condition_number", a.condition_number},
          {"camera_span_mm", 1e3 * a.camera_span_m},
          {"board_distance_mm", 1e3 * a.board_distance_m},
          {"warnings", warnings}};
}

json VerdictJson(const Verdict& v) {
  return {{"grade", v.grade},
          {"limit", v.limit},
          {"headline", v.headline},
          {"reason", v.reason},
          {"next", v.next},
          {"pnp_rms_px", v.pnp_rms_px},
          {"chain_rms_px", v.chain_rms_px},
          {"per_view_share", v.per_view_share},
          {"error_mm", v.error_mm},
          {"error_held_out", v.error_held_out}};
}

double BoardScaleSigma(const MethodResult& r) {
  for (const std::optional<Uncertainty>* u : {&r.uncertainty, &r.uncertainty_jacobian}) {
    if (*u && (*u)->board_scale_variance) return std::sqrt(*(*u)->board_scale_variance);
  }
  return kNaN;
}

json BoardScaleJson(const MethodResult& r) {
  if (!r.estimate || !r.estimate->board_scale) return nullptr;
  return {{"value", *r.estimate->board_scale}, {"sigma", BoardScaleSigma(r)}};
}

namespace {

json RecommendationJson(const std::vector<MethodResult>& results, const Recommendation& rec,
                        const std::string& hand_eye, const std::string& robot_world) {
  if (rec.index < 0) return {{"method", nullptr}, {"rule", rec.rule}, {"note", rec.note}};
  const MethodResult& r = results[rec.index];
  const std::optional<Uncertainty>& u = r.uncertainty;
  return {{"method", r.method},
          {"rule", rec.rule},
          {"value", rec.value},
          {"unit", rec.unit},
          {"uncertainty_source", u ? json(UncertaintySourceName(u->source)) : json(nullptr)},
          {hand_eye, PoseJson(r.estimate->tool_from_cam,
                              u ? std::optional<Mat6>(u->tool_from_cam) : std::nullopt)},
          {robot_world,
           PoseJson(*r.estimate->base_from_target, u ? u->base_from_target : std::nullopt)}};
}

json ScreenJson(const ScreenResult& s) {
  json outliers = json::array();
  for (const OutlierView& o : s.outliers) {
    outliers.push_back({{"image", o.name},
                        {"score", o.score},
                        {"median", o.median},
                        {"threshold", o.threshold},
                        {"reason", o.reason}});
  }
  return {{"method", s.method.empty() ? json(nullptr) : json(s.method)},
          {"unit", s.unit},
          {"scores", s.scores},
          {"outliers", outliers},
          {"note", s.note}};
}

// The JSON's "warnings": every warning of the run, each with its stable code
// (rwhe::Warning, rwhe/pipeline.h, lists them) and the line printed: the
// prepared data's, one per dropped and per corrected view (with its image),
// and one per weakness of the pose set (with the advice's kind), so that a
// pipeline reading only "warnings" sees them all.
json WarningsJson(const PreparedData& data, const PoseSetAdvice& advice) {
  json out = json::array();
  for (const Warning& w : data.warnings) {
    out.push_back({{"code", w.code}, {"message", w.message}});
  }
  for (const DroppedView& d : data.dropped) {
    out.push_back({{"code", "view_dropped"},
                   {"message", "dropped " + d.image + ": " + d.reason},
                   {"image", d.image}});
  }
  for (const CorrectedView& c : data.corrected) {
    out.push_back({{"code", "view_corrected"},
                   {"message", "corrected " + c.image + ": " + c.what},
                   {"image", c.image}});
  }
  for (const PoseWarning& w : advice.warnings) {
    out.push_back({{"code", "weak_pose_set"},
                   {"message", "weak pose set: " + w.message + ": " + w.advice},
                   {"kind", PoseWarningKindName(w.kind)}});
  }
  return out;
}

// Dataset view i's per-method residuals: in-sample (rrmse_px) or held-out
// (cv_rrmse_px, in each method's own form); null for a view not used.
json ViewResidualsJson(const PreparedData& data, const std::vector<MethodResult>& results, size_t i,
                       bool held_out) {
  if (!data.views[i].used) return nullptr;
  json out = json::object();
  for (const MethodResult& r : results) {
    if (held_out ? !r.holdout : r.view_rrmse_px.empty()) continue;
    for (size_t k = 0; k < data.problem.views.size(); ++k) {
      if (data.problem.views[k].dataset_index != static_cast<int>(i)) continue;
      if (!held_out) {
        out[r.method] = r.view_rrmse_px[k];
        continue;
      }
      const HeldOutView& h = r.holdout->views[k];
      out[r.method] = h.solved ? json((r.form == Formulation::kAXXB ? h.axxb : h.axzb).rrmse_px)
                               : json(nullptr);
    }
  }
  return out;
}

json ViewsJson(const PreparedData& data, const std::vector<MethodResult>& results) {
  json dropped = json::array();
  for (const auto& d : data.dropped) dropped.push_back({{"image", d.image}, {"reason", d.reason}});
  json corrected = json::array();
  for (const auto& c : data.corrected) corrected.push_back({{"image", c.image}, {"what", c.what}});
  json list = json::array();
  for (size_t i = 0; i < data.views.size(); ++i) {
    const ViewRecord& v = data.views[i];
    json e = {
        {"image", v.image},
        {"used", v.used},
        {"corners", v.corners},
        {"base_from_tool", MatrixJson(v.base_from_tool)},
        {"cam_from_target", v.cam_from_target ? MatrixJson(*v.cam_from_target) : json(nullptr)}};
    if (!v.used) e["reason"] = v.reason;
    e["rrmse_px"] = ViewResidualsJson(data, results, i, false);
    e["cv_rrmse_px"] = ViewResidualsJson(data, results, i, true);
    list.push_back(e);
  }
  return {{"total", data.total_views},
          {"used", data.problem.views.size()},
          {"dropped", dropped},
          {"corrected", corrected},
          {"list", list}};
}

// The board's scale from the motions (rwhe::FitCameraScale): the camera's
// translations are `factor` times the robot's; 1 within sigma when
// board.square_size is right.
json ScaleFromMotionsJson(const ScaleFit& scale) {
  if (!scale.valid) return nullptr;
  return {{"factor", scale.factor},
          {"sigma", scale.sigma},
          {"pairs", scale.pairs},
          {"pairs_agreeing", scale.agree},
          {"pairs_agreeing_as_given", scale.agree_given},
          {"x_translation_shift_mm", 1e3 * scale.x_shift_m}};
}

json ResultJson(const MethodResult& r, const std::string& hand_eye,
                const std::string& robot_world) {
  json e;
  e["method"] = r.method;
  e["form"] = FormulationName(r.form);
  e["status"] = MethodStatusName(r.status);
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
  e["cv_rrmse_px"] = r.CvRrmsePx();
  e["holdout"] = r.holdout ? HoldoutJson(*r.holdout) : json(nullptr);
  e["uncertainty"] =
      r.uncertainty ? UncertaintyJson(*r.uncertainty, hand_eye, robot_world) : json(nullptr);
  if (r.uncertainty_jacobian && r.uncertainty &&
      r.uncertainty->source != UncertaintySource::kJacobian) {
    e["uncertainty_jacobian"] = UncertaintyJson(*r.uncertainty_jacobian, hand_eye, robot_world);
  }
  if (!r.init.empty()) {
    e["init"] = r.init;
    e["iterations"] = r.summary.iterations;
    e["initial_cost"] = r.summary.initial_cost;
    e["final_cost"] = r.summary.final_cost;
    e["termination"] = TerminationName(r.summary.termination);
    e["termination_reason"] = r.summary.reason;
  }
  // The fitted board scale (true size = value x the manifest's), null when
  // not fitted (the fit off, or a closed form).
  e["board_scale"] = BoardScaleJson(r);
  if (r.estimate && r.estimate->refined_camera) {
    const Camera& cam = *r.estimate->refined_camera;
    e["refined_intrinsics"] = {{"K", Matrix3Json(cam.K)}, {"dist", cam.dist}};
  }
  return e;
}

}  // namespace

json CalibrationJson(const Dataset& dataset, const Calibration& c) {
  const std::string hand_eye = HandEyeName(dataset.setup);
  const std::string robot_world = RobotWorldName(dataset.setup);
  json j;
  j["dataset"] = dataset.name;
  j["setup"] = SetupName(dataset.setup);
  j["unknowns"] = {{"X", hand_eye}, {"Z", robot_world}};
  j["views"] = ViewsJson(c.data, c.results);
  j["intrinsics"] = c.data.intrinsics ? CameraJson(*c.data.intrinsics) : json(nullptr);
  j["warnings"] = WarningsJson(c.data, c.advice);
  j["board_scale_from_motions"] = ScaleFromMotionsJson(c.data.board_scale);
  json rs = json::array();
  for (const MethodResult& r : c.results) rs.push_back(ResultJson(r, hand_eye, robot_world));
  j["results"] = rs;
  j["recommended"] = RecommendationJson(c.results, c.recommendation, hand_eye, robot_world);
  j["outlier_screening"] = c.screen ? ScreenJson(*c.screen) : json(nullptr);
  j["pose_advice"] = PoseAdviceJson(c.advice);
  return j;
}

}  // namespace rwhe
