// OpenCV FileStorage camera files, YAML or XML (internal to core/src).
#pragma once

#include <string>

#include "camera_format.h"

namespace rwhe {
namespace camera_file {

// camera_matrix, distortion_coefficients, image_width, image_height as
// OpenCV's calibration sample writes them; `text` is the whole file.
KnownCamera ReadOpenCv(const Reader& rd, const std::string& text);

}  // namespace camera_file
}  // namespace rwhe
