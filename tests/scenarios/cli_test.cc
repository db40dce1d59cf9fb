// tools/calibrate as a user runs it: exit codes, one-line errors, JSON, and
// a solver plugin loaded at run time.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "rwhe/sim/synthetic.h"
#include "rwhe/version.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace {

rwhe_test::ToolRun RunCalibrate(const std::string& args) {
  return rwhe_test::RunTool(RWHE_CALIBRATE, args);
}

}  // namespace

TEST_CASE("calibrate: bad invocations exit 2 with one line naming the problem", "[cli][errors]") {
  rwhe_test::ToolRun r = RunCalibrate("");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("--dataset"));
  CHECK(rwhe_test::CountLines(r.err) == 1);

  r = RunCalibrate("--dataset /nonexistent/dataset.yaml");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("/nonexistent/dataset.yaml"));
  CHECK(rwhe_test::CountLines(r.err) == 1);

  r = RunCalibrate("--dataset x.yaml --methods opencv.nosuch");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("unknown solver 'opencv.nosuch'"));
  CHECK_THAT(r.err, Catch::Contains("opencv.park"));

  r = RunCalibrate("--dataset x.yaml --detector nosuch");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("unknown detector 'nosuch'"));

  r = RunCalibrate("--plugin /nonexistent/plugin.so --list-methods");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("cannot load plugin /nonexistent/plugin.so"));

  r = RunCalibrate("--dataset x.yaml --corner-refine sharpest");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("--corner-refine"));
  CHECK(rwhe_test::CountLines(r.err) == 1);

  r = RunCalibrate("--bogus-flag");
  CHECK(r.code == 2);
}

TEST_CASE("calibrate: a solver built outside the tree loads with --plugin", "[cli][plugin]") {
  rwhe_test::ToolRun r = RunCalibrate("--list-methods");
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, !Catch::Contains("test.external_park"));
  r = RunCalibrate(std::string("--plugin ") + RWHE_TEST_PLUGIN + " --list-methods");
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("test.external_park"));
  CHECK_THAT(r.out, Catch::Contains("opencv.tsai"));
}

TEST_CASE("calibrate: pose-only dataset, JSON output, plugin solver recovers X", "[cli][plugin]") {
  const fs::path dir = rwhe_test::TempDir("cli_poses");
  rwhe::SceneSpec spec;
  spec.num_views = 8;
  const rwhe::Problem p = rwhe::MakeSyntheticProblem(spec);
  const std::string manifest = rwhe_test::WritePoseOnlyDataset(dir.string(), p);
  const fs::path json_path = dir / "out.json";
  const rwhe_test::ToolRun r = RunCalibrate(
      "--dataset " + manifest + " --plugin " + RWHE_TEST_PLUGIN +
      " --methods test.external_park,opencv.park --json " + json_path.string() + " --quiet");
  REQUIRE(r.code == 0);
  CHECK(r.err.empty());  // --quiet: no progress lines
  const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile(json_path.string()));
  CHECK(j["dataset"] == "poses");
  CHECK(j["setup"] == "eye_in_hand");
  CHECK(j["views"]["total"] == 8);
  CHECK(j["views"]["used"] == 8);
  CHECK(j["intrinsics"].is_null());
  REQUIRE(j["results"].size() == 2);
  for (const auto& res : j["results"]) {
    INFO(res["method"]);
    CHECK(res["status"] == "ok");
    CHECK(res["form"] == "AXXB");
    CHECK(res["metrics"]["rrmse_px"].is_null());  // no pixels in a pose-only dataset
    CHECK(res["metrics_axzb"]["e_rt_mm"].get<double>() < 1e-6);
    CHECK(res["base_from_target_source"] == "chordal_average");
    const auto& x = res["tool_from_cam"];
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        CHECK(x[a][b].get<double>() == Approx(spec.tool_from_cam.matrix()(a, b)).margin(1e-9));
  }
  fs::remove_all(dir);
}

