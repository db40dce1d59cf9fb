// calibrate: runs a dataset end to end and prints the methods' comparison.
//
//   calibrate --dataset datasets/sim_chessboard/dataset.yaml --methods all --json out.json
//
// Exit 0 on success, 2 on bad input with one line on stderr naming the problem.
#include <dlfcn.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "rwhe/camera_file.h"
#include "rwhe/dataset.h"
#include "rwhe/detector.h"
#include "rwhe/pipeline.h"
#include "rwhe/solver.h"
#include "tool_main.h"

namespace {

using nlohmann::json;
using rwhe_tools::MakeProgress;
using rwhe_tools::SplitList;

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
                r.status.c_str(), rwhe_tools::Fixed(m.e_rR_deg, 5).c_str(),
                rwhe_tools::Fixed(m.e_rt_mm, 4).c_str(), rwhe_tools::Fixed(m.rrmse_px, 4).c_str());
    if (has_truth)
      std::printf(" %9s %9s", rwhe_tools::Fixed(m.e_aR_deg, 5).c_str(),
                  rwhe_tools::Fixed(m.e_at_mm, 4).c_str());
    std::printf(" %9s\n", rwhe_tools::Fixed(r.time_ms, 2).c_str());
  }
  for (const rwhe::MethodResult& r : results) {
    if (r.status != "ok")
      std::printf("  %s: %s: %s\n", r.method.c_str(), r.status.c_str(), r.message.c_str());
  }
}

json Matrix3Json(const rwhe::Mat3& k) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({k(r, 0), k(r, 1), k(r, 2)});
  return rows;
}

// Progress on stderr: on a terminal one line per stage updated in place,
// otherwise one line when a stage starts.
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

// One line for the table header: "intrinsics rms 0.0672 px (Zhang's method
// over 30 views; sigma fx 0.41, cx 0.35, cy 0.29 px)".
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

