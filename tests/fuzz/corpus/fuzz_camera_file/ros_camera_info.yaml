header: {frame_id: cam}
height: 480
width: 640
distortion_model: rational_polynomial
D: [-0.2, 0.03, 0, 0, 0, 0, 0, 0]
K: [600, 0, 319.5, 0, 600, 239.5, 0, 0, 1]
R: [1, 0, 0, 0, 1, 0, 0, 0, 1]
P: [600, 0, 319.5, 0, 0, 600, 239.5, 0, 0, 0, 1, 0]
