// ReadRos (camera_ros.h): ROS camera_info / camera_calibration YAML files.
#include "camera_ros.h"

#include <vector>

#include "yaml_keys.h"

namespace rwhe {
namespace camera_file {

namespace {

double YamlNumber(const Reader& rd, const YAML::Node& n, const std::string& field) {
  if (!n.IsScalar()) rd.Fail(field, "expected a number");
  return rd.Number(n.Scalar(), field);
}

std::vector<double> YamlNumbers(const Reader& rd, const YAML::Node& n, const std::string& field) {
  if (!n.IsSequence()) rd.Fail(field, "expected a list of numbers [a, b, ...]");
  std::vector<double> v;
  for (size_t i = 0; i < n.size(); ++i) {
    v.push_back(YamlNumber(rd, n[i], field + "[" + std::to_string(i) + "]"));
  }
  return v;
}

// {rows, cols, data} or a plain list; rows/cols out, -1 where not given.
std::vector<double> RosMatrix(const Reader& rd, const YAML::Node& n, const std::string& field,
                              int* rows, int* cols) {
  if (n.IsSequence()) {
    std::vector<double> v = YamlNumbers(rd, n, field);
    *rows = *cols = -1;  // shape not given
    return v;
  }
  if (!n.IsMap() || !n["data"]) rd.Fail(field, "expected {rows: R, cols: C, data: [...]}");
  std::vector<double> v = YamlNumbers(rd, n["data"], field + ".data");
  *rows = n["rows"] ? rd.Size(YamlNumber(rd, n["rows"], field + ".rows"), field + ".rows") : -1;
  *cols = n["cols"] ? rd.Size(YamlNumber(rd, n["cols"], field + ".cols"), field + ".cols") : -1;
  if (*rows >= 0 && *cols >= 0 && size_t(*rows) * size_t(*cols) != v.size()) {
    rd.Fail(field, "rows x cols = " + std::to_string(*rows) + "x" + std::to_string(*cols) +
                       " does not match the " + std::to_string(v.size()) + " numbers of data");
  }
  return v;
}

int YamlSize(const Reader& rd, const YAML::Node& map, const std::string& key) {
  const YAML::Node n = map[key];
  if (!n || n.IsNull()) return 0;
  return rd.Size(YamlNumber(rd, n, key), key);
}

}  // namespace

KnownCamera ReadRos(const Reader& rd, const YAML::Node& root) {
  KnownCamera kc;
  kc.format = "ros";
  if (const std::string dup = yaml_keys::FindDuplicateKey(root); !dup.empty()) rd.FailFile(dup);
  std::vector<std::string> keys;
  for (const auto& kv : root) {
    if (!kv.first.IsScalar()) rd.FailFile("a key must be a plain name, not a list or mapping");
    keys.push_back(kv.first.Scalar());
  }
  CheckNearMisses(rd, keys,
                  {"camera_matrix", "distortion_coefficients", "distortion_model", "image_width",
                   "image_height", "K", "D", "k", "d", "width", "height"},
                  // The rest of camera_calibration_parsers' file and of CameraInfo.
                  {"camera_name", "rectification_matrix", "projection_matrix", "header", "R", "P",
                   "r", "p", "binning_x", "binning_y", "roi"});
  // Two layouts: camera_calibration_parsers' file (camera_matrix: {rows,
  // cols, data}, image_width) and the camera_info message (K, D, width; ROS 2
  // spells them k, d).
  const bool calib = bool(root["camera_matrix"]);
  const std::string kkey = calib ? "camera_matrix" : (root["K"] ? "K" : "k");
  const std::string dkey = calib ? "distortion_coefficients" : (root["D"] ? "D" : "d");
  const Fields f{
      kkey, kkey, kkey, dkey, calib ? "image_width" : "width", calib ? "image_height" : "height"};

  int rows = 0, cols = 0;
  const std::vector<double> k = RosMatrix(rd, root[kkey], kkey, &rows, &cols);
  if (rows >= 0 && (rows != 3 || cols != 3)) rd.Fail(kkey, MatrixShapeError(rows, cols, k.size()));
  if (k.size() != 9) {
    rd.Fail(kkey, "expected a 3x3 matrix (9 numbers, row by row), got " + std::to_string(k.size()) +
                      " numbers");
  }
  for (int i = 0; i < 9; ++i) kc.camera.K(i / 3, i % 3) = k[i];

  if (root[dkey] && !root[dkey].IsNull()) {
    kc.camera.dist = RosMatrix(rd, root[dkey], dkey, &rows, &cols);
    if (rows > 1 && cols > 1) {
      rd.Fail(dkey, "expected 1xN or Nx1 coefficients, got " + std::to_string(rows) + "x" +
                        std::to_string(cols));
    }
  }
  const size_t n = kc.camera.dist.size();
  const YAML::Node model_node = root["distortion_model"];
  const std::string model =
      model_node && model_node.IsScalar() ? model_node.Scalar() : std::string();
  if (model == "plumb_bob") {
    if (n != 0 && n != 5) {
      rd.Fail(dkey, "distortion_model plumb_bob takes 5 coefficients (k1 k2 p1 p2 k3), got " +
                        std::to_string(n));
    }
  } else if (model == "rational_polynomial") {
    if (n != 0 && n != 8) {
      rd.Fail(dkey,
              "distortion_model rational_polynomial takes 8 coefficients (k1 k2 p1 p2 k3 k4 k5 "
              "k6), got " +
                  std::to_string(n));
    }
  } else if (model == "equidistant" || model == "fisheye" || model == "kannala_brandt") {
    rd.Fail("distortion_model",
            "'" + model +
                "' (fisheye, Kannala-Brandt) is not supported: rwhe's camera is the pinhole "
                "model with OpenCV's distortion; calibrate the camera with plumb_bob (5 "
                "coefficients) or rational_polynomial (8)");
  } else if (!model.empty()) {
    rd.Fail("distortion_model", "'" + model +
                                    "' is not supported; expected plumb_bob (5 coefficients) or "
                                    "rational_polynomial (8)");
  } else if (n != 0) {
    kc.notes.push_back("no distortion_model: the " + std::to_string(n) +
                       " coefficients taken in OpenCV's order (k1 k2 p1 p2 [k3 [k4 k5 k6]])");
  }
  if (n == 0) kc.notes.push_back("no distortion coefficients: no lens distortion assumed");

  kc.camera.width = YamlSize(rd, root, f.width);
  kc.camera.height = YamlSize(rd, root, f.height);
  Validate(rd, f, kc.camera);
  NoteSize(&kc, f);
  if (root["camera_name"] && root["camera_name"].IsScalar()) {
    kc.notes.push_back("camera_name '" + root["camera_name"].Scalar() + "'");
  }
  return kc;
}

}  // namespace camera_file
}  // namespace rwhe
