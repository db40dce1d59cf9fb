// The dataset generator behind tools/make_dataset: robot and camera poses with
// a known answer, rendered views of a chessboard, ChArUco board or AprilTag
// grid (rwhe/sim/render.h), optional partial occlusion, a check that each
// view reads back as it should; rwhe/sim/generated_files.h writes the dataset
// in the dataset.yaml format.
// Everything follows from the options: the same options give the same bytes.
//
//   rwhe::GeneratorOptions o;                 // 12 views of a 9 x 6 chessboard
//   o.board = ...;  o.setup = rwhe::Setup::kEyeToHand;  o.occlusion = 0.3;
//   std::string why = o.Check();              // "" when valid
//   rwhe::GeneratedDataset d = rwhe::GenerateDataset(o, &std::cout);
//   if (d.ok()) rwhe::WriteGeneratedDataset("out", "my_set", o, d, "make_dataset ...");
//
// Setups (the ground truth is always kept in the solvers' form A_i X B_i = Z,
// rwhe::GroundTruth):
//   eye-in-hand  camera on the tool:  X = tool_from_cam, Z = base_from_target,
//                base_from_tool_i = Z * target_from_cam_i * inv(X).
//   eye-to-hand  camera fixed, board on the tool:  X = base_from_cam,
//                Z = tool_from_target, A_i = tool_from_base_i, so that
//                inv(base_from_tool_i) * base_from_cam * cam_from_target_i
//                = tool_from_target, i.e. base_from_tool_i = X * B_i * inv(Z).
//
// Camera poses: rwhe::MakeSyntheticProblem's sampler (distance, tilt between
// the optical axis and the board normal, roll about the optical axis), aimed
// at the middle of the board's printed pattern; a view is kept when the whole
// pattern is at least edge_margin px inside the distorted image.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/noise.h"
#include "rwhe/rigid.h"
#include "rwhe/sim/render.h"

namespace rwhe {

struct GeneratorOptions {
  int views = 12;
  uint64_t seed = 1;
  Camera camera;    // default: 1024 x 768, f = 900 px, mild barrel distortion
  BoardSpec board;  // default: chessboard, 9 x 6 inner corners of 30 mm
  Setup setup = Setup::kEyeInHand;
  // The answer in the solvers' form (see above). Defaults: DefaultToolFromCam
  // and DefaultBaseFromTarget for eye-in-hand, DefaultBaseFromCam and
  // DefaultToolFromTarget for eye-to-hand (set by SetDefaultTruth).
  Rigid x;
  Rigid z;
  double min_distance = 0.35;  // camera to pattern centre, metres
  double max_distance = 0.6;
  double max_tilt_deg = 35.0;  // optical axis to board normal
  double max_roll_deg = 45.0;  // spin about the optical axis, +-
  double edge_margin = 20.0;   // every corner this far inside the image, px
  RenderOptions render;        // supersample, blur, noise (noise_seed is set per view)
  // Fraction of the views with a grey card over part of the board (coded
  // boards only: a chessboard detector needs every corner).
  double occlusion = 0.0;
  // Detect each view (the chessboard with cv::findChessboardCorners +
  // cornerSubPix, coded boards with the project's detector) and skip those
  // not read as they should: the board found, its corners within
  // check_tolerance_px of the truth, all of them in a view without occluder.
  bool check = true;
  double check_tolerance_px = 0.5;
  // Non-empty: the views are rendered at these robot poses (base_from_tool,
  // as a pose file gives them; make_dataset --robot-poses), one view each
  // in their order, instead of sampled ones: `views` and the sampler's
  // bounds (distances, tilt, roll) are not used. A pose that leaves part of
  // the board outside the image (edge_margin) or fails the check is an
  // error naming it, not a skipped view.
  std::vector<Rigid> robot_poses;
  // Non-zero: the pose file holds what a robot with this noise reports,
  // not the true poses. Each view's written base_from_tool is N *
  // base_from_tool, N drawn per view (the study's rule, rwhe/noise.h; its
  // stream is the view's own, so a view's draw does not depend on the
  // others); the images and the ground truth are the noise-free ones.
  // make_dataset --robot-noise study.
  RobotPoseNoise robot_noise;

