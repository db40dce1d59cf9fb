// Result files (rwhe/output_file.h): written atomically, and an output
// that would overwrite an input refused.
#include "rwhe/output_file.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "rwhe/dataset.h"
#include "test_util.h"

namespace fs = std::filesystem;

TEST_CASE("WriteFileAtomically: whole file or an error, no temporary left",
          "[core][output][hardening]") {
  const fs::path dir = rwhe_test::TempDir("atomic");
  const std::string path = (dir / "out.json").string();
  std::ofstream(path) << "old";
  rwhe::WriteFileAtomically(path, "new contents\n");
  CHECK(rwhe_test::ReadFile(path) == "new contents\n");
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  CHECK(files == 1);
  CHECK_INPUT_ERROR(rwhe::WriteFileAtomically((dir / "no" / "x.json").string(), "x"),
                    "does not exist");
  CHECK_INPUT_ERROR(rwhe::WriteFileAtomically(dir.string(), "x"), "it is a folder");
  if (fs::exists("/dev/full")) {
    CHECK_INPUT_ERROR(rwhe::WriteFileAtomically("/dev/full", "x"), "/dev/full", "the disk is full");
  }
  CHECK_NOTHROW(rwhe::WriteFileAtomically("/dev/null", "x"));
  CHECK(fs::is_character_file("/dev/null"));  // written in place, not replaced
  fs::remove_all(dir);
}

TEST_CASE("CheckOutputIsNotInput: the same file by any name is refused",
          "[core][output][hardening]") {
  const fs::path dir = rwhe_test::TempDir("same_file");
  const std::string manifest = (dir / "dataset.yaml").string();
  std::ofstream(manifest) << "x";
  fs::create_symlink(manifest, dir / "link.yaml");
  const std::vector<std::pair<std::string, std::string>> inputs{{"dataset manifest", manifest}};
  CHECK_INPUT_ERROR(rwhe::CheckOutputIsNotInput("--json", manifest, inputs), "--json",
                    "is the dataset manifest");
  CHECK_INPUT_ERROR(
      rwhe::CheckOutputIsNotInput("--json", (dir / "." / "dataset.yaml").string(), inputs),
      "is the dataset manifest");
  CHECK_INPUT_ERROR(rwhe::CheckOutputIsNotInput("--json", (dir / "link.yaml").string(), inputs),
                    "is the dataset manifest");
  CHECK_NOTHROW(rwhe::CheckOutputIsNotInput("--json", (dir / "out.json").string(), inputs));
  // Two outputs that do not exist yet, by two names of one path.
  CHECK_INPUT_ERROR(rwhe::CheckOutputIsNotInput("--ros", (dir / "sub" / ".." / "a.yaml").string(),
                                                {{"--json file", (dir / "a.yaml").string()}}),
                    "--ros", "is the --json file");
  fs::remove_all(dir);
}

TEST_CASE("CheckOutputPath: a file or a folder that cannot receive the output, named with the fix",
          "[core][output]") {
  const fs::path dir = rwhe_test::TempDir("output_path");
  const std::string d = dir.string();
  std::ofstream(dir / "plain.txt") << "x";
  const std::string file = (dir / "plain.txt").string();
  // Not asked for, an existing file, a new file in an existing folder, devices written in place.
  CHECK_NOTHROW(rwhe::CheckOutputPath("--json", ""));
  CHECK_NOTHROW(rwhe::CheckOutputPath("--json", file));
  CHECK_NOTHROW(rwhe::CheckOutputPath("--json", d + "/new.json"));
  CHECK_NOTHROW(rwhe::CheckOutputPath("--json", "/dev/null"));
  // Files.
  CHECK_INPUT_ERROR(rwhe::CheckOutputPath("--json", d + "/no/run.json"),
                    "--json " + d + "/no/run.json: its folder " + d +
                        "/no does not exist; create it first (mkdir -p " + d + "/no)");
  CHECK_INPUT_ERROR(rwhe::CheckOutputPath("--json", d), "--json " + d + ": it is a folder",
                    std::string("name a file in it"));
  CHECK_INPUT_ERROR(rwhe::CheckOutputPath("--ros", d + "/later/"), "--ros " + d + "/later/:",
                    std::string("it names a folder (ends in /); name a file"));
  CHECK_INPUT_ERROR(rwhe::CheckOutputPath("--json", file + "/run.json"),
                    file + " is a file, not a folder; name a file in a folder");
  // Folders: a file given as one, one to create under a file, one to create (fine).
  CHECK_INPUT_ERROR(
      rwhe::CheckOutputPath("--report", file, rwhe::OutputKind::kFolder, "report.html"),
      "--report " + file + " is a file: give a folder (report.html goes in it)");
  CHECK_INPUT_ERROR(
      rwhe::CheckOutputPath("--out", file + "/sub", rwhe::OutputKind::kFolder),
      "--out " + file + "/sub: cannot create it: " + file + " is a file, not a folder");
  CHECK_NOTHROW(rwhe::CheckOutputPath("--out", d + "/a/b", rwhe::OutputKind::kFolder));
  CHECK_FALSE(fs::exists(dir / "a"));  // checked, not created
  // An existing folder: the file that goes in it is checked too.
  fs::create_directories(dir / "report" / "report.html");
  CHECK_INPUT_ERROR(
      rwhe::CheckOutputPath("--report", d + "/report", rwhe::OutputKind::kFolder, "report.html"),
      "report.html", "it is a folder");
}

TEST_CASE("DatasetInputs: the manifest, the pose files and every image, for CheckOutputIsNotInput",
          "[core][output]") {
  const fs::path dir = rwhe_test::TempDir("dataset_inputs");
  const rwhe::Dataset d = rwhe::LoadDataset(rwhe_test::WritePlaceholderImageDataset(dir, ""));
  const std::vector<std::pair<std::string, std::string>> inputs = rwhe::DatasetInputs(d);
  REQUIRE(inputs.size() == 6);
  CHECK(inputs[0] == std::make_pair(std::string("dataset manifest"), d.manifest_path));
  CHECK(inputs[1] == std::make_pair(std::string("robot pose file"), d.robot_pose_file));
  CHECK(fs::path(inputs[1].second).filename() == "poses.txt");
  CHECK(inputs[2].first == "camera pose file");
  CHECK(inputs[2].second.empty());  // an image dataset has none: ignored
  for (size_t i = 3; i < 6; ++i) {
    CHECK(inputs[i].first == "image");
    CHECK(inputs[i].second == d.image_files[i - 3]);
  }
  CHECK_INPUT_ERROR(rwhe::CheckOutputIsNotInput("--json", d.image_files[1], inputs), "--json",
                    "is the image");
  CHECK_INPUT_ERROR(rwhe::CheckOutputIsNotInput("--ros", (dir / "poses.txt").string(), inputs),
                    "--ros", "is the robot pose file");
  CHECK_NOTHROW(rwhe::CheckOutputIsNotInput("--json", (dir / "out.json").string(), inputs));
}
