setup: eye_to_hand
images: [a.png, b.png, c.png]
image_size: [80, 60]
image_note: grey
lens_focal_length_mm: 12
robot_poses: {file: poses.txt, format: matrix4x4_rowmajor, frame: base_from_tool, units: m}
board:
  type: apriltag
  family: tag36h11
  tags: [4, 3]
  tag_size: 0.05
  tag_spacing: 0.015
  first_id: 0
camera: {file: camera.yaml}
ground_truth:
  base_from_cam: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
  tool_from_target: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
