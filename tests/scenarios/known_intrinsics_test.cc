// Known intrinsics end to end: datasets/sim_franka (a ViSP-Franka-like
// eye-in-hand capture whose manifest names its true camera) solved with the
// given camera and by self-calibration; the same camera given inline and in
// every camera file format; calibrate --intrinsics; and a single-tag
// eye-to-hand set whose self-calibration PrepareProblem must warn about.
#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpXmlParserCamera.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "rwhe/camera_file.h"
#include "rwhe/dataset.h"
#include "rwhe/pipeline.h"
#include "rwhe/rigid.h"
#include "rwhe/sim/generated_files.h"
#include "rwhe/sim/simulator.h"
#include "test_util.h"

namespace fs = std::filesystem;
using namespace rwhe;

namespace {

const std::string kFrankaDir = std::string(RWHE_SOURCE_DIR) + "/datasets/sim_franka";
const std::string kFranka = kFrankaDir + "/dataset.yaml";

struct XError {
  double deg = 0;
  double mm = 0;
};

XError ErrorOf(const Rigid& x, const Rigid& truth) {
  XError e;
  e.deg = GeodesicAngle(x.rotation(), truth.rotation()) * 180.0 / M_PI;
  e.mm = (x.translation() - truth.translation()).norm() * 1000.0;
  return e;
}

PrepareOptions Quiet() {
  PrepareOptions o;
  o.intrinsics_sensitivity = false;  // not needed for the comparisons below
  return o;
}

// The manifest's text without its `camera:` block (the key and its indented lines).
std::string WithoutCameraBlock(const std::string& text) {
  std::istringstream in(text);
  std::string line, out;
  bool in_block = false;
  while (std::getline(in, line)) {
    if (line.rfind("camera:", 0) == 0) {
      in_block = true;
      continue;
    }
    if (in_block && line.rfind("  ", 0) == 0) continue;
    in_block = false;
    out += line + "\n";
  }
  return out;
}

// A copy of sim_franka in a temporary folder (images and poses), its manifest
// without the camera block and with `camera_yaml` (a whole block, or "")
// appended. Returns the manifest's path.
std::string FrankaCopy(const std::string& dir, const std::string& camera_yaml) {
  for (const auto& e : fs::directory_iterator(kFrankaDir)) {
    const std::string f = e.path().filename().string();
    if (f != "dataset.yaml" && f != "camera.yaml") fs::copy_file(e.path(), fs::path(dir) / f);
  }
  const std::string manifest = dir + "/dataset.yaml";
  std::ofstream(manifest) << WithoutCameraBlock(rwhe_test::ReadFile(kFranka)) << camera_yaml;
  return manifest;
}

using rwhe_test::Num17;
using rwhe_test::YamlList;

double MaxAbsDiff(const Rigid& a, const Rigid& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

// X of opencv.park through PrepareProblem on a manifest.
Rigid ParkX(const std::string& manifest) {
  const Dataset d = LoadDataset(manifest);
  const PreparedData p = PrepareProblem(d, Quiet());
  const MethodResult r = RunMethod("opencv.park", p.problem, d.ground_truth);
  REQUIRE(r.status == rwhe::MethodStatus::kOk);
  return r.estimate->tool_from_cam;
}

// X of the first result of a calibrate --json file.
Rigid JsonX(const std::string& path) {
  const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile(path));
  const nlohmann::json& m = j.at("results").at(0).at("tool_from_cam");
  Rigid x = Rigid::Identity();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) x.matrix()(r, c) = m.at(r).at(c).get<double>();
  return x;
}

std::string Joined(const std::vector<std::string>& lines) {
  std::string s;
  for (const std::string& l : lines) s += l + "\n";
  return s;
}

}  // namespace

