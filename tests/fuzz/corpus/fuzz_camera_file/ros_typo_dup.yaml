image_width: 640
image_height: 480
camera_matrix: {rows: 3, cols: 3, data: [600, 0, 319.5, 0, 600, 239.5, 0, 0, 1]}
distortion_coeficients: {rows: 1, cols: 5, data: [-0.2, 0.03, 0, 0, 0]}
image_width: 320
