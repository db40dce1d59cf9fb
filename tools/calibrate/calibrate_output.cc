#include "calibrate_output.h"

#include <cmath>
#include <cstdio>

#include "tool_main.h"

namespace rwhe_calibrate {

json MatrixJson(const rwhe::Rigid& t) {
  json rows = json::array();
  const rwhe::Mat4 m = t.matrix();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

json NumberOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json MetricsJson(const rwhe::Metrics& m) {
  return {{"e_rR_deg", NumberOrNull(m.e_rR_deg)},
          {"e_rt_mm", NumberOrNull(m.e_rt_mm)},
          {"rrmse_px", NumberOrNull(m.rrmse_px)},
          {"e_aR_deg", NumberOrNull(m.e_aR_deg)},
          {"e_at_mm", NumberOrNull(m.e_at_mm)}};
}

void PrintTable(const std::vector<rwhe::MethodResult>& results, bool has_truth) {
  std::printf("%-20s %-5s %-7s %9s %9s %9s", "method", "form", "status", "e_rR deg", "e_rt mm",
              "rrmse px");
  if (has_truth) std::printf(" %9s %9s", "e_aR deg", "e_at mm");
  std::printf(" %9s\n", "time ms");
  for (const rwhe::MethodResult& r : results) {
    const rwhe::Metrics& m = r.OwnMetrics();
    std::printf("%-20s %-5s %-7s %9s %9s %9s", r.method.c_str(), rwhe::FormulationName(r.form),
                rwhe::MethodStatusName(r.status), rwhe_tools::Fixed(m.e_rR_deg, 5).c_str(),
                rwhe_tools::Fixed(m.e_rt_mm, 4).c_str(), rwhe_tools::Fixed(m.rrmse_px, 4).c_str());
    if (has_truth)
      std::printf(" %9s %9s", rwhe_tools::Fixed(m.e_aR_deg, 5).c_str(),
                  rwhe_tools::Fixed(m.e_at_mm, 4).c_str());
    std::printf(" %9s\n", rwhe_tools::Fixed(r.time_ms, 2).c_str());
  }
  for (const rwhe::MethodResult& r : results) {
    if (r.status != rwhe::MethodStatus::kOk)
      std::printf("  %s: %s: %s\n", r.method.c_str(), rwhe::MethodStatusName(r.status), r.message.c_str());
  }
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

json CalibrationJson(const rwhe::Dataset& dataset, const rwhe::PreparedData& data,
                     const std::vector<rwhe::MethodResult>& results) {
  const std::string hand_eye = rwhe::HandEyeName(dataset.setup);
  const std::string robot_world = rwhe::RobotWorldName(dataset.setup);
  json j;
  j["dataset"] = dataset.name;
  j["setup"] = rwhe::SetupName(dataset.setup);
  j["unknowns"] = {{"X", hand_eye}, {"Z", robot_world}};
  json dropped = json::array();
  for (const auto& d : data.dropped)
    dropped.push_back({{"image", d.image}, {"reason", d.reason}});
  json corrected = json::array();
  for (const auto& c : data.corrected)
    corrected.push_back({{"image", c.image}, {"what", c.what}});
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
    list.push_back(e);
  }
  j["views"] = {{"total", data.total_views},
                {"used", data.problem.views.size()},
                {"dropped", dropped},
                {"corrected", corrected},
                {"list", list}};
  j["intrinsics"] = data.intrinsics ? CameraJson(*data.intrinsics) : json(nullptr);
  j["warnings"] = data.warnings;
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
    if (!r.init.empty()) {
      e["init"] = r.init;
      e["iterations"] = r.summary.iterations;
      e["initial_cost"] = r.summary.initial_cost;
      e["final_cost"] = r.summary.final_cost;
      e["termination"] = r.summary.termination;
    }
    if (r.estimate && r.estimate->refined_camera) {
      const rwhe::Camera& cam = *r.estimate->refined_camera;
      e["refined_intrinsics"] = {{"K", Matrix3Json(cam.K)}, {"dist", cam.dist}};
    }
    rs.push_back(e);
  }
  j["results"] = rs;
  return j;
}

}  // namespace rwhe_calibrate
