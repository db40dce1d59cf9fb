// ReadCameraFile: known intrinsics from OpenCV FileStorage (YAML/XML), ROS
// camera_info / camera_calibration YAML and ViSP's camera XML, told apart by
// content. Every failure is an InputError naming the file and the field.
#include "rwhe/camera_file.h"

#include <tinyxml2.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <sstream>

#include "rwhe/errors.h"
#include "yaml_keys.h"

namespace rwhe {

namespace {

constexpr const char* kAccepted =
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

// ---------------------------------------------------------------- OpenCV

int CvSize(const Reader& rd, const cv::FileNode& n, const std::string& field) {
  if (n.empty() || n.isNone()) return 0;
  if (!n.isInt() && !n.isReal()) rd.Fail(field, "expected a whole number of pixels");
  return rd.Size(n.real(), field);
}

// A numeric matrix node (!!opencv-matrix / <... type_id="opencv-matrix">) or
// a plain sequence of numbers (rows = 1).
cv::Mat CvMatrix(const Reader& rd, const cv::FileNode& n, const std::string& field) {
  cv::Mat m;
  if (n.isSeq()) {
    std::vector<double> v;
    for (const cv::FileNode& e : n) {
      if (!e.isInt() && !e.isReal()) rd.Fail(field, "expected numbers");
      v.push_back(e.real());
    }
    return cv::Mat(v, true).t();
  }
  if (!n.isMap()) {
    rd.Fail(field,
            "expected an !!opencv-matrix (rows, cols, dt, data), as cv::FileStorage "
            "writes a cv::Mat");
  }
  // rows and cols first: a damaged file's huge size would otherwise be
  // allocated before the data are found to be short (a fuzz finding: 16 GB).
  const auto small = [](const cv::FileNode& x) {
    return x.isInt() && static_cast<int>(x) >= 1 && static_cast<int>(x) <= 100;
  };
  if (!small(n["rows"]) || !small(n["cols"])) {
    rd.Fail(field, "the !!opencv-matrix's rows and cols must be whole numbers from 1 to 100");
  }
  try {
    n >> m;
  } catch (const cv::Exception& e) {
    rd.Fail(field, "malformed !!opencv-matrix (rows x cols must match the data): " + e.err);
  }
  if (m.empty()) {
    rd.Fail(field,
            "expected an !!opencv-matrix (rows, cols, dt, data), as cv::FileStorage "
            "writes a cv::Mat");
  }
  if (m.channels() != 1) rd.Fail(field, "expected a one-channel matrix");
  m.convertTo(m, CV_64F);
  return m;
}

KnownCamera ReadOpenCvStorage(const Reader& rd, const std::string& text);

// FileStorage asserts (throws cv::Exception) on shapes it does not expect,
// e.g. fs["key"] on a document that is a list, and its parser can throw
// std::length_error: one InputError for all.
KnownCamera ReadOpenCv(const Reader& rd, const std::string& text) {
  try {
    return ReadOpenCvStorage(rd, text);
  } catch (const InputError&) {
    throw;
  } catch (const cv::Exception& e) {
    rd.FailFile("not a readable OpenCV FileStorage camera file (" + e.err + "); " + kAccepted);
  } catch (const std::exception& e) {
    // OpenCV 4.6's parser lets std::length_error out of some damaged files.
    rd.FailFile(std::string("not a readable OpenCV FileStorage camera file (its parser failed: ") +
                e.what() + "); " + kAccepted);
  }
}

// OpenCV 4.6's YAML parser loops forever once its first document has ended
// and what follows starts with '-' but not "---" (a fuzz finding): text after a
// '...' line, or a line indented less than the top-level keys, which ends the
// document early. A camera file is one document whose top-level keys line up;
// the rest is refused here, by line, before FileStorage sees it.
void CheckOneYamlDocument(const Reader& rd, const std::string& text) {
  std::istringstream in(text);
  std::string line;
  int number = 0, first = 0, end = 0;
  size_t indent = std::string::npos;
  while (std::getline(in, line)) {
    ++number;
    const size_t b = line.find_first_not_of(' ');
    if (b == std::string::npos || line[b] == '#' || line[b] == '\r') continue;
    const std::string at = "line " + std::to_string(number) + ": ";
    if (indent == std::string::npos) {
      if (line[b] == '%' || line.compare(b, 3, "---") == 0) continue;  // directive, start
      indent = b;
      first = number;
      continue;
    }
    if (end != 0) {
      rd.FailFile(at + "text after the end of the document ('...' on line " + std::to_string(end) +
                  "); a camera file holds one YAML document");
    }
    if (line.compare(b, 3, "...") == 0) {
      end = number;
    } else if (line.compare(b, 3, "---") == 0) {
      rd.FailFile(at + "a second YAML document ('---'); a camera file holds one");
    } else if (b < indent) {
      rd.FailFile(at + "indented less than line " + std::to_string(first) +
                  ", where the top-level keys begin; indent every top-level key alike");
    }
  }
}

KnownCamera ReadOpenCvStorage(const Reader& rd, const std::string& text) {
  const size_t start = text.find_first_not_of(" \t\r\n");
  if (start != std::string::npos && text[start] != '<' && text[start] != '{') {
    CheckOneYamlDocument(rd, text);
  }
  const Fields f{"camera_matrix",           "camera_matrix", "camera_matrix",
                 "distortion_coefficients", "image_width",   "image_height"};
  KnownCamera kc;
  kc.format = "opencv";
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  } catch (const cv::Exception& e) {
    rd.FailFile("not a readable OpenCV FileStorage file: " + e.err);
  }
  if (!fs.isOpened()) rd.FailFile("not a readable OpenCV FileStorage file");
  if (!fs.root().isMap()) {
    rd.FailFile(
        "expected keys at the top level (camera_matrix: ..., distortion_coefficients: "
        "...), as cv::FileStorage writes them");
  }
  // FileStorage, like yaml-cpp, keeps the first of two equal keys silently.
  std::vector<std::string> keys;
  if (fs.root().isMap()) keys = fs.root().keys();
  if (const std::string dup = Repeated(keys); !dup.empty()) {
    rd.FailFile("duplicate key '" + yaml_keys::Printable(dup) +
                "': only one of them would be read; remove or rename one");
  }
  CheckNearMisses(
      rd, keys, {"camera_matrix", "distortion_coefficients", "image_width", "image_height"},
      // What OpenCV's calibration sample (and its fisheye variant) writes besides.
      {"calibration_time", "calibration_Time", "nr_of_frames", "nframes", "board_width",
       "board_height", "square_size", "marker_size", "aspectRatio", "flags", "flagValue",
       "fisheye_model", "avg_reprojection_error", "per_view_reprojection_errors",
       "extrinsic_parameters", "image_points", "grid_points", "nr_of_frames"});

