// ROS camera_info / camera_calibration YAML camera files (internal to
// core/src).
#pragma once

#include <yaml-cpp/yaml.h>

#include "camera_format.h"

namespace rwhe {
namespace camera_file {

// camera_matrix: {rows, cols, data} or K: [9 numbers], distortion_model,
// distortion_coefficients or D, image_width, image_height.
KnownCamera ReadRos(const Reader& rd, const YAML::Node& root);

}  // namespace camera_file
}  // namespace rwhe
