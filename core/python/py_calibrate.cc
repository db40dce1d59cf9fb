#include "py_calibrate.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "py_args.h"
#include "py_convert.h"
#include "py_watch.h"
#include "rwhe/calibration_json.h"
#include "rwhe/method_list.h"
#include "rwhe/output_file.h"
#include "rwhe/report/calibration_report.h"

namespace rwhe_py {

using namespace pybind11::literals;
using nlohmann::json;

namespace {

// methods: None (every registered method), a string ("all", "study", or
// comma-separated names) or a list of names (each may be "all" or "study").
// Unknown names raise InputError listing the known ones.
std::vector<std::string> MethodItems(const py::object& methods) {
  std::vector<std::string> items;
  if (methods.is_none()) {
    items = {"all"};
  } else if (py::isinstance<py::str>(methods)) {
    items = rwhe::SplitMethodList(methods.cast<std::string>());
  } else {
    try {
      items = methods.cast<std::vector<std::string>>();
    } catch (const py::cast_error&) {
      throw rwhe::InputError(
          "methods: expected a list of method names or a string such as 'all' or "
          "'opencv.park,ceres.rp1', got " +
          TypeName(methods));
    }
  }
  std::vector<std::string> expanded;
  try {
    expanded = rwhe::ExpandMethods(items);
  } catch (const std::invalid_argument& e) {
    throw rwhe::InputError(std::string("methods: ") + e.what());
  }
  if (expanded.empty()) {
    throw rwhe::InputError(
        "methods: names no method; give 'all', 'study' or names from "
        "rwhe.methods()");
  }
  return items;
}

}  // namespace

PyCalibration ReadCalibrationArgs(const py::object& methods, const py::object& holdout_arg,
                                  const py::object& folds_arg, const py::object& threads,
                                  const py::object& keep_all_views, const py::object& init_arg,
                                  const py::object& max_iterations_arg,
                                  const py::object& accept_inconsistent, const py::object& report) {
  PyCalibration o;
  rwhe::CalibrationSettings& s = o.settings;
  s.holdout = BoolArg(holdout_arg, "holdout");
  const int folds = IntArg(folds_arg, "folds");
  const std::string init = StrArg(init_arg, "init", "a method name");
  const int max_iterations = IntArg(max_iterations_arg, "max_iterations");
  s.methods = MethodItems(methods);
  if (folds < 0 || folds == 1 || folds == 2) {
    throw rwhe::InputError("folds: expected 0 (one view left out at a time) or at least 3, got " +
                           std::to_string(folds));
  }
  s.folds = folds;
  s.threads = Threads(threads);
  s.keep_all_views = BoolArg(keep_all_views, "keep_all_views");
  if (!init.empty()) CheckRegistered(rwhe::SolverRegistry(), init, "init");
  s.init = init;
  if (max_iterations < 1) {
    throw rwhe::InputError("max_iterations: expected at least 1, got " +
                           std::to_string(max_iterations));
  }
  s.max_iterations = max_iterations;
  s.accept_inconsistent = BoolArg(accept_inconsistent, "accept_inconsistent");
  if (!report.is_none()) o.report_dir = PathArg(report, "report");
  return o;
}

namespace {

// A method's error bars from its JSON (rwhe::UncertaintyJson with the
// names X and Z): per unknown the 1-sigma and the 6x6 covariance in deg and
// mm (rows and columns rx ry rz tx ty tz); None without error bars.
py::object UncertaintyDict(const std::optional<rwhe::Uncertainty>& u) {
  if (!u) return py::none();
  const json j = rwhe::UncertaintyJson(*u, "X", "Z");
  py::dict sigma, covariance;
  for (const char* key : {"X", "Z"}) {
    sigma[key] = j[key].is_null() ? py::object(py::none()) : py::object(SigmaFromJson(j[key]));
    covariance[key] = j[key].is_null() ? py::none() : FromJson(j[key]["covariance"]);
  }
  return py::dict("source"_a = FromJson(j["source"]), "sigma"_a = sigma,
                  "covariance"_a = covariance);
}

// A transform as calibrate's JSON gives it (rwhe::PoseJson, less its
// matrix): translation mm, the unit quaternion x y z w (w >= 0), roll pitch
// yaw deg (URDF's), and their 1-sigma when the covariance is known.
py::dict PoseDict(const rwhe::Rigid& t, const std::optional<rwhe::Mat6>& covariance) {
  return DictFromJson(rwhe::PoseJson(t, covariance),
                      {"translation_mm", "quaternion_xyzw", "rpy_deg", "rpy_convention",
                       "sigma_translation_mm", "sigma_rotation_deg", "sigma_rpy_deg"});
}

py::object PosesDict(const rwhe::MethodResult& r) {
  if (!r.estimate) return py::none();
  const std::optional<rwhe::Uncertainty>& u = r.uncertainty;
  return py::dict("X"_a = PoseDict(r.estimate->tool_from_cam,
                                   u ? std::optional<rwhe::Mat6>(u->tool_from_cam) : std::nullopt),
                  "Z"_a = r.estimate->base_from_target
                              ? py::object(PoseDict(*r.estimate->base_from_target,
                                                    u ? u->base_from_target : std::nullopt))
                              : py::object(py::none()));
}

const std::vector<const char*> kPredictionKeys = {"rrmse_px", "mm", "deg", "corners",
                                                  "predictions"};

// The metrics from their JSON (rwhe::MetricsJson), in MetricFields' order.
py::dict MetricsDict(const json& j) {
  std::vector<const char*> keys;
  for (const rwhe::MetricField& f : rwhe::MetricFields()) keys.push_back(f.key);
  return DictFromJson(j, keys);
}

// The held-out folds from their JSON (rwhe::HoldoutJson), with each view's
// held-out AXZB error.
py::object HoldoutDict(const rwhe::MethodResult& r, const json& j) {
  if (!r.holdout) return py::none();
  std::vector<double> px, mm;
  for (const rwhe::HeldOutView& v : r.holdout->views) {
    px.push_back(v.axzb.rrmse_px);
    mm.push_back(v.axzb.mm);
  }
  return py::dict("folds"_a = FromJson(j["folds"]), "folds_solved"_a = FromJson(j["folds_solved"]),
                  "folds_asked"_a = FromJson(j["folds_asked"]),
                  "max_steps"_a = FromJson(j["max_steps"]), "note"_a = FromJson(j["note"]),
                  "AXZB"_a = DictFromJson(j["axzb"], kPredictionKeys),
                  "AXXB"_a = DictFromJson(j["axxb"], kPredictionKeys),
                  "view_rrmse_px"_a = VectorArray(px), "view_mm"_a = VectorArray(mm));
}

// Each view's AX=ZB residual in the solvers' form: A_i^-1 Z against X B_i
// (deg, mm); empty without a Z.
void ViewErrors(const rwhe::MethodResult& r, const rwhe::Problem& problem, std::vector<double>* deg,
                std::vector<double>* mm) {
  if (!r.estimate || !r.estimate->base_from_target) return;
  const rwhe::Rigid& x = r.estimate->tool_from_cam;
  const rwhe::Rigid& z = *r.estimate->base_from_target;
  for (const rwhe::View& v : problem.views) {
    const rwhe::Rigid predicted = v.base_from_tool.inverse() * z;  // tool_from_target
    const rwhe::Rigid seen = x * v.cam_from_target;                // tool_from_target
    deg->push_back(rwhe::Deg(rwhe::GeodesicAngle(predicted.linear(), seen.linear())));
    mm->push_back(1e3 * (predicted.translation() - seen.translation()).norm());
  }
}

// One method's result from its JSON (`j`, an element of CalibrationJson's
// "results"). Per-view arrays follow the problem's views (the result's
// "view_names").
py::dict ResultDict(const rwhe::MethodResult& r, const json& j, const rwhe::Problem& problem,
                    rwhe::Setup setup) {
  const std::string hand_eye = rwhe::HandEyeName(setup), robot_world = rwhe::RobotWorldName(setup);
  py::dict d;
  d["method"] = FromJson(j["method"]);
  d["setup"] = rwhe::SetupName(setup);
  d["formulation"] = FromJson(j["form"]);
  d["status"] = FromJson(j["status"]);
  d["message"] = FromJson(j["message"]);
  d["init"] = r.init;
  d["time_ms"] = FromJson(j["time_ms"]);
  d["iterations"] = r.summary.iterations;
  d["termination"] = rwhe::TerminationName(r.summary.termination);
  const py::object X = FromJson(j[hand_eye]), Z = FromJson(j[robot_world]);
  d["X"] = X;
  d["Z"] = Z;
  d[hand_eye.c_str()] = X;
  d[robot_world.c_str()] = Z;
  d["Z_estimated"] = r.base_from_target_estimated;
  d["metrics"] = py::dict("AXXB"_a = MetricsDict(j["metrics_axxb"]),
                          "AXZB"_a = MetricsDict(j["metrics_axzb"]));
  std::vector<double> view_deg, view_mm;
  ViewErrors(r, problem, &view_deg, &view_mm);
  d["view_rrmse_px"] = VectorArray(r.view_rrmse_px);
  d["view_error_deg"] = VectorArray(view_deg);
  d["view_error_mm"] = VectorArray(view_mm);
  d["holdout"] = HoldoutDict(r, j["holdout"]);
  d["cv_rrmse_px"] = FromJson(j["cv_rrmse_px"]);
  d["uncertainty"] = UncertaintyDict(r.uncertainty);
  d["uncertainty_jacobian"] = UncertaintyDict(r.uncertainty_jacobian);
  d["sigma"] = r.uncertainty ? py::object(d["uncertainty"]["sigma"]) : py::object(py::none());
  // X and Z as the CLI's JSON gives them: quaternion, rpy, their 1-sigma.
  d["pose"] = PosesDict(r);
  // The fitted board scale (the manifest's board.fit_scale): true size =
  // value x the manifest's; None when not fitted.
  d["board_scale"] = j["board_scale"].is_null()
                         ? py::object(py::none())
                         : py::object(DictFromJson(j["board_scale"], {"value", "sigma"}));
  return d;
}

py::list ViewsList(const rwhe::PreparedData& data) {
  py::list views;
  for (const rwhe::ViewRecord& v : data.views) {
    views.append(py::dict("name"_a = v.image, "used"_a = v.used, "reason"_a = v.reason,
                          "base_from_tool"_a = RigidArray(v.base_from_tool),
                          "cam_from_target"_a = v.cam_from_target ? RigidArray(*v.cam_from_target)
                                                                  : py::object(py::none()),
                          "corners"_a = v.corners));
  }
  return views;
}

// The screening from its JSON (rwhe::CalibrationJson's outlier_screening).
py::object ScreeningDict(const std::optional<rwhe::ScreenResult>& screen, const json& j) {
  if (!screen) return py::none();
  py::list outliers;
  for (const json& v : j["outliers"]) {
    outliers.append(py::dict("name"_a = FromJson(v["image"]), "score"_a = FromJson(v["score"]),
                             "reason"_a = FromJson(v["reason"])));
  }
  return py::dict("method"_a = screen->method, "unit"_a = FromJson(j["unit"]),
                  "scores"_a = ArrayFromJson(j["scores"]), "outliers"_a = outliers,
                  "note"_a = FromJson(j["note"]));
}

// The camera from its JSON (rwhe::CameraJson).
py::object CameraFromJson(const std::optional<rwhe::CameraCalibration>& cal, const json& j) {
  if (!cal) return py::none();
  return py::dict("K"_a = FromJson(j["K"]), "dist"_a = ArrayFromJson(j["dist"]),
                  "width"_a = FromJson(j["width"]), "height"_a = FromJson(j["height"]),
                  "estimated"_a = cal->estimated, "source"_a = FromJson(j["from"]),
                  "rms_px"_a = FromJson(j["rms_px"]), "stddev"_a = VectorArray(cal->stddev));
}

// The prepared data's part of the dict: views, dropped and corrected ones,
// the warnings (in Python words).
void AddPreparedData(const rwhe::PreparedData& data, const json& j, py::dict* out) {
  py::dict& o = *out;
  o["total_views"] = FromJson(j["views"]["total"]);
  o["views_used"] = FromJson(j["views"]["used"]);
  py::list view_names;
  for (const rwhe::View& v : data.problem.views) view_names.append(v.name);
  o["view_names"] = view_names;
  o["views"] = ViewsList(data);
  py::list dropped, corrected, warnings;
  for (const json& v : j["views"]["dropped"]) {
    dropped.append(py::dict("name"_a = FromJson(v["image"]),
                            "reason"_a = PythonWords(v["reason"].get<std::string>(), "manifest")));
  }
  for (const json& v : j["views"]["corrected"])
    corrected.append(py::dict("name"_a = FromJson(v["image"]), "what"_a = FromJson(v["what"])));
  for (const rwhe::Warning& w : data.warnings) warnings.append(PythonWords(w.message, "manifest"));
  o["dropped"] = dropped;
  o["corrected"] = corrected;
  o["warnings"] = warnings;
}

py::dict RecommendedDict(const rwhe::Recommendation& rec) {
  return py::dict(
      "method"_a = rec.index >= 0 ? py::object(py::str(rec.method)) : py::object(py::none()),
      "index"_a = rec.index >= 0 ? py::object(py::int_(rec.index)) : py::object(py::none()),
      "value"_a = rec.value, "unit"_a = rec.unit, "rule"_a = rec.rule, "note"_a = rec.note);
}

// The result dict of a calibration, from rwhe::CalibrationJson.
py::dict CalibrationDict(const rwhe::Dataset& dataset, const rwhe::Calibration& c,
                         const std::string& report_path) {
  const json j = rwhe::CalibrationJson(dataset, c);
  const rwhe::Setup setup = dataset.setup;
  py::dict out;
  out["dataset"] = FromJson(j["dataset"]);
  out["setup"] = FromJson(j["setup"]);
  out["X_name"] = FromJson(j["unknowns"]["X"]);
  out["Z_name"] = FromJson(j["unknowns"]["Z"]);
  AddPreparedData(c.data, j, &out);
  out["screening"] = ScreeningDict(c.screen, j["outlier_screening"]);
  out["camera"] = CameraFromJson(c.data.intrinsics, j["intrinsics"]);
  out["ground_truth"] = TruthDict(dataset.ground_truth, setup);
  py::list list;
  for (size_t k = 0; k < c.results.size(); ++k)
    list.append(ResultDict(c.results[k], j["results"][k], c.data.problem, setup));
  out["results"] = list;
  py::list advice_lines;
  for (const std::string& line : rwhe::PoseAdviceLines(c.advice)) advice_lines.append(line);
  py::list advice_warnings;
  for (const json& w : j["pose_advice"]["warnings"])
    advice_warnings.append(DictFromJson(w, {"kind", "message", "advice"}));
  out["pose_advice"] = py::dict("lines"_a = advice_lines, "warnings"_a = advice_warnings);
  out["report"] = report_path.empty() ? py::object(py::none()) : py::object(py::str(report_path));
  out["recommended"] = RecommendedDict(c.recommendation);
  return out;
}

}  // namespace

py::dict RunPipeline(const rwhe::Dataset& dataset, const PyCalibration& o,
                     const py::object& progress) {
  if (!progress.is_none() && !PyCallable_Check(progress.ptr())) {
    throw rwhe::InputError(
        "progress: expected a callable(stage: str, fraction: float) or None, got " +
        TypeName(progress));
  }
  std::string report_path;
  const rwhe::Calibration c = RunWatched(progress, [&](const rwhe::ProgressFn& report) {
    if (!o.report_dir.empty()) {
      rwhe::CheckOutputPath("report=", o.report_dir, rwhe::OutputKind::kFolder, "report.html");
      rwhe::CheckOutputIsNotInput("report",
                                  (std::filesystem::path(o.report_dir) / "report.html").string(),
                                  rwhe::DatasetInputs(dataset));
    }
    rwhe::Calibration c =
        rwhe::CalibrateDataset(dataset, rwhe::MakeCalibrationOptions(o.settings, report));
    if (!o.report_dir.empty()) {
      if (report) report("writing the report", 0, 1);
      rwhe::ReportOptions report_options;
      report_options.threads = o.settings.threads;
      report_options.flag = "report=";
      report_path = rwhe::WriteCalibrationReport(o.report_dir, dataset, c, report_options);
      if (report) report("writing the report", 1, 1);
    }
    return c;
  });
  return CalibrationDict(dataset, c, report_path);
}

namespace {

py::dict CalibrateManifest(const py::object& manifest, const py::object& methods,
                           const py::object& intrinsics, const py::object& holdout,
                           const py::object& folds, const py::object& threads,
                           const py::object& keep_all_views, const py::object& init,
                           const py::object& max_iterations, const py::object& detector_arg,
                           const py::object& report, const py::object& accept_inconsistent,
                           const py::object& fit_board_scale, const py::object& progress) {
  return InPythonWords("manifest", [&] {
    const bool fit_scale = BoolArg(fit_board_scale, "fit_board_scale");
    PyCalibration o = ReadCalibrationArgs(methods, holdout, folds, threads, keep_all_views, init,
                                          max_iterations, accept_inconsistent, report);
    o.settings.fit_board_scale = fit_scale;
    const std::string detector =
        StrArg(detector_arg, "detector", "'auto' or a name from rwhe.detectors()");
    if (detector != "auto") CheckRegistered(rwhe::DetectorRegistry(), detector, "detector");
    o.settings.detector = detector;
    rwhe::Dataset dataset;
    {
      const std::string manifest_path = PathArg(manifest, "manifest");
      const std::string intrinsics_path =
          intrinsics.is_none() ? std::string() : PathArg(intrinsics, "intrinsics");
      py::gil_scoped_release release;
      dataset = rwhe::LoadForCalibration(manifest_path, intrinsics_path, o.settings);
    }
    return RunPipeline(dataset, o, progress);
  });
}

}  // namespace

void DefineCalibrate(py::module_& m) {
  m.def("calibrate", &CalibrateManifest, "manifest"_a, py::kw_only(), "methods"_a = py::none(),
        "intrinsics"_a = py::none(), "holdout"_a = true, "folds"_a = 10, "threads"_a = 0,
        "keep_all_views"_a = false, "init"_a = rwhe::RunOptions().init,
        "max_iterations"_a = rwhe::SolverOptions().max_iterations, "detector"_a = "auto",
        "report"_a = py::none(), "accept_inconsistent"_a = false, "fit_board_scale"_a = false,
        "progress"_a = py::none(),
        R"(Calibrates a dataset manifest end to end, as tools/calibrate does.

manifest: dataset.yaml (or its folder). Board detection, the camera (Zhang's
method unless the manifest's camera: block or `intrinsics`, an OpenCV, ROS or
ViSP camera file, gives it), PnP, the motion-consistency checks, outlier
screening (keep_all_views=True skips it), the methods, the recommendation.
methods: None or "all", "study", "a,b" or a list of names. holdout: the
held-out folds (folds=0: one view at a time) for held-out errors, jackknife
error bars and the recommendation. threads=0: all cores. init: the closed
form at the root of the iterative methods' chain. detector: "auto" (the one
board.type names) or a name from rwhe.detectors(). report: a folder for
report.html, the page calibrate --report writes (its path in result["report"]).
accept_inconsistent=True: run although the diagnosis refuses the data (a board
size off, swapped or repeated views, motions that disagree); its finding is
then in result["warnings"]. fit_board_scale=True: the iterative methods fit
the board's scale (as board.fit_scale: true; result["results"][i]["board_scale"]).
progress: a callable(stage, fraction), called on this thread as the stages
advance; Ctrl-C, or an exception raised by progress, stops the call within a
fraction of a second (KeyboardInterrupt, or that exception).
Returns a dict (see help(rwhe)); raises rwhe.InputError on bad input.)");
}

}  // namespace rwhe_py
