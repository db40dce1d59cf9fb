// ReadCameraFile: OpenCV FileStorage YAML/XML, ROS camera_calibration /
// camera_info YAML and ViSP camera XML, each written the way its tool writes
// it, read back to the same numbers; and the errors, each naming file and field.
#include "rwhe/camera_file.h"

#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpMeterPixelConversion.h>
#include <visp3/core/vpXmlParserCamera.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/core.hpp>
#include <sstream>

#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;
using rwhe_test::WriteText;

namespace {

// The camera of the "same numbers" test: only k1, so that ViSP can say it too.
constexpr int kW = 640, kH = 480;
constexpr double kFx = 612.2512345678901, kFy = 611.7498765432109;
constexpr double kCx = 319.4871234567891, kCy = 241.1253210987654;
constexpr double kK1 = -0.1234567890123457;

using rwhe_test::Num17;
using rwhe_test::YamlList;

// What OpenCV's calibration sample (samples/cpp/calibration.cpp,
// saveCameraParams) writes: its other keys must be ignored.
void WriteOpenCvSample(const std::string& path, const cv::Mat& K, const cv::Mat& dist, int width,
                       int height) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  fs << "calibration_time"
     << "Mon Jan  1 12:00:00 2024";
  fs << "nr_of_frames" << 25;
  fs << "image_width" << width;
  fs << "image_height" << height;
  fs << "board_width" << 9;
  fs << "board_height" << 6;
  fs << "square_size" << 0.03;
  fs << "flags" << 0;
  fs.writeComment("flags: +fix_aspectRatio", false);
  fs << "camera_matrix" << K;
  fs << "distortion_coefficients" << dist;
  fs << "avg_reprojection_error" << 0.21;
  fs << "per_view_reprojection_errors" << cv::Mat((cv::Mat_<float>(3, 1) << 0.2f, 0.25f, 0.18f));
  fs << "extrinsic_parameters" << cv::Mat((cv::Mat_<float>(1, 6) << 0.1f, 0.2f, 0.3f, 0, 0, 1));
  fs << "image_points" << cv::Mat((cv::Mat_<cv::Vec2f>(1, 2) << cv::Vec2f(1, 2), cv::Vec2f(3, 4)));
}

cv::Mat CvK(double fx, double fy, double cx, double cy) {
  return (cv::Mat_<double>(3, 3) << fx, 0, cx, 0, fy, cy, 0, 0, 1);
}

// ROS camera_calibration_parsers' layout (what camera_calibration saves).
std::string RosCalibrationYaml(const std::string& model, const std::vector<double>& d,
                               double fx = kFx, double fy = kFy, double cx = kCx, double cy = kCy) {
  std::ostringstream y;
  y << "image_width: 640\n"
    << "image_height: 480\n"
    << "camera_name: narrow_stereo\n"
    << "camera_matrix:\n  rows: 3\n  cols: 3\n"
    << "  data: " << YamlList({fx, 0, cx, 0, fy, cy, 0, 0, 1}) << "\n"
    << "distortion_model: " << model << "\n"
    << "distortion_coefficients:\n  rows: 1\n  cols: " << d.size() << "\n"
    << "  data: " << YamlList(d) << "\n"
    << "rectification_matrix:\n  rows: 3\n  cols: 3\n"
    << "  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
    << "projection_matrix:\n  rows: 3\n  cols: 4\n"
    << "  data: " << YamlList({fx, 0, cx, 0, 0, fy, cy, 0, 0, 0, 1, 0}) << "\n";
  return y.str();
}

void CheckSameCamera(const Camera& a, const Camera& b) {
  CHECK((a.K - b.K).cwiseAbs().maxCoeff() <= 1e-12);
  REQUIRE(a.dist.size() == b.dist.size());
  for (size_t i = 0; i < a.dist.size(); ++i) CHECK(std::abs(a.dist[i] - b.dist[i]) <= 1e-12);
  CHECK(a.width == b.width);
  CHECK(a.height == b.height);
}

