// Hardening across the library: absurd magnitudes refused by the
// preparation and survived by every method called directly, and test names
// that ctest can run. (The registry's and the result files' own hardening:
// registry_test.cc, output_file_test.cc.)
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <string>

#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/solver.h"
#include "test_util.h"

namespace fs = std::filesystem;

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
  for (const auto& e : fs::recursive_directory_iterator(fs::path(RWHE_SOURCE_DIR) / "tests")) {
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
