%YAML:1.0
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 6.0510000000000002e+02, 0., 3.2550000000000000e+02, 0.,
       6.0479999999999995e+02, 2.4490000000000001e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -5.0000000000000003e-02, 0., 0., 0., 0. ]