  const cv::FileNode kn = fs["camera_matrix"];
  if (kn.empty() || kn.isNone()) {
    rd.Fail("camera_matrix",
            "missing; expected the 3x3 camera matrix as OpenCV's calibration "
            "sample writes it (fs << \"camera_matrix\" << K)");
  }
  const cv::Mat k = CvMatrix(rd, kn, "camera_matrix");
  if (k.rows != 3 || k.cols != 3)
    rd.Fail("camera_matrix", MatrixShapeError(k.rows, k.cols, k.total()));
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) kc.camera.K(r, c) = k.at<double>(r, c);

  const cv::FileNode dn = fs["distortion_coefficients"];
  if (dn.empty() || dn.isNone()) {
    kc.notes.push_back("no distortion_coefficients: no lens distortion assumed");
  } else {
    const cv::Mat d = CvMatrix(rd, dn, "distortion_coefficients");
    if (d.rows != 1 && d.cols != 1) {
      rd.Fail("distortion_coefficients", "expected a 1xN or Nx1 matrix, got " +
                                             std::to_string(d.rows) + "x" + std::to_string(d.cols));
    }
    for (size_t i = 0; i < d.total(); ++i) kc.camera.dist.push_back(d.at<double>(int(i)));
    // calibrateCamera can return 12 or 14 terms (thin prism s1..s4, tilt
    // tauX, tauY); when those extra terms are all zero the first 8 are the
    // same model exactly.
    std::vector<double>& dist = kc.camera.dist;
    if ((dist.size() == 12 || dist.size() == 14) &&
        std::all_of(dist.begin() + 8, dist.end(), [](double c) { return c == 0.0; })) {
      kc.notes.push_back("distortion_coefficients: " + std::to_string(dist.size()) +
                         " terms whose thin-prism/tilt terms are zero, read as the 8-term model");
      dist.resize(8);
    }
  }
  kc.camera.width = CvSize(rd, fs["image_width"], "image_width");
  kc.camera.height = CvSize(rd, fs["image_height"], "image_height");
  Validate(rd, f, kc.camera);
  NoteSize(&kc, f);
  return kc;
}

