// rwhe/sim/plan_dataset.h: a dataset's scene for the planner. A pose-only
// dataset is refused naming its manifest; a shipped dataset gives its board,
// its ground truth as X and Z, a camera calibrated from its images, and its
// own views as the robot gives them, each on the loop of X and Z.
#include "rwhe/sim/plan_dataset.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <string>

#include "rwhe/sim/synthetic.h"
#include "test_util.h"

using namespace rwhe;
using rwhe_test::RigidNear;

TEST_CASE("plan dataset: a pose-only dataset is refused with its manifest named", "[plan]") {
  SceneSpec spec;
  spec.num_views = 6;
  const std::string dir = rwhe_test::TempDir("plan_dataset_poses");
  const Dataset d = LoadDataset(rwhe_test::WritePoseOnlyDataset(dir, MakeSyntheticProblem(spec)));
  CHECK_INPUT_ERROR(CheckPlannable(d), d.manifest_path.c_str(), "has no images and board",
                    "pose-only dataset");
  CHECK_INPUT_ERROR(SceneOfDataset(d, GeneratorOptions(), false), d.manifest_path.c_str());
  std::filesystem::remove_all(dir);
}

TEST_CASE("plan dataset: sim_chessboard's scene is its board, its truth and its own views",
          "[plan]") {
  const Dataset d =
      LoadDataset(std::string(RWHE_SOURCE_DIR) + "/datasets/sim_chessboard/dataset.yaml");
  REQUIRE(d.ground_truth);
  REQUIRE(d.board);
  CHECK_NOTHROW(CheckPlannable(d));
  const DatasetScene s = SceneOfDataset(d, GeneratorOptions(), true);
  CHECK(s.x_and_z_from == "the manifest's ground_truth");
  CHECK(s.scene.setup == d.setup);
  CHECK(s.scene.board.Describe() == d.board->Describe());
  CHECK_THAT(s.scene.x, RigidNear(d.ground_truth->tool_from_cam, 1e-12, 1e-12));
  CHECK_THAT(s.scene.z, RigidNear(d.ground_truth->base_from_target, 1e-12, 1e-12));
  // No camera block: the camera comes from calibrating the images.
  CHECK(s.scene.camera.K(0, 0) > 0);
  REQUIRE(s.views.size() >= d.NumViews() - 2);  // a view may be dropped
  for (const PlannedPose& v : s.views) {
    CHECK_THAT(Rigid(v.base_from_tool * s.scene.x * v.cam_from_target),
               RigidNear(s.scene.z, 1e-9, 1e-9));
    // The robot's pose as the dataset gives it, unchanged.
    CHECK(std::any_of(d.base_from_tool.begin(), d.base_from_tool.end(),
                      [&](const Rigid& a) { return a.isApprox(v.base_from_tool, 0); }));
  }
}
