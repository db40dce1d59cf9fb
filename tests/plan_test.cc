// The pose planner (rwhe/sim/plan.h): its predicted covariance of X
// against the Monte-Carlo spread of ceres.rp1, planned poses that render
// and read back inside the reach, the plan against the sampler's random
// poses, the next-pose proposal, and its errors.
#include "rwhe/sim/plan.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "rwhe/noise.h"
#include "rwhe/pipeline.h"
#include "rwhe/sim/render.h"
#include "rwhe/study.h"
#include "test_util.h"

using namespace rwhe;

namespace {

// make_dataset's default eye-in-hand scene, without lens distortion.
GeneratorOptions Scene() {
  GeneratorOptions o;
  o.camera.dist.clear();
  o.SetDefaultTruth();
  return o;
}

// ceres.rp1 from rwhe.park's X (the chain's zc2 start can stall at its
// n(E) kink on a few of these sets; rp1 itself is what the plan predicts).
MethodResult Rp1(const Problem& noisy, const GeneratorOptions& scene) {
  const GroundTruth truth{scene.x, scene.z};
  const MethodResult park = RunMethod("rwhe.park", noisy, truth);
  REQUIRE(park.status == MethodStatus::kOk);
  SolverOptions o;
  o.initial = park.estimate;
  o.initial->base_from_target = AverageBaseFromTarget(noisy, park.estimate->tool_from_cam);
  return RunMethod("ceres.rp1", noisy, truth, o);
}

// Each of X's six predicted sigmas within 30% of the spread of the draws
// (one per column, PerturbationOf's tangent).
void CheckSigmasAgainstSpread(const Mat6& predicted,
                              const Eigen::Matrix<double, 6, Eigen::Dynamic>& d) {
  const Eigen::Matrix<double, 6, 1> mean = d.rowwise().mean();
  const Mat6 spread =
      (d.colwise() - mean) * (d.colwise() - mean).transpose() / static_cast<double>(d.cols() - 1);
  for (int k = 0; k < 6; ++k) {
    INFO("component " << k << ": predicted " << std::sqrt(predicted(k, k)) << ", spread "
                      << std::sqrt(spread(k, k)));
    CHECK(std::sqrt(predicted(k, k) / spread(k, k)) == Approx(1).margin(0.3));
  }
}

PlanOptions Options(int views, uint64_t seed) {
  PlanOptions o;
  o.views = views;
  o.seed = seed;
  o.candidates = 600;
  return o;
}

}  // namespace

TEST_CASE("plan: the predicted sigma of X is rp1's Monte-Carlo spread", "[plan]") {
  const GeneratorOptions scene = Scene();
  const PlanNoise noise;  // 0.5 px, the study's robot noise on the base side
  const PosePlan plan = PlanPoses(scene, noise, Options(8, 3));
  INFO(plan.error);
  REQUIRE(plan.ok());
  REQUIRE(plan.poses.size() == 8u);
  const Problem clean = ProblemAtPoses(scene, plan.poses);
  StudyOptions study;
  study.robot_noise = RobotPoseNoise::Study();
  constexpr int kDraws = 150;
  Eigen::Matrix<double, 6, Eigen::Dynamic> d(6, kDraws);
  for (int t = 0; t < kDraws; ++t) {
    NoiseRng rng(11, 0, t);
    const Problem noisy = NoisyProblem(clean, noise.pixel_sigma, study, &rng);
    const MethodResult r = Rp1(noisy, scene);
    INFO(r.message);
    REQUIRE(r.status == MethodStatus::kOk);
    d.col(t) = PerturbationOf(scene.x, r.estimate->tool_from_cam);
  }
  CheckSigmasAgainstSpread(plan.prediction.ToolFromCam(), d);  // 150 draws: within ~6% (1 sigma)
}

