// Known intrinsics: a camera given by the user instead of being estimated
// from the hand-eye views (the manifest's `camera:` block, calibrate
// --intrinsics FILE).
#pragma once

#include <string>
#include <vector>

#include "rwhe/camera.h"

namespace rwhe {

struct KnownCamera {
  Camera camera;                   // width/height 0 when the source does not say
  std::string source;              // for messages: the file, or "<manifest>: camera"
  std::string format;              // "inline" | "opencv" | "ros" | "visp"
  std::vector<std::string> notes;  // what was assumed or converted, for the report
};

// Reads a camera file in any of the formats users have, told apart by
// content: OpenCV FileStorage YAML or XML (camera_matrix,
// distortion_coefficients, image_width, image_height, as OpenCV's
// calibration sample writes them), ROS camera_info / camera_calibration YAML
// (camera_matrix: {rows, cols, data}, distortion_coefficients: {data},
// image_width, image_height) and ViSP's camera XML (vpXmlParserCamera).
// Throws rwhe::InputError naming the file and the field, and how to fix it.
KnownCamera ReadCameraFile(const std::string& path);

}  // namespace rwhe
