images: [a.png, b.png, c.png]
image_size: [80, 60]
robot_poses: {file: /dev/zero, frame: base_from_tool, units: m}
board: {type: chessboard, inner_corners: [9, 6], square_size: 0.03}
