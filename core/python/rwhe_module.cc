// rwhe._rwhe: the Python bindings (pybind11). The package rwhe
// (core/python/rwhe/__init__.py) re-exports everything; see its docstring
// and the README's "Python" section for the API.
//
// Matrices cross as numpy float64 arrays: a pose is 4x4, a list of poses is
// (N, 4, 4), a_from_b as everywhere in rwhe (x_in_a = a_from_b @ x_in_b),
// metres and radians. Results come back as dicts of numpy arrays, numbers
// and strings. Every bad argument raises rwhe.InputError (a ValueError)
// naming the argument; the library's messages, written for the tools, have
// their flags translated into the arguments' names (PythonWords).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <iomanip>
#include <mutex>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "rwhe/calibration.h"
#include "rwhe/camera_file.h"
#include "rwhe/cancel.h"
#include "rwhe/dataset.h"
#include "rwhe/detector.h"
#include "rwhe/diagnosis.h"
#include "rwhe/outliers.h"
#include "rwhe/output_file.h"
#include "rwhe/pipeline.h"
#include "rwhe/plugins.h"
#include "rwhe/pose_advice.h"
#include "rwhe/recommend.h"
#include "rwhe/report/calibration_report.h"
#include "rwhe/ros_export.h"
#include "rwhe/sim/plan_dataset.h"
#include "rwhe/solver.h"
#include "rwhe/study.h"
#include "rwhe/version.h"

namespace py = pybind11;
using namespace pybind11::literals;

namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// The type of a Python object, for messages: "str", "float", "NoneType".
std::string TypeName(const py::handle& obj) {
  return py::str(py::type::of(obj).attr("__name__")).cast<std::string>();
}

// An int argument (a Python or numpy integer, not a bool or a float);
// InputError naming `what` otherwise.
int IntArg(const py::handle& obj, const std::string& what) {
  if (py::isinstance<py::bool_>(obj) || !py::hasattr(obj, "__index__")) {
    throw rwhe::InputError(what + ": expected an integer, got " + TypeName(obj) + " " +
                           std::string(py::repr(obj)).substr(0, 80));
  }
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(
      py::module_::import("operator").attr("index")(obj).ptr(), &overflow);
  if (PyErr_Occurred()) PyErr_Clear();
  if (overflow != 0 || v < -(1LL << 31) || v >= (1LL << 31)) {
    throw rwhe::InputError(what + ": " + std::string(py::repr(obj)).substr(0, 80) +
                           " is out of range");
  }
  return static_cast<int>(v);
}

// True or False (or a numpy bool); InputError naming `what` otherwise: a
// string such as "no" would otherwise count as true.
bool BoolArg(const py::handle& obj, const std::string& what) {
  if (py::isinstance<py::bool_>(obj)) return obj.cast<bool>();
  if (TypeName(obj) == "bool_" || TypeName(obj) == "bool") return PyObject_IsTrue(obj.ptr()) == 1;
  throw rwhe::InputError(what + ": expected True or False, got " + TypeName(obj) + " " +
                         std::string(py::repr(obj)).substr(0, 80));
}

// A finite number (int or float, not a bool); InputError naming `what`
// otherwise.
double DoubleArg(const py::handle& obj, const std::string& what) {
  if (py::isinstance<py::bool_>(obj) || !py::hasattr(obj, "__float__")) {
    throw rwhe::InputError(what + ": expected a number, got " + TypeName(obj) + " " +
                           std::string(py::repr(obj)).substr(0, 80));
  }
  const double v = obj.cast<double>();
  if (!std::isfinite(v)) throw rwhe::InputError(what + ": expected a finite number");
  return v;
}

std::string StrArg(const py::handle& obj, const std::string& what, const std::string& expected) {
  if (!py::isinstance<py::str>(obj)) {
    throw rwhe::InputError(what + ": expected " + expected + " (a str), got " + TypeName(obj));
  }
  return obj.cast<std::string>();
}

// A name the registry must know; InputError naming `what` and listing the
// known names otherwise (the registry's own error is std::invalid_argument).
template <typename Registry>
void CheckRegistered(const Registry& registry, const std::string& name, const std::string& what) {
  if (registry.Has(name)) return;
  try {
    registry.Create(name);
  } catch (const std::invalid_argument& e) {
    throw rwhe::InputError(what + ": " + e.what());
  }
}

// The library's messages are written for the tools: their flags become the
// arguments of the Python function that called it ("--methods all" is
// methods='all'). `manifest_arg` names the argument that takes the manifest
// (load_dataset's path, calibrate's manifest).
std::string PythonWords(std::string text, const std::string& manifest_arg) {
  struct Rule {
    const char* pattern;
    std::string replacement;
  };
  const Rule rules[] = {
      {"pass --dataset PATH/dataset\\.yaml",
       "pass " + manifest_arg + "=, the path of a dataset.yaml or of its folder"},
      {"use --detector auto or ([A-Za-z0-9_.]+)\\)", "use detector='auto' or detector='$1')"},
      {"--detector ([A-Za-z0-9_.]+)", "detector='$1'"},
      {"and --detector\\b", "and the detector= argument"},
      {"--methods all", "methods='all'"},
      {"calibrate --intrinsics FILE", "intrinsics=FILE"},
      // CheckMagnitudes (pipeline.cc) names the block by what it checked.
      {"(the (robot|camera) pose of .*)set units: mm in the manifest's pose block",
       "$1set $2_poses.units: mm in the manifest"},
      {"--no-holdout", "holdout=False"},
      // rwhe/ros_export.h's messages, for write_ros.
      {"--camera-link-from-optical and --camera-frame-is-optical",
       "camera_link_from_optical= and camera_frame_is_optical=True"},
      {"--camera-link-from-optical", "camera_link_from_optical="},
      {"--camera-frame-is-optical", "camera_frame_is_optical=True"},
      {"--frames\\b", "frames="},
      {"--keep-all-views", "keep_all_views=True"},
      {"--accept-inconsistent", "accept_inconsistent=True"},
      {"calibrate --fit-board-scale", "fit_board_scale=True"},
      {"--max-iterations", "max_iterations="},
      {"--(dataset|methods|intrinsics|detector|report|threads|folds|init)\\b", "$1="},
  };
  for (const Rule& r : rules) text = std::regex_replace(text, std::regex(r.pattern), r.replacement);
  return text;
}

// Runs `body`, its InputErrors in Python words.
template <typename Body>
auto InPythonWords(const std::string& manifest_arg, Body body) -> decltype(body()) {
  try {
    return body();
  } catch (const rwhe::InputError& e) {
    throw rwhe::InputError(PythonWords(e.what(), manifest_arg));
  }
}

// Rotation rows of a rigid matrix may be this far from orthonormal, as in a
// pose file (rwhe::ReadPoseFile); accepted ones are re-orthonormalised.
constexpr double kRigidTolerance = 1e-3;

py::array_t<double> MatrixArray(const rwhe::Mat4& m) {
  py::array_t<double> out(std::vector<py::ssize_t>{4, 4});
  auto a = out.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) a(r, c) = m(r, c);
  }
  return out;
}

py::array_t<double> Mat6Array(const rwhe::Mat6& m, const double* scale) {
  py::array_t<double> out(std::vector<py::ssize_t>{6, 6});
  auto a = out.mutable_unchecked<2>();
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) a(r, c) = m(r, c) * scale[r] * scale[c];
  }
  return out;
}

py::object RigidArray(const rwhe::Rigid& t) { return MatrixArray(t.matrix()); }

py::array_t<double> PoseStack(const std::vector<rwhe::Rigid>& poses) {
  py::array_t<double> out(std::vector<py::ssize_t>{static_cast<py::ssize_t>(poses.size()), 4, 4});
  auto a = out.mutable_unchecked<3>();
  for (size_t i = 0; i < poses.size(); ++i) {
    const rwhe::Mat4 m = poses[i].matrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) a(static_cast<py::ssize_t>(i), r, c) = m(r, c);
    }
  }
  return out;
}

