%YAML:1.0
---
image_width: 640
image_height: 480
came=_rmatrix: !!opencv-matrix
   rows: 4
   cols: 3
   :dtd 
  image_width: 640
image_height: 480
camera_matrix: {rows: 3, cols: 3, data: [600, 0, 319.,,,,,•,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,5, 0, 600, 239.5, 0, 0, 1]}
distorth: 3 data20: [ 6.0510000000000002e+02, 0., 3.255
00•0000000000e+022, 