#include "test_util.h"

#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <random>

namespace fs = std::filesystem;

namespace rwhe_test {

std::string SharedDataset(const std::string& name) {
  const char* env = std::getenv("RWHE_SHARED_DIR");
  const fs::path shared = env ? fs::path(env) : fs::path(RWHE_SOURCE_DIR) / ".." / "shared";
  const fs::path manifest = shared / "datasets" / name / "dataset.yaml";
  return fs::exists(manifest) ? manifest.string() : std::string();
}

bool RequireShared(const std::string& name) {
  if (!SharedDataset(name).empty()) return true;
  const char* require = std::getenv("RWHE_REQUIRE_SHARED");
  if (require && std::string(require) == "1") {
    FAIL("../shared/datasets/" + name +
         " is missing but RWHE_REQUIRE_SHARED=1: CI must run beside ../shared");
  }
  WARN("SKIPPED: ../shared/datasets/" + name +
       " not found (set RWHE_SHARED_DIR to the folder that holds datasets/)");
  return false;
}

std::string TempDir(const std::string& tag) {
  std::random_device rd;
  const fs::path dir = fs::temp_directory_path() /
                       ("rwhe_test_" + tag + "_" + std::to_string(rd()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

}  // namespace rwhe_test