TEST_CASE("calibrate: pixel methods are skipped on pose-only data, iterative ones seeded",
          "[cli]") {
  const fs::path dir = rwhe_test::TempDir("cli_skip");
  rwhe::SceneSpec spec;
  spec.num_views = 8;
  const std::string manifest =
      rwhe_test::WritePoseOnlyDataset(dir.string(), rwhe::MakeSyntheticProblem(spec));
  const fs::path json_path = dir / "out.json";
  const rwhe_test::ToolRun r = RunCalibrate(
      "--dataset " + manifest + " --methods ceres.rp1,ceres.zc2_block --init opencv.shah --json " +
      json_path.string());
  REQUIRE(r.code == 0);
  const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile(json_path.string()));
  REQUIRE(j["results"].size() == 2);
  CHECK(j["results"][0]["method"] == "ceres.rp1");
  CHECK(j["results"][0]["status"] == "skipped");
  CHECK_THAT(j["results"][0]["message"].get<std::string>(), Catch::Contains("camera poses only"));
  CHECK(j["results"][1]["status"] == "ok");
  CHECK(j["results"][1]["init"] == "opencv.shah");
  CHECK(j["results"][1]["iterations"].get<int>() >= 1);
  CHECK(j["results"][1]["metrics"]["e_rt_mm"].get<double>() < 1e-6);
  const rwhe_test::ToolRun bad = RunCalibrate("--dataset " + manifest + " --init opencv.nosuch");
  CHECK(bad.code == 2);
  CHECK_THAT(bad.err, Catch::Contains("unknown solver 'opencv.nosuch'"));
  fs::remove_all(dir);
}

TEST_CASE("calibrate: --methods all leaves visp.handeye out above 60 views, named it runs",
          "[cli]") {
  const fs::path dir = rwhe_test::TempDir("cli_visp_cap");
  rwhe::SceneSpec spec;
  spec.num_views = 61;
  const std::string manifest =
      rwhe_test::WritePoseOnlyDataset(dir.string(), rwhe::MakeSyntheticProblem(spec));
  const fs::path json_path = dir / "out.json";
  const rwhe_test::ToolRun all =
      RunCalibrate("--dataset " + manifest + " --no-holdout --json " + json_path.string());
  REQUIRE(all.code == 0);
  CHECK_THAT(all.err, Catch::Contains("visp.handeye left out of --methods all with 61 views"));
  const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile(json_path.string()));
  bool has_visp = false, has_park = false;
  for (const auto& r : j["results"]) {
    has_visp = has_visp || r["method"] == "visp.handeye";
    has_park = has_park || r["method"] == "opencv.park";
  }
  CHECK_FALSE(has_visp);
  CHECK(has_park);
  const rwhe_test::ToolRun named =
      RunCalibrate("--dataset " + manifest + " --no-holdout --methods visp.handeye --json " +
                   json_path.string());
  REQUIRE(named.code == 0);
  CHECK_THAT(named.err, !Catch::Contains("left out"));
  const nlohmann::json k = nlohmann::json::parse(rwhe_test::ReadFile(json_path.string()));
  REQUIRE(k["results"].size() == 1);
  CHECK(k["results"][0]["status"] == "ok");
  fs::remove_all(dir);
}

