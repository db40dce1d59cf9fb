// The checks every camera file format shares (camera_format.h).
#include "camera_format.h"

#include <algorithm>

#include "yaml_keys.h"

namespace rwhe {
namespace camera_file {

std::string Str(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

std::string Factor(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

// "3x3 matrix (9 numbers), got 3x2 (6 numbers)"
std::string MatrixShapeError(int rows, int cols, size_t n) {
  return "expected a 3x3 matrix (9 numbers) [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], got " +
         std::to_string(rows) + "x" + std::to_string(cols) + " (" + std::to_string(n) + " numbers)";
}

// The checks every format shares, each naming the format's own field; then
// Camera::CheckModel for anything left (with a size of 1 where the file gives
// none, as width/height 0 mean "not given" here).
void Validate(const Reader& rd, const Fields& f, const Camera& cam) {
  if (!cam.K.allFinite()) rd.Fail(f.matrix, "expected finite numbers");
  if (!(cam.fx() > 0)) rd.Fail(f.fx, "the focal length must be positive, got " + Str(cam.fx()));
  if (!(cam.fy() > 0)) rd.Fail(f.fy, "the focal length must be positive, got " + Str(cam.fy()));
  if (cam.K(1, 0) != 0 || cam.K(2, 0) != 0 || cam.K(2, 1) != 0 || cam.K(2, 2) != 1) {
    rd.Fail(f.matrix, "expected [[fx, s, cx], [0, fy, cy], [0, 0, 1]], got a lower part " +
                          Str(cam.K(1, 0)) + ", " + Str(cam.K(2, 0)) + ", " + Str(cam.K(2, 1)) +
                          ", " + Str(cam.K(2, 2)));
  }
  const size_t n = cam.dist.size();
  if (n != 0 && n != 4 && n != 5 && n != 8) {
    rd.Fail(f.dist,
            "expected 0, 4, 5 or 8 distortion coefficients in OpenCV's order (k1 k2 p1 p2 [k3 "
            "[k4 k5 k6]]), got " +
                std::to_string(n));
  }
  for (double c : cam.dist) {
    if (!std::isfinite(c)) rd.Fail(f.dist, "expected finite numbers, got " + Str(c));
  }
  if (cam.width < 0) rd.Fail(f.width, "must be >= 0");
  if (cam.height < 0) rd.Fail(f.height, "must be >= 0");
  Camera sized = cam;
  if (sized.width == 0) sized.width = 1;
  if (sized.height == 0) sized.height = 1;
  if (const std::string why = sized.CheckModel(); !why.empty()) rd.FailFile(why);
  // A file that states its image size: the camera must be one of such images.
  if (cam.width > 0 && cam.height > 0) {
    bool in_dist = false;
    if (const std::string why = cam.CheckImage(&in_dist); !why.empty()) {
      rd.Fail(in_dist ? f.dist : f.matrix, why);
    }
  }
}

void NoteSize(KnownCamera* kc, const Fields& f) {
  if (kc->camera.width == 0 || kc->camera.height == 0) {
    kc->notes.push_back("image size not given (" + f.width + ", " + f.height +
                        "); width/height left 0");
  }
}

// Camera files come from OpenCV, ROS and ViSP tools that write keys of
// their own (calibration_time, rectification_matrix, ...), so an unknown
// key is no error in itself; one that is a near miss of a key read here and
// not one of the format's own is a typo that would silently drop what it
// holds (distortion_coeficients: no distortion), and is refused.
void CheckNearMisses(const Reader& rd, const std::vector<std::string>& keys,
                     const std::vector<std::string>& read,
                     const std::vector<std::string>& format_keys) {
  for (const std::string& key : keys) {
    if (std::find(read.begin(), read.end(), key) != read.end()) continue;
    if (std::find(format_keys.begin(), format_keys.end(), key) != format_keys.end()) continue;
    const std::string near = yaml_keys::Nearest(key, read);
    if (near.empty()) continue;
    rd.FailFile("unknown key '" + yaml_keys::Printable(key) + "' (did you mean '" + near +
                "'? a misspelt key is not read)");
  }
}

// The first key given twice in `keys`, or "".
std::string Repeated(const std::vector<std::string>& keys) {
  for (size_t i = 0; i < keys.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (keys[i] == keys[j]) return keys[i];
  return "";
}

}  // namespace camera_file
}  // namespace rwhe
