#include "rwhe/ros_export.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <initializer_list>
#include <set>
#include <sstream>
#include <utility>

namespace rwhe {

namespace {

// A ROS frame name: letters, digits, '_' and '/', not starting with a digit.
bool ValidRosName(const std::string& name) {
  if (name.empty() || name.size() > 256) return false;
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '/';
    if (!ok) return false;
  }
  return !(name[0] >= '0' && name[0] <= '9');
}

// 17 significant digits: a double read back is the same double.
std::string Number(double v) {
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

// `key: {name: value, ...}` in the order given.
void EmitNamedValues(YAML::Emitter& out, const char* key,
                     std::initializer_list<std::pair<const char*, double>> values) {
  out << YAML::Key << key << YAML::Value << YAML::BeginMap;
  for (const auto& [name, v] : values) out << YAML::Key << name << YAML::Value << v;
  out << YAML::EndMap;
}

// easy_handeye's form: transformation: {x, y, z, qx, qy, qz, qw}.
void EmitTransformation(YAML::Emitter& out, const Rigid& t) {
  const Eigen::Quaterniond q = CanonicalQuaternion(t.linear());
  const Vec3 p = t.translation();
  EmitNamedValues(out, "transformation",
                  {{"x", p.x()},
                   {"y", p.y()},
                   {"z", p.z()},
                   {"qx", q.x()},
                   {"qy", q.y()},
                   {"qz", q.z()},
                   {"qw", q.w()}});
}

// geometry_msgs/Transform's form: translation: {x, y, z}, rotation: {x, y, z, w}.
void EmitTranslationRotation(YAML::Emitter& out, const Rigid& t) {
  const Eigen::Quaterniond q = CanonicalQuaternion(t.linear());
  const Vec3 p = t.translation();
  EmitNamedValues(out, "translation", {{"x", p.x()}, {"y", p.y()}, {"z", p.z()}});
  EmitNamedValues(out, "rotation", {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}});
}

// What the transformation is, for the files' first comment.
std::string TransformComment(const RosFrames& frames, const char* parent_key,
                             const char* child_key) {
  std::string s = std::string("the ") + parent_key + " -> " + child_key +
                  " transform (parent -> child, parent_from_child), metres, unit quaternion "
                  "(w >= 0). ";
  if (frames.camera_is_link) {
    s += std::string(child_key) + " '" + frames.camera +
         "' is the camera's body frame (x forward, z up): rwhe's optical X times "
         "inverse(link_from_optical)";
  } else {
    s += std::string(child_key) +
         " is the camera's optical frame (z along the optical axis, x right, y down), not the "
         "driver's camera_link";
  }
  return s;
}

}  // namespace

Rigid Rep103LinkFromOptical() {
  return MakeRigid(RotationFromYawPitchRoll(Vec3(-M_PI / 2, 0, -M_PI / 2)), Vec3::Zero());
}

std::vector<std::string> SetCameraFrame(RosFrames* frames, const std::string& from_optical,
                                        bool is_optical) {
  const std::string& cam = frames->camera;
  if (!from_optical.empty() && is_optical) {
    throw InputError(
        "--camera-link-from-optical and --camera-frame-is-optical contradict each other: the "
        "camera frame '" +
        cam + "' is either the optical frame or the body frame");
  }
  if (from_optical.empty()) {
    if (is_optical || cam.find("optical") != std::string::npos) return {};
    throw InputError(
        "--frames cam=" + cam +
        ": rwhe's X ends in the camera's optical frame (z along the optical axis, x right, y "
        "down; REP 103 names it *_optical_frame), and '" +
        cam +
        "' does not say optical: a camera_link is a body frame (x forward, z up), 90 deg "
        "off. Name the driver's optical frame (e.g. cam=camera_color_optical_frame), or add "
        "--camera-link-from-optical to publish X to '" +
        cam + "' (REP 103), or --camera-frame-is-optical if '" + cam + "' is an optical frame");
  }
  frames->camera_is_link = true;
  if (from_optical == "rep103") {
    frames->link_from_optical = Rep103LinkFromOptical();
    return {
        "camera frame '" + cam +
        "' is a body frame: X is published to it by REP 103 (optical = link turned by rpy(-pi/2, "
        "0, -pi/2), same origin); if the driver puts its optical frame off the link (tf2_echo " +
        cam +
        " OPTICAL shows a translation), give that transform: --camera-link-from-optical "
        "x,y,z,qx,qy,qz,qw"};
  }
  std::vector<double> v;
  std::stringstream in(from_optical);
  std::string item;
  while (std::getline(in, item, ',')) {
    const char* begin = item.c_str();
    char* end = nullptr;
    const double d = std::strtod(begin, &end);
    if (item.empty() || end == begin || *end != '\0' || !std::isfinite(d)) {
      v.clear();
      break;
    }
    v.push_back(d);
  }
  const Eigen::Quaterniond q =
      v.size() == 7 ? Eigen::Quaterniond(v[6], v[3], v[4], v[5]) : Eigen::Quaterniond(0, 0, 0, 0);
  if (v.size() != 7 || std::abs(q.norm() - 1.0) > 1e-6) {
    throw InputError("--camera-link-from-optical '" + from_optical +
                     "': expected 'rep103' or x,y,z,qx,qy,qz,qw (metres and a unit quaternion, "
                     "as tf2_echo LINK OPTICAL prints link_from_optical)");
  }
  frames->link_from_optical = MakeRigid(q.normalized(), Vec3(v[0], v[1], v[2]));
  return {"camera frame '" + cam + "' is a body frame: X is published to it through the given " +
          "link_from_optical"};
}