TEST_CASE("calibrate: every shipped dataset prints a recommendation with error bars",
          "[cli][recommend]") {
  for (const std::string name :
       {"sim_chessboard", "sim_charuco", "sim_apriltag", "sim_eye_to_hand", "sim_franka"}) {
    INFO(name);
    const fs::path dir = rwhe_test::TempDir("cli_recommend_" + name);
    const fs::path json_path = dir / "out.json";
    const rwhe_test::ToolRun r =
        RunCalibrate("--dataset " + std::string(RWHE_SOURCE_DIR) + "/datasets/" + name +
                     "/dataset.yaml --methods opencv.park,rwhe.li,ceres.rp1 --quiet --json " +
                     json_path.string());
    INFO(r.err);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.out, Catch::Contains("recommended: "));
    CHECK_THAT(r.out, Catch::Contains("translation mm"));
    CHECK_THAT(r.out, Catch::Contains("+- "));
    CHECK_THAT(r.out, Catch::Contains("roll pitch yaw deg"));
    CHECK_THAT(r.out, Catch::Contains("pose set: "));
    const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile(json_path.string()));
    const std::string x = j["unknowns"]["X"], z = j["unknowns"]["Z"];
    const nlohmann::json& rec = j["recommended"];
    REQUIRE(rec["method"].is_string());
    CHECK(rec[x]["quaternion_xyzw"].size() == 4);
    CHECK(rec[x]["sigma_translation_mm"].size() == 3);
    CHECK(rec[z]["rpy_deg"].size() == 3);
    for (const auto& res : j["results"]) {
      INFO(res["method"]);
      REQUIRE(res["status"] == "ok");
      CHECK(res["cv_rrmse_px"].is_number());
      CHECK(res["holdout"]["folds_solved"].get<int>() >= 3);
      CHECK(res["uncertainty"][x]["sigma"].size() == 6);
      CHECK(res["uncertainty"][x]["covariance"].size() == 6);
      // A 1-sigma on generated data of ~0.1-0.5 px noise: well under a mm and 0.1 deg.
      for (int k = 0; k < 6; ++k) {
        const double s = res["uncertainty"][x]["sigma"][k].get<double>();
        CHECK(s > 0);
        CHECK(s < (k < 3 ? 0.1 : 1.0));
      }
    }
    for (const auto& v : j["views"]["list"]) {
      if (!v["used"].get<bool>()) continue;
      CHECK(v["rrmse_px"]["ceres.rp1"].is_number());
      CHECK(v["cv_rrmse_px"]["ceres.rp1"].is_number());
    }
    CHECK(j["outlier_screening"]["outliers"].empty());
    CHECK(j["pose_advice"]["warnings"].is_array());
    fs::remove_all(dir);
  }
}

TEST_CASE("calibrate: a robot pose 2.5 mm off is named and dropped, and --keep-all-views keeps it",
          "[cli][outliers]") {
  const fs::path dir = rwhe_test::TempDir("cli_outlier");
  rwhe::SceneSpec spec;
  spec.num_views = 12;
  rwhe::Problem p = rwhe::MakeSyntheticProblem(spec);
  // Pose-only data with a little noise on the robot's poses, view 7 shifted
  // by less than the motion-consistency check's 3 mm (which catches 2 cm).
  for (size_t i = 0; i < p.views.size(); ++i) {
    const double s = 1e-4 * std::sin(1.7 * i + 0.3);
    p.views[i].base_from_tool.pretranslate(rwhe::Vec3(s, -s, 0.5 * s));
  }
  p.views[7].base_from_tool.pretranslate(rwhe::Vec3(0.0, 0.0, 0.0025));
  const std::string manifest = rwhe_test::WritePoseOnlyDataset(dir.string(), p);
  const fs::path json_path = dir / "out.json";
  const rwhe_test::ToolRun r = RunCalibrate(
      "--dataset " + manifest + " --methods opencv.park --quiet --json " + json_path.string());
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("11 of 12 views used"));
  CHECK_THAT(r.out, Catch::Contains("dropped pose 8: outlier"));
  const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile(json_path.string()));
  REQUIRE(j["outlier_screening"]["outliers"].size() == 1);
  CHECK(j["outlier_screening"]["unit"] == "mm");
  CHECK(j["views"]["list"][7]["used"] == false);
  CHECK_THAT(j["views"]["list"][7]["reason"].get<std::string>(), Catch::Contains("outlier"));

  const rwhe_test::ToolRun kept =
      RunCalibrate("--dataset " + manifest + " --methods opencv.park --quiet --keep-all-views");
  REQUIRE(kept.code == 0);
  CHECK_THAT(kept.out, Catch::Contains("12 of 12 views used"));
  const rwhe_test::ToolRun bad = RunCalibrate("--dataset " + manifest + " --folds 2");
  CHECK(bad.code == 2);
  CHECK_THAT(bad.err, Catch::Contains("--folds"));
  fs::remove_all(dir);
}

