#include "py_args.h"

#include <algorithm>
#include <cmath>
#include <regex>
#include <thread>

namespace rwhe_py {

using namespace pybind11::literals;

std::string TypeName(const py::handle& obj) {
  return py::str(py::type::of(obj).attr("__name__")).cast<std::string>();
}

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

bool BoolArg(const py::handle& obj, const std::string& what) {
  if (py::isinstance<py::bool_>(obj)) return obj.cast<bool>();
  if (TypeName(obj) == "bool_" || TypeName(obj) == "bool") return PyObject_IsTrue(obj.ptr()) == 1;
  throw rwhe::InputError(what + ": expected True or False, got " + TypeName(obj) + " " +
                         std::string(py::repr(obj)).substr(0, 80));
}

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

// A str or os.PathLike argument as a path; InputError naming `what` otherwise.
std::string PathArg(const py::handle& obj, const std::string& what) {
  try {
    return py::str(py::module_::import("os").attr("fspath")(obj)).cast<std::string>();
  } catch (py::error_already_set&) {
    throw rwhe::InputError(what + ": expected a path (str or os.PathLike), got " + TypeName(obj));
  }
}

int Threads(const py::object& arg) {
  const int threads = IntArg(arg, "threads");
  if (threads < 0)
    throw rwhe::InputError("threads: expected 0 (all cores) or more, got " +
                           std::to_string(threads));
  if (threads == 0) return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return threads;
}

rwhe::Setup ParseSetup(const std::string& setup) {
  if (setup == "eye_in_hand") return rwhe::Setup::kEyeInHand;
  if (setup == "eye_to_hand") return rwhe::Setup::kEyeToHand;
  throw rwhe::InputError(
      "setup: expected 'eye_in_hand' (camera on the tool) or 'eye_to_hand' "
      "(camera fixed, board on the tool), got '" +
      setup + "'");
}

namespace {

// Rotation rows of a rigid matrix may be this far from orthonormal, as in a
// pose file (rwhe::ReadPoseFile); accepted ones are re-orthonormalised.
constexpr double kRigidTolerance = 1e-3;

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

}  // namespace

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

}  // namespace rwhe_py
