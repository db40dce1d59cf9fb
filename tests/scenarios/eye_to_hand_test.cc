// Eye-to-hand (camera fixed in the base frame, board on the tool): the same
// pipeline and methods, with the unknowns base_from_cam and tool_from_target.
#include <catch2/catch.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;

namespace {

// A fixed camera 1.5 m from the base looking back at the workspace, and a
// board held 15 cm off the flange.
Rigid BaseFromCam() {
  return MakeRigid(RotationFromAxisAngle(Vec3(0.2, 2.8, -0.3)), Vec3(1.5, 0.2, 0.6));
}
Rigid ToolFromTarget() {
  return MakeRigid(RotationFromAxisAngle(Vec3(0.1, 0.3, 0.9)), Vec3(-0.05, 0.02, 0.15));
}

// The scene in the solvers' form: X = base_from_cam, Z = tool_from_target.
Problem EyeToHandScene(int views) {
  SceneSpec spec;
  spec.num_views = views;
  spec.tool_from_cam = BaseFromCam();
  spec.base_from_target = ToolFromTarget();
  return MakeSyntheticProblem(spec);
}

}  // namespace

TEST_CASE("eye-to-hand: every pose method recovers base_from_cam and tool_from_target",
          "[eye_to_hand][solver]") {
  const fs::path dir = rwhe_test::TempDir("e2h");
  const Dataset d = LoadDataset(rwhe_test::WriteEyeToHandPoseOnlyDataset(
      dir.string(), EyeToHandScene(12), BaseFromCam(), ToolFromTarget()));
  REQUIRE(d.setup == Setup::kEyeToHand);
  REQUIRE(d.ground_truth.has_value());
  CHECK(GeodesicAngle(d.ground_truth->tool_from_cam.linear(), BaseFromCam().linear()) < 1e-12);
  const PreparedData prep = PrepareProblem(d, PrepareOptions());
  // The robot file holds base_from_tool; solvers see tool_from_base.
  for (size_t i = 0; i < d.NumViews(); ++i) {
    const Rigid loop = prep.problem.views[i].base_from_tool * BaseFromCam() *
                       prep.problem.views[i].cam_from_target;
    CHECK((loop.matrix() - ToolFromTarget().matrix()).norm() < 1e-9);
  }
  for (const MethodResult& r :
       RunMethods(rwhe_test::ProjectSolvers(), prep.problem, d.ground_truth)) {
    INFO(r.method << ": " << rwhe::MethodStatusName(r.status) << " " << r.message);
    if (SolverRegistry().Create(r.method)->Traits().needs_pixels) {
      CHECK(r.status == rwhe::MethodStatus::kSkipped);  // pose-only data
      continue;
    }
    REQUIRE(r.status == rwhe::MethodStatus::kOk);
    CHECK(r.OwnMetrics().e_aR_deg < 1e-4);
    CHECK(r.OwnMetrics().e_at_mm < 1e-3);
    CHECK((r.estimate->base_from_target->translation() - ToolFromTarget().translation()).norm() <
          1e-6);
  }
  fs::remove_all(dir);
}

TEST_CASE("eye-to-hand: calibrate names the unknowns of the setup", "[eye_to_hand][cli]") {
  const fs::path dir = rwhe_test::TempDir("e2h_cli");
  const std::string manifest = rwhe_test::WriteEyeToHandPoseOnlyDataset(
      dir.string(), EyeToHandScene(8), BaseFromCam(), ToolFromTarget());
  const fs::path json_path = dir / "out.json";
  const rwhe_test::ToolRun r =
      rwhe_test::RunTool(RWHE_CALIBRATE, "--dataset " + manifest +
                                             " --methods opencv.shah --json " + json_path.string());
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("X = base_from_cam, Z = tool_from_target"));
  const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile(json_path.string()));
  CHECK(j["setup"] == "eye_to_hand");
  CHECK(j["unknowns"]["X"] == "base_from_cam");
  const auto& res = j["results"][0];
  CHECK(res.contains("base_from_cam"));
  CHECK(res.contains("tool_from_target"));
  CHECK_FALSE(res.contains("tool_from_cam"));
  const Mat4 truth = BaseFromCam().matrix();
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 4; ++b)
      CHECK(res["base_from_cam"][a][b].get<double>() == Approx(truth(a, b)).margin(1e-9));
  fs::remove_all(dir);
}
