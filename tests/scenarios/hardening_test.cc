// Core pieces of the hardening: registration conflicts recorded instead of
// thrown inside static initialisers, result files written atomically, an
// output that would overwrite an input refused, absurd magnitudes refused.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "rwhe/output_file.h"
#include "rwhe/pipeline.h"
#include "rwhe/registry.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/solver.h"
#include "test_util.h"

namespace fs = std::filesystem;

TEST_CASE("registry: a duplicate name keeps the first entry and is reported once",
          "[core][registry][hardening]") {
  rwhe::Registry<int> registry("thing");
  registry.Register("a", [] { return std::make_unique<int>(1); });
  CHECK_NOTHROW(registry.Register("a", [] { return std::make_unique<int>(2); }));
  CHECK(*registry.Create("a") == 1);
  CHECK(registry.TakeConflicts() == std::vector<std::string>{"a"});
  CHECK(registry.TakeConflicts().empty());
  // An unknown name of any length is echoed cut short.
  try {
    registry.Create(std::string(5000, 'q'));
    FAIL("no throw");
  } catch (const std::invalid_argument& e) {
    CHECK(std::string(e.what()).size() < 200);
    CHECK_THAT(e.what(), Catch::Contains("qqq...") && Catch::Contains("(known: a)"));
  }
  // The built-in plugins register each name once.
  CHECK(rwhe::SolverRegistry().TakeConflicts().empty());
  CHECK(rwhe::DetectorRegistry().TakeConflicts().empty());
}

TEST_CASE("LoadPlugin: missing, not a library, duplicate names: InputError naming the file",
          "[core][registry][hardening]") {
  CHECK_INPUT_ERROR(rwhe::LoadPlugin("/nonexistent/plugin.so"), "cannot load plugin",
                    "/nonexistent/plugin.so");
  CHECK_INPUT_ERROR(rwhe::LoadPlugin(RWHE_TEST_DUP_PLUGIN), RWHE_TEST_DUP_PLUGIN,
                    "registers solver 'opencv.park'", "already registered");
  // The first opencv.park is the one that stays.
  const rwhe::Problem p = rwhe::MakeSyntheticProblem(rwhe::SceneSpec());
  const rwhe::MethodResult r = rwhe::RunMethod("opencv.park", p, std::nullopt);
  CHECK(r.status == rwhe::MethodStatus::kOk);
}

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

TEST_CASE("PrepareProblem: a robot translation of absurd magnitude is an input error",
          "[core][hardening]") {
  const fs::path dir = rwhe_test::TempDir("magnitude");
  rwhe::SceneSpec spec;
  spec.num_views = 8;
  rwhe::Problem p = rwhe::MakeSyntheticProblem(spec);
  p.views[4].base_from_tool.translation() *= 1e100;
  const rwhe::Dataset d = rwhe::LoadDataset(rwhe_test::WritePoseOnlyDataset(dir.string(), p));
  CHECK_INPUT_ERROR(rwhe::PrepareProblem(d, rwhe::PrepareOptions()), "robot.txt", "pose 5",
                    "m from the origin");
  fs::remove_all(dir);
}

TEST_CASE("no test name contains a semicolon or starts with '-' (ctest could not run it)",
          "[meta]") {
  // Catch2 v2's test discovery splits names at ';': "A; B" became two ctest
  // entries that matched no test and passed without running anything. A
  // name starting with '-' is read as an option by the test binary
  // ("--frames names what is wrong": "Unrecognised token").
  int files = 0;
  for (const auto& e : fs::directory_iterator(fs::path(RWHE_SOURCE_DIR) / "tests")) {
    if (e.path().extension() != ".cc") continue;
    ++files;
    const std::string text = rwhe_test::ReadFile(e.path().string());
    for (size_t at = text.find("TEST_CASE(\""); at != std::string::npos;
         at = text.find("TEST_CASE(\"", at + 1)) {
      const size_t open = at + 11, close = text.find('"', open);
      const std::string name = text.substr(open, close - open);
      INFO(e.path().filename().string() << ": " << name);
      CHECK(name.find(';') == std::string::npos);
      CHECK(name.rfind('-', 0) != 0);
    }
  }
  CHECK(files > 20);
}

TEST_CASE("methods on numbers of absurd magnitude: failed or finite, never an abort or ok NaN",
          "[core][hardening][solver]") {
  // PrepareProblem refuses such input; a library user calling RunMethod
  // directly must still get a result. ViSP's GSL SVD called abort() on
  // these before its error handler was turned off.
  rwhe::SceneSpec spec;
  spec.num_views = 8;
  rwhe::Problem p = rwhe::MakeSyntheticProblem(spec);
  for (size_t i = 0; i < p.views.size(); ++i) {
    p.views[i].base_from_tool.translation() *= 1e100;
  }
  for (const std::string method :
       {"visp.handeye", "opencv.park", "opencv.tsai", "rwhe.li", "ceres.xc1", "ceres.zc1"}) {
    const rwhe::MethodResult r = rwhe::RunMethod(method, p, std::nullopt);
    INFO(method << ": " << rwhe::MethodStatusName(r.status) << " " << r.message);
    if (r.status == rwhe::MethodStatus::kOk) {
      CHECK(std::isfinite(r.metrics_axzb.e_rt_mm));
      CHECK(std::isfinite(r.metrics_axxb.e_rR_deg));
    } else {
      CHECK(r.status == rwhe::MethodStatus::kFailed);
      CHECK_FALSE(r.message.empty());
    }
  }
}