TEST_CASE("plan: the maximum-likelihood prediction is rp1_ml's spread, below rp1's sandwich",
          "[plan]") {
  const GeneratorOptions scene = Scene();
  std::vector<PlannedPose> poses = ReachablePoses(scene, 400, 7);
  REQUIRE(poses.size() >= 8u);
  poses.resize(8);
  PlanNoise ml;
  ml.estimator = PlanEstimator::kMaximumLikelihood;
  const PosePrediction sandwich = PredictPoseSet(scene, PlanNoise(), poses);
  const PosePrediction information = PredictPoseSet(scene, ml, poses);
  REQUIRE(sandwich.ok);
  REQUIRE(information.ok);
  // The efficient estimator's covariance is below rp1's (a positive
  // semidefinite difference), and the same without robot noise.
  const Eigen::Matrix<double, 12, 12> gap = sandwich.covariance - information.covariance;
  const double scale = sandwich.covariance.diagonal().maxCoeff();
  CHECK(Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 12, 12>>(gap).eigenvalues().minCoeff() >
        -1e-9 * scale);
  CHECK(information.criterion < 0.8 * sandwich.criterion);
  PlanNoise exact = ml, exact_rp1;
  exact.robot_noise = exact_rp1.robot_noise = RobotPoseNoise();
  CHECK(PredictPoseSet(scene, exact, poses).criterion ==
        Approx(PredictPoseSet(scene, exact_rp1, poses).criterion).epsilon(1e-6));
  // ceres.rp1_ml's spread over noise draws (its pixel sigma held at 0.5 px).
  const Problem clean = ProblemAtPoses(scene, poses);
  StudyOptions study;
  study.robot_noise = RobotPoseNoise::Study();
  constexpr int kDraws = 100;
  Eigen::Matrix<double, 6, Eigen::Dynamic> d(6, kDraws);
  const GroundTruth truth{scene.x, scene.z};
  for (int t = 0; t < kDraws; ++t) {
    NoiseRng rng(12, 0, t);
    const Problem noisy = NoisyProblem(clean, ml.pixel_sigma, study, &rng);
    const MethodResult rp1 = Rp1(noisy, scene);
    REQUIRE(rp1.status == MethodStatus::kOk);
    SolverOptions o;
    o.initial = rp1.estimate;
    o.pixel_sigma = ml.pixel_sigma;
    const MethodResult r = RunMethod("ceres.rp1_ml", noisy, truth, o);
    INFO(r.message);
    REQUIRE(r.status == MethodStatus::kOk);
    d.col(t) = PerturbationOf(scene.x, r.estimate->tool_from_cam);
  }
  CheckSigmasAgainstSpread(information.ToolFromCam(), d);  // 100 draws: within ~7% (1 sigma)
}

TEST_CASE("plan: every planned pose shows the whole board within the reach, and renders",
          "[plan][render]") {
  GeneratorOptions scene = Scene();
  scene.camera = Camera::Make(640, 480, 560, 560, 320, 240, {});
  const PosePlan plan = PlanPoses(scene, PlanNoise(), Options(6, 5));
  INFO(plan.error);
  REQUIRE(plan.ok());
  REQUIRE(plan.poses.size() == 6u);
  const Vec3 centre(0.5 * (scene.board.cols - 1) * scene.board.square_size,
                    0.5 * (scene.board.rows - 1) * scene.board.square_size, 0.0);
  GeneratorOptions render = scene;
  for (const PlannedPose& p : plan.poses) {
    CHECK(BoardFullyVisible(scene.camera, scene.board, p.cam_from_target, scene.edge_margin));
    CHECK(CamFromTarget(scene.setup, scene.x, scene.z, p.base_from_tool)
              .isApprox(p.cam_from_target, 1e-12));
    const Rigid target_from_cam = p.cam_from_target.inverse();
    const double distance = (target_from_cam.translation() - centre).norm();
    // The camera's distance from the board's centre and its optical axis's
    // tilt from the board's normal within the bounds (the refinement clamps
    // them, the candidates are drawn inside).
    CHECK(distance >= scene.min_distance - 1e-9);
    CHECK(distance <= scene.max_distance + 1e-9);
    const double tilt = Deg(std::acos(std::abs(target_from_cam.rotation()(2, 2))));
    CHECK(tilt <= scene.max_tilt_deg + 1e-6);
    render.robot_poses.push_back(p.base_from_tool);
  }
  // make_dataset's check: each view rendered, the chessboard found and its
  // corners within 0.5 px of the truth.
  const GeneratedDataset d = GenerateDataset(render, nullptr);
  INFO(d.error);
  REQUIRE(d.ok());
  CHECK(d.views.size() == 6u);
  CHECK(plan.path_m > 0);
}

