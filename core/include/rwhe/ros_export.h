// A calibration result in the forms ROS users paste: easy_handeye's YAML,
// the static_transform_publisher command (ROS 1 and ROS 2) and a URDF fixed
// joint. The frames are named by the user (--frames); the convention of each
// form is stated in what is written, because frame and Euler conventions are
// the commonest cause of a wrong hand-eye result in ROS.
//
// Eye-in-hand: X = tool_from_cam is published with parent = the tool
// (easy_handeye's robot_effector_frame) and child = the camera
// (tracking_base_frame). Eye-to-hand: X = base_from_cam, parent = the base
// (robot_base_frame). tf's transform parent -> child is parent_from_child:
// a point in the child frame maps into the parent frame by it.
#pragma once

#include <string>

#include "rwhe/dataset.h"
#include "rwhe/rigid.h"

namespace rwhe {

// ROS frame names; the defaults are the usual ones of a ROS-Industrial arm.
// The camera frame is rwhe's (OpenCV's) optical frame: z along the optical
// axis, x right, y down in the image, what REP 103 calls an _optical_frame.
// A camera driver's camera_link (x forward, z up) is another frame: name the
// driver's optical frame here, not camera_link.
struct RosFrames {
  std::string base = "base_link";
  std::string tool = "tool0";
  std::string camera = "camera_optical_frame";
  std::string target = "calib_target";
};

// "base=base_link,tool=flange,cam=camera_optical,target=board": the names
// given replace the defaults. Throws InputError (naming --frames) on an
// unknown key, an empty or invalid name (ROS names: letters, digits, '_',
// '/'), a key given twice, and what tf2 refuses (ros2/geometry2
// tf2/src/buffer_core.cpp): a name starting with '/' (validateFrameId) and
// two of the four frames under one name (a transform from a frame to itself,
// TF_SELF_TRANSFORM, or a frame with two parents).
RosFrames ParseRosFrames(const std::string& spec);

// The transform to publish: X with its parent and child frames.
struct RosTransform {
  std::string parent, child;
  Rigid parent_from_child = Rigid::Identity();
};
RosTransform HandEyeTransform(const Rigid& hand_eye, Setup setup, const RosFrames& frames);
// Z: base_from_target (eye-in-hand) or tool_from_target (eye-to-hand).
RosTransform RobotWorldTransform(const Rigid& robot_world, Setup setup, const RosFrames& frames);

// easy_handeye's calibration file (eye_on_hand, the four frame names,
// transformation: {x, y, z, qx, qy, qz, qw} in metres and a unit quaternion
// with qw >= 0), plus an rwhe: block with the method, the setup, the
// conventions and Z (robot_world) when given. Numbers with 17 significant
// digits: read back, they rebuild X to rounding.
std::string EasyHandeyeYaml(const Rigid& hand_eye, const Rigid* robot_world, Setup setup,
                            const RosFrames& frames, const std::string& method);

// The commands and the URDF joint for X, one per line, each preceded by a
// comment line with its convention:
//   ROS 1: rosrun tf2_ros static_transform_publisher x y z qx qy qz qw parent child
//   ROS 2: ros2 run tf2_ros static_transform_publisher --x ... --frame-id parent --child-frame-id
//   child URDF:  <joint ... type="fixed"><parent link/><child link/><origin xyz rpy/></joint>
// rpy is URDF's: roll about x, pitch about y, yaw about z, all about the
// parent's fixed axes, i.e. R = Rz(yaw) Ry(pitch) Rx(roll).
std::string RosPublishLines(const RosTransform& t);

}  // namespace rwhe
