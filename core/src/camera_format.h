// What the camera file readers share (internal to core/src): the accepted
// formats for messages, a reader that names the file and the field in every
// failure, and the checks every format makes.
#pragma once

#include <cctype>
#include <charconv>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "rwhe/camera.h"
#include "rwhe/camera_file.h"
#include "rwhe/errors.h"

namespace rwhe {
namespace camera_file {

inline constexpr const char* kAccepted =
    "accepted formats: OpenCV FileStorage YAML or XML (camera_matrix, distortion_coefficients, "
    "image_width, image_height, as OpenCV's calibration sample writes them); ROS "
    "camera_calibration / camera_info YAML (camera_matrix: {rows, cols, data} or K: [9 numbers], "
    "distortion_model, distortion_coefficients or D); ViSP camera XML (<root><camera>... as "
    "vpXmlParserCamera::save writes it)";

// The names of the fields of one format, for messages.
struct Fields {
  std::string matrix;  // the 3x3 camera matrix (or its parts)
  std::string fx, fy;
  std::string dist;
  std::string width, height;
};

// Reports problems in one camera file, always naming the file (and the field).
class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void Fail(const std::string& field, const std::string& what) const {
    throw InputError(path_ + ": field '" + field + "': " + what);
  }
  [[noreturn]] void FailFile(const std::string& what) const {
    throw InputError(path_ + ": " + what);
  }

  // A finite number written in full (surrounding blanks allowed), else Fail.
  double Number(const std::string& raw, const std::string& field) const {
    const size_t b = raw.find_first_not_of(" \t\r\n");
    const size_t e = raw.find_last_not_of(" \t\r\n");
    const std::string text = b == std::string::npos ? "" : raw.substr(b, e - b + 1);
    const char* first = text.c_str();
    if (!text.empty() && text[0] == '+') ++first;  // from_chars takes no '+'
    double v = 0;
    const auto [end, ec] = std::from_chars(first, text.c_str() + text.size(), v);
    std::string lower = text;
    for (char& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (lower == ".nan" || lower == ".inf" || lower == "-.inf" || lower == "+.inf") {
      Fail(field, "expected a finite number, got '" + text + "'");  // YAML's spellings
    }
    if (text.empty() || ec != std::errc() || end != text.c_str() + text.size()) {
      Fail(field, "expected a number, got '" + text + "'");
    }
    if (!std::isfinite(v)) Fail(field, "expected a finite number, got '" + text + "'");
    return v;
  }

  // An image size: a whole number >= 0 (0: not given).
  int Size(double v, const std::string& field) const {
    if (!std::isfinite(v) || v != std::floor(v) || v < 0 || v > 1e6) {
      std::ostringstream s;
      s << "expected the image size in pixels (a whole number >= 0), got " << v;
      Fail(field, s.str());
    }
    return static_cast<int>(v);
  }

  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

std::string Str(double v);

std::string Factor(double v);

// "3x3 matrix (9 numbers), got 3x2 (6 numbers)"
std::string MatrixShapeError(int rows, int cols, size_t n);

// The checks every format shares, each naming the format's own field; then
// Camera::CheckModel for anything left (with a size of 1 where the file gives
// none, as width/height 0 mean "not given" here).
void Validate(const Reader& rd, const Fields& f, const Camera& cam);

void NoteSize(KnownCamera* kc, const Fields& f);

// Camera files come from OpenCV, ROS and ViSP tools that write keys of
// their own (calibration_time, rectification_matrix, ...), so an unknown
// key is no error in itself; one that is a near miss of a key read here and
// not one of the format's own is a typo that would silently drop what it
// holds (distortion_coeficients: no distortion), and is refused.
void CheckNearMisses(const Reader& rd, const std::vector<std::string>& keys,
                     const std::vector<std::string>& read,
                     const std::vector<std::string>& format_keys);

// The first key given twice in `keys`, or "".
std::string Repeated(const std::vector<std::string>& keys);

}  // namespace camera_file
}  // namespace rwhe