bool HasNote(const KnownCamera& kc, const std::string& part) {
  for (const std::string& n : kc.notes)
    if (n.find(part) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_CASE("OpenCV calibration sample files, YAML and XML", "[camera]") {
  const std::string dir = rwhe_test::TempDir("camera_file");
  const std::vector<double> d = {-0.21, 0.034, 0.0012, -0.0007, 0.0101};
  const cv::Mat dist = (cv::Mat_<double>(5, 1) << d[0], d[1], d[2], d[3], d[4]);
  const Camera want = Camera::Make(kW, kH, kFx, kFy, kCx, kCy, d);
  for (const std::string ext : {"yaml", "xml"}) {
    INFO(ext);
    const std::string path = dir + "/cam." + ext;
    WriteOpenCvSample(path, CvK(kFx, kFy, kCx, kCy), dist, kW, kH);
    const KnownCamera kc = ReadCameraFile(path);
    CHECK(kc.format == "opencv");
    CHECK(kc.source == path);
    CheckSameCamera(kc.camera, want);
  }
  SECTION("1x5 coefficients and no image size") {
    const std::string path = dir + "/row.yaml";
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "camera_matrix" << CvK(kFx, kFy, kCx, kCy);
    fs << "distortion_coefficients" << dist.t();
    fs.release();
    const KnownCamera kc = ReadCameraFile(path);
    CHECK(kc.camera.dist == d);
    CHECK(kc.camera.width == 0);
    CHECK(kc.camera.height == 0);
    CHECK(HasNote(kc, "image size not given"));
  }
  SECTION("14 coefficients with zero thin-prism and tilt terms are the 8-term model") {
    const std::string path = dir + "/d14.yaml";
    cv::Mat d14 = cv::Mat::zeros(14, 1, CV_64F);
    for (int i = 0; i < 5; ++i) d14.at<double>(i) = d[i];
    d14.at<double>(5) = 0.07;
    WriteOpenCvSample(path, CvK(kFx, kFy, kCx, kCy), d14, kW, kH);
    const KnownCamera kc = ReadCameraFile(path);
    CHECK(kc.camera.dist == std::vector<double>{d[0], d[1], d[2], d[3], d[4], 0.07, 0, 0});
    d14.at<double>(12) = 0.001;  // a tilt: not our model
    WriteOpenCvSample(path, CvK(kFx, kFy, kCx, kCy), d14, kW, kH);
    CHECK_INPUT_ERROR(ReadCameraFile(path), "d14.yaml", "field 'distortion_coefficients'",
                      "got 14");
  }
}

TEST_CASE("ROS camera_calibration YAML, plumb_bob and rational_polynomial", "[camera]") {
  const std::string dir = rwhe_test::TempDir("camera_file");
  SECTION("plumb_bob") {
    const std::vector<double> d = {-0.21, 0.034, 0.0012, -0.0007, 0.0101};
    WriteText(dir + "/ost.yaml", RosCalibrationYaml("plumb_bob", d));
    const KnownCamera kc = ReadCameraFile(dir + "/ost.yaml");
    CHECK(kc.format == "ros");
    CHECK(kc.source == dir + "/ost.yaml");
    CheckSameCamera(kc.camera, Camera::Make(kW, kH, kFx, kFy, kCx, kCy, d));
    CHECK(HasNote(kc, "narrow_stereo"));
  }
  SECTION("rational_polynomial") {
    const std::vector<double> d = {-0.21, 0.034, 0.0012, -0.0007, 0.0101, 0.11, -0.02, 0.003};
    WriteText(dir + "/ost.yaml", RosCalibrationYaml("rational_polynomial", d));
    const KnownCamera kc = ReadCameraFile(dir + "/ost.yaml");
    CheckSameCamera(kc.camera, Camera::Make(kW, kH, kFx, kFy, kCx, kCy, d));
  }
  SECTION("camera_info message form (K, D, width, height)") {
    const std::vector<double> d = {-0.21, 0.034, 0.0012, -0.0007, 0.0101};
    WriteText(dir + "/info.yaml",
              "header:\n  seq: 0\n  stamp: {secs: 0, nsecs: 0}\n  frame_id: camera\n"
              "height: 480\nwidth: 640\ndistortion_model: \"plumb_bob\"\n"
              "D: " +
                  YamlList(d) + "\nK: " + YamlList({kFx, 0, kCx, 0, kFy, kCy, 0, 0, 1}) +
                  "\nR: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
                  "P: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]\nbinning_x: 0\nbinning_y: 0\n");
    const KnownCamera kc = ReadCameraFile(dir + "/info.yaml");
    CHECK(kc.format == "ros");
    CheckSameCamera(kc.camera, Camera::Make(kW, kH, kFx, kFy, kCx, kCy, d));
  }
}

TEST_CASE("ViSP camera XML written by vpXmlParserCamera", "[camera]") {
  const std::string dir = rwhe_test::TempDir("camera_file");
  SECTION("perspectiveProjWithoutDistortion") {
    vpCameraParameters cam;
    cam.initPersProjWithoutDistortion(kFx, kFy, kCx, kCy);
    vpXmlParserCamera xml;
    REQUIRE(xml.save(cam, dir + "/cam.xml", "cam", kW, kH) == vpXmlParserCamera::SEQUENCE_OK);
    const KnownCamera kc = ReadCameraFile(dir + "/cam.xml");
    CHECK(kc.format == "visp");
    CHECK(kc.source == dir + "/cam.xml");
    CheckSameCamera(kc.camera, Camera::Make(kW, kH, kFx, kFy, kCx, kCy));
  }
  SECTION("perspectiveProjWithDistortion: kud is OpenCV's k1, exactly for projection") {
    vpCameraParameters cam;
    cam.initPersProjWithDistortion(kFx, kFy, kCx, kCy, kK1, 0.1301);
    vpXmlParserCamera xml;
    REQUIRE(xml.save(cam, dir + "/cam.xml", "cam", kW, kH) == vpXmlParserCamera::SEQUENCE_OK);
    const KnownCamera kc = ReadCameraFile(dir + "/cam.xml");
    CheckSameCamera(kc.camera, Camera::Make(kW, kH, kFx, kFy, kCx, kCy, {kK1, 0, 0, 0, 0}));
    CHECK(HasNote(kc, "kud taken as OpenCV k1"));
    double worst = 0;
    for (double x : {-0.5, -0.2, 0.0, 0.13, 0.4}) {
      for (double y : {-0.37, 0.0, 0.05, 0.3}) {
        double u = 0, v = 0;
        vpMeterPixelConversion::convertPoint(cam, x, y, u, v);
        Vec2 px;
        REQUIRE(kc.camera.Project(Vec3(x, y, 1) * 0.8, &px));
        worst = std::max({worst, std::abs(px.x() - u), std::abs(px.y() - v)});
      }
    }
    CHECK(worst < 1e-9);
  }
  SECTION("both models in the file: the distortion model is used") {
    vpCameraParameters pinhole, distorted;
    pinhole.initPersProjWithoutDistortion(600, 601, 320, 240);
    distorted.initPersProjWithDistortion(kFx, kFy, kCx, kCy, kK1, 0.1301);
    vpXmlParserCamera a, b;
    REQUIRE(a.save(pinhole, dir + "/both.xml", "cam", kW, kH) == vpXmlParserCamera::SEQUENCE_OK);
    REQUIRE(b.save(distorted, dir + "/both.xml", "cam", kW, kH) == vpXmlParserCamera::SEQUENCE_OK);
    const std::string text = rwhe_test::ReadFile(dir + "/both.xml");
    REQUIRE(text.find("perspectiveProjWithoutDistortion") != std::string::npos);
    REQUIRE(text.find("perspectiveProjWithDistortion") != std::string::npos);
    const KnownCamera kc = ReadCameraFile(dir + "/both.xml");
    CheckSameCamera(kc.camera, Camera::Make(kW, kH, kFx, kFy, kCx, kCy, {kK1, 0, 0, 0, 0}));
    CHECK(HasNote(kc, "perspectiveProjWithDistortion used"));
  }
  SECTION("two cameras of different sizes are refused") {
    vpCameraParameters cam;
    cam.initPersProjWithoutDistortion(kFx, kFy, kCx, kCy);
    vpXmlParserCamera a, b;
    REQUIRE(a.save(cam, dir + "/two.xml", "cam", kW, kH) == vpXmlParserCamera::SEQUENCE_OK);
    REQUIRE(b.save(cam, dir + "/two.xml", "cam", 320, 240) == vpXmlParserCamera::SEQUENCE_OK);
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/two.xml"), "two.xml", "field 'camera'", "2 cameras",
                      "640x480", "320x240");
  }
  SECTION("Kannala-Brandt (fisheye) is refused") {
    vpCameraParameters cam(kFx, kFy, kCx, kCy, {0.1, 0.01, 0.001, 0.0001, 0});
    vpXmlParserCamera xml;
    REQUIRE(xml.save(cam, dir + "/kb.xml", "cam", kW, kH) == vpXmlParserCamera::SEQUENCE_OK);
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/kb.xml"), "kb.xml", "camera/model/type",
                      "ProjWithKannalaBrandtDistortion", "not supported");
  }
}

