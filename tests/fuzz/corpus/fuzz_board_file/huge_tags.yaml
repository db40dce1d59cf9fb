board:
  type: apriltag
  tags: [46341, 46341]
  tag_size: 0.05