py::array_t<double> VectorArray(const std::vector<double>& v) {
  py::array_t<double> out(static_cast<py::ssize_t>(v.size()));
  auto a = out.mutable_unchecked<1>();
  for (size_t i = 0; i < v.size(); ++i) a(static_cast<py::ssize_t>(i)) = v[i];
  return out;
}

std::string ShapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k) {
    s += (k ? ", " : "") + std::to_string(a.shape(k));
  }
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// Any array-like of numbers as a C-contiguous float64 array; InputError
// naming `what` when numpy cannot read it as one.
DoubleArray NumberArray(const py::handle& obj, const std::string& what) {
  if (obj.is_none()) throw rwhe::InputError(what + ": got None, give an array of 4x4 matrices");
  try {
    py::object a = py::module_::import("numpy").attr("asarray")(obj, "dtype"_a = "float64");
    return DoubleArray::ensure(a);
  } catch (py::error_already_set& e) {
    throw rwhe::InputError(what + ": cannot be read as an array of numbers (" +
                           std::string(py::str(e.value())) + ")");
  }
}

rwhe::Rigid CheckedRigid(const double* p, const std::string& what) {
  rwhe::Mat4 m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = p[4 * r + c];
  }
  std::string why;
  if (!rwhe::IsRigidMatrix(m, kRigidTolerance, &why)) {
    throw rwhe::InputError(what + " is not a rigid transform: " + why);
  }
  return rwhe::RigidFromMatrix(m);
}

// A (N, 4, 4) array-like of rigid transforms; InputError naming `what` (and
// the index of a bad matrix) otherwise.
std::vector<rwhe::Rigid> PosesFromArray(const py::handle& obj, const std::string& what) {
  const DoubleArray a = NumberArray(obj, what);
  const bool single = a.ndim() == 2 && a.shape(0) == 4 && a.shape(1) == 4;
  if (a.ndim() != 3 || a.shape(1) != 4 || a.shape(2) != 4) {
    throw rwhe::InputError(what + ": expected shape (N, 4, 4), a list of 4x4 matrices, got " +
                           ShapeText(a) +
                           (single ? ": a single 4x4 matrix, wrap it in a list" : ""));
  }
  if (a.shape(0) == 0) throw rwhe::InputError(what + ": no poses (shape " + ShapeText(a) + ")");
  std::vector<rwhe::Rigid> out;
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    out.push_back(CheckedRigid(a.data(i, 0, 0), what + "[" + std::to_string(i) + "]"));
  }
  return out;
}

rwhe::Rigid PoseFromArray(const py::handle& obj, const std::string& what) {
  const DoubleArray a = NumberArray(obj, what);
  if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4) {
    throw rwhe::InputError(what + ": expected a 4x4 matrix, got shape " + ShapeText(a));
  }
  return CheckedRigid(a.data(0, 0), what);
}

rwhe::Setup ParseSetup(const std::string& setup) {
  if (setup == "eye_in_hand") return rwhe::Setup::kEyeInHand;
  if (setup == "eye_to_hand") return rwhe::Setup::kEyeToHand;
  throw rwhe::InputError(
      "setup: expected 'eye_in_hand' (camera on the tool) or 'eye_to_hand' "
      "(camera fixed, board on the tool), got '" +
      setup + "'");
}

