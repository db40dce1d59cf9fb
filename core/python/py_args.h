// Reading the Python module's arguments (each checked, InputError naming
// the argument otherwise) and saying the library's messages in the
// arguments' words (PythonWords): what every binding file shares.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/rigid.h"

namespace rwhe_py {

namespace py = pybind11;

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// The type of a Python object, for messages: "str", "float", "NoneType".
std::string TypeName(const py::handle& obj);
// An int argument (a Python or numpy integer, not a bool or a float).
int IntArg(const py::handle& obj, const std::string& what);
// True or False (or a numpy bool): a string such as "no" would otherwise
// count as true.
bool BoolArg(const py::handle& obj, const std::string& what);
// A finite number (int or float, not a bool).
double DoubleArg(const py::handle& obj, const std::string& what);
std::string StrArg(const py::handle& obj, const std::string& what, const std::string& expected);
// A str or os.PathLike argument as a path.
std::string PathArg(const py::handle& obj, const std::string& what);
// threads=: 0 is all cores.
int Threads(const py::object& arg);
// "eye_in_hand" or "eye_to_hand".
rwhe::Setup ParseSetup(const std::string& setup);
// A (N, 4, 4) array-like of rigid transforms (the index of a bad matrix
// named), and one 4x4.
std::vector<rwhe::Rigid> PosesFromArray(const py::handle& obj, const std::string& what);
rwhe::Rigid PoseFromArray(const py::handle& obj, const std::string& what);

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
std::string PythonWords(std::string text, const std::string& manifest_arg);

// Runs `body`, its InputErrors in Python words.
template <typename Body>
auto InPythonWords(const std::string& manifest_arg, Body body) -> decltype(body()) {
  try {
    return body();
  } catch (const rwhe::InputError& e) {
    throw rwhe::InputError(PythonWords(e.what(), manifest_arg));
  }
}

}  // namespace rwhe_py
