// What calibrate prints and writes: the comparison table and the JSON of a
// run.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/pipeline.h"

namespace rwhe_calibrate {

using nlohmann::json;

json MatrixJson(const rwhe::Rigid& t);
json NumberOrNull(double v);
json MetricsJson(const rwhe::Metrics& m);
json Matrix3Json(const rwhe::Mat3& k);
json CameraJson(const rwhe::CameraCalibration& cal);
// One line for the table header: "intrinsics rms 0.0672 px (Zhang's method
// over 30 views; sigma fx 0.41, cx 0.35, cy 0.29 px)".
std::string CameraLine(const rwhe::CameraCalibration& cal);
void PrintTable(const std::vector<rwhe::MethodResult>& results, bool has_truth);
// The whole run: dataset, views (with each method's per-view residuals),
// intrinsics, warnings and every method's result.
json CalibrationJson(const rwhe::Dataset& dataset, const rwhe::PreparedData& data,
                     const std::vector<rwhe::MethodResult>& results);

}  // namespace rwhe_calibrate