// ---------------------------------------------------------------- ROS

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

// ---------------------------------------------------------------- ViSP

// Text of <name> under e, or "" when absent.
std::string XmlText(const tinyxml2::XMLElement* e, const char* name) {
  const tinyxml2::XMLElement* c = e->FirstChildElement(name);
  return c && c->GetText() ? c->GetText() : "";
}

// Refuses a second <name> child of e for each of `names`: the reader takes
// the first, as vpXmlParserCamera does, so a second one would be ignored.
void CheckSingle(const Reader& rd, const tinyxml2::XMLElement* e, const std::string& where,
                 const std::vector<const char*>& names) {
  for (const char* name : names) {
    const tinyxml2::XMLElement* first = e->FirstChildElement(name);
    if (first && first->NextSiblingElement(name)) {
      rd.Fail(where + "/" + name,
              "given twice (lines " + std::to_string(first->GetLineNum()) + " and " +
                  std::to_string(first->NextSiblingElement(name)->GetLineNum()) +
                  "): only the first would be read; remove one");
    }
  }
}

struct VispCamera {
  std::string name;
  int width = 0, height = 0;
  const tinyxml2::XMLElement* element = nullptr;
};

double VispNumber(const Reader& rd, const tinyxml2::XMLElement* model, const std::string& where,
                  const char* name) {
  const std::string field = where + "/" + name;
  const tinyxml2::XMLElement* c = model->FirstChildElement(name);
  if (!c) rd.Fail(field, "missing (required)");
  return rd.Number(c->GetText() ? c->GetText() : "", field);
}