int Run(int argc, char** argv) {
  CLI::App app{"rwhe calibrate: robot-world / hand-eye calibration of a dataset"};
  std::string dataset_path, methods_arg = "all", detector = "auto", json_path, intrinsics;
  std::string init = rwhe::RunOptions().init;
  std::vector<std::string> plugins;
  bool list_methods = false, use_sb = false, quiet = false;
  double consistency_tol = 1.0;
  int max_iterations = rwhe::SolverOptions().max_iterations;
  double subpix_fraction = rwhe::DetectorOptions().subpix_window_fraction;
  std::string corner_refine = "model";
  app.add_option("--dataset", dataset_path, "dataset manifest (dataset.yaml)");
  app.add_option("--intrinsics", intrinsics,
                 "known camera (OpenCV YAML/XML, ROS camera_info YAML or ViSP XML): Zhang "
                 "calibration is skipped; overrides the manifest's camera: block");
  app.add_option("--methods", methods_arg, "all, or a comma-separated list of method names");
  app.add_option("--detector", detector,
                 "board detector, or auto (default): the one named by board.type");
  app.add_option("--init", init,
                 "closed-form method at the root of the iterative methods' initialisation "
                 "chain (default rwhe.shah; the study used opencv.li)");
  app.add_flag("--sb", use_sb, "chessboard: use OpenCV's SB detector (slower)");
  app.add_option("--max-iterations", max_iterations, "iterative methods: iteration limit")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--json", json_path, "write the results as JSON to this file");
  app.add_flag("--list-methods", list_methods, "list the registered methods and exit");
  app.add_flag("--quiet", quiet, "no progress on stderr (warnings and errors still show)");
  app.add_option("--plugin", plugins, "load a solver plugin (shared module) first")->take_all();
  app.add_option("--consistency-tol", consistency_tol, "motion-consistency tolerance, degrees")
      ->check(CLI::PositiveNumber);
  app.add_option("--subpix-fraction", subpix_fraction,
                 "chessboard: cornerSubPix half-window as a fraction of the imaged square "
                 "(capped below half a square)")
      ->check(CLI::Range(0.01, 0.5));
  app.add_option("--corner-refine", corner_refine,
                 "chessboard: final sub-pixel step, model (a blurred X-junction fitted to each "
                 "corner, default) or cornersubpix (cv::cornerSubPix alone)")
      ->check(CLI::IsMember({"model", "cornersubpix"}));
  if (const int code = rwhe_tools::Parse(app, argc, argv, "calibrate"); code >= 0) return code;

  for (const std::string& p : plugins) {
    if (!dlopen(p.c_str(), RTLD_NOW | RTLD_GLOBAL)) {
      std::fprintf(stderr, "calibrate: cannot load plugin %s: %s\n", p.c_str(), dlerror());
      return 2;
    }
  }
  if (list_methods) {
    for (const std::string& name : rwhe::SolverRegistry().Names()) {
      const auto traits = rwhe::SolverRegistry().Create(name)->Traits();
      std::printf("%-20s %s%s\n", name.c_str(), rwhe::FormulationName(traits.formulation),
                  traits.needs_pixels ? " (needs image corners)" : "");
    }
    return 0;
  }
  if (dataset_path.empty()) {
    std::fprintf(stderr, "calibrate: --dataset PATH/dataset.yaml is required (see --help)\n");
    return 2;
  }
  std::vector<std::string> methods =
      methods_arg == "all" ? rwhe::SolverRegistry().Names() : SplitList(methods_arg);
  for (const std::string& m : methods) {
    if (!rwhe::SolverRegistry().Has(m)) {
      rwhe::SolverRegistry().Create(m);  // throws with the list of known names
    }
  }
  if (detector != "auto" && !rwhe::DetectorRegistry().Has(detector)) {
    rwhe::DetectorRegistry().Create(detector);  // throws with the list of known names
  }
  if (!init.empty() && !rwhe::SolverRegistry().Has(init)) rwhe::SolverRegistry().Create(init);

  rwhe::Dataset dataset = rwhe::LoadDataset(dataset_path);
  if (!intrinsics.empty()) rwhe::SetKnownCamera(&dataset, rwhe::ReadCameraFile(intrinsics));
  rwhe::PrepareOptions prep;
  prep.detector = detector;
  prep.detector_options.use_sb = use_sb;
  prep.detector_options.subpix_window_fraction = subpix_fraction;
  prep.detector_options.corner_refinement =
      corner_refine == "model" ? rwhe::DetectorOptions::CornerRefinement::kModel
                               : rwhe::DetectorOptions::CornerRefinement::kCornerSubPix;
  prep.consistency_tol_deg = consistency_tol;
  prep.progress = MakeProgress("calibrate", quiet);
  const rwhe::PreparedData data = rwhe::PrepareProblem(dataset, prep);
  for (const std::string& w : data.warnings)
    std::fprintf(stderr, "calibrate: warning: %s\n", w.c_str());

  rwhe::RunOptions run_options;
  run_options.init = init;
  run_options.solver.max_iterations = max_iterations;
  // Robot noise is in the file's base_from_tool; eye-to-hand solvers see its inverse.
  run_options.solver.robot_noise_inverse = dataset.setup == rwhe::Setup::kEyeToHand;
  const std::vector<rwhe::MethodResult> results =
      rwhe::RunMethods(methods, data.problem, dataset.ground_truth, run_options, prep.progress);

  std::printf("dataset %s (%s; X = %s, Z = %s): %zu of %zu views used", dataset.name.c_str(),
              rwhe::SetupName(dataset.setup), rwhe::HandEyeName(dataset.setup),
              rwhe::RobotWorldName(dataset.setup), data.problem.views.size(), data.total_views);
  if (data.intrinsics) std::printf(", %s", CameraLine(*data.intrinsics).c_str());
  std::printf("\n");
  for (const std::string& w : data.warnings) std::printf("  warning: %s\n", w.c_str());
  for (const auto& d : data.dropped)
    std::printf("  dropped %s: %s\n", d.image.c_str(), d.reason.c_str());
  for (const auto& c : data.corrected)
    std::printf("  corrected %s: %s\n", c.image.c_str(), c.what.c_str());
  PrintTable(results, dataset.ground_truth.has_value());

  if (!json_path.empty()) {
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
      e["status"] = r.status;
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
    std::ofstream out(json_path);
    if (!out) {
      std::fprintf(stderr, "calibrate: cannot write %s\n", json_path.c_str());
      return 2;
    }
    out << j.dump(2) << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return rwhe_tools::Main("calibrate", Run, argc, argv); }
