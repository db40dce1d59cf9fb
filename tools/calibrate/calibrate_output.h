// What calibrate prints and writes besides its JSON (rwhe/calibration_json.h):
// the comparison table, the recommendation, the verdict and the ROS files.
#pragma once

#include <string>
#include <vector>

#include "rwhe/calibration.h"
#include "rwhe/dataset.h"
#include "rwhe/pipeline.h"
#include "rwhe/recommend.h"
#include "rwhe/ros_export.h"
#include "rwhe/verdict.h"

namespace rwhe_calibrate {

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
// calibrate's stdout: the dataset line, its warnings, dropped and corrected
// views, the table, the recommendation, the verdict and the pose advice.
void PrintCalibration(const rwhe::Dataset& dataset, const rwhe::Calibration& calibration,
                      const rwhe::Verdict& verdict);
// --ros, --ros2: writes easy_handeye's YAML (ros_path) and easy_handeye2's
// .calib (ros2_path), either may be empty, of `method`'s result (the
// recommended one when empty) and prints the static_transform_publisher
// commands and the URDF joint of X (and of Z) on stdout. Throws InputError
// when that method has no result to export.
void WriteRos(const std::string& ros_path, const std::string& ros2_path, const std::string& method,
              const std::vector<rwhe::MethodResult>& results, const rwhe::Recommendation& rec,
              rwhe::Setup setup, const rwhe::RosFrames& frames);

}  // namespace rwhe_calibrate