TEST_CASE("calibrate --timings: every stage's wall time and peak RSS on stderr and in the JSON",
          "[cli]") {
  const fs::path dir = rwhe_test::TempDir("cli_timings");
  const fs::path json_path = dir / "out.json";
  const rwhe_test::ToolRun r = RunCalibrate(
      "--dataset " + std::string(RWHE_SOURCE_DIR) +
      "/datasets/sim_chessboard/dataset.yaml --methods opencv.park,ceres.rp1 --quiet --timings "
      "--json " +
      json_path.string());
  REQUIRE(r.code == 0);
  for (const char* stage :
       {"load", "detecting boards", "calibrating the camera", "screening the views", "solving",
        "held-out views", "solve ceres.rp1"}) {
    CHECK_THAT(r.err, Catch::Contains(stage));
  }
  const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile(json_path.string()));
  const nlohmann::json& t = j["timings_ms"];
  REQUIRE(t.is_array());
  CHECK(t.front()["stage"] == "load");
  CHECK(t.back()["stage"] == "output");
  for (const auto& s : t) {
    CHECK(s["ms"].get<double>() >= 0);
    REQUIRE(s.contains("peak_rss_mb"));
    CHECK(s["peak_rss_mb"].get<double>() > 0);
    REQUIRE(s.contains("cpu_ms"));
    CHECK(s["cpu_ms"].get<double>() >= 0);
  }
  CHECK(j["startup_cpu_ms"].get<double>() > 0);
  CHECK_THAT(r.err, Catch::Contains("the intrinsics' sensitivity"));
  CHECK_THAT(r.err, Catch::Contains(" MB"));
  CHECK(j["results"][1]["holdout"]["time_ms"].get<double>() > 0);
  fs::remove_all(dir);
}

TEST_CASE("every tool prints its version, and --help shows the options' defaults",
          "[cli][version]") {
  // Before: no --version ("The following argument was not expected"), and
  // --help showed no default but where a tool asked for it option by option.
  for (const char* tool :
       {RWHE_CALIBRATE, RWHE_DETECT, RWHE_MAKE_DATASET, RWHE_STUDY, RWHE_REPRODUCE}) {
    const std::string name = fs::path(tool).filename().string();
    INFO(name);
    const rwhe_test::ToolRun version = rwhe_test::RunTool(tool, "--version");
    CHECK(version.code == 0);
    CHECK(version.out == name + " " + rwhe::Version() + " (rwhe)\n");
  }
  CHECK(std::string(rwhe::Version()) == "0.1.0");
  const rwhe_test::ToolRun help = rwhe_test::RunTool(RWHE_CALIBRATE, "--help");
  CHECK(help.code == 0);
  CHECK_THAT(help.out, Catch::Contains("--methods TEXT=all"));
  CHECK_THAT(help.out, Catch::Contains("[0.01 - 0.5]=0.3"));    // --subpix-fraction
  CHECK_THAT(help.out, Catch::Contains("[1 - 1000000]=1000"));  // --max-iterations
  // A default the help text gives in words is not repeated as a placeholder.
  const rwhe_test::ToolRun gen_help = rwhe_test::RunTool(RWHE_MAKE_DATASET, "--help");
  CHECK_THAT(gen_help.out, Catch::Contains("--views INT=12"));
  CHECK_THAT(gen_help.out, !Catch::Contains("--fy FLOAT=0"));
  CHECK_THAT(gen_help.out, !Catch::Contains("--square FLOAT=0"));
  CHECK_THAT(help.out, Catch::Contains("--version"));
  CHECK_THAT(help.out, !Catch::Contains("=[]"));  // an empty list shows no default
}