KnownCamera ReadVisp(const Reader& rd, const tinyxml2::XMLElement* root) {
  KnownCamera kc;
  kc.format = "visp";
  std::vector<VispCamera> cams;
  for (const tinyxml2::XMLElement* c = root->FirstChildElement("camera"); c;
       c = c->NextSiblingElement("camera")) {
    VispCamera vc;
    vc.element = c;
    CheckSingle(rd, c, "camera", {"name", "image_width", "image_height"});
    for (const tinyxml2::XMLElement* m = c->FirstChildElement("model"); m;
         m = m->NextSiblingElement("model")) {
      CheckSingle(rd, m, "camera/model", {"type", "px", "py", "u0", "v0", "kud", "kdu"});
    }
    vc.name = XmlText(c, "name");
    const std::string w = XmlText(c, "image_width"), h = XmlText(c, "image_height");
    if (!w.empty()) vc.width = rd.Size(rd.Number(w, "camera/image_width"), "camera/image_width");
    if (!h.empty()) {
      vc.height = rd.Size(rd.Number(h, "camera/image_height"), "camera/image_height");
    }
    cams.push_back(vc);
  }
  if (cams.empty()) rd.Fail("camera", "missing: expected <root><camera>...</camera></root>");
  // Several <camera> entries (vpXmlParserCamera::save appends one per name and
  // image size): the same name and size twice is taken as a repeat and the
  // first used; different cameras or sizes cannot be told apart without a
  // choice the user has to make, so they are refused.
  for (size_t i = 1; i < cams.size(); ++i) {
    if (cams[i].name != cams[0].name || cams[i].width != cams[0].width ||
        cams[i].height != cams[0].height) {
      std::string list;
      for (const VispCamera& c : cams) {
        list += (list.empty() ? "" : ", ") + ("'" + c.name + "' ") + std::to_string(c.width) + "x" +
                std::to_string(c.height);
      }
      rd.Fail("camera", "the file holds " + std::to_string(cams.size()) + " cameras (" + list +
                            "); keep only the <camera> you mean in a copy of the file");
    }
  }
  if (cams.size() > 1) {
    kc.notes.push_back("ViSP file has " + std::to_string(cams.size()) +
                       " identical <camera> entries '" + cams[0].name + "'; the first was used");
  }
  const VispCamera& vc = cams[0];

  const tinyxml2::XMLElement* without = nullptr;
  const tinyxml2::XMLElement* with = nullptr;
  bool fisheye = false;
  for (const tinyxml2::XMLElement* m = vc.element->FirstChildElement("model"); m;
       m = m->NextSiblingElement("model")) {
    const std::string type = XmlText(m, "type");
    if (type == "perspectiveProjWithoutDistortion") {
      if (!without) without = m;
    } else if (type == "perspectiveProjWithDistortion") {
      if (!with) with = m;
    } else if (type == "ProjWithKannalaBrandtDistortion") {
      fisheye = true;  // refused below unless a perspective model is there too
    } else {
      rd.Fail("camera/model/type",
              "'" + type +
                  "' is not a ViSP projection model; expected perspectiveProjWithoutDistortion "
                  "or perspectiveProjWithDistortion");
    }
  }
  if (!without && !with) {
    if (fisheye) {
      rd.Fail("camera/model/type",
              "ProjWithKannalaBrandtDistortion (fisheye) is not supported: rwhe's camera is the "
              "pinhole model with OpenCV's distortion; save the camera with "
              "perspectiveProjWithDistortion or perspectiveProjWithoutDistortion");
    }
    rd.Fail("camera/model",
            "missing: expected <model><type>perspectiveProjWithoutDistortion"
            "</type><px>..</px><py>..</py><u0>..</u0><v0>..</v0></model>");
  }
  if (fisheye) kc.notes.push_back("ViSP ProjWithKannalaBrandtDistortion model ignored");
  // Both models in one file are two separate fits of the same images
  // (vpXmlParserCamera::save adds the second <model> to the <camera> of the
  // same name and size, as the test shows). The one with distortion is the better
  // description of the raw images the hand-eye views come from, and rwhe's
  // Camera reproduces ViSP's projection with it exactly (kud -> k1, below),
  // so it is preferred; the pinhole-only fit is kept for the single-model case.
  const tinyxml2::XMLElement* model = with ? with : without;
  const std::string where =
      std::string("camera/model[") +
      (with ? "perspectiveProjWithDistortion" : "perspectiveProjWithoutDistortion") + "]";
  const double px = VispNumber(rd, model, where, "px");
  const double py = VispNumber(rd, model, where, "py");
  const double u0 = VispNumber(rd, model, where, "u0");
  const double v0 = VispNumber(rd, model, where, "v0");
  kc.camera = Camera::Make(vc.width, vc.height, px, py, u0, v0);
  if (with) {
    // ViSP 3.5 (vpMeterPixelConversion::convertPointWithDistortion) projects
    // u = u0 + px * x * (1 + kud * (x^2 + y^2)), v likewise: OpenCV's k1 = kud
    // with k2 = p1 = p2 = k3 = 0, exact for projection. kdu is ViSP's
    // approximate inverse (vpPixelMeterConversion, pixel -> metre), not a
    // further term of the model, so it is not used.
    const double kud = VispNumber(rd, model, where, "kud");
    VispNumber(rd, model, where, "kdu");  // checked for the message, not used
    kc.camera.dist = {kud, 0, 0, 0, 0};
    kc.notes.push_back(
        "ViSP kud/kdu model: kud taken as OpenCV k1 (ViSP's projection model); kdu, ViSP's "
        "approximate inverse, not used");
    if (without) {
      kc.notes.push_back(
          "ViSP file has both perspectiveProjWithoutDistortion and perspectiveProjWithDistortion; "
          "perspectiveProjWithDistortion used (the fit that models the lens of the raw images)");
    }
  }
  const Fields f{where + "/px,py,u0,v0", where + "/px",        where + "/py",
                 where + "/kud",         "camera/image_width", "camera/image_height"};
  Validate(rd, f, kc.camera);
  NoteSize(&kc, f);
  if (!vc.name.empty()) kc.notes.push_back("ViSP camera name '" + vc.name + "'");
  return kc;
}

}  // namespace