TEST_CASE("plan: the planned set is predicted better than the sampler's, the next poses too",
          "[plan]") {
  const GeneratorOptions scene = Scene();
  const PlanNoise noise;
  for (uint64_t seed : {1, 2, 3}) {
    const PosePlan plan = PlanPoses(scene, noise, Options(10, seed));
    REQUIRE(plan.ok());
    const std::vector<PlannedPose> pool = ReachablePoses(scene, 600, seed);
    const std::vector<PlannedPose> random(pool.begin(), pool.begin() + 10);
    const PosePrediction r = PredictPoseSet(scene, noise, random);
    REQUIRE(r.ok);
    INFO("seed " << seed << ": planned " << plan.prediction.criterion << ", random "
                 << r.criterion);
    CHECK(plan.prediction.criterion < 0.5 * r.criterion);
    // The prediction of a set does not depend on its order.
    const PosePrediction again = PredictPoseSet(scene, noise, plan.poses);
    CHECK(again.criterion == Approx(plan.prediction.criterion).epsilon(1e-9));

    // From 5 random poses: the 3 proposed lower the criterion more than
    // the next 3 random ones, and each proposal lowers it.
    const std::vector<PlannedPose> have(pool.begin(), pool.begin() + 5);
    const NextPoses next = PlanNextPoses(scene, noise, have, 3, Options(3, seed + 10));
    REQUIRE(next.ok());
    REQUIRE(next.poses.size() == 3u);
    std::vector<PlannedPose> plus_random(pool.begin(), pool.begin() + 8);
    const double before = PredictPoseSet(scene, noise, have).criterion;
    CHECK(next.predictions[0].criterion < before);
    CHECK(next.predictions[2].criterion < next.predictions[1].criterion);
    CHECK(next.predictions[2].criterion < PredictPoseSet(scene, noise, plus_random).criterion);
  }
}

TEST_CASE("plan: the starts and the refinement each lower the criterion", "[plan]") {
  const GeneratorOptions scene = Scene();
  const PlanNoise noise;
  for (uint64_t seed : {1, 2}) {
    PlanOptions o = Options(10, seed);
    const PosePlan full = PlanPoses(scene, noise, o);
    o.refine = false;
    const PosePlan exchanged = PlanPoses(scene, noise, o);
    o.part_starts = false;
    const PosePlan one_start = PlanPoses(scene, noise, o);
    REQUIRE(full.ok());
    REQUIRE(exchanged.ok());
    REQUIRE(one_start.ok());
    INFO("seed " << seed << ": one start " << one_start.prediction.criterion << ", all starts "
                 << exchanged.prediction.criterion << ", refined " << full.prediction.criterion);
    CHECK(exchanged.prediction.criterion <= one_start.prediction.criterion);
    CHECK(full.prediction.criterion <= exchanged.prediction.criterion);
    // The greedy start of the whole noise alone ends well above the rest
    // (bench_plan --decompose: 0.42 against 0.19 mm^2 at N = 10).
    CHECK(full.prediction.criterion < 0.8 * one_start.prediction.criterion);
    // What the plan predicts is what the refined poses give.
    CHECK(PredictPoseSet(scene, noise, full.poses).criterion ==
          Approx(full.prediction.criterion).epsilon(1e-9));
  }
}

