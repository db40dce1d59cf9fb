name: sim
source: rendered
kind: synthetic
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
  square_size: 0.025
camera_truth:
  K:
    - [605.1, 0, 325.5]
    - [0, 604.8, 244.9]
    - [0, 0, 1]
  dist: [-0.05, 0, 0, 0, 0]
generator:
  seed: 1
  grey_levels: {black: 30, white: 220, background: 128}
