// ReadOpenCv (camera_opencv.h): OpenCV FileStorage camera files.
#include "camera_opencv.h"

#include <opencv2/core.hpp>
#include <sstream>
#include <vector>

#include "yaml_keys.h"

namespace rwhe {
namespace camera_file {

namespace {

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

// OpenCV 4.6's YAML parser loops forever once its first document has ended
// and what follows starts with '-' but not "---" (fuzz findings): text after a
// '...' line, or a line indented less than the top-level keys, which ends the
// document early. The first key may follow "---" on its line ("---a: 1"); its
// column is then the document's indent, as for FileStorage. A camera file is
// one document whose top-level keys line up; the rest is refused here, by
// line, before FileStorage sees it.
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
      if (line[b] == '%') continue;  // a directive
      size_t key = b;
      if (line.compare(b, 3, "---") == 0) {  // the start, maybe with the first key after it
        key = line.find_first_not_of(' ', b + 3);
        if (key == std::string::npos || line[key] == '#' || line[key] == '\r') continue;
      }
      indent = key;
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

}  // namespace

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

}  // namespace camera_file
}  // namespace rwhe
