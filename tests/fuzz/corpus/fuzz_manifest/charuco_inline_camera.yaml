name: fuzz_charuco
source: written for the fuzzer
kind: synthetic
images: "*.png"
image_size: [80, 60]
robot_poses: {file: poses.txt, frame: tool_from_base, units: mm}
board: {type: charuco, squares: [7, 5], square_size: 0.04, marker_size: 0.03, dictionary: DICT_5X5_100}
camera:
  K: [[100, 0, 40], [0, 100, 30], [0, 0, 1]]
  dist: [-0.1, 0.01, 0, 0, 0]
ground_truth: null
