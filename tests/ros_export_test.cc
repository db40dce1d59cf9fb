// ROS-ready output: easy_handeye's YAML, the static_transform_publisher
// commands and the URDF joint, in core (ros_export.h) and from calibrate
// --ros. Each form is read back and X rebuilt from it.
#include "rwhe/ros_export.h"

#include <yaml-cpp/yaml.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "rwhe/sim/synthetic.h"
#include "test_util.h"

namespace fs = std::filesystem;
using rwhe::Rigid;

namespace {

Rigid SomeTransform() {
  return rwhe::MakeRigid(rwhe::RotationFromAxisAngle(rwhe::Vec3(0.3, -1.9, 0.7)),
                         rwhe::Vec3(0.0123456789012345, -0.25, 0.5));
}

// A transformation: {x, y, z, qx, qy, qz, qw} block back to a transform.
Rigid FromYaml(const YAML::Node& t) {
  const Eigen::Quaterniond q(t["qw"].as<double>(), t["qx"].as<double>(), t["qy"].as<double>(),
                             t["qz"].as<double>());
  CHECK(std::abs(q.norm() - 1.0) < 1e-15);
  CHECK(q.w() >= 0);
  return rwhe::MakeRigid(q,
                         rwhe::Vec3(t["x"].as<double>(), t["y"].as<double>(), t["z"].as<double>()));
}

double Gap(const Rigid& a, const Rigid& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

std::vector<double> Numbers(const std::string& text) {
  std::vector<double> out;
  std::istringstream in(text);
  for (double v; in >> v;) out.push_back(v);
  return out;
}

}  // namespace

TEST_CASE("easy_handeye YAML reads back to X and Z with the frames named", "[ros]") {
  const Rigid x = SomeTransform(), z = SomeTransform().inverse();
  rwhe::RosFrames frames = rwhe::ParseRosFrames("base=world,tool=flange,cam=cam0");
  CHECK(frames.target == "calib_target");  // the default kept
  for (const rwhe::Setup setup : {rwhe::Setup::kEyeInHand, rwhe::Setup::kEyeToHand}) {
    const bool in_hand = setup == rwhe::Setup::kEyeInHand;
    INFO(rwhe::SetupName(setup));
    const YAML::Node doc =
        YAML::Load(rwhe::EasyHandeyeYaml(x, &z, setup, frames, "ceres.rp1", "my_calib"));
    // easy_handeye's layout since v0.3.0: the frames under parameters:
    // (tests/ros loads it as easy_handeye does).
    const YAML::Node p = doc["parameters"];
    CHECK(p["namespace"].as<std::string>() == "/my_calib/");
    CHECK(p["eye_on_hand"].as<bool>() == in_hand);
    CHECK(p["robot_base_frame"].as<std::string>() == "world");
    CHECK(p["robot_effector_frame"].as<std::string>() == "flange");
    CHECK(p["tracking_base_frame"].as<std::string>() == "cam0");
    CHECK(p["tracking_marker_frame"].as<std::string>() == "calib_target");
    CHECK(p.size() == 8);  // HandeyeCalibrationParameters' keywords, no more
    CHECK(Gap(FromYaml(doc["transformation"]), x) < 1e-15);
    const YAML::Node own = doc["rwhe"];
    CHECK(own["method"].as<std::string>() == "ceres.rp1");
    CHECK(own["hand_eye"]["name"].as<std::string>() ==
          (in_hand ? "tool_from_cam" : "base_from_cam"));
    CHECK(own["hand_eye"]["parent"].as<std::string>() == (in_hand ? "flange" : "world"));
    CHECK(own["hand_eye"]["child"].as<std::string>() == "cam0");
    CHECK(own["robot_world"]["parent"].as<std::string>() == (in_hand ? "world" : "flange"));
    CHECK(own["robot_world"]["child"].as<std::string>() == "calib_target");
    CHECK(Gap(FromYaml(own["robot_world"]["transformation"]), z) < 1e-15);
  }
}

TEST_CASE("static_transform_publisher and URDF lines rebuild the transform", "[ros]") {
  const Rigid x = SomeTransform();
  const rwhe::RosTransform t =
      rwhe::HandEyeTransform(x, rwhe::Setup::kEyeInHand, rwhe::RosFrames());
  const std::string lines = rwhe::RosPublishLines(t);
  std::smatch m;
  // ROS 1: x y z qx qy qz qw parent child.
  REQUIRE(std::regex_search(
      lines, m,
      std::regex("static_transform_publisher ([-0-9.e ]+) tool0 camera_optical_frame\n")));
  const std::vector<double> v = Numbers(m[1]);
  REQUIRE(v.size() == 7);
  CHECK(
      Gap(rwhe::MakeRigid(Eigen::Quaterniond(v[6], v[3], v[4], v[5]), rwhe::Vec3(v[0], v[1], v[2])),
          x) < 1e-15);
  // ROS 2: named arguments.
  CHECK_THAT(lines, Catch::Contains("--frame-id tool0 --child-frame-id camera_optical_frame"));
  // URDF: rpy about fixed axes, R = Rz(yaw) Ry(pitch) Rx(roll).
  REQUIRE(
      std::regex_search(lines, m,
                        std::regex("<parent link=\"tool0\"/><child link=\"camera_optical_frame\"/>"
                                   "<origin xyz=\"([^\"]+)\" rpy=\"([^\"]+)\"/>")));
  const std::vector<double> xyz = Numbers(m[1]), rpy = Numbers(m[2]);
  REQUIRE(xyz.size() == 3);
  REQUIRE(rpy.size() == 3);
  const rwhe::Mat3 r = (Eigen::AngleAxisd(rpy[2], rwhe::Vec3::UnitZ()) *
                        Eigen::AngleAxisd(rpy[1], rwhe::Vec3::UnitY()) *
                        Eigen::AngleAxisd(rpy[0], rwhe::Vec3::UnitX()))
                           .toRotationMatrix();
  CHECK(Gap(rwhe::MakeRigid(r, rwhe::Vec3(xyz[0], xyz[1], xyz[2])), x) < 1e-14);
  CHECK_THAT(lines, Catch::Contains("R = Rz(yaw) Ry(pitch) Rx(roll)"));
}

TEST_CASE("REP 103: camera_link and its optical frame, and the camera frame named", "[ros]") {
  // Optical z (forward) is the link's x, optical x (right) its -y, optical y
  // (down) its -z.
  rwhe::Mat3 expected;
  expected << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  CHECK((rwhe::Rep103LinkFromOptical().linear() - expected).cwiseAbs().maxCoeff() < 1e-15);
  CHECK(rwhe::Rep103LinkFromOptical().translation().norm() == 0);

  rwhe::RosFrames frames = rwhe::ParseRosFrames("cam=camera_color_optical_frame");
  CHECK(rwhe::SetCameraFrame(&frames, "", false).empty());
  CHECK_FALSE(frames.camera_is_link);
  frames = rwhe::ParseRosFrames("cam=camera_link");
  CHECK_THROWS_WITH(rwhe::SetCameraFrame(&frames, "", false),
                    Catch::Contains("--frames cam=camera_link") &&
                        Catch::Contains("--camera-link-from-optical") &&
                        Catch::Contains("--camera-frame-is-optical"));
  const std::vector<std::string> notes = rwhe::SetCameraFrame(&frames, "rep103", false);
  REQUIRE(notes.size() == 1);
  CHECK_THAT(notes[0], Catch::Contains("REP 103"));
  const Rigid x = SomeTransform();
  const rwhe::RosTransform t = rwhe::HandEyeTransform(x, rwhe::Setup::kEyeInHand, frames);
  CHECK(t.child == "camera_link");
  CHECK(Gap(t.parent_from_child * rwhe::Rep103LinkFromOptical(), x) < 1e-15);
  frames = rwhe::ParseRosFrames("cam=cam0");
  CHECK(rwhe::SetCameraFrame(&frames, "", true).empty());
  CHECK_THROWS_WITH(rwhe::SetCameraFrame(&frames, "0,0,0,0,0,0,2", false),
                    Catch::Contains("x,y,z,qx,qy,qz,qw"));
}

TEST_CASE("ROS frames: a wrong --frames is named", "[ros][errors]") {
  CHECK_THROWS_WITH(rwhe::ParseRosFrames("camera=cam0"),
                    Catch::Contains("--frames: unknown frame 'camera'"));
  CHECK_THROWS_WITH(rwhe::ParseRosFrames("cam=cam0,cam=cam1"), Catch::Contains("given twice"));
  CHECK_THROWS_WITH(rwhe::ParseRosFrames("base="), Catch::Contains("not a ROS frame name"));
  CHECK_THROWS_WITH(rwhe::ParseRosFrames("tool=my tool"), Catch::Contains("not a ROS frame name"));
  CHECK_THROWS_WITH(rwhe::ParseRosFrames("tool=\"/><evil"),
                    Catch::Contains("not a ROS frame name"));
  CHECK(rwhe::ParseRosFrames("").camera == "camera_optical_frame");
  // What tf2 refuses (ros2/geometry2 tf2/src/buffer_core.cpp): a leading '/'
  // (validateFrameId) and a transform from a frame to itself.
  CHECK_THROWS_WITH(rwhe::ParseRosFrames("base=/world"),
                    Catch::Contains("cannot start with a '/'") && Catch::Contains("base=world"));
  CHECK_THROWS_WITH(rwhe::ParseRosFrames("tool=link,cam=link"),
                    Catch::Contains("tool and cam are both 'link'"));
  CHECK_THROWS_WITH(rwhe::ParseRosFrames("target=tool0"),  // the default tool's name
                    Catch::Contains("tool and target are both 'tool0'"));
  CHECK(rwhe::ParseRosFrames("base=robot1/base_link,tool=robot1/tool0").base ==
        "robot1/base_link");  // '/' inside a name: a namespace, accepted
}

TEST_CASE("calibrate --ros writes the chosen method's X, read back to 1e-9", "[ros][cli]") {
  rwhe::SceneSpec spec;
  spec.num_views = 10;
  const rwhe::Problem scene = rwhe::MakeSyntheticProblem(spec);
  const fs::path dir = rwhe_test::TempDir("ros_cli");
  const std::string manifest = rwhe_test::WritePoseOnlyDataset(dir.string(), scene);
  const std::string ros = (dir / "handeye.yaml").string(), js = (dir / "out.json").string();
  const std::string base =
      "--dataset " + manifest + " --quiet --no-holdout --methods opencv.park,ceres.xc2 ";
  const std::string common = base + "--frames base=world,tool=flange,cam=cam0_optical ";
  const rwhe_test::ToolRun run =
      rwhe_test::RunTool(RWHE_CALIBRATE, common + "--ros " + ros + " --json " + js);
  INFO(run.err);
  REQUIRE(run.code == 0);
  const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile(js));
  const std::string recommended = j["recommended"]["method"];
  rwhe::Mat4 m;
  for (const auto& r : j["results"]) {
    if (r["method"] != recommended) continue;
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) m(a, b) = r["tool_from_cam"][a][b];
  }
  const YAML::Node doc = YAML::LoadFile(ros);
  CHECK(doc["rwhe"]["method"].as<std::string>() == recommended);
  CHECK(doc["parameters"]["eye_on_hand"].as<bool>());
  CHECK(doc["parameters"]["robot_effector_frame"].as<std::string>() == "flange");
  CHECK((FromYaml(doc["transformation"]).matrix() - m).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((FromYaml(doc["transformation"]).matrix() - spec.tool_from_cam.matrix())
            .cwiseAbs()
            .maxCoeff() < 1e-6);
  CHECK_THAT(run.out, Catch::Contains("rosrun tf2_ros static_transform_publisher"));
  CHECK_THAT(run.out, Catch::Contains("flange cam0_optical\n"));
  CHECK_THAT(run.out, Catch::Contains("world calib_target\n"));  // Z: base_from_target

  // --method chooses another; its name is in the file.
  REQUIRE(
      rwhe_test::RunTool(RWHE_CALIBRATE, common + "--ros " + ros + " --method opencv.park").code ==
      0);
  CHECK(YAML::LoadFile(ros)["rwhe"]["method"].as<std::string>() == "opencv.park");

  // Mistakes: one line, exit 2.
  const auto refused = [&](const std::string& args, const std::string& part) {
    const rwhe_test::ToolRun r = rwhe_test::RunTool(RWHE_CALIBRATE, base + args);
    INFO(args << "\n" << r.err);
    CHECK(r.code == 2);
    CHECK(rwhe_test::CountLines(r.err) == 1);
    CHECK_THAT(r.err, Catch::Contains(part));
  };
  refused("--ros " + ros + " --method ceres.rp1", "not among the methods run");
  refused("--method opencv.park", "give --ros");
  refused("--ros " + ros + " --frames cam=a,cam=b", "given twice");
  refused("--ros " + ros + " --frames base=/world", "tf2 frame ids cannot start with a '/'");
  refused("--ros " + ros + " --frames tool=link,cam=link", "both 'link'");
  refused("--frames tool=flange", "--frames names the frames of the --ros file: give --ros");
  refused("--ros " + ros + " --frames cam=cam0", "does not say optical");
  refused("--ros " + (dir / "hand-eye.yaml").string(), "a calibration name is a ROS name");
  refused("--ros " + ros + " --json " + ros, "is the --json file");
  refused("--ros " + manifest, "it would be overwritten");
  fs::remove_all(dir);
}
