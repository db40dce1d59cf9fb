board:
  type: apriltag
  family: tagStandard41h12
  tags: [6, 4]
  tag_size: 0.08
  tag_spacing: 0.02
  first_id: 10
notes: printed A3