TEST_CASE("OpenCV, ROS and ViSP files of one camera give the same numbers", "[camera]") {
  const std::string dir = rwhe_test::TempDir("camera_file");
  const std::vector<double> d = {kK1, 0, 0, 0, 0};
  const cv::Mat dist = (cv::Mat_<double>(5, 1) << kK1, 0, 0, 0, 0);
  WriteOpenCvSample(dir + "/cv.yaml", CvK(kFx, kFy, kCx, kCy), dist, kW, kH);
  WriteOpenCvSample(dir + "/cv.xml", CvK(kFx, kFy, kCx, kCy), dist, kW, kH);
  WriteText(dir + "/ros.yaml", RosCalibrationYaml("plumb_bob", d));
  vpCameraParameters cam;
  cam.initPersProjWithDistortion(kFx, kFy, kCx, kCy, kK1, 0.1301);
  vpXmlParserCamera xml;
  REQUIRE(xml.save(cam, dir + "/visp.xml", "cam", kW, kH) == vpXmlParserCamera::SEQUENCE_OK);

  const Camera want = Camera::Make(kW, kH, kFx, kFy, kCx, kCy, d);
  const std::vector<std::pair<std::string, std::string>> files = {
      {"cv.yaml", "opencv"}, {"cv.xml", "opencv"}, {"ros.yaml", "ros"}, {"visp.xml", "visp"}};
  for (const auto& [name, format] : files) {
    INFO(name);
    const KnownCamera kc = ReadCameraFile(dir + "/" + name);
    CHECK(kc.format == format);
    CheckSameCamera(kc.camera, want);
  }
}

