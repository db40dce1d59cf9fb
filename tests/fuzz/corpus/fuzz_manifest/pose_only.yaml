name: poses
robot_poses: {file: quat.txt, format: xyz_quat_xyzw, frame: base_from_tool, units: m}
camera_poses: {file: cam.txt, format: matrix4x4_rowmajor, frame: target_from_cam, units: m}
notes: {anything: [1, 2, 3]}