std::string FitKnownCameraToImages(KnownCamera* kc, int width, int height, bool* distortion) {
  if (distortion) *distortion = false;
  Camera& cam = kc->camera;
  const std::string have = std::to_string(width) + "x" + std::to_string(height);
  if (cam.width == 0 && cam.height == 0) {
    cam.width = width;
    cam.height = height;
    if (kc->format != "inline")
      kc->notes.push_back("image size " + have + " taken from image_size");
  } else if (cam.width != width || cam.height != height) {
    const std::string own = std::to_string(cam.width) + "x" + std::to_string(cam.height);
    const std::string why = "describes a " + own + " camera but image_size is " + have + ": ";
    // Resized images: one factor for both axes, and K scaled by it a camera
    // of these images.
    const double sx = double(width) / cam.width, sy = double(height) / cam.height;
    Camera scaled = cam;
    scaled.width = width;
    scaled.height = height;
    scaled.K(0, 0) *= sx;
    scaled.K(1, 1) *= sy;
    scaled.K(0, 2) = (cam.cx() + 0.5) * sx - 0.5;
    scaled.K(1, 2) = (cam.cy() + 0.5) * sy - 0.5;
    if (std::abs(sx / sy - 1) < 0.01 && scaled.CheckImage().empty()) {
      return why + "the camera was calibrated at " + own + ": calibrate at " + have +
             " or, for images resized from " + own + ", scale K by " + Factor(sx) +
             " (fx, fy, and cx + 0.5, cy + 0.5, times the factor)";
    }
    return why + "the intrinsics belong to another resolution; give the intrinsics calibrated at " +
           have +
           " (a K for another resolution is not valid here, and a resized or cropped "
           "image needs its own K)";
  }
  std::string why = cam.CheckModel();
  if (!why.empty()) return "unusable camera model: " + why;
  why = cam.CheckImage(distortion);
  if (!why.empty()) return "unusable camera for " + have + " images: " + why;
  return "";
}

KnownCamera ReadCameraFile(const std::string& path) {
  const Reader rd(path);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    rd.FailFile("camera file not found; give the path of an OpenCV, ROS or ViSP camera file");
  }
  if (!std::filesystem::is_regular_file(path, ec)) rd.FailFile("not a regular file");
  std::ifstream in(path, std::ios::binary);
  std::stringstream buf;
  if (!in) rd.FailFile("cannot read the file (permissions?)");
  // An empty file inserts nothing, which sets buf's failbit: not a read error.
  if (in.peek() != std::ifstream::traits_type::eof() && !(buf << in.rdbuf())) {
    rd.FailFile("cannot read the file (permissions?)");
  }
  std::string text = buf.str();
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);  // UTF-8 BOM
  const size_t start = text.find_first_not_of(" \t\r\n");
  if (start == std::string::npos) rd.FailFile(std::string("empty file; ") + kAccepted);

  KnownCamera kc;
  if (text[start] == '<') {
    tinyxml2::XMLDocument doc;
    if (doc.Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS) {
      rd.FailFile(std::string("not well-formed XML (") + doc.ErrorStr() + "); " + kAccepted);
    }
    const tinyxml2::XMLElement* root = doc.RootElement();
    const std::string name = root ? root->Name() : "";
    if (name == "opencv_storage") {
      kc = ReadOpenCv(rd, text);
    } else if (name == "root" && root->FirstChildElement("camera")) {
      kc = ReadVisp(rd, root);
    } else {
      rd.FailFile("XML root <" + name + "> is not a camera file; " + kAccepted);
    }
  } else if (text.compare(start, 6, "%YAML:") == 0 ||
             text.find("!!opencv-matrix") != std::string::npos) {
    kc = ReadOpenCv(rd, text);
  } else {
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::Exception& e) {
      rd.FailFile("not a camera file (not valid YAML: " + e.msg + " at line " +
                  std::to_string(e.mark.line + 1) + "); " + kAccepted);
    }
    if (!root.IsMap() || !(root["camera_matrix"] || root["K"] || root["k"])) {
      rd.FailFile(std::string("not a camera file (no camera_matrix or K); ") + kAccepted);
    }
    kc = ReadRos(rd, root);
  }
  kc.source = path;
  return kc;
}

}  // namespace rwhe