TEST_CASE("camera file errors name the file and the field", "[camera]") {
  const std::string dir = rwhe_test::TempDir("camera_file");
  const cv::Mat dist5 = (cv::Mat_<double>(5, 1) << -0.2, 0.03, 0, 0, 0);

  CHECK_INPUT_ERROR(ReadCameraFile(dir + "/nope.yaml"), "nope.yaml", "not found");
  CHECK_INPUT_ERROR(ReadCameraFile(dir), "rwhe_test_camera_file", "not a regular file");

  WriteText(dir + "/garbage.txt", "this is not a camera\n");
  CHECK_INPUT_ERROR(ReadCameraFile(dir + "/garbage.txt"), "garbage.txt", "not a camera file",
                    "OpenCV", "ROS", "ViSP");
  WriteText(dir + "/noise.bin", std::string("\x01\x89PNG\r\n\x1a\n\x00\xff{[: ", 14));
  CHECK_INPUT_ERROR(ReadCameraFile(dir + "/noise.bin"), "noise.bin", "OpenCV", "ROS", "ViSP");
  WriteText(dir + "/empty.yaml", "\n");
  CHECK_INPUT_ERROR(ReadCameraFile(dir + "/empty.yaml"), "empty.yaml", "empty file");
  WriteText(dir + "/zero.yaml", "");  // 0 bytes: was "cannot read the file (permissions?)"
  CHECK_INPUT_ERROR(ReadCameraFile(dir + "/zero.yaml"), "zero.yaml", "empty file");
  WriteText(dir + "/other.xml", "<?xml version=\"1.0\"?>\n<svg><g/></svg>\n");
  CHECK_INPUT_ERROR(ReadCameraFile(dir + "/other.xml"), "other.xml", "<svg>", "ViSP");
  WriteText(dir + "/broken.xml", "<root><camera><name>x</camera>");
  CHECK_INPUT_ERROR(ReadCameraFile(dir + "/broken.xml"), "broken.xml", "not well-formed XML");

  // OpenCV 4.6's parser never returns on these (a fuzz finding): refused first.
  WriteText(dir + "/dedent.yaml", "%YAML:1.0\n s:1\ntav-\n ");
  CHECK_INPUT_ERROR(ReadCameraFile(dir + "/dedent.yaml"), "dedent.yaml", "line 3",
                    "indented less than line 2");
  WriteText(dir + "/after_end.yaml", "%YAML:1.0\n---\ncamera_matrix: 1\n...\n-\n");
  CHECK_INPUT_ERROR(ReadCameraFile(dir + "/after_end.yaml"), "after_end.yaml", "line 5",
                    "after the end of the document ('...' on line 4)");
  // The first key on the "---" line sets the indent (column 3 here); a lone
  // carriage return is no line end for this check.
  WriteText(dir + "/key_on_start.yaml", "%YAML:1.0\n---YAML:1.0\na\r---\nimage_width: 3\n");
  CHECK_INPUT_ERROR(ReadCameraFile(dir + "/key_on_start.yaml"), "key_on_start.yaml", "line 3",
                    "indented less than line 2");
  WriteText(dir + "/two_docs.yaml", "%YAML:1.0\n---\ncamera_matrix: 1\n---\nx: 1\n");
  CHECK_INPUT_ERROR(ReadCameraFile(dir + "/two_docs.yaml"), "two_docs.yaml", "line 4",
                    "second YAML document");

  SECTION("3x2 camera_matrix") {
    WriteOpenCvSample(dir + "/k32.yaml", cv::Mat::ones(3, 2, CV_64F) * 500, dist5, kW, kH);
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/k32.yaml"), "k32.yaml", "field 'camera_matrix'", "3x3",
                      "got 3x2 (6 numbers)");
    WriteText(dir + "/k32ros.yaml",
              "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 2\n"
              "  data: [600, 0, 0, 600, 320, 240]\ndistortion_model: plumb_bob\n");
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/k32ros.yaml"), "k32ros.yaml", "field 'camera_matrix'",
                      "3x3", "got 3x2");
    WriteText(dir + "/kscalar.yaml", "%YAML:1.0\ncamera_matrix: 3\n");
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/kscalar.yaml"), "kscalar.yaml",
                      "field 'camera_matrix'", "!!opencv-matrix");
    WriteText(dir + "/kdata.yaml",
              "%YAML:1.0\ncamera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
              "  data: [600, 0, 320, 0, 600, 240]\n");
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/kdata.yaml"), "kdata.yaml", "field 'camera_matrix'",
                      "malformed");
    WriteText(dir + "/k6.yaml", "camera_matrix:\n  data: [600, 0, 320, 0, 600, 240]\n");
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/k6.yaml"), "k6.yaml", "field 'camera_matrix'",
                      "3x3 matrix (9 numbers", "got 6");
  }
  SECTION("NaN focal length") {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    WriteOpenCvSample(dir + "/nan.yaml", CvK(nan, kFy, kCx, kCy), dist5, kW, kH);
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/nan.yaml"), "nan.yaml", "field 'camera_matrix'",
                      "finite");
    WriteOpenCvSample(dir + "/nan.xml", CvK(nan, kFy, kCx, kCy), dist5, kW, kH);
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/nan.xml"), "nan.xml", "field 'camera_matrix'",
                      "finite");
    std::string ros = RosCalibrationYaml("plumb_bob", {0, 0, 0, 0, 0});
    ros.replace(ros.find(Num17(kFx)), Num17(kFx).size(), ".nan");
    WriteText(dir + "/nan_ros.yaml", ros);
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/nan_ros.yaml"), "nan_ros.yaml",
                      "field 'camera_matrix.data[0]'", "finite", ".nan");
  }
  SECTION("non-positive focal length") {
    WriteText(dir + "/neg.yaml", RosCalibrationYaml("plumb_bob", {0, 0, 0, 0, 0}, 600, -600));
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/neg.yaml"), "neg.yaml", "field 'camera_matrix'",
                      "focal length must be positive", "-600");
    vpCameraParameters cam;
    cam.initPersProjWithoutDistortion(-600, kFy, kCx, kCy);
    vpXmlParserCamera xml;
    REQUIRE(xml.save(cam, dir + "/zero.xml", "cam", kW, kH) == vpXmlParserCamera::SEQUENCE_OK);
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/zero.xml"), "zero.xml",
                      "field 'camera/model[perspectiveProjWithoutDistortion]/px'", "positive");
  }
  SECTION("6 distortion coefficients") {
    const cv::Mat d6 = (cv::Mat_<double>(6, 1) << -0.2, 0.03, 0, 0, 0, 0.1);
    WriteOpenCvSample(dir + "/d6.yaml", CvK(kFx, kFy, kCx, kCy), d6, kW, kH);
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/d6.yaml"), "d6.yaml",
                      "field 'distortion_coefficients'", "0, 4, 5 or 8", "got 6");
    WriteText(dir + "/d6ros.yaml", RosCalibrationYaml("plumb_bob", {-0.2, 0.03, 0, 0, 0, 0.1}));
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/d6ros.yaml"), "d6ros.yaml",
                      "field 'distortion_coefficients'", "plumb_bob takes 5", "got 6");
    WriteText(dir + "/d5rat.yaml",
              RosCalibrationYaml("rational_polynomial", {-0.2, 0.03, 0, 0, 0}));
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/d5rat.yaml"), "d5rat.yaml",
                      "field 'distortion_coefficients'", "takes 8", "got 5");
  }
  SECTION("fisheye ROS model") {
    WriteText(dir + "/fish.yaml", RosCalibrationYaml("equidistant", {0.1, 0.01, 0.001, 0.0001}));
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/fish.yaml"), "fish.yaml", "field 'distortion_model'",
                      "'equidistant'", "not supported", "plumb_bob");
  }
  SECTION("malformed numbers and sizes") {
    vpCameraParameters cam;
    cam.initPersProjWithoutDistortion(kFx, kFy, kCx, kCy);
    vpXmlParserCamera xml;
    REQUIRE(xml.save(cam, dir + "/bad.xml", "cam", kW, kH) == vpXmlParserCamera::SEQUENCE_OK);
    std::string text = rwhe_test::ReadFile(dir + "/bad.xml");
    const size_t at = text.find("<py>");
    REQUIRE(at != std::string::npos);
    text.insert(at + 4, "6O0x");
    WriteText(dir + "/bad.xml", text);
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/bad.xml"), "bad.xml",
                      "field 'camera/model[perspectiveProjWithoutDistortion]/py'",
                      "expected a number");
    std::string ros = RosCalibrationYaml("plumb_bob", {0, 0, 0, 0, 0});
    ros.replace(ros.find("image_width: 640"), 16, "image_width: 640.5");
    WriteText(dir + "/w.yaml", ros);
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/w.yaml"), "w.yaml", "field 'image_width'",
                      "whole number");
    WriteText(dir + "/word.yaml", "camera_matrix:\n  data: [six, 0, 320, 0, 600, 240, 0, 0, 1]\n");
    CHECK_INPUT_ERROR(ReadCameraFile(dir + "/word.yaml"), "word.yaml",
                      "field 'camera_matrix.data[0]'", "expected a number, got 'six'");
  }
}

