name: fuzz
setup: eye_in_hand
images: [a.png, b.png, c.png]
image_size: [80, 60]
robot_poses:
  file: poses.txt
  format: matrix4x4_rowmajor
  frame: base_from_tool
  units: m
board:
  type: chessboard
  inner_corners: [9, 6]
  square_size: 0.03
ground_truth:
  tool_from_cam:
    - [1, 0, 0, 0.05]
    - [0, 1, 0, 0]
    - [0, 0, 1, 0.1]
    - [0, 0, 0, 1]
  base_from_target:
    - [1, 0, 0, 0.8]
    - [0, 1, 0, 0.1]
    - [0, 0, 1, 0]
    - [0, 0, 0, 1]
