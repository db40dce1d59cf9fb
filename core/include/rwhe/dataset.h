// The dataset manifest (dataset.yaml), documented in datasets/README.md.
// LoadDataset validates every field and throws rwhe::InputError whose message
// names the file and the field, and says how to fix it. Unknown keys (with
// the nearest known one suggested) and keys given twice are errors too.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rwhe/board.h"
#include "rwhe/camera.h"
#include "rwhe/camera_file.h"
#include "rwhe/errors.h"
#include "rwhe/pose_format.h"
#include "rwhe/rigid.h"

namespace rwhe {

// Where the camera is. Eye-in-hand: on the tool; the unknowns are
// tool_from_cam (X) and base_from_target (Z). Eye-to-hand: fixed in the base
// frame, watching a board on the tool; the unknowns are base_from_cam and
// tool_from_target. PrepareProblem turns eye-to-hand data into the
// eye-in-hand form in one place (A_i -> inv(A_i) = tool_from_base_i), so that
// solvers and metrics see one form, in which X = base_from_cam and
// Z = tool_from_target:  inv(A_i) * base_from_cam * B_i = tool_from_target.
enum class Setup { kEyeInHand, kEyeToHand };
const char* SetupName(Setup setup);       // "eye_in_hand" | "eye_to_hand"
const char* HandEyeName(Setup setup);     // X: "tool_from_cam" | "base_from_cam"
const char* RobotWorldName(Setup setup);  // Z: "base_from_target" | "tool_from_target"

// Ground truth in the solvers' form: the fields are named for eye-in-hand;
// for eye-to-hand, tool_from_cam holds base_from_cam (X) and
// base_from_target holds tool_from_target (Z). The manifest uses the
// setup's own names (HandEyeName / RobotWorldName).
struct GroundTruth {
  Rigid tool_from_cam;     // X
  Rigid base_from_target;  // Z
};

struct Dataset {
  std::string manifest_path;  // as given
  std::string directory;      // folder of the manifest; relative paths start here
  std::string name;
  Setup setup = Setup::kEyeInHand;
  // Either images + board, or camera_poses (pose-only data).
  std::vector<std::string> image_files;  // full paths
  int image_width = 0;
  int image_height = 0;
  std::optional<BoardSpec> board;
  std::vector<Rigid> base_from_tool;   // one per view, metres, as the robot gives them
  std::vector<Rigid> cam_from_target;  // pose-only datasets, one per view
  std::string robot_pose_file;
  std::string camera_pose_file;
  // What the pose blocks said, as read (the frame and units strings as given
  // in the manifest), so that a file can be re-read another way.
  PoseFormat robot_pose_format = PoseFormat::kMatrix4x4RowMajor;
  std::string robot_pose_frame;  // "base_from_tool" | "tool_from_base"
  std::string robot_pose_units;  // "m" | "mm"
  PoseFormat camera_pose_format = PoseFormat::kMatrix4x4RowMajor;  // pose-only data
  std::string camera_pose_frame;  // "cam_from_target" | "target_from_cam"
  std::string camera_pose_units;
  // The pose files' lines as written (ReadPoseRows), for readers that try
  // another reading of the same numbers (the diagnosis): the files are read
  // once.
  std::vector<PoseRow> robot_pose_rows;
  std::vector<PoseRow> camera_pose_rows;  // pose-only data
  std::optional<GroundTruth> ground_truth;
  // Known intrinsics (the manifest's `camera:` block, or SetKnownCamera):
  // Zhang calibration is skipped. Its width/height equal image_width/height.
  std::optional<KnownCamera> camera;
  // The board's scale is one more unknown of the iterative methods (a board
  // printed at another scale, a size measured wrongly): the manifest's
  // board.fit_scale, or calibrate --fit-board-scale. The views' checks must
  // then not refuse a scale error the fit absorbs.
  bool fit_board_scale = false;

  bool HasImages() const { return !image_files.empty(); }
  size_t NumViews() const { return base_from_tool.size(); }
  // The robot's poses in the solvers' eye-in-hand form A_i X B_i = Z (the
  // one place where the setup is translated): base_from_tool as given for
  // eye-in-hand; for eye-to-hand its inverses, tool_from_base_i, so that
  // X = base_from_cam and Z = tool_from_target.
  std::vector<Rigid> SolverRobotPoses() const;
  // A short display name for view i (image file name or "pose <i+1>").
  std::string ViewName(size_t i) const;
};

// manifest_path: dataset.yaml, or a folder holding one (then
// Dataset::manifest_path is that folder's dataset.yaml).
Dataset LoadDataset(const std::string& manifest_path);

// Applies known intrinsics to an image dataset (calibrate --intrinsics FILE,
// which overrides the manifest's `camera:` block). A camera without a size
// takes the dataset's image_size; one with another size is refused with the
// reason, as are pose-only datasets and unusable models (Camera::CheckModel).
// Throws InputError naming cam.source.
void SetKnownCamera(Dataset* d, const KnownCamera& cam);

// Writes a manifest + pose file (used by the dataset generator and tests).
struct DatasetWriteSpec {
  std::string name;
  std::string source;
  std::string kind;
  std::vector<std::string> image_names;  // relative to the manifest
  int image_width = 0;
  int image_height = 0;
  BoardSpec board;
  std::vector<Rigid> base_from_tool;  // the robot's own poses, whatever the setup
  Setup setup = Setup::kEyeInHand;
  std::optional<GroundTruth> ground_truth;  // solvers' form, see GroundTruth
  std::string pose_file_name = "RobotPosesVec.txt";
  PoseFormat pose_format = PoseFormat::kMatrix4x4RowMajor;  // of the written pose file
  std::optional<Camera> camera;  // written as the inline `camera:` block (known intrinsics)
};
void WriteDataset(const std::string& directory, const DatasetWriteSpec& spec);

}  // namespace rwhe