TEST_CASE("calibrate: a log ends with the last stage's end, not its start", "[cli]") {
  const fs::path dir = rwhe_test::TempDir("cli_progress_end");
  rwhe::SceneSpec spec;
  spec.num_views = 8;
  const std::string manifest =
      rwhe_test::WritePoseOnlyDataset(dir.string(), rwhe::MakeSyntheticProblem(spec));
  const rwhe_test::ToolRun r = RunCalibrate("--dataset " + manifest + " --methods opencv.park");
  REQUIRE(r.code == 0);
  // Not a terminal: a line as each stage starts, then the last one's end.
  CHECK_THAT(r.err, Catch::Contains("calibrate: held-out views (1)\n") &&
                        Catch::EndsWith("calibrate: held-out views 1/1, done\n"));
  fs::remove_all(dir);
}

TEST_CASE("calibrate: an output that cannot be written is refused before the detection",
          "[cli][errors][output]") {
  const fs::path dir = rwhe_test::TempDir("cli_outputs_first");
  fs::copy(fs::path(RWHE_SOURCE_DIR) / "datasets" / "sim_franka", dir, fs::copy_options::recursive);
  const std::string base = "--dataset " + (dir / "dataset.yaml").string() + " ";
  for (const std::string& args :
       {"--json " + (dir / "no" / "out.json").string(), "--ros " + dir.string(),
        "--report " + (dir / "dataset.yaml").string(), std::string("--json /proc/version")}) {
    INFO(args);
    const rwhe_test::ToolRun r = RunCalibrate(base + args);
    CHECK(r.code == 2);
    // One line and no progress line before it: no image was read.
    CHECK(rwhe_test::CountLines(r.err) == 1);
    CHECK_THAT(r.err, !Catch::Contains("detecting boards"));
  }
  fs::remove_all(dir);
}

TEST_CASE("calibrate --json: every warning with a stable code, a dropped view included",
          "[cli][json]") {
  const fs::path dir = rwhe_test::TempDir("cli_warning_codes");
  rwhe::SceneSpec spec;
  spec.num_views = 10;
  rwhe::Problem p = rwhe::MakeSyntheticProblem(spec);
  // View 5's robot pose turned by 20 deg: it no longer fits its camera pose.
  p.views[4].base_from_tool.linear() =
      p.views[4].base_from_tool.linear() *
      Eigen::AngleAxisd(20 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const std::string manifest = rwhe_test::WritePoseOnlyDataset(dir.string(), p);
  const fs::path json_path = dir / "out.json";
  const rwhe_test::ToolRun r = RunCalibrate(
      "--dataset " + manifest + " --methods opencv.park --quiet --json " + json_path.string());
  REQUIRE(r.code == 0);
  const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile(json_path.string()));
  REQUIRE(j["views"]["dropped"].size() == 1);
  const std::string image = j["views"]["dropped"][0]["image"];
  const nlohmann::json& warnings = j["warnings"];
  REQUIRE(warnings.is_array());
  int dropped = 0;
  for (const nlohmann::json& w : warnings) {
    INFO(w.dump());
    REQUIRE(w["code"].is_string());
    REQUIRE(w["message"].is_string());
    if (w["code"] == "view_dropped") {
      ++dropped;
      CHECK(w["image"] == image);
      CHECK_THAT(w["message"].get<std::string>(), Catch::Contains(image));
    }
  }
  CHECK(dropped == 1);
  fs::remove_all(dir);
}

TEST_CASE("calibrate: an opencv.* row that a defect of OpenCV 4.6 bites carries its note",
          "[cli][classical]") {
  // sim_eye_to_hand's X turns 157.7 deg: opencv.tsai keeps OpenCV's result
  // and the table says why it may be off; rwhe.tsai is guarded and has no note.
  const rwhe_test::ToolRun r =
      RunCalibrate("--dataset " + std::string(RWHE_SOURCE_DIR) +
                   "/datasets/sim_eye_to_hand/dataset.yaml --methods opencv.tsai,rwhe.tsai "
                   "--no-holdout --quiet");
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("opencv.tsai: note: OpenCV 4.6 defect: X turns 157.7 deg"));
  CHECK_THAT(r.out, Catch::Contains("rwhe.tsai is guarded"));
  CHECK_THAT(r.out, !Catch::Contains("rwhe.tsai: note"));
}