std::vector<std::string> SplitCommas(const std::string& s) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= s.size()) {
    const size_t end = std::min(s.find(',', start), s.size());
    if (end > start) out.push_back(s.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

// methods: None (every registered method), a string ("all", "study", or
// comma-separated names) or a list of names (each may be "all" or "study").
// Unknown names raise InputError listing the known ones.
std::vector<std::string> ExpandMethods(const py::object& methods) {
  std::vector<std::string> items;
  if (methods.is_none()) {
    items = {"all"};
  } else if (py::isinstance<py::str>(methods)) {
    items = SplitCommas(methods.cast<std::string>());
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
  std::vector<std::string> out;
  const auto add = [&out](const std::string& m) {
    if (std::find(out.begin(), out.end(), m) == out.end()) out.push_back(m);
  };
  for (const std::string& item : items) {
    if (item == "all") {
      for (const std::string& m : rwhe::SolverRegistry().Names()) add(m);
    } else if (item == "study") {
      for (const std::string& m : rwhe::StudyMethods()) add(m);
    } else {
      CheckRegistered(rwhe::SolverRegistry(), item, "methods");
      add(item);
    }
  }
  if (out.empty()) {
    throw rwhe::InputError(
        "methods: names no method; give 'all', 'study' or names from "
        "rwhe.methods()");
  }
  return out;
}

int Threads(const py::object& arg) {
  const int threads = IntArg(arg, "threads");
  if (threads < 0)
    throw rwhe::InputError("threads: expected 0 (all cores) or more, got " +
                           std::to_string(threads));
  if (threads == 0) return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return threads;
}

// The pipeline's knobs shared by calibrate() and calibrate_poses().
struct Options {
  std::vector<std::string> methods;
  bool holdout = true;
  int folds = 10;
  int threads = 1;
  bool keep_all_views = false;
  std::string init = rwhe::RunOptions().init;
  int max_iterations = rwhe::SolverOptions().max_iterations;
  std::string detector = "auto";
  std::string report_dir;  // "": no report
  bool methods_are_all = false;
  bool accept_inconsistent = false;  // PrepareOptions::accept_inconsistent
};

Options MakeOptions(const py::object& methods, const py::object& holdout_arg,
                    const py::object& folds_arg, const py::object& threads,
                    const py::object& keep_all_views, const py::object& init_arg,
                    const py::object& max_iterations_arg) {
  Options o;
  const bool holdout = BoolArg(holdout_arg, "holdout");
  const int folds = IntArg(folds_arg, "folds");
  const std::string init = StrArg(init_arg, "init", "a method name");
  const int max_iterations = IntArg(max_iterations_arg, "max_iterations");
  o.methods = ExpandMethods(methods);
  // "all", as calibrate --methods all: visp.handeye left out above kVispAllViews views.
  o.methods_are_all = methods.is_none() ||
                      (py::isinstance<py::str>(methods) && methods.cast<std::string>() == "all");
  o.holdout = holdout;
  if (folds < 0 || folds == 1 || folds == 2) {
    throw rwhe::InputError("folds: expected 0 (one view left out at a time) or at least 3, got " +
                           std::to_string(folds));
  }
  o.folds = folds;
  o.threads = Threads(threads);
  o.keep_all_views = BoolArg(keep_all_views, "keep_all_views");
  if (!init.empty()) CheckRegistered(rwhe::SolverRegistry(), init, "init");
  o.init = init;
  if (max_iterations < 1) {
    throw rwhe::InputError("max_iterations: expected at least 1, got " +
                           std::to_string(max_iterations));
  }
  o.max_iterations = max_iterations;
  return o;
}

py::dict MetricsDict(const rwhe::Metrics& m) {
  py::dict d;
  for (const rwhe::MetricField& f : rwhe::MetricFields()) d[f.key] = m.*(f.value);
  return d;
}

py::dict PredictionDict(const rwhe::PredictionError& p) {
  return py::dict("rrmse_px"_a = p.rrmse_px, "mm"_a = p.mm, "deg"_a = p.deg,
                  "corners"_a = p.corners, "predictions"_a = p.predictions);
}

const double kDegMm[6] = {180 / rwhe::kPi, 180 / rwhe::kPi, 180 / rwhe::kPi, 1e3, 1e3, 1e3};

py::array_t<double> Vec3Array(const rwhe::Vec3& v) { return VectorArray({v[0], v[1], v[2]}); }

// A covariance's 1-sigma, labelled with its units: rotation_deg about the
// estimate's own x y z axes, translation_mm in the parent frame.
py::object SigmaDict(const rwhe::Mat6& c) {
  const Eigen::Matrix<double, 6, 1> s = rwhe::SigmaDegMm(c);
  return py::dict("rotation_deg"_a = VectorArray({s[0], s[1], s[2]}),
                  "translation_mm"_a = VectorArray({s[3], s[4], s[5]}));
}

// A transform as calibrate's JSON gives it (PoseJson, rwhe::MakePoseReport):
// translation mm, the unit quaternion x y z w (w >= 0), roll pitch yaw deg
// (URDF's, R = Rz(yaw) Ry(pitch) Rx(roll)), and their 1-sigma when the
// covariance is known (None otherwise).
py::dict PoseDict(const rwhe::Rigid& t, const std::optional<rwhe::Mat6>& covariance) {
  const rwhe::PoseReport p = rwhe::MakePoseReport(t, covariance);
  const auto opt = [](const std::optional<rwhe::Vec3>& v) {
    return v ? py::object(Vec3Array(*v)) : py::object(py::none());
  };
  return py::dict(
      "translation_mm"_a = Vec3Array(p.translation_mm),
      "quaternion_xyzw"_a =
          VectorArray({p.quaternion.x(), p.quaternion.y(), p.quaternion.z(), p.quaternion.w()}),
      "rpy_deg"_a = Vec3Array(p.rpy_deg),
      "rpy_convention"_a = "R = Rz(yaw) Ry(pitch) Rx(roll) (URDF rpy, fixed axes x, y, z)",
      "sigma_translation_mm"_a = opt(p.sigma_translation_mm),
      "sigma_rotation_deg"_a = opt(p.sigma_rotation_deg), "sigma_rpy_deg"_a = opt(p.sigma_rpy_deg));
}

// Error bars: per unknown the 1-sigma {rotation_deg: [rx ry rz] about the
// estimate's own axes, translation_mm: [tx ty tz]} and the 6x6 covariance in
// deg and mm (rows and columns rx ry rz tx ty tz).
py::object UncertaintyDict(const std::optional<rwhe::Uncertainty>& u) {
  if (!u) return py::none();
  py::dict sigma, covariance;
  sigma["X"] = SigmaDict(u->tool_from_cam);
  covariance["X"] = Mat6Array(u->tool_from_cam, kDegMm);
  sigma["Z"] = u->base_from_target ? SigmaDict(*u->base_from_target) : py::object(py::none());
  covariance["Z"] = u->base_from_target ? py::object(Mat6Array(*u->base_from_target, kDegMm))
                                        : py::object(py::none());
  return py::dict("source"_a = rwhe::UncertaintySourceName(u->source), "sigma"_a = sigma,
                  "covariance"_a = covariance);
}

// One method's result. Per-view arrays follow the problem's views (the
// result's "view_names").
py::dict ResultDict(const rwhe::MethodResult& r, const rwhe::Problem& problem, rwhe::Setup setup) {
  py::dict d;
  d["method"] = r.method;
  d["setup"] = rwhe::SetupName(setup);
  d["formulation"] = rwhe::FormulationName(r.form);
  d["status"] = rwhe::MethodStatusName(r.status);
  d["message"] = r.message;
  d["init"] = r.init;
  d["time_ms"] = r.time_ms;
  d["iterations"] = r.summary.iterations;
  d["termination"] = rwhe::TerminationName(r.summary.termination);
  py::object X = py::none(), Z = py::none();
  std::vector<double> view_deg, view_mm;
  if (r.estimate) {
    X = RigidArray(r.estimate->tool_from_cam);
    if (r.estimate->base_from_target) {
      Z = RigidArray(*r.estimate->base_from_target);
      // Each view's AX=ZB residual in the solvers' form: A_i^-1 Z against X B_i.
      const rwhe::Rigid& x = r.estimate->tool_from_cam;
      const rwhe::Rigid& z = *r.estimate->base_from_target;
      for (const rwhe::View& v : problem.views) {
        const rwhe::Rigid predicted = v.base_from_tool.inverse() * z;  // tool_from_target
        const rwhe::Rigid seen = x * v.cam_from_target;                // tool_from_target
        view_deg.push_back(rwhe::Deg(rwhe::GeodesicAngle(predicted.linear(), seen.linear())));
        view_mm.push_back(1e3 * (predicted.translation() - seen.translation()).norm());
      }
    }
  }
  d["X"] = X;
  d["Z"] = Z;
  d[rwhe::HandEyeName(setup)] = X;
  d[rwhe::RobotWorldName(setup)] = Z;
  d["Z_estimated"] = r.base_from_target_estimated;
  d["metrics"] =
      py::dict("AXXB"_a = MetricsDict(r.metrics_axxb), "AXZB"_a = MetricsDict(r.metrics_axzb));
  d["view_rrmse_px"] = VectorArray(r.view_rrmse_px);
  d["view_error_deg"] = VectorArray(view_deg);
  d["view_error_mm"] = VectorArray(view_mm);
  if (r.holdout) {
    const rwhe::HoldoutResult& h = *r.holdout;
    std::vector<double> px, mm;
    for (const rwhe::HeldOutView& v : h.views) {
      px.push_back(v.axzb.rrmse_px);
      mm.push_back(v.axzb.mm);
    }
    d["holdout"] =
        py::dict("folds"_a = h.folds, "folds_solved"_a = h.folds_solved,
                 "folds_asked"_a = h.folds_asked, "max_steps"_a = h.max_steps, "note"_a = h.note,
                 "AXZB"_a = PredictionDict(h.axzb), "AXXB"_a = PredictionDict(h.axxb),
                 "view_rrmse_px"_a = VectorArray(px), "view_mm"_a = VectorArray(mm));
  } else {
    d["holdout"] = py::none();
  }
  d["cv_rrmse_px"] = r.CvRrmsePx();
  d["uncertainty"] = UncertaintyDict(r.uncertainty);
  d["uncertainty_jacobian"] = UncertaintyDict(r.uncertainty_jacobian);
  py::object sigma = py::none();
  if (r.uncertainty) sigma = UncertaintyDict(r.uncertainty)["sigma"];
  d["sigma"] = sigma;
  // X and Z as the CLI's JSON gives them: quaternion, rpy, their 1-sigma.
  py::object pose = py::none();
  if (r.estimate) {
    const std::optional<rwhe::Uncertainty>& u = r.uncertainty;
    pose =
        py::dict("X"_a = PoseDict(r.estimate->tool_from_cam,
                                  u ? std::optional<rwhe::Mat6>(u->tool_from_cam) : std::nullopt),
                 "Z"_a = r.estimate->base_from_target
                             ? py::object(PoseDict(*r.estimate->base_from_target,
                                                   u ? u->base_from_target : std::nullopt))
                             : py::object(py::none()));
  }
  d["pose"] = pose;
  // The fitted board scale (the manifest's board.fit_scale): true size =
  // value x the manifest's; None when not fitted.
  py::object board_scale = py::none();
  if (r.estimate && r.estimate->board_scale) {
    double variance = std::nan("");
    for (const auto* u : {&r.uncertainty, &r.uncertainty_jacobian}) {
      if (*u && (*u)->board_scale_variance) {
        variance = *(*u)->board_scale_variance;
        break;
      }
    }
    board_scale = py::dict("value"_a = *r.estimate->board_scale, "sigma"_a = std::sqrt(variance));
  }
  d["board_scale"] = board_scale;
  return d;
}

py::object CameraDict(const rwhe::Camera& c) {
  py::array_t<double> K(std::vector<py::ssize_t>{3, 3});
  auto k = K.mutable_unchecked<2>();
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 3; ++col) k(r, col) = c.K(r, col);
  }
  return py::dict("K"_a = K, "dist"_a = VectorArray(c.dist), "width"_a = c.width,
                  "height"_a = c.height);
}

py::dict BoardDict(const rwhe::BoardSpec& b) {
  py::dict d("type"_a = rwhe::BoardTypeName(b.type), "cols"_a = b.cols, "rows"_a = b.rows,
             "corners"_a = b.NumCorners(), "description"_a = b.Describe());
  switch (b.type) {
    case rwhe::BoardType::kChessboard:
      d["square_size"] = b.square_size;
      break;
    case rwhe::BoardType::kCharuco:
      d["square_size"] = b.square_size;
      d["marker_size"] = b.marker_size;
      d["dictionary"] = b.dictionary;
      break;
    case rwhe::BoardType::kAprilTag:
      d["family"] = b.family;
      d["tag_size"] = b.tag_size;
      d["tag_spacing"] = b.tag_spacing;
      d["first_id"] = b.first_id;
      break;
  }
  return d;
}

py::object TruthDict(const std::optional<rwhe::GroundTruth>& truth, rwhe::Setup setup) {
  if (!truth) return py::none();
  py::object X = RigidArray(truth->tool_from_cam), Z = RigidArray(truth->base_from_target);
  py::dict d("X"_a = X, "Z"_a = Z);
  d[rwhe::HandEyeName(setup)] = X;
  d[rwhe::RobotWorldName(setup)] = Z;
  return d;
}

// A str or os.PathLike argument as a path; InputError naming `what` otherwise.
std::string PathArg(const py::handle& obj, const std::string& what) {
  try {
    return py::str(py::module_::import("os").attr("fspath")(obj)).cast<std::string>();
  } catch (py::error_already_set&) {
    throw rwhe::InputError(what + ": expected a path (str or os.PathLike), got " + TypeName(obj));
  }
}

py::dict DatasetDict(const rwhe::Dataset& d) {
  py::list images, names;
  for (const std::string& f : d.image_files) images.append(f);
  for (size_t i = 0; i < d.NumViews(); ++i) names.append(d.ViewName(i));
  py::dict out;
  out["name"] = d.name;
  out["manifest_path"] = d.manifest_path;
  out["directory"] = d.directory;
  out["setup"] = rwhe::SetupName(d.setup);
  out["X_name"] = rwhe::HandEyeName(d.setup);
  out["Z_name"] = rwhe::RobotWorldName(d.setup);
  out["num_views"] = d.NumViews();
  out["view_names"] = names;
  out["base_from_tool"] = PoseStack(d.base_from_tool);
  out["cam_from_target"] =
      d.cam_from_target.empty() ? py::object(py::none()) : py::object(PoseStack(d.cam_from_target));
  out["image_files"] = images;
  out["image_size"] = d.HasImages() ? py::object(py::make_tuple(d.image_width, d.image_height))
                                    : py::object(py::none());
  out["board"] = d.board ? py::object(BoardDict(*d.board)) : py::object(py::none());
  out["camera"] = d.camera ? CameraDict(d.camera->camera) : py::object(py::none());
  out["ground_truth"] = TruthDict(d.ground_truth, d.setup);
  return out;
}

py::dict LoadDatasetPy(const py::object& path) {
  return InPythonWords("path", [&] {
    const std::string manifest = PathArg(path, "path");
    rwhe::Dataset d;
    {
      py::gil_scoped_release release;
      d = rwhe::LoadDataset(manifest);
    }
    return DatasetDict(d);
  });
}

// Runs body(progress_fn) on a worker thread while the calling (Python)
// thread waits without the GIL and, every 20 ms or when the worker reports,
// takes the GIL to call `progress` (a callable(stage: str, fraction: float),
// or None) with the stages the pipeline reported and to run Python's signal
// handlers (PyErr_CheckSignals: Ctrl-C's KeyboardInterrupt, on the main
// thread). An exception there (KeyboardInterrupt, or one the callable
// raised) sets the worker's cancel flag (rwhe/cancel.h): the pipeline stops
// at its next check, and the exception is raised here once the worker has
// ended. The body runs without the GIL: it must not touch Python objects.
template <typename Body>
auto RunWatched(const py::object& progress, Body body) -> decltype(body(rwhe::ProgressFn())) {
  using Result = decltype(body(rwhe::ProgressFn()));
  struct Event {
    std::string stage;
    size_t done, total;
  };
  struct Shared {
    std::mutex mutex;
    std::condition_variable wake;
    std::deque<Event> events;
    bool done = false;
    std::atomic<bool> cancel{false};
  };
  const auto shared = std::make_shared<Shared>();
  rwhe::ProgressFn report;
  if (!progress.is_none()) {
    report = [shared](const std::string& stage, size_t done, size_t total) {
      {
        const std::lock_guard<std::mutex> lock(shared->mutex);
        shared->events.push_back({stage, done, total});
      }
      shared->wake.notify_one();
    };
  }
  std::optional<Result> result;
  std::exception_ptr worker_error, python_error;
  {
    py::gil_scoped_release release;
    std::thread worker([&] {
      try {
        const rwhe::CancelScope scope(&shared->cancel);
        result.emplace(body(report));
      } catch (...) {
        worker_error = std::current_exception();
      }
      {
        const std::lock_guard<std::mutex> lock(shared->mutex);
        shared->done = true;
      }
      shared->wake.notify_one();
    });
    std::unique_lock<std::mutex> lock(shared->mutex);
    for (;;) {
      shared->wake.wait_for(lock, std::chrono::milliseconds(20),
                            [&] { return shared->done || !shared->events.empty(); });
      // The worker reports before it is done: once `done` is seen, every
      // event is in this batch.
      const bool done = shared->done;
      std::deque<Event> events;
      events.swap(shared->events);
      lock.unlock();
      {
        py::gil_scoped_acquire gil;
        try {
          for (const Event& e : events) {
            const double fraction =
                e.total > 0 ? static_cast<double>(e.done) / static_cast<double>(e.total) : 1.0;
            progress(e.stage, fraction);
          }
          if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        } catch (...) {
          python_error = std::current_exception();
        }
      }
      if (python_error) {
        shared->cancel = true;
        break;
      }
      if (done) break;
      lock.lock();
    }
    worker.join();
  }
  if (python_error) std::rethrow_exception(python_error);
  if (worker_error) {
    try {
      std::rethrow_exception(worker_error);
    } catch (const rwhe::Cancelled&) {
      // Only this thread sets the flag, after a Python error; kept for safety.
      PyErr_SetNone(PyExc_KeyboardInterrupt);
      throw py::error_already_set();
    }
  }
  return std::move(*result);
}

// The pipeline after loading, as tools/calibrate runs it: PrepareProblem
// (detection, the camera, PnP, the consistency checks), outlier screening,
// RunMethods, Recommend; then everything as a dict.
py::dict RunPipeline(const rwhe::Dataset& dataset, const Options& o, const py::object& progress) {
  if (!progress.is_none() && !PyCallable_Check(progress.ptr())) {
    throw rwhe::InputError(
        "progress: expected a callable(stage: str, fraction: float) or None, got " +
        TypeName(progress));
  }
  std::string report_path;
  rwhe::Calibration c = RunWatched(progress, [&](const rwhe::ProgressFn& report) {
    rwhe::Calibration c;
    if (!o.report_dir.empty()) {
      rwhe::CheckOutputPath("report=", o.report_dir, rwhe::OutputKind::kFolder, "report.html");
      rwhe::CheckOutputIsNotInput("report",
                                  (std::filesystem::path(o.report_dir) / "report.html").string(),
                                  rwhe::DatasetInputs(dataset));
    }
    rwhe::CalibrationOptions options;
    options.prepare.threads = o.threads;
    options.prepare.detector = o.detector;
    options.screen_outliers = !o.keep_all_views;
    options.prepare.accept_inconsistent = o.accept_inconsistent;
    options.methods = o.methods;
    options.methods_are_all = o.methods_are_all;
    options.run.init = o.init;
    options.run.solver.max_iterations = o.max_iterations;
    options.run.holdout =
        o.holdout ? rwhe::RunOptions::Holdout::kAll : rwhe::RunOptions::Holdout::kOff;
    options.run.max_folds = o.folds;
    options.run.threads = o.threads;
    options.prepare.progress = report;
    c = rwhe::CalibrateDataset(dataset, options);
    if (!o.report_dir.empty()) {
      if (report) report("writing the report", 0, 1);
      rwhe::ReportOptions report_options;
      report_options.threads = o.threads;
      report_options.flag = "report=";
      report_path = rwhe::WriteCalibrationReport(o.report_dir, dataset, c, report_options);
      if (report) report("writing the report", 1, 1);
    }
    return c;
  });
  const rwhe::PreparedData& data = c.data;
  const std::optional<rwhe::ScreenResult>& screen = c.screen;
  const std::vector<rwhe::MethodResult>& results = c.results;
  const rwhe::Recommendation& rec = c.recommendation;

  const rwhe::Setup setup = dataset.setup;
  py::dict out;
  out["dataset"] = dataset.name;
  out["setup"] = rwhe::SetupName(setup);
  out["X_name"] = rwhe::HandEyeName(setup);
  out["Z_name"] = rwhe::RobotWorldName(setup);
  out["total_views"] = data.total_views;
  out["views_used"] = data.problem.views.size();
  py::list view_names;
  for (const rwhe::View& v : data.problem.views) view_names.append(v.name);
  out["view_names"] = view_names;
  py::list views;
  for (const rwhe::ViewRecord& v : data.views) {
    views.append(py::dict("name"_a = v.image, "used"_a = v.used, "reason"_a = v.reason,
                          "base_from_tool"_a = RigidArray(v.base_from_tool),
                          "cam_from_target"_a = v.cam_from_target ? RigidArray(*v.cam_from_target)
                                                                  : py::object(py::none()),
                          "corners"_a = v.corners));
  }
  out["views"] = views;
  py::list dropped, corrected, warnings;
  for (const rwhe::DroppedView& v : data.dropped)
    dropped.append(py::dict("name"_a = v.image, "reason"_a = PythonWords(v.reason, "manifest")));
  for (const rwhe::CorrectedView& v : data.corrected)
    corrected.append(py::dict("name"_a = v.image, "what"_a = v.what));
  for (const rwhe::Warning& w : data.warnings) warnings.append(PythonWords(w.message, "manifest"));
  out["dropped"] = dropped;
  out["corrected"] = corrected;
  out["warnings"] = warnings;
  if (screen) {
    py::list outliers;
    for (const rwhe::OutlierView& v : screen->outliers) {
      outliers.append(py::dict("name"_a = v.name, "score"_a = v.score, "reason"_a = v.reason));
    }
    out["screening"] = py::dict("method"_a = screen->method, "unit"_a = screen->unit,
                                "scores"_a = VectorArray(screen->scores), "outliers"_a = outliers,
                                "note"_a = screen->note);
  } else {
    out["screening"] = py::none();
  }
  if (data.intrinsics) {
    py::dict cam = CameraDict(data.intrinsics->camera);
    cam["estimated"] = data.intrinsics->estimated;
    cam["source"] = data.intrinsics->source;
    cam["rms_px"] = data.intrinsics->rms_px;
    cam["stddev"] = VectorArray(data.intrinsics->stddev);
    out["camera"] = cam;
  } else {
    out["camera"] = py::none();
  }
  out["ground_truth"] = TruthDict(dataset.ground_truth, setup);
  py::list list;
  for (const rwhe::MethodResult& r : results) list.append(ResultDict(r, data.problem, setup));
  out["results"] = list;
  py::list advice_lines, advice_warnings;
  for (const std::string& line : rwhe::PoseAdviceLines(c.advice)) advice_lines.append(line);
  for (const rwhe::PoseWarning& w : c.advice.warnings) {
    advice_warnings.append(py::dict("kind"_a = rwhe::PoseWarningKindName(w.kind),
                                    "message"_a = w.message, "advice"_a = w.advice));
  }
  out["pose_advice"] = py::dict("lines"_a = advice_lines, "warnings"_a = advice_warnings);
  out["report"] = report_path.empty() ? py::object(py::none()) : py::object(py::str(report_path));
  out["recommended"] = py::dict(
      "method"_a = rec.index >= 0 ? py::object(py::str(rec.method)) : py::object(py::none()),
      "index"_a = rec.index >= 0 ? py::object(py::int_(rec.index)) : py::object(py::none()),
      "value"_a = rec.value, "unit"_a = rec.unit, "rule"_a = rec.rule, "note"_a = rec.note);
  return out;
}

py::dict CalibrateManifest(const py::object& manifest, const py::object& methods,
                           const py::object& intrinsics, const py::object& holdout,
                           const py::object& folds, const py::object& threads,
                           const py::object& keep_all_views, const py::object& init,
                           const py::object& max_iterations, const py::object& detector_arg,
                           const py::object& report, const py::object& accept_inconsistent,
                           const py::object& fit_board_scale, const py::object& progress) {
  return InPythonWords("manifest", [&] {
    const bool fit_scale = BoolArg(fit_board_scale, "fit_board_scale");
    Options o = MakeOptions(methods, holdout, folds, threads, keep_all_views, init, max_iterations);
    o.accept_inconsistent = BoolArg(accept_inconsistent, "accept_inconsistent");
    if (!report.is_none()) o.report_dir = PathArg(report, "report");
    const std::string detector =
        StrArg(detector_arg, "detector", "'auto' or a name from rwhe.detectors()");
    if (detector != "auto") CheckRegistered(rwhe::DetectorRegistry(), detector, "detector");
    o.detector = detector;
    rwhe::Dataset dataset;
    {
      const std::string manifest_path = PathArg(manifest, "manifest");
      const std::string intrinsics_path =
          intrinsics.is_none() ? std::string() : PathArg(intrinsics, "intrinsics");
      py::gil_scoped_release release;
      dataset = rwhe::LoadDataset(manifest_path);
      if (!intrinsics_path.empty()) {
        rwhe::SetKnownCamera(&dataset, rwhe::ReadCameraFile(intrinsics_path));
      }
    }
    // calibrate --fit-board-scale: as the manifest's board.fit_scale: true.
    if (fit_scale) dataset.fit_board_scale = true;
    return RunPipeline(dataset, o, progress);
  });
}

// PrepareProblem refuses translations beyond this (pipeline.cc,
// kMaxTranslationM); checked here first to name the array and its index.
constexpr double kMaxTranslationM = 100.0;

void CheckTranslations(const std::vector<rwhe::Rigid>& poses, const std::string& what) {
  for (size_t i = 0; i < poses.size(); ++i) {
    const double t = poses[i].translation().norm();
    if (t <= kMaxTranslationM) continue;
    std::ostringstream s;
    s << what << "[" << i << "]: the translation is " << std::setprecision(3) << t
      << " m from the origin, more than " << kMaxTranslationM << " m: "
      << (t <= 1e3 * kMaxTranslationM ? "the numbers look like millimetres: give the "
                                        "translations in metres (" +
                                            what + "[:, :3, 3] / 1000)"
                                      : "give the translations in metres");
    throw rwhe::InputError(s.str());
  }
}

std::string Percent(double share) { return std::to_string(static_cast<int>(100 * share)) + "%"; }

// calibrate_poses has no manifest: the diagnosis of motions that disagree
// ("set robot_poses.frame: base_from_tool in <manifest>") said again for its
// arguments, from the diagnosis' verdict (rwhe::Diagnosis::fix). "" when
// `library_message` is not the diagnosis or its verdict is not one known here.
std::string PosesDiagnosis(const rwhe::Dataset& d, const std::string& library_message) {
  const bool in_hand = d.setup == rwhe::Setup::kEyeInHand;
  rwhe::Problem problem;  // as PrepareProblem builds it from pose-only data
  const std::vector<rwhe::Rigid> robot = d.SolverRobotPoses();
  for (size_t i = 0; i < d.NumViews(); ++i) {
    rwhe::View v;
    v.name = d.ViewName(i);
    v.dataset_index = static_cast<int>(i);
    v.base_from_tool = robot[i];
    v.cam_from_target = d.cam_from_target[i];
    problem.views.push_back(v);
  }
  const rwhe::Diagnosis diag = rwhe::DiagnoseMotions(d, problem, rwhe::ConsistencyOptions());
  if (!diag.inconsistent || diag.message != library_message) return "";
  const std::string odds = Percent(diag.fixed_agree) + " of the motion pairs agree, against " +
                           Percent(diag.given_agree) + " as given";
  const std::string other_setup = in_hand ? "eye_to_hand" : "eye_in_hand";
  // The verdict's units: millimetres given as metres, or the reverse.
  const bool shrink = library_message.find("units: mm") != std::string::npos ||
                      library_message.find("1000 times too large") != std::string::npos;
  const auto rescaled = [shrink](const std::string& what) {
    return shrink ? " with the translations in metres (they look like millimetres: " + what +
                        "[:, :3, 3] / 1000)"
                  : " with the translations in metres (they look 1000 times too small: " + what +
                        "[:, :3, 3] * 1000)";
  };
  // The pairs' invariants cannot tell inverted robot poses (or the other
  // setup) from inverted camera poses: with images the camera poses are
  // rwhe's own, here they are an argument like the robot's.
  const std::string camera_too =
      "; or, if cam_from_target holds target_from_cam, pass np.linalg.inv(cam_from_target)";
  const std::string& fix = diag.fix;
  std::ostringstream m;
  m << "calibrate_poses: ";
  if (fix.empty()) {
    m << "the robot and camera motions disagree for " << Percent(1.0 - diag.given_agree)
      << " of the motion pairs, and none of the usual mistakes (base_from_tool or "
         "cam_from_target inverted, translations in millimetres, the other setup) explains it: "
         "check that base_from_tool[i] and cam_from_target[i] were recorded at the same moment "
         "for every i, and that the camera did not move on its mount";
  } else if (fix == "robot_frame" || fix == "robot_frame+units") {
    const std::string units = fix == "robot_frame" ? "" : rescaled("base_from_tool");
    m << "base_from_tool looks inverted, as if it held tool_from_base: pass "
         "np.linalg.inv(base_from_tool)"
      << units << " (" << odds << "); or, if the camera is "
      << (in_hand ? "fixed and the board on the tool" : "on the tool") << ", setup='" << other_setup
      << "'" << camera_too;
  } else if (fix == "setup" || fix == "setup+units") {
    const std::string units = fix == "setup" ? "" : rescaled("base_from_tool");
    m << "the motions fit the other setup: pass setup='" << other_setup << "'" << units
      << " (the camera looks " << (in_hand ? "fixed in the base frame" : "mounted on the tool")
      << "; " << odds << "); or, if the camera is " << (in_hand ? "on the tool" : "fixed")
      << ", pass np.linalg.inv(base_from_tool)" << camera_too;
  } else if (fix == "robot_units") {
    m << "base_from_tool's translations are not in metres: pass base_from_tool"
      << rescaled("base_from_tool") << " (" << odds << ")";
  } else if (fix == "camera_frame" || fix == "camera_frame+units") {
    const std::string units = fix == "camera_frame" ? "" : rescaled("cam_from_target");
    m << "cam_from_target looks inverted, as if it held target_from_cam: pass "
         "np.linalg.inv(cam_from_target)"
      << units << " (" << odds << ")";
  } else if (fix == "camera_units") {
    m << "cam_from_target's translations are not in metres: pass cam_from_target"
      << rescaled("cam_from_target") << " (" << odds << ")";
  } else if (fix == "board_scale") {
    m << std::setprecision(4) << "cam_from_target's translations are " << diag.scale.factor
      << " times the robot's: the camera poses look computed with a board size "
      << diag.scale.factor
      << " times the true one: recompute them with the board's true size, or pass "
         "cam_from_target with its translations divided by "
      << diag.scale.factor << " (" << odds << ")";
  } else if (fix == "pose_shift") {
    const int k = std::abs(diag.shift);
    const std::string ks = std::to_string(k);
    m << "cam_from_target[i] fits base_from_tool[i " << (diag.shift > 0 ? "+ " : "- ") << k
      << "]: the arrays are shifted by " << k << ": pass "
      << (diag.shift > 0 ? "base_from_tool[" + ks + ":] and cam_from_target[:-" + ks + "]"
                         : "base_from_tool[:-" + ks + "] and cam_from_target[" + ks + ":]")
      << " (" << odds << ")";
  } else {
    return "";
  }
  return m.str();
}

py::dict CalibratePoses(const py::object& base_from_tool, const py::object& cam_from_target,
                        const py::object& setup, const py::object& methods,
                        const py::object& ground_truth, const py::object& holdout,
                        const py::object& folds, const py::object& threads,
                        const py::object& keep_all_views, const py::object& init,
                        const py::object& max_iterations, const py::object& report,
                        const py::object& accept_inconsistent, const py::object& progress) {
  rwhe::Dataset d;
  d.setup = ParseSetup(StrArg(setup, "setup", "'eye_in_hand' or 'eye_to_hand'"));
  d.name = "calibrate_poses";
  d.manifest_path = "calibrate_poses";
  d.robot_pose_file = "calibrate_poses: base_from_tool";
  d.camera_pose_file = "calibrate_poses: cam_from_target";
  d.robot_pose_frame = "base_from_tool";
  d.camera_pose_frame = "cam_from_target";
  d.robot_pose_units = d.camera_pose_units = "m";
  d.base_from_tool = PosesFromArray(base_from_tool, "base_from_tool");
  d.cam_from_target = PosesFromArray(cam_from_target, "cam_from_target");
  if (d.base_from_tool.size() != d.cam_from_target.size()) {
    throw rwhe::InputError("base_from_tool has " + std::to_string(d.base_from_tool.size()) +
                           " poses and cam_from_target " +
                           std::to_string(d.cam_from_target.size()) +
                           ": give one of each per view, in the same order");
  }
  if (d.base_from_tool.size() < 3) {
    throw rwhe::InputError("calibrate_poses: " + std::to_string(d.base_from_tool.size()) +
                           " views given; at least 3 are needed");
  }
  CheckTranslations(d.base_from_tool, "base_from_tool");
  CheckTranslations(d.cam_from_target, "cam_from_target");
  if (!ground_truth.is_none()) {
    py::sequence pair;
    if (py::isinstance<py::sequence>(ground_truth)) pair = ground_truth;
    if (!pair || pair.size() != 2) {
      throw rwhe::InputError("ground_truth: expected a pair (X, Z) of 4x4 matrices (X = " +
                             std::string(rwhe::HandEyeName(d.setup)) +
                             ", Z = " + rwhe::RobotWorldName(d.setup) + ")");
    }
    d.ground_truth = rwhe::GroundTruth{PoseFromArray(pair[0], "ground_truth X"),
                                       PoseFromArray(pair[1], "ground_truth Z")};
  }
  Options o = MakeOptions(methods, holdout, folds, threads, keep_all_views, init, max_iterations);
  o.accept_inconsistent = BoolArg(accept_inconsistent, "accept_inconsistent");
  if (!report.is_none()) o.report_dir = PathArg(report, "report");
  try {
    return RunPipeline(d, o, progress);
  } catch (const rwhe::InputError& e) {
    const std::string what = e.what();
    const std::string said = PosesDiagnosis(d, what);
    if (!said.empty()) throw rwhe::InputError(said);
    // Another check that speaks of a manifest's fields: say what they mean here.
    const bool manifest_fix = what.find("frame:") != std::string::npos ||
                              what.find("units:") != std::string::npos ||
                              what.find("setup:") != std::string::npos;
    if (!manifest_fix) throw rwhe::InputError(PythonWords(what, "manifest"));
    throw rwhe::InputError(PythonWords(what, "manifest") +
                           " (calibrate_poses: a manifest's frame: tool_from_base / "
                           "target_from_cam means pass the inverses, units: mm means "
                           "give the translations in metres, setup: is the setup argument)");
  }
}

// write_ros's C++ side (rwhe.write_ros picks the method's X and Z from a
// result): easy_handeye's YAML (flavour "easy_handeye", ROS 1) or
// easy_handeye2's .calib (flavour "easy_handeye2", ROS 2) written to `path`
// by the CLI's own writers (rwhe/ros_export.h); returns the notes on the
// camera frame and the static_transform_publisher and URDF lines for X and Z.
// rwhe.plan: tools/plan's plan (rwhe/sim/plan_dataset.h) as a dict, and
// its pose file when `out` is given.
py::dict PlanPy(const py::object& manifest, const py::object& views_arg, const py::object& next_arg,
                const py::object& pixel_sigma, const py::object& robot_noise_arg,
                const py::dict& reach_args, const py::object& workspace, const py::object& seed,
                const py::object& candidates, const py::object& length, const py::object& out,
                const py::object& pose_format) {
  return InPythonWords("manifest", [&] {
    rwhe::PlanOptions options;
    rwhe::PlanNoise noise;
    rwhe::GeneratorOptions reach;
    options.views = IntArg(views_arg, "views");
    const int next = next_arg.is_none() ? 0 : IntArg(next_arg, "next");
    if (options.views < 3 || options.views > 1000) {
      throw rwhe::InputError("views: expected 3 to 1000 poses, got " +
                             std::to_string(options.views));
    }
    if (!next_arg.is_none() && (next < 1 || next > 1000)) {
      throw rwhe::InputError("next: expected 1 to 1000 poses to add, got " + std::to_string(next));
    }
    noise.pixel_sigma = DoubleArg(pixel_sigma, "pixel_sigma");
    if (noise.pixel_sigma < 0 || noise.pixel_sigma > 100) {
      throw rwhe::InputError("pixel_sigma: expected 0 to 100 px");
    }
    const std::string robot_noise = StrArg(robot_noise_arg, "robot_noise", "'study' or 'none'");
    if (robot_noise != "study" && robot_noise != "none") {
      throw rwhe::InputError("robot_noise: expected 'study' or 'none', got '" + robot_noise + "'");
    }
    if (robot_noise == "none") noise.robot_noise = rwhe::RobotPoseNoise();
    // The reach: make_dataset's bounds, each None for its default.
    const std::pair<const char*, double*> bounds[] = {{"min_distance", &reach.min_distance},
                                                      {"max_distance", &reach.max_distance},
                                                      {"max_tilt_deg", &reach.max_tilt_deg},
                                                      {"max_roll_deg", &reach.max_roll_deg},
                                                      {"edge_margin", &reach.edge_margin}};
    for (const auto& [name, field] : bounds) {
      const py::object v = reach_args[name];
      if (!v.is_none()) *field = DoubleArg(v, name);
    }
    if (!workspace.is_none()) {
      std::vector<double> box;
      for (const py::handle& v : workspace) box.push_back(DoubleArg(v, "workspace"));
      if (box.size() != 6) {
        throw rwhe::InputError(
            "workspace: expected (xmin, ymin, zmin, xmax, ymax, zmax), base frame, m");
      }
      options.limits.workspace = {rwhe::Vec3(box[0], box[1], box[2]),
                                  rwhe::Vec3(box[3], box[4], box[5])};
    }
    const int seed_value = IntArg(seed, "seed");
    if (seed_value < 0) throw rwhe::InputError("seed: expected a whole number >= 0");
    options.seed = static_cast<uint64_t>(seed_value);
    options.candidates = IntArg(candidates, "candidates");
    if (options.candidates < 10) throw rwhe::InputError("candidates: expected at least 10");
    options.length_m = DoubleArg(length, "length");
    if (options.length_m < 0 || options.length_m > 100) {
      throw rwhe::InputError("length: expected 0 to 100 m");
    }
    rwhe::PoseFormat format = rwhe::PoseFormat::kMatrix4x4RowMajor;
    const std::string format_name =
        StrArg(pose_format, "pose_format", "a pose format name, e.g. 'xyz_quat_xyzw'");
    if (!rwhe::ParsePoseFormat(format_name, &format)) {
      throw rwhe::InputError("pose_format: unknown pose format '" + format_name + "'");
    }
    const std::string out_path = out.is_none() ? std::string() : PathArg(out, "out");
    const std::string manifest_path = PathArg(manifest, "manifest");
    const rwhe::DatasetPlan plan = RunWatched(py::none(), [&](const rwhe::ProgressFn&) {
      const rwhe::Dataset d = rwhe::LoadDataset(manifest_path);
      if (!out_path.empty()) {
        rwhe::CheckOutputPath("out", out_path);
        rwhe::CheckOutputIsNotInput("out", out_path, rwhe::DatasetInputs(d));
      }
      rwhe::DatasetPlan p = rwhe::PlanForDataset(d, reach, noise, options, next);
      if (!out_path.empty()) {
        std::vector<rwhe::Rigid> poses;
        for (const rwhe::PlannedPose& q : p.poses) poses.push_back(q.base_from_tool);
        rwhe::WriteFileAtomically(
            out_path, rwhe::PoseFileText(poses, format,
                                         std::string(next > 0 ? "next poses" : "planned poses") +
                                             " for " + d.manifest_path + ", base_from_tool, " +
                                             rwhe::PoseFormatName(format) + ", metres"));
      }
      return p;
    });
    std::vector<rwhe::Rigid> base_from_tool, cam_from_target;
    for (const rwhe::PlannedPose& q : plan.poses) {
      base_from_tool.push_back(q.base_from_tool);
      cam_from_target.push_back(q.cam_from_target);
    }
    const rwhe::GeneratorOptions& scene = plan.scene.scene;
    py::list advice;
    for (const std::string& line :
         rwhe::PoseAdviceLines(rwhe::AdvisePoseSet(rwhe::ProblemAtPoses(scene, plan.poses)))) {
      advice.append(line);
    }
    const auto sigma = [](const rwhe::PosePrediction& p) {
      return py::dict("X"_a = SigmaDict(p.ToolFromCam()), "Z"_a = SigmaDict(p.BaseFromTarget()));
    };
    py::dict result(
        "setup"_a = rwhe::SetupName(scene.setup), "base_from_tool"_a = PoseStack(base_from_tool),
        "cam_from_target"_a = PoseStack(cam_from_target),
        "predicted_sigma"_a = sigma(plan.prediction), "criterion_m2"_a = plan.prediction.criterion,
        "x_and_z_from"_a = plan.scene.x_and_z_from, "advice"_a = advice,
        "out"_a = out_path.empty() ? py::object(py::none()) : py::str(out_path));
    if (next > 0) {
      py::list steps;
      for (const rwhe::PosePrediction& p : plan.steps) steps.append(sigma(p));
      result["before"] = plan.before.ok ? py::object(sigma(plan.before)) : py::object(py::none());
      result["after_each"] = steps;
    } else {
      result["path_m"] = plan.path_m;
      result["candidates"] = plan.candidates;
    }
    return result;
  });
}

std::string WriteRosPy(const py::object& X, const py::object& Z, const std::string& setup_name,
                       const py::object& path_arg, const std::string& flavour,
                       const std::string& frames_spec, const std::string& method,
                       const std::string& camera_link_from_optical, bool camera_frame_is_optical) {
  return InPythonWords("path", [&] {
    const rwhe::Setup setup = ParseSetup(setup_name);
    const std::string path = PathArg(path_arg, "path");
    const rwhe::Rigid x = PoseFromArray(X, "X");
    std::optional<rwhe::Rigid> z;
    if (!Z.is_none()) z = PoseFromArray(Z, "Z");
    if (flavour != "easy_handeye" && flavour != "easy_handeye2") {
      throw rwhe::InputError(
          "flavour: expected 'easy_handeye' (ROS 1, NAME.yaml) or "
          "'easy_handeye2' (ROS 2, NAME.calib), got '" +
          flavour + "'");
    }
    const bool ros2 = flavour == "easy_handeye2";
    if (ros2 && std::filesystem::path(path).extension() != ".calib") {
      throw rwhe::InputError("path: " + path +
                             ": easy_handeye2 loads NAME.calib (from "
                             "~/.ros2/easy_handeye2/calibrations/): give a .calib file");
    }
    const std::string name = rwhe::RosCalibrationName("path:", path);
    rwhe::RosFrames frames = rwhe::ParseRosFrames(frames_spec);
    std::string text;
    for (const std::string& note :
         rwhe::SetCameraFrame(&frames, camera_link_from_optical, camera_frame_is_optical)) {
      text += "# " + note + "\n";
    }
    rwhe::CheckOutputPath("path", path);
    const std::string file =
        ros2 ? rwhe::EasyHandeye2Calib(x, setup, frames, method, name)
             : rwhe::EasyHandeyeYaml(x, z ? &*z : nullptr, setup, frames, method, name);
    rwhe::WriteFileAtomically(path, file);
    text += rwhe::RosPublishLines(rwhe::HandEyeTransform(x, setup, frames));
    if (z) text += rwhe::RosPublishLines(rwhe::RobotWorldTransform(*z, setup, frames));
    return text;
  });
}

py::list MethodsPy() {
  py::list out;
  for (const std::string& name : rwhe::SolverRegistry().Names()) {
    const rwhe::SolverTraits t = rwhe::SolverRegistry().Create(name)->Traits();
    out.append(py::dict("name"_a = name, "formulation"_a = rwhe::FormulationName(t.formulation),
                        "needs_pixels"_a = t.needs_pixels,
                        "needs_initial_guess"_a = t.needs_initial_guess,
                        "estimates_base_from_target"_a = t.estimates_base_from_target,
                        "min_views"_a = t.min_views, "default_init"_a = t.default_init));
  }
  return out;
}

}  // namespace