std::string RosCalibrationName(const std::string& option, const std::string& path) {
  const std::string name = std::filesystem::path(path).stem().string();
  bool ok = !name.empty() && !(name[0] >= '0' && name[0] <= '9');
  for (const char c : name) {
    ok = ok &&
         ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_');
  }
  if (!ok) {
    throw InputError(option + " " + path +
                     ": easy_handeye names the calibration after the file ('" + name +
                     "'), and a calibration name is a ROS name: letters, digits and '_', not "
                     "starting with a digit; rename the file");
  }
  return name;
}

RosFrames ParseRosFrames(const std::string& spec) {
  RosFrames frames;
  std::set<std::string> seen;
  std::stringstream in(spec);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    const std::string key = item.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : item.substr(eq + 1);
    std::string* slot = key == "base"     ? &frames.base
                        : key == "tool"   ? &frames.tool
                        : key == "cam"    ? &frames.camera
                        : key == "target" ? &frames.target
                                          : nullptr;
    const std::string shown = item.size() > 60 ? item.substr(0, 57) + "..." : item;
    if (!slot) {
      throw InputError("--frames: unknown frame '" + shown.substr(0, shown.find('=')) +
                       "': give base=, tool=, cam= and target=, e.g. "
                       "--frames base=base_link,tool=tool0,cam=camera_optical_frame");
    }
    if (!seen.insert(key).second) throw InputError("--frames: '" + key + "' is given twice");
    if (!ValidRosName(value)) {
      throw InputError("--frames: '" + shown +
                       "' is not a ROS frame name (letters, digits, '_' and '/', not starting "
                       "with a digit)");
    }
    // tf2's rule (ros2/geometry2, tf2/src/buffer_core.cpp,
    // BufferCore::validateFrameId): "in tf2 frame_ids cannot start with a
    // '/'" (nor be empty, checked above); ROS 1's tf prefix is gone.
    if (value[0] == '/') {
      throw InputError("--frames: '" + shown +
                       "': tf2 frame ids cannot start with a '/' (tf2's validateFrameId refuses "
                       "them): give " +
                       key + "=" + value.substr(value.find_first_not_of('/')));
    }
    *slot = value;
  }
  // One name per frame. tf2 ignores a transform whose parent and child are
  // one frame (BufferCore::setTransformImpl, TF_SELF_TRANSFORM), and two of
  // the four frames under one name give that frame two parents in the tree.
  const std::pair<const char*, const std::string*> named[] = {{"base", &frames.base},
                                                              {"tool", &frames.tool},
                                                              {"cam", &frames.camera},
                                                              {"target", &frames.target}};
  for (size_t a = 0; a < 4; ++a) {
    for (size_t b = a + 1; b < 4; ++b) {
      if (*named[a].second != *named[b].second) continue;
      throw InputError(std::string("--frames: ") + named[a].first + " and " + named[b].first +
                       " are both '" + *named[a].second +
                       "': tf2 needs one name per frame (a transform from a frame to itself is "
                       "ignored, TF_SELF_TRANSFORM); give each of base, tool, cam and target its "
                       "own name");
    }
  }
  return frames;
}

RosTransform HandEyeTransform(const Rigid& hand_eye, Setup setup, const RosFrames& frames) {
  const Rigid published =
      frames.camera_is_link ? Rigid(hand_eye * frames.link_from_optical.inverse()) : hand_eye;
  return {setup == Setup::kEyeInHand ? frames.tool : frames.base, frames.camera, published};
}

RosTransform RobotWorldTransform(const Rigid& robot_world, Setup setup, const RosFrames& frames) {
  return {setup == Setup::kEyeInHand ? frames.base : frames.tool, frames.target, robot_world};
}