  GeneratorOptions();
  void SetDefaultTruth();  // x and z for `setup`
  // "" when valid, else a message naming the option.
  std::string Check() const;
};

// Eye-to-hand defaults: a camera 1.2 m from the base looking down at the
// workspace, and a board 8 cm off the flange.
Rigid DefaultBaseFromCam();
Rigid DefaultToolFromTarget();

// Robot pose of a view: eye-in-hand Z * inv(B) * inv(X), eye-to-hand
// X * B * inv(Z) (both the robot's base_from_tool).
Rigid RobotPose(Setup setup, const Rigid& x, const Rigid& z, const Rigid& cam_from_target);
// Its inverse, the board's pose in the camera at a robot pose: eye-in-hand
// inv(X) * inv(base_from_tool) * Z, eye-to-hand inv(X) * base_from_tool * Z.
Rigid CamFromTarget(Setup setup, const Rigid& x, const Rigid& z, const Rigid& base_from_tool);

// Candidate views in the sampler's order (before the visibility filter); the
// first ones do not depend on `count`.
struct PoseSample {
  Rigid cam_from_target;
  Rigid base_from_tool;  // the robot's pose, as written to the pose file
};
std::vector<PoseSample> SamplePoses(const GeneratorOptions& options, int count);

// A convex card over part of the board in target coordinates (metres): a
// rotated rectangle over 10-35% of the board's corners, and its grey.
// Deterministic in `seed`.
struct Occluder {
  std::vector<Vec2> polygon;
  double grey = 100.0;
};
Occluder SampleOccluder(const BoardSpec& board, uint64_t seed);
// Board corners inside the polygon.
std::vector<int> HiddenCorners(const BoardSpec& board, const std::vector<Vec2>& polygon);

struct GeneratedView {
  std::string image_name;  // im_01.png, ...
  cv::Mat image;
  Rigid cam_from_target;
  Rigid base_from_tool;           // the true pose (the one rendered)
  Rigid reported_base_from_tool;  // the pose file's: the truth, or with robot_noise N * it
  size_t candidate = 0;           // index in the sampler's order
  std::vector<Vec2> occluder;     // empty: none
  int corners_detected = -1;      // -1: not checked
  double detection_error = -1;    // px, largest; -1: not checked
};

struct GeneratedDataset {
  std::vector<GeneratedView> views;
  int skipped_visibility = 0;
  int skipped_detection = 0;
  std::string error;  // "" when every requested view was made
  bool ok() const { return error.empty(); }
};

// Renders and checks the views; progress lines go to `log` (may be null).
GeneratedDataset GenerateDataset(const GeneratorOptions& options, std::ostream* log);

// ---------------------------------------------------------------------------
// make_dataset's board and camera flags as plain values: tools/make_dataset
// parses its flags into these (its output folder's checks are in
// rwhe/sim/generated_files.h).
//
//   rwhe::BoardRequest b;  b.type = rwhe::BoardType::kAprilTag;  b.cols = 6;
//   o.board = b.Make();    // 6 x 3 tags of 50 mm, 15 mm apart, tag36h11

// The board of the --board, --cols, ... flags, each type's defaults where a
// value is not given: chessboard 9 x 6 inner corners of 30 mm; ChArUco 7 x 5
// squares of 40 mm, markers 0.75 of the square; AprilTag 4 x 3 tags of 50 mm,
// tag_spacing 0.3 of the tag (Kalibr's usual), or a tenth of the tag more
// than the family's outer bits where that is too tight (tagStandard41h12).
struct BoardRequest {
  BoardType type = BoardType::kChessboard;
  int cols = 0;  // 0: the type's default
  int rows = 0;
  double square = 0.0;  // <= 0: the default (also for marker and tag_size)
  double marker = 0.0;
  std::string dictionary = "DICT_5X5_100";
  std::string family = "tag36h11";
  double tag_size = 0.0;
  double tag_spacing = -1.0;  // < 0: the default
  int first_id = 0;

  BoardSpec Make() const;  // not checked: GeneratorOptions::Check does that
};

// The camera of the --width, --fx, ... flags: fy = fx and the principal
// point at the image centre where not given, k3 = 0 when 4 coefficients are.
struct CameraRequest {
  int width = 1024;
  int height = 768;
  double fx = 900.0;
  double fy = 0.0;                                                // 0: same as fx
  double cx = -1.0;                                               // < 0: width / 2
  double cy = -1.0;                                               // < 0: height / 2
  std::vector<double> dist = {-0.15, 0.05, 0.001, -0.0005, 0.0};  // k1 k2 p1 p2 [k3]

  // "" when Make() can build the camera, else a message naming the flag.
  std::string Check() const;
  Camera Make() const;
};

}  // namespace rwhe
