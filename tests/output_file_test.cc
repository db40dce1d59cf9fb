// Result files (rwhe/output_file.h): written atomically, and an output
// that would overwrite an input refused.
#include "rwhe/output_file.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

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