TEST_CASE("sim_franka: known intrinsics within 0.1 deg / 1 mm, better than self-calibration",
          "[camera][pipeline]") {
  const Dataset known = LoadDataset(kFranka);
  REQUIRE(known.camera);
  REQUIRE(known.ground_truth);
  CHECK(known.NumViews() == 8);
  CHECK(known.robot_pose_format == PoseFormat::kXyzQuatXyzw);
  const Rigid& truth = known.ground_truth->tool_from_cam;

  const PreparedData pk = PrepareProblem(known, Quiet());
  REQUIRE(pk.intrinsics);
  CHECK_FALSE(pk.intrinsics->estimated);
  CHECK(pk.intrinsics->rms_px < 0.2);
  CHECK(pk.intrinsics->warnings.empty());
  CHECK(pk.warnings.empty());
  CHECK(pk.problem.views.size() == 8);

  Dataset self = known;
  self.camera.reset();
  const PreparedData ps = PrepareProblem(self, Quiet());
  REQUIRE(ps.intrinsics);
  CHECK(ps.intrinsics->estimated);

  const std::vector<std::string> methods = {"opencv.park", "visp.handeye"};
  const std::vector<MethodResult> rk = RunMethods(methods, pk.problem, known.ground_truth);
  const std::vector<MethodResult> rs = RunMethods(methods, ps.problem, self.ground_truth);
  REQUIRE(rk.size() == 2);
  REQUIRE(rs.size() == 2);
  for (size_t m = 0; m < methods.size(); ++m) {
    INFO(methods[m]);
    REQUIRE(rk[m].status == rwhe::MethodStatus::kOk);
    REQUIRE(rs[m].status == rwhe::MethodStatus::kOk);
    const XError ek = ErrorOf(rk[m].estimate->tool_from_cam, truth);
    const XError es = ErrorOf(rs[m].estimate->tool_from_cam, truth);
    INFO("known: " << ek.deg << " deg, " << ek.mm << " mm; self: " << es.deg << " deg, " << es.mm
                   << " mm");
    CHECK(ek.deg < 0.1);
    CHECK(ek.mm < 1.0);
    CHECK(ek.mm < es.mm);
    CHECK(std::abs(rk[m].OwnMetrics().e_at_mm - ek.mm) < 1e-6);
  }
}

TEST_CASE("sim_franka: one camera inline and in every file format gives one X",
          "[camera][pipeline]") {
  // sim_franka's camera has only k1 (as ViSP's kud model, which Franka/ViSP
  // users' camera.xml holds), so every format states it exactly.
  const KnownCamera truth = ReadCameraFile(kFrankaDir + "/camera.yaml");
  const Camera& c = truth.camera;
  REQUIRE(c.dist.size() == 5);
  for (int k = 1; k < 5; ++k) REQUIRE(c.dist[k] == 0.0);
  const std::string dir = rwhe_test::TempDir("known_intrinsics");

  const std::string inline_block = "camera:\n  K: [" + YamlList({c.fx(), 0, c.cx()}) + ", " +
                                   YamlList({0, c.fy(), c.cy()}) +
                                   ", [0, 0, 1]]\n  dist: " + YamlList(c.dist) + "\n";
  fs::create_directories(dir + "/inline");
  const Rigid reference = ParkX(FrankaCopy(dir + "/inline", inline_block));
  CHECK(MaxAbsDiff(reference, ParkX(kFranka)) <= 1e-12);  // the shipped camera.yaml

  // The files, each written the way its tool writes it.
  const cv::Mat K = (cv::Mat_<double>(3, 3) << c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1);
  const cv::Mat dist = (cv::Mat_<double>(5, 1) << c.dist[0], 0, 0, 0, 0);
  for (const std::string name : {"cam.yaml", "cam.xml"}) {
    cv::FileStorage fs(dir + "/" + name, cv::FileStorage::WRITE);
    fs << "image_width" << c.width << "image_height" << c.height << "camera_matrix" << K
       << "distortion_coefficients" << dist;
  }
  std::ofstream(dir + "/ros.yaml")
      << "image_width: " << c.width << "\nimage_height: " << c.height
      << "\ncamera_name: franka_cam\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: "
      << YamlList({c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1})
      << "\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n"
      << "  data: " << YamlList(c.dist)
      << "\nrectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
      << "projection_matrix:\n  rows: 3\n  cols: 4\n  data: "
      << YamlList({c.fx(), 0, c.cx(), 0, 0, c.fy(), c.cy(), 0, 0, 0, 1, 0}) << "\n";
  vpCameraParameters cam;
  // kdu (ViSP's inverse model) is not read; the first-order inverse of kud will do.
  cam.initPersProjWithDistortion(c.fx(), c.fy(), c.cx(), c.cy(), c.dist[0], -c.dist[0]);
  vpXmlParserCamera xml;
  REQUIRE(xml.save(cam, dir + "/visp.xml", "franka_cam", c.width, c.height) ==
          vpXmlParserCamera::SEQUENCE_OK);

  for (const std::string name : {"cam.yaml", "cam.xml", "ros.yaml", "visp.xml"}) {
    INFO(name);
    const std::string sub = dir + "/" + name + ".d";
    fs::create_directories(sub);
    const std::string manifest = FrankaCopy(sub, "camera:\n  file: " + dir + "/" + name + "\n");
    CHECK(LoadDataset(manifest).camera->format == std::string(name == "ros.yaml"   ? "ros"
                                                              : name == "visp.xml" ? "visp"
                                                                                   : "opencv"));
    CHECK(MaxAbsDiff(reference, ParkX(manifest)) <= 1e-12);
  }
}

