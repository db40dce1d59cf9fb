// ReadCameraFile and FitKnownCameraToImages (camera_file.h): known
// intrinsics from OpenCV FileStorage (YAML/XML), ROS camera_info /
// camera_calibration YAML and ViSP's camera XML, told apart by content. Every
// failure is an InputError naming the file and the field.
#include "rwhe/camera_file.h"

#include <tinyxml2.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "camera_format.h"
#include "camera_opencv.h"
#include "camera_ros.h"
#include "camera_visp.h"

namespace rwhe {

using camera_file::Factor;
using camera_file::kAccepted;
using camera_file::Reader;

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
