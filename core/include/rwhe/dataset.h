// The dataset manifest (dataset.yaml), documented in datasets/README.md.
// LoadDataset validates every field and throws rwhe::InputError whose message
// names the file and the field, and says how to fix it.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rwhe/rigid.h"

namespace rwhe {

// Bad user input (files, manifests, data): the CLI prints what() and exits 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct BoardSpec {
  std::string type = "chessboard";
  int cols = 0;  // inner corners along x (chessboard)
  int rows = 0;  // inner corners along y
  double square_size = 0.0;  // metres
  // Target-frame coordinates of corner id = r * cols + c: (c * s, r * s, 0).
  Vec3 CornerPoint(int id) const;
  int NumCorners() const { return cols * rows; }
};

enum class Setup { kEyeInHand };

struct GroundTruth {
  Rigid tool_from_cam;
  Rigid base_from_target;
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
  std::vector<Rigid> base_from_tool;  // one per view, metres
  std::vector<Rigid> cam_from_target;  // pose-only datasets, one per view
  std::string robot_pose_file;
  std::string camera_pose_file;
  std::optional<GroundTruth> ground_truth;

  bool HasImages() const { return !image_files.empty(); }
  size_t NumViews() const { return base_from_tool.size(); }
  // A short display name for view i (image file name or "pose <i+1>").
  std::string ViewName(size_t i) const;
};

Dataset LoadDataset(const std::string& manifest_path);

// Reads a pose file of 16 whitespace-separated numbers per line (row-major
// 4x4). units "m" or "mm". Throws InputError naming file and line.
std::vector<Rigid> ReadPoseFile(const std::string& path, const std::string& units);

// Writes a manifest + pose file (used by the dataset generator and tests).
struct DatasetWriteSpec {
  std::string name;
  std::string source;
  std::string kind;
  std::vector<std::string> image_names;  // relative to the manifest
  int image_width = 0;
  int image_height = 0;
  BoardSpec board;
  std::vector<Rigid> base_from_tool;
  std::optional<GroundTruth> ground_truth;
  std::string pose_file_name = "RobotPosesVec.txt";
};
void WriteDataset(const std::string& directory, const DatasetWriteSpec& spec);

}  // namespace rwhe
