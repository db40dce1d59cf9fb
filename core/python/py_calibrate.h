// calibrate() and calibrate_poses(): their shared arguments read into one
// rwhe::CalibrationSettings (rwhe/calibration_settings.h, the structure
// tools/calibrate's flags fill too), the pipeline run watched, and its
// Calibration as the result dict, built from the library's JSON of it
// (rwhe/calibration_json.h).
#pragma once

#include <pybind11/pybind11.h>

#include <string>

#include "rwhe/calibration_settings.h"
#include "rwhe/dataset.h"

namespace rwhe_py {

namespace py = pybind11;

struct PyCalibration {
  rwhe::CalibrationSettings settings;
  std::string report_dir;  // "": no report
};

// The arguments calibrate() and calibrate_poses() share, checked in this
// order (InputError naming the first that is wrong).
PyCalibration ReadCalibrationArgs(const py::object& methods, const py::object& holdout,
                                  const py::object& folds, const py::object& threads,
                                  const py::object& keep_all_views, const py::object& init,
                                  const py::object& max_iterations,
                                  const py::object& accept_inconsistent, const py::object& report);

// The pipeline after loading, as tools/calibrate runs it (CalibrateDataset
// and the report), watched with `progress`; then everything as a dict.
py::dict RunPipeline(const rwhe::Dataset& dataset, const PyCalibration& o,
                     const py::object& progress);

// Defines calibrate() and calibrate_poses() (py_poses.cc) in the module.
void DefineCalibrate(py::module_& m);
void DefineCalibratePoses(py::module_& m);

}  // namespace rwhe_py
