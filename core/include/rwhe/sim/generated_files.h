// The generator's files (rwhe/sim/simulator.h makes the views): the dataset
// written in the dataset.yaml format with the images, the pose file and,
// optionally, the true camera; and make_dataset's checks of its output
// folder and of the camera file's name.
//
//   rwhe::GeneratedDataset d = rwhe::GenerateDataset(o, &std::cout);
//   rwhe::DatasetFileOptions files;  files.camera_file = "camera.yaml";
//   std::string why = rwhe::CheckOutputFolder("out", files, /*replace=*/false);
//   if (why.empty() && d.ok()) rwhe::WriteGeneratedDataset("out", "my_set", o, d, "make_dataset
//   ...", files);
#pragma once

#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/sim/simulator.h"

namespace rwhe {

// How the files are written (the defaults: today's layout, a 4x4 pose file
// and no camera file).
struct DatasetFileOptions {
  // Layout of RobotPosesVec.txt (the manifest's robot_poses.format).
  PoseFormat pose_format = PoseFormat::kMatrix4x4RowMajor;
  // Non-empty: the true camera is also written, as OpenCV's calibration
  // sample writes it (cv::FileStorage: camera_matrix, distortion_coefficients,
  // image_width, image_height), to this file beside the manifest (a plain
  // name ending in .yaml, .yml or .xml), and the manifest gets
  // `camera: {file: <name>}`: known intrinsics.
  std::string camera_file;
};
// "" when `name` is a usable DatasetFileOptions::camera_file, else why not.
std::string CheckCameraFileName(const std::string& name);

// Writes the true camera in OpenCV FileStorage form (YAML or XML by the
// extension of `path`). Throws rwhe::InputError when it cannot be written.
void WriteOpenCvCameraFile(const std::string& path, const Camera& camera);

// Writes dataset.yaml (named `name`, headed by `command`, with the true
// camera and the rendering settings for information), the pose file, the
// images and the camera file (files.camera_file) into `directory`, then
// reads the manifest back with LoadDataset. Throws rwhe::InputError when a
// file cannot be written or read back.
void WriteGeneratedDataset(const std::string& directory, const std::string& name,
                           const GeneratorOptions& options, const GeneratedDataset& dataset,
                           const std::string& command,
                           const DatasetFileOptions& files = DatasetFileOptions());

// The views' file names WriteGeneratedDataset writes (what --force replaces).
bool IsGeneratedFile(const std::string& file_name);

// "" when `directory` (--out, as given) may receive a dataset: it does not
// exist, is empty, or holds only the generator's files (IsGeneratedFile, or
// files.camera_file) and `replace` (--force) is set. Else why not.
std::string CheckOutputFolder(const std::string& directory, const DatasetFileOptions& files,
                              bool replace);
// Removes the generator's files from `directory` (what --force replaces);
// nothing when it does not exist.
void RemoveGeneratedFiles(const std::string& directory, const DatasetFileOptions& files);

// The dataset's name when none is given: the name of its folder ("a/b" and
// "a/b/" give "b").
std::string DatasetNameOfFolder(const std::string& directory);

// A command as one line for the manifest's header: words that hold blanks or
// shell characters in single quotes.
std::string CommandText(const std::vector<std::string>& words);

}  // namespace rwhe