TEST_CASE("plan: a workspace box and an arm keep only the poses they allow", "[plan]") {
  const GeneratorOptions scene = Scene();
  const std::vector<PlannedPose> all = ReachablePoses(scene, 400, 1);
  REQUIRE(all.size() > 100u);
  // A box that cuts the sampler's tool heights at their median.
  std::vector<double> heights;
  for (const PlannedPose& p : all) heights.push_back(p.base_from_tool.translation().z());
  std::nth_element(heights.begin(), heights.begin() + heights.size() / 2, heights.end());
  const double median = heights[heights.size() / 2];
  PlanOptions o = Options(6, 1);
  o.limits.workspace = {Vec3(-5, -5, -5), Vec3(5, 5, median)};
  const std::vector<PlannedPose> boxed = ReachablePoses(scene, 400, 1, o.limits);
  CHECK(boxed.size() < 0.6 * all.size());
  CHECK(boxed.size() > 0.4 * all.size());
  PosePlan plan = PlanPoses(scene, PlanNoise(), o);
  INFO(plan.error);
  REQUIRE(plan.ok());
  REQUIRE(plan.poses.size() == 6u);
  for (const PlannedPose& p : plan.poses) {
    CHECK(p.base_from_tool.translation().z() <= median);
    CHECK(BoardFullyVisible(scene.camera, scene.board, p.cam_from_target, scene.edge_margin));
  }

  // The study's KR5 at the robot's base, with joint 1 limited to the
  // median over the reached poses of its smallest |q1|: each planned pose
  // has an IK solution within the limits.
  o.limits = PlanLimits();
  o.limits.arm = Arm::KukaKr5();
  const std::vector<PlannedPose> reached = ReachablePoses(scene, 400, 1, o.limits);
  std::vector<double> q1;
  for (const PlannedPose& p : reached) {
    double smallest = kPi;
    for (const std::vector<double>& q : o.limits.arm->Solve(p.base_from_tool)) {
      smallest = std::min(smallest, std::abs(q[0]));
    }
    q1.push_back(smallest);
  }
  std::nth_element(q1.begin(), q1.begin() + q1.size() / 2, q1.end());
  const double q1_limit = q1[q1.size() / 2];
  o.limits.joint_limits.assign(6, {-kPi, kPi});
  o.limits.joint_limits[0] = {-q1_limit, q1_limit};
  const size_t limited = ReachablePoses(scene, 400, 1, o.limits).size();
  INFO("sampled " << all.size() << ", KR5 reaches " << reached.size() << ", joint 1 within "
                  << Deg(q1_limit) << " deg " << limited);
  CHECK(reached.size() > 0.5 * all.size());
  CHECK(limited < 0.6 * reached.size());
  plan = PlanPoses(scene, PlanNoise(), o);
  INFO(plan.error);
  REQUIRE(plan.ok());
  for (const PlannedPose& p : plan.poses) {
    CHECK(o.limits.Reaches(p.base_from_tool));
    bool within = false;
    for (const std::vector<double>& q : o.limits.arm->Solve(p.base_from_tool)) {
      CHECK(o.limits.arm->BaseFromTcp(q).isApprox(p.base_from_tool, 1e-8));
      within = within || std::abs(q[0]) <= q1_limit + 1e-9;
    }
    CHECK(within);
  }

  // Limits that cannot be met, or are not limits, are named.
  o.limits = PlanLimits();
  o.limits.workspace = {Vec3(-5, -5, -5), Vec3(5, 5, -4)};
  CHECK_THAT(PlanPoses(scene, PlanNoise(), o).error, Catch::Contains("within the reach"));
  o.limits.workspace = {Vec3(0, 0, 0), Vec3(1, -1, 1)};
  CHECK_THAT(o.limits.Check(), Catch::Contains("each min below its max"));
  o.limits = PlanLimits();
  o.limits.joint_limits.assign(6, {-1, 1});
  CHECK_THAT(o.limits.Check(), Catch::Contains("need an arm"));
  o.limits.arm = Arm::KukaKr5();
  o.limits.joint_limits.resize(5);
  CHECK_THAT(o.limits.Check(), Catch::Contains("5 pairs for an arm of 6 joints"));
}

TEST_CASE("plan: too few views or no reach are named", "[plan]") {
  GeneratorOptions scene = Scene();
  PosePlan plan = PlanPoses(scene, PlanNoise(), Options(2, 1));
  CHECK_THAT(plan.error, Catch::Contains("--views must be at least 3"));
  // A board larger than the image at every distance of the reach.
  scene.board.square_size = 0.2;
  plan = PlanPoses(scene, PlanNoise(), Options(6, 1));
  CHECK_THAT(plan.error, Catch::Contains("sampled poses show the whole board"));
  // One pose cannot determine X and Z.
  scene = Scene();
  const std::vector<PlannedPose> one(1, ReachablePoses(scene, 50, 1).front());
  CHECK_FALSE(PredictPoseSet(scene, PlanNoise(), one).ok);
}

