// Values crossing into Python: matrices and vectors as numpy float64
// arrays, the library's JSON (rwhe/calibration_json.h, the one serialiser
// of a calibration) as Python objects, and a loaded dataset as a dict.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/problem.h"
#include "rwhe/rigid.h"

namespace rwhe_py {

namespace py = pybind11;

py::array_t<double> MatrixArray(const rwhe::Mat4& m);
py::object RigidArray(const rwhe::Rigid& t);
// (N, 4, 4).
py::array_t<double> PoseStack(const std::vector<rwhe::Rigid>& poses);
py::array_t<double> VectorArray(const std::vector<double>& v);

// A JSON value as Python: null None, numbers int or float (NaN kept),
// objects dicts, arrays of numbers (or of equal rows of numbers) numpy
// float64 arrays, other arrays lists (an empty array a list).
py::object FromJson(const nlohmann::json& j);
// A JSON object as a dict with its keys in the order given (those of `keys`
// it has; nlohmann's objects sort theirs), each value FromJson.
py::dict DictFromJson(const nlohmann::json& j, const std::vector<const char*>& keys);
// A JSON array of numbers as a 1-D numpy array, also when empty.
py::array_t<double> ArrayFromJson(const nlohmann::json& j);
// A covariance's 1-sigma from rwhe::CovarianceJson, labelled with its units:
// {"rotation_deg": [rx ry rz] about the estimate's own axes,
// "translation_mm": [tx ty tz] in the parent frame}.
py::dict SigmaFromJson(const nlohmann::json& covariance);
// The same of a covariance.
py::dict SigmaDict(const rwhe::Mat6& covariance);

py::dict CameraDict(const rwhe::Camera& c);
// {"X", "Z"} and the same under the setup's names, or None.
py::object TruthDict(const std::optional<rwhe::GroundTruth>& truth, rwhe::Setup setup);
// load_dataset's dict.
py::dict DatasetDict(const rwhe::Dataset& d);

}  // namespace rwhe_py
