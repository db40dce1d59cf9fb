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
//
// The bindings by job: py_args (reading arguments, PythonWords),
// py_convert (numpy arrays, the library's JSON as Python, datasets),
// py_watch.h (the worker thread, progress and Ctrl-C), py_calibrate
// (calibrate()), py_poses (calibrate_poses()), py_plan (plan()); this file
// defines the module and its small functions.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <filesystem>
#include <optional>
#include <string>

#include "py_args.h"
#include "py_calibrate.h"
#include "py_convert.h"
#include "py_plan.h"
#include "rwhe/dataset.h"
#include "rwhe/detector.h"
#include "rwhe/output_file.h"
#include "rwhe/plugins.h"
#include "rwhe/ros_export.h"
#include "rwhe/solver.h"
#include "rwhe/version.h"

namespace py = pybind11;
using namespace pybind11::literals;
using namespace rwhe_py;

namespace {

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

// write_ros's C++ side (rwhe.write_ros picks the method's X and Z from a
// result): easy_handeye's YAML (flavour "easy_handeye", ROS 1) or
// easy_handeye2's .calib (flavour "easy_handeye2", ROS 2) written to `path`
// by the CLI's own writers (rwhe/ros_export.h); returns the notes on the
// camera frame and the static_transform_publisher and URDF lines for X and Z.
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
  DefineCalibrate(m);
  DefineCalibratePoses(m);
  DefinePlan(m);
}
