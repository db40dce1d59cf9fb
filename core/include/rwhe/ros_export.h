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
#include <vector>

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
  // The camera frame is a body frame (camera_link), reached from the optical
  // frame by link_from_optical: X is published to it as
  // parent_from_link = parent_from_optical * inverse(link_from_optical).
  bool camera_is_link = false;
  Rigid link_from_optical = Rigid::Identity();
};

// REP 103: a camera's body frame (x forward, y left, z up) and its optical
// frame (z forward, x right, y down) share their origin, the optical frame
// turned by rpy(-pi/2, 0, -pi/2): link_from_optical.
Rigid Rep103LinkFromOptical();

// What the camera frame --frames names is: the optical frame (rwhe's X ends
// there) unless from_optical is given. from_optical: "" (not given), "rep103"
// (REP 103's turn, no offset) or "x,y,z,qx,qy,qz,qw" (link_from_optical as
// tf2_echo LINK OPTICAL prints it: metres, unit quaternion). A camera name
// without "optical" in it is refused (InputError naming --frames and both
// ways out) unless declared optical (is_optical) or a link (from_optical):
// publishing the optical X under camera_link's name puts the camera 90 deg
// off and gives the optical frame a second parent. Returns the notes to print
// (the convention used), empty for an optical frame.
std::vector<std::string> SetCameraFrame(RosFrames* frames, const std::string& from_optical,
                                        bool is_optical);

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
//
// The layout is easy_handeye's since v0.3.0 (IFL-CAMP/easy_handeye,
// handeye_calibration.py, HandeyeCalibration.from_dict): parameters: holds
// HandeyeCalibrationParameters' constructor arguments (namespace,
// move_group_namespace, move_group, eye_on_hand and the four frames; nothing
// else, or the constructor refuses it) and transformation: the transform.
// `name` is the calibration's name, easy_handeye's namespace: its
// publish.launch finds ~/.ros/easy_handeye/NAME.yaml.
std::string EasyHandeyeYaml(const Rigid& hand_eye, const Rigid* robot_world, Setup setup,
                            const RosFrames& frames, const std::string& method,
                            const std::string& name);

// easy_handeye2's calibration file (marcoesposito1988/easy_handeye2,
// handeye_calibration.py load_calibration: yaml.full_load, then
// rosidl_runtime_py's set_message_fields into an
// easy_handeye2_msgs/HandeyeCalibration): parameters: {name,
// calibration_type: eye_in_hand | eye_on_base, the four frames,
// freehand_robot_movement, move_group_namespace, move_group} and transform:
// {translation: {x, y, z}, rotation: {x, y, z, w}}. No other key (the
// message has none): rwhe's notes are comments. easy_handeye2 loads
// ~/.ros2/easy_handeye2/calibrations/NAME.calib.
std::string EasyHandeye2Calib(const Rigid& hand_eye, Setup setup, const RosFrames& frames,
                              const std::string& method, const std::string& name);

// The calibration name a --ros/--ros2 file gives easy_handeye(2): its file
// name without the extension. Throws InputError (naming `option`) when it is
// not a ROS name (letters, digits and '_', not starting with a digit), which
// easy_handeye could not store as a namespace.
std::string RosCalibrationName(const std::string& option, const std::string& path);

// The commands and the URDF joint for X, one per line, each preceded by a
// comment line with its convention:
//   ROS 1: rosrun tf2_ros static_transform_publisher x y z qx qy qz qw parent child
//   ROS 2: ros2 run tf2_ros static_transform_publisher --x ... --frame-id parent --child-frame-id
//   child URDF:  <joint ... type="fixed"><parent link/><child link/><origin xyz rpy/></joint>
// rpy is URDF's: roll about x, pitch about y, yaw about z, all about the
// parent's fixed axes, i.e. R = Rz(yaw) Ry(pitch) Rx(roll).
std::string RosPublishLines(const RosTransform& t);

}  // namespace rwhe