std::string EasyHandeyeYaml(const Rigid& hand_eye, const Rigid* robot_world, Setup setup,
                            const RosFrames& frames, const std::string& method,
                            const std::string& name) {
  const bool in_hand = setup == Setup::kEyeInHand;
  const RosTransform x = HandEyeTransform(hand_eye, setup, frames);
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::Comment("easy_handeye calibration by rwhe (" + method + "). transformation: " +
                       TransformComment(frames,
                                        in_hand ? "robot_effector_frame" : "robot_base_frame",
                                        "tracking_base_frame"));
  out << YAML::BeginMap;
  out << YAML::Key << "parameters" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "namespace" << YAML::Value << "/" + name + "/";
  out << YAML::Key << "move_group_namespace" << YAML::Value << "/";
  out << YAML::Key << "move_group" << YAML::Value << "manipulator";
  out << YAML::Key << "eye_on_hand" << YAML::Value << in_hand;
  out << YAML::Key << "robot_base_frame" << YAML::Value << frames.base;
  out << YAML::Key << "robot_effector_frame" << YAML::Value << frames.tool;
  out << YAML::Key << "tracking_base_frame" << YAML::Value << frames.camera;
  out << YAML::Key << "tracking_marker_frame" << YAML::Value << frames.target;
  out << YAML::EndMap;
  EmitTransformation(out, x.parent_from_child);
  out << YAML::Key << "rwhe" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "method" << YAML::Value << method;
  out << YAML::Key << "setup" << YAML::Value << SetupName(setup);
  out << YAML::Key << "hand_eye" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << HandEyeName(setup);
  out << YAML::Key << "parent" << YAML::Value << x.parent;
  out << YAML::Key << "child" << YAML::Value << x.child;
  EmitTransformation(out, x.parent_from_child);
  out << YAML::EndMap;
  if (frames.camera_is_link) {
    out << YAML::Key << "link_from_optical" << YAML::Value << YAML::BeginMap;
    EmitTransformation(out, frames.link_from_optical);
    out << YAML::EndMap;
  }
  if (robot_world) {
    const RosTransform z = RobotWorldTransform(*robot_world, setup, frames);
    out << YAML::Key << "robot_world" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << RobotWorldName(setup);
    out << YAML::Key << "parent" << YAML::Value << z.parent;
    out << YAML::Key << "child" << YAML::Value << z.child;
    EmitTransformation(out, *robot_world);
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::string EasyHandeye2Calib(const Rigid& hand_eye, Setup setup, const RosFrames& frames,
                              const std::string& method, const std::string& name) {
  const bool in_hand = setup == Setup::kEyeInHand;
  const RosTransform x = HandEyeTransform(hand_eye, setup, frames);
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::Comment("easy_handeye2 calibration by rwhe (" + method + ", " +
                       std::string(HandEyeName(setup)) + "). transform: " +
                       TransformComment(frames,
                                        in_hand ? "robot_effector_frame" : "robot_base_frame",
                                        "tracking_base_frame") +
                       ". easy_handeye2 loads ~/.ros2/easy_handeye2/calibrations/" + name +
                       ".calib (ros2 launch easy_handeye2 publish.launch.py name:=" + name + ")");
  out << YAML::BeginMap;
  out << YAML::Key << "parameters" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << name;
  out << YAML::Key << "calibration_type" << YAML::Value
      << (in_hand ? "eye_in_hand" : "eye_on_base");
  out << YAML::Key << "robot_base_frame" << YAML::Value << frames.base;
  out << YAML::Key << "robot_effector_frame" << YAML::Value << frames.tool;
  out << YAML::Key << "tracking_base_frame" << YAML::Value << frames.camera;
  out << YAML::Key << "tracking_marker_frame" << YAML::Value << frames.target;
  out << YAML::Key << "freehand_robot_movement" << YAML::Value << false;
  out << YAML::Key << "move_group_namespace" << YAML::Value << "/";
  out << YAML::Key << "move_group" << YAML::Value << "manipulator";
  out << YAML::EndMap;
  out << YAML::Key << "transform" << YAML::Value << YAML::BeginMap;
  EmitTranslationRotation(out, x.parent_from_child);
  out << YAML::EndMap;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::string RosPublishLines(const RosTransform& t) {
  const Eigen::Quaterniond q = CanonicalQuaternion(t.parent_from_child.linear());
  const Vec3 p = t.parent_from_child.translation();
  const Vec3 ypr = YawPitchRollFromRotation(t.parent_from_child.linear());
  const std::string xyz = Number(p.x()) + " " + Number(p.y()) + " " + Number(p.z());
  const std::string quat =
      Number(q.x()) + " " + Number(q.y()) + " " + Number(q.z()) + " " + Number(q.w());
  std::string s;
  s += "# ROS 1: x y z (m) qx qy qz qw parent child: the transform parent -> child "
       "(parent_from_child)\n";
  s += "rosrun tf2_ros static_transform_publisher " + xyz + " " + quat + " " + t.parent + " " +
       t.child + "\n";
  s += "# ROS 2 (Humble and later)\n";
  s += "ros2 run tf2_ros static_transform_publisher --x " + Number(p.x()) + " --y " +
       Number(p.y()) + " --z " + Number(p.z()) + " --qx " + Number(q.x()) + " --qy " +
       Number(q.y()) + " --qz " + Number(q.z()) + " --qw " + Number(q.w()) + " --frame-id " +
       t.parent + " --child-frame-id " + t.child + "\n";
  s += "# URDF: rpy = roll about x, pitch about y, yaw about z, fixed axes: R = Rz(yaw) Ry(pitch) "
       "Rx(roll), radians\n";
  s += "<joint name=\"" + t.parent + "_to_" + t.child + "\" type=\"fixed\"><parent link=\"" +
       t.parent + "\"/><child link=\"" + t.child + "\"/><origin xyz=\"" + xyz + "\" rpy=\"" +
       Number(ypr.z()) + " " + Number(ypr.y()) + " " + Number(ypr.x()) + "\"/></joint>\n";
  return s;
}

}  // namespace rwhe
