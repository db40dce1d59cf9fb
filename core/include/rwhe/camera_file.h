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
// A file that states its image size is checked at it (Camera::CheckImage).
KnownCamera ReadCameraFile(const std::string& path);

// A known camera against the images it is to be used on: a camera without a
// size takes width x height; one of another size is refused (with, when its
// K scaled to this size would be a camera of these images, the factor);
// then Camera::CheckImage. Returns "" or the reason, to follow the camera's
// source in a message; *distortion tells whether the distortion is at fault.
std::string FitKnownCameraToImages(KnownCamera* kc, int width, int height,
                                   bool* distortion = nullptr);

}  // namespace rwhe
