// rwhe.plan (py_plan.cc): tools/plan's plan of robot poses for a dataset.
#pragma once

#include <pybind11/pybind11.h>

namespace rwhe_py {

void DefinePlan(pybind11::module_& m);

}  // namespace rwhe_py