TEST_CASE("plan: the tool writes poses that make_dataset renders, and names bad input",
          "[plan][cli]") {
  namespace fs = std::filesystem;
  const fs::path dir = rwhe_test::TempDir("plan_cli");
  const std::string dataset = std::string(RWHE_SOURCE_DIR) + "/datasets/sim_chessboard";
  const std::string poses = (dir / "poses.txt").string();
  rwhe_test::ToolRun r = rwhe_test::RunTool(
      RWHE_PLAN, "--dataset " + dataset + " --views 8 --candidates 400 --out " + poses +
                     " --pose-format xyz_quat_xyzw --json " + (dir / "plan.json").string() +
                     " --arm kuka_kr5 --workspace -2,-2,-1,2,2,2 --preview " +
                     (dir / "preview").string());
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("plan for sim_chessboard: 8 poses") &&
                        Catch::Contains("X and Z from the manifest's ground_truth") &&
                        Catch::Contains("predicted 1-sigma (ceres.rp1, 0.50 px") &&
                        Catch::Contains("reached by kuka_kr5's inverse kinematics") &&
                        Catch::Contains("tool position within x -2.00..2.00"));
  CHECK(ReadPoseFile(poses, PoseFormat::kXyzQuatXyzw, "m").size() == 8u);
  // The preview: the board rendered at each pose, found by OpenCV's
  // detector with all its corners, and the 3-D pose plot.
  for (int k = 1; k <= 8; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "pose_%02d.png", k);
    INFO(name);
    const cv::Mat image = cv::imread((dir / "preview" / name).string(), cv::IMREAD_GRAYSCALE);
    REQUIRE(!image.empty());
    CHECK(image.cols == 1024);
    std::vector<cv::Point2f> corners;
    CHECK(cv::findChessboardCorners(image, cv::Size(9, 6), corners));
    CHECK(corners.size() == 54u);
  }
  CHECK_FALSE(fs::exists(dir / "preview" / "pose_09.png"));
  const std::string plot = rwhe_test::ReadFile((dir / "preview" / "poses.png").string());
  CHECK(plot.substr(1, 3) == "PNG");
  CHECK(plot.size() > 10000u);
  CHECK_THAT(rwhe_test::ReadFile((dir / "plan.json").string()),
             Catch::Contains("\"predicted_sigma\""));
  // Rendered in sim_chessboard's scene (make_dataset's defaults), every
  // pose shows the board and reads back.
  r = rwhe_test::RunTool(RWHE_MAKE_DATASET, "--out " + (dir / "rendered").string() +
                                                " --pose-format xyz_quat_xyzw --robot-poses " +
                                                poses);
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("wrote 8 views"));

  // The next 2 poses for the dataset's own 12 views.
  r = rwhe_test::RunTool(RWHE_PLAN, "--dataset " + dataset + " --next 2 --candidates 400 --out " +
                                        (dir / "next.txt").string());
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("12 views") && Catch::Contains("+ pose 2: X"));
  CHECK(ReadPoseFile((dir / "next.txt").string(), PoseFormat::kMatrix4x4RowMajor, "m").size() ==
        2u);

  for (const std::string& bad :
       {std::string(" --views 2 --out ") + poses, std::string(" --views 5 --next 2 --out ") + poses,
        std::string(" --views 5 --out ") + dataset + "/dataset.yaml",
        std::string(" --views 5 --workspace 0,0,0,1,-1,1 --out ") + poses,
        std::string(" --views 5 --workspace 5,5,5,6,6,6 --out ") + poses,
        std::string(" --views 5 --joint-limits-deg 0,1 --out ") + poses,
        std::string(" --views 5 --arm kuka_kr5 --joint-limits-deg 0,1,2 --out ") + poses,
        std::string(" --views 5 --preview ") + dataset + "/dataset.yaml --out " + poses}) {
    INFO(bad);
    r = rwhe_test::RunTool(RWHE_PLAN, "--dataset " + dataset + bad);
    CHECK(r.code == 2);
    CHECK(rwhe_test::CountLines(r.err) == 1);
  }
  fs::remove_all(dir);
}

TEST_CASE("plan: a ChArUco plan from a calibrated camera renders and reads back in the true one",
          "[plan][cli]") {
  // sim_charuco has no camera block: the plan's camera is calibrated from
  // its 10 views, the rendering's is the true one; the planned poses sit
  // near the image's edge, so the plan keeps kPlanInsetPx to spare (without
  // it a pattern outline 0.1 px past the 2 px limit failed make_dataset).
  namespace fs = std::filesystem;
  const fs::path dir = rwhe_test::TempDir("plan_charuco");
  const std::string poses = (dir / "poses.txt").string();
  rwhe_test::ToolRun r = rwhe_test::RunTool(
      RWHE_PLAN, "--dataset " + std::string(RWHE_SOURCE_DIR) +
                     "/datasets/sim_charuco --views 8 --candidates 600 --out " + poses);
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  r = rwhe_test::RunTool(RWHE_MAKE_DATASET,
                         "--board charuco --cols 7 --rows 5 --square 0.04 --marker 0.03 --width "
                         "640 --height 480 --fx 560 --out " +
                             (dir / "rendered").string() + " --robot-poses " + poses);
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("wrote 8 views"));
  fs::remove_all(dir);
}
