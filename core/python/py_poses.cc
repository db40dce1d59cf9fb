// calibrate_poses(): a dataset of poses alone, from numpy arrays, through
// the pipeline of calibrate(); the motion diagnosis' verdict said again for
// its arguments.
#include <pybind11/pybind11.h>

#include <iomanip>
#include <sstream>

#include "py_args.h"
#include "py_calibrate.h"
#include "rwhe/diagnosis.h"
#include "rwhe/pipeline.h"
#include "rwhe/solver.h"

namespace rwhe_py {

using namespace pybind11::literals;

namespace {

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
  const PyCalibration o = ReadCalibrationArgs(methods, holdout, folds, threads, keep_all_views,
                                              init, max_iterations, accept_inconsistent, report);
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

}  // namespace

void DefineCalibratePoses(py::module_& m) {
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
}

}  // namespace rwhe_py