TEST_CASE("calibrate --intrinsics gives the manifest block's X, and another size is refused",
          "[camera][pipeline]") {
  const std::string dir = rwhe_test::TempDir("known_intrinsics_cli");
  fs::create_directories(dir + "/bare");
  const std::string bare = FrankaCopy(dir + "/bare", "");
  const std::string args = " --methods opencv.park --json ";
  const rwhe_test::ToolRun block =
      rwhe_test::RunTool(RWHE_CALIBRATE, "--dataset " + kFranka + args + dir + "/a.json");
  REQUIRE(block.code == 0);
  const rwhe_test::ToolRun file =
      rwhe_test::RunTool(RWHE_CALIBRATE, "--dataset " + bare + " --intrinsics " + kFrankaDir +
                                             "/camera.yaml" + args + dir + "/b.json");
  INFO(file.err);
  REQUIRE(file.code == 0);
  CHECK(MaxAbsDiff(JsonX(dir + "/a.json"), JsonX(dir + "/b.json")) <= 1e-12);

  const KnownCamera truth = ReadCameraFile(kFrankaDir + "/camera.yaml");
  const Camera& c = truth.camera;
  cv::FileStorage fs(dir + "/hd.yaml", cv::FileStorage::WRITE);
  fs << "image_width" << 1280 << "image_height" << 720 << "camera_matrix"
     << cv::Mat((cv::Mat_<double>(3, 3) << 2 * c.fx(), 0, 2 * c.cx(), 0, 2 * c.fy(), 1.5 * c.cy(),
                 0, 0, 1))
     << "distortion_coefficients" << cv::Mat((cv::Mat_<double>(5, 1) << c.dist[0], 0, 0, 0, 0));
  fs.release();
  const rwhe_test::ToolRun hd =
      rwhe_test::RunTool(RWHE_CALIBRATE, "--dataset " + bare + " --intrinsics " + dir + "/hd.yaml" +
                                             args + dir + "/c.json");
  CHECK(hd.code == 2);
  CHECK_THAT(hd.err, Catch::Contains(dir + "/hd.yaml"));
}

TEST_CASE("single-tag eye-to-hand: weak self-calibration warns to give camera:",
          "[camera][pipeline]") {
  GeneratorOptions o;
  o.views = 8;
  o.seed = 1;
  o.setup = Setup::kEyeToHand;
  o.camera = Camera::Make(640, 480, 605.0, 604.5, 325.5, 244.9, {-0.05, 0, 0, 0, 0});
  o.board.type = BoardType::kAprilTag;
  o.board.family = "tag36h11";
  o.board.cols = o.board.rows = 1;
  o.board.tag_size = 0.08;
  o.board.tag_spacing = 0.0;
  o.render.noise_sigma = 1.5;
  o.render.blur_sigma = 0.8;
  o.SetDefaultTruth();
  REQUIRE(o.Check() == "");
  const GeneratedDataset g = GenerateDataset(o, nullptr);
  REQUIRE(g.ok());
  const std::string dir = rwhe_test::TempDir("single_tag_e2h");
  WriteGeneratedDataset(dir, "single_tag_e2h", o, g, "known_intrinsics_test");

  const Dataset d = LoadDataset(dir + "/dataset.yaml");
  REQUIRE_FALSE(d.camera);
  const PreparedData p = PrepareProblem(d, PrepareOptions());
  REQUIRE(p.intrinsics);
  CHECK(p.intrinsics->estimated);
  std::vector<std::string> messages;
  for (const rwhe::Warning& w : p.warnings) messages.push_back(w.message);
  const std::string warnings = Joined(messages);
  INFO(warnings);
  REQUIRE_FALSE(p.warnings.empty());
  CHECK_THAT(warnings, Catch::Contains("camera:"));
  CHECK_THAT(warnings, Catch::Contains("deg"));
  CHECK_THAT(warnings, Catch::Contains("mm"));
  // Known core issue (not checked here): on this set cv::calibrateCamera's
  // standard deviations are NaN, and the sensitivity comes out as 0.000 deg /
  // 0.00 mm (std::max(0.0, NaN) in pipeline.cc) although X is off by ~0.16 deg
  // / 1.7 mm; once fixed, check x_sensitivity_mm > 0 or NaN with a warning.
}
