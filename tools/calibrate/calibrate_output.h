// What calibrate prints and writes: the comparison table and the JSON of a
// run.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/outliers.h"
#include "rwhe/pipeline.h"
#include "rwhe/pose_advice.h"
#include "rwhe/recommend.h"
#include "rwhe/ros_export.h"
#include "rwhe/verdict.h"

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
// The comparison table; `recommended` (an index, -1: none) is starred.
void PrintTable(const std::vector<rwhe::MethodResult>& results, bool has_truth, int recommended);
// The block after the table: the method, its held-out error, X and Z as
// 4x4, translation + quaternion and roll-pitch-yaw, each with its 1-sigma.
void PrintRecommendation(const std::vector<rwhe::MethodResult>& results,
                         const rwhe::Recommendation& rec, const std::string& hand_eye,
                         const std::string& robot_world);
// The whole run: dataset, views (with each method's per-view residuals),
// intrinsics, warnings and every method's result.
json HoldoutJson(const rwhe::HoldoutResult& h);
json UncertaintyJson(const rwhe::Uncertainty& u, const std::string& hand_eye,
                     const std::string& robot_world);
json CalibrationJson(const rwhe::Dataset& dataset, const rwhe::PreparedData& data,
                     const std::vector<rwhe::MethodResult>& results,
                     const rwhe::Recommendation& recommendation,
                     const std::optional<rwhe::ScreenResult>& screen,
                     const rwhe::PoseSetAdvice& advice);
json PoseAdviceJson(const rwhe::PoseSetAdvice& a);
// The verdict (rwhe/verdict.h): grade, limit, headline, reason, next and
// the numbers behind them (null where they do not apply).
json VerdictJson(const rwhe::Verdict& v);
// --ros, --ros2: writes easy_handeye's YAML (ros_path) and easy_handeye2's
// .calib (ros2_path), either may be empty, of `method`'s result (the
// recommended one when empty) and prints the static_transform_publisher
// commands and the URDF joint of X (and of Z) on stdout. Throws InputError
// when that method has no result to export.
void WriteRos(const std::string& ros_path, const std::string& ros2_path, const std::string& method,
              const std::vector<rwhe::MethodResult>& results, const rwhe::Recommendation& rec,
              rwhe::Setup setup, const rwhe::RosFrames& frames);

}  // namespace rwhe_calibrate