TEST_CASE("camera files: a near miss of a key that is read is refused, other keys are not",
          "[parser_hardening][camera_file]") {
  const fs::path dir = rwhe_test::TempDir("hard_camera_keys");
  const std::string path = (dir / "cam.yaml").string();
  const std::string k =
      "camera_matrix: {rows: 3, cols: 3, data: [600, 0, 320, 0, 600, 240, 0, 0, "
      "1]}\n";
  // Before: loaded with no distortion at all.
  WriteText(path, "image_width: 640\nimage_height: 480\n" + k +
                      "distortion_coeficients: {rows: 1, cols: 5, data: [-0.2, 0, 0, 0, 0]}\n");
  CHECK_INPUT_ERROR(ReadCameraFile(path), "cam.yaml", "unknown key 'distortion_coeficients'",
                    "did you mean 'distortion_coefficients'?");
  WriteText(path, "image_widht: 640\nimage_height: 480\n" + k);
  CHECK_INPUT_ERROR(ReadCameraFile(path), "did you mean 'image_width'?");
  // ROS's own keys, and keys far from ours, stay legitimate.
  WriteText(path, "image_width: 640\nimage_height: 480\ncamera_name: c\n" + k +
                      "rectification_matrix: {rows: 3, cols: 3, data: [1, 0, 0, 0, 1, 0, 0, 0, "
                      "1]}\nmy_lab_serial: 1234\n");
  CHECK_NOTHROW(ReadCameraFile(path));
  // OpenCV FileStorage: the same rule.
  WriteText(path,
            "%YAML:1.0\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix "
            "{rows: 3, cols: 3, dt: d, data: [600, 0, 320, 0, 600, 240, 0, 0, 1]}\n"
            "distortion_coefficent: !!opencv-matrix {rows: 5, cols: 1, dt: d, data: [0, 0, "
            "0, 0, 0]}\ncalibration_time: now\n");
  CHECK_INPUT_ERROR(ReadCameraFile(path), "cam.yaml", "unknown key 'distortion_coefficent'",
                    "did you mean 'distortion_coefficients'?");
  fs::remove_all(dir);
}