PYBIND11_MODULE(_rwhe, m) {
  m.doc() = "rwhe's C++ library (robot-world / hand-eye calibration); use the package rwhe";
  // Subclass of ValueError: `except ValueError` catches it too.
  py::register_exception<rwhe::InputError>(m, "InputError", PyExc_ValueError);
  m.attr("__version__") = rwhe::Version();

  m.def("_python_words", &PythonWords, "text"_a, "manifest_arg"_a,
        "The library's message `text` with its flags as the arguments' names (for the tests).");
  m.def("_write_ros", &WriteRosPy, "X"_a, "Z"_a, "setup"_a, "path"_a, "flavour"_a, "frames"_a,
        "method"_a, "camera_link_from_optical"_a, "camera_frame_is_optical"_a,
        "The file of rwhe.write_ros for the transforms X and Z (None) of `method`; returns the "
        "static_transform_publisher and URDF lines.");
  m.def("builtin_plugins_loaded", &rwhe::BuiltinPluginsLoaded,
        "True when every built-in solver and detector is registered (librwhe_plugins).");
  m.def("methods", &MethodsPy,
        "The registered methods: a list of dicts with name, formulation ('AXXB' or 'AXZB'), "
        "needs_pixels, needs_initial_guess, estimates_base_from_target, min_views, "
        "default_init.");
  m.def(
      "detectors", [] { return rwhe::DetectorRegistry().Names(); },
      "The registered board detectors' names.");
  m.def("load_dataset", &LoadDatasetPy, "path"_a,
        "Reads a dataset manifest (dataset.yaml, or its folder) as a dict: name, setup, "
        "X_name, Z_name, num_views, view_names, base_from_tool (N, 4, 4), cam_from_target "
        "(N, 4, 4) or None, image_files, image_size, board, camera, ground_truth ({'X', 'Z'} "
        "or None). Raises rwhe.InputError naming the file and the field.");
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
  m.def("calibrate_poses", &CalibratePoses, "base_from_tool"_a, "cam_from_target"_a, py::kw_only(),
        "setup"_a = "eye_in_hand", "methods"_a = py::none(), "ground_truth"_a = py::none(),
        "holdout"_a = true, "folds"_a = 10, "threads"_a = 0, "keep_all_views"_a = false,
        "init"_a = rwhe::RunOptions().init,
        "max_iterations"_a = rwhe::SolverOptions().max_iterations, "report"_a = py::none(),
        "accept_inconsistent"_a = false, "progress"_a = py::none(),
        R"(Calibrates from robot and camera poses alone, without pixels.

base_from_tool, cam_from_target: (N, 4, 4) array-likes, metres, one pair per
view in the same order: the robot's tool pose and the board's pose in the
camera. setup="eye_in_hand" (camera on the tool): X = tool_from_cam,
Z = base_from_target. setup="eye_to_hand" (camera fixed, board on the tool):
X = base_from_cam, Z = tool_from_target, with base_from_tool still the
robot's own poses. ground_truth=(X, Z) adds the errors against it. The same
checks and options as calibrate(); the methods that need board corners are
"skipped". report: a folder for report.html, as for calibrate(). progress:
as for calibrate(). Returns a dict (see help(rwhe)); raises rwhe.InputError
on bad input (shapes, NaN or non-rigid matrices, counts that differ).)");
  m.def(
      "plan",
      [](const py::object& manifest, const py::object& views, const py::object& next,
         const py::object& pixel_sigma, const py::object& robot_noise,
         const py::object& min_distance, const py::object& max_distance,
         const py::object& max_tilt_deg, const py::object& max_roll_deg,
         const py::object& edge_margin, const py::object& workspace, const py::object& seed,
         const py::object& candidates, const py::object& length, const py::object& out,
         const py::object& pose_format) {
        py::dict reach("min_distance"_a = min_distance, "max_distance"_a = max_distance,
                       "max_tilt_deg"_a = max_tilt_deg, "max_roll_deg"_a = max_roll_deg,
                       "edge_margin"_a = edge_margin);
        return PlanPy(manifest, views, next, pixel_sigma, robot_noise, reach, workspace, seed,
                      candidates, length, out, pose_format);
      },
      "manifest"_a, py::kw_only(), "views"_a = 10, "next"_a = py::none(), "pixel_sigma"_a = 0.5,
      "robot_noise"_a = "study", "min_distance"_a = py::none(), "max_distance"_a = py::none(),
      "max_tilt_deg"_a = py::none(), "max_roll_deg"_a = py::none(), "edge_margin"_a = py::none(),
      "workspace"_a = py::none(), "seed"_a = 1, "candidates"_a = rwhe::PlanOptions().candidates,
      "length"_a = 0.0, "out"_a = py::none(), "pose_format"_a = "matrix4x4_rowmajor",
      R"(Plans robot poses for a calibration, as tools/plan does.

manifest: dataset.yaml (or its folder): its setup, board and camera (its
camera: block, else calibrated from its images) and a rough X and Z (its
ground_truth, else its calibration). views: how many poses to plan; next=K
instead gives the K poses to add to the dataset's own views. The reach is
make_dataset's (min_distance, max_distance m, max_tilt_deg, max_roll_deg,
edge_margin px; None: its default), with workspace=(xmin, ymin, zmin, xmax,
ymax, zmax) a box for the tool's position (base frame, m). The noise planned
for: pixel_sigma px and robot_noise 'study' or 'none'. The criterion: X's
translation variance, plus its rotation variance times length**2 (m).
out: also write the poses (base_from_tool, path order) as a pose file in
pose_format. Returns a dict: base_from_tool and cam_from_target (N, 4, 4),
predicted_sigma {'X', 'Z'} (rotation_deg, translation_mm), criterion_m2,
advice (the pose advice's lines), x_and_z_from, and path_m and candidates
(a plan) or before and after_each (next=K). Ctrl-C stops it (KeyboardInterrupt).
Raises rwhe.InputError on bad input.)");
}
