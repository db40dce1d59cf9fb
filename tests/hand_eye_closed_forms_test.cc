// The AX = XB closed forms against OpenCV 4.6 itself: every opencv.* method
// is OpenCV's own result, on kuka_1 (through the pipeline's prepared
// problem) and on a pose-only dataset, equal to a direct
// cv::calibrateHandEye / cv::calibrateRobotWorldHandEye call to 1e-9; and
// rwhe's own rwhe.tsai, rwhe.park, rwhe.horaud, rwhe.daniilidis
// (plugins/solvers/rwhe/hand_eye_closed_forms.cc) give OpenCV's result
// where it is sound, and rwhe.horaud and rwhe.daniilidis sign motions near
// 180 degrees by a first solve. The OpenCV defect cases (180-degree X, motions
// over 120 degrees) are in opencv_solvers_test.cc.
#include "../plugins/solvers/rwhe/hand_eye_closed_forms.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>
#include <string>
#include <vector>

#include "hand_eye_direct.h"
#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/solver.h"
#include "test_util.h"

using namespace rwhe;

namespace {

using rwhe_test::CvRotation;
using rwhe_test::CvTranslation;
using rwhe_test::DirectHandEye;
using rwhe_test::ProblemFromCameraPoses;
using rwhe_test::RigidFromCv;
using rwhe_test::RigidNear;
using rwhe_test::RotationError;
using rwhe_test::RunSolver;
using rwhe_test::SolveToolFromCam;
using rwhe_test::TranslationError;
using rwhe_test::WithPoseNoise;

struct CvMethod {
  std::string name;
  cv::HandEyeCalibrationMethod method;
};
const std::vector<CvMethod> kHandEye = {{"opencv.tsai", cv::CALIB_HAND_EYE_TSAI},
                                        {"opencv.park", cv::CALIB_HAND_EYE_PARK},
                                        {"opencv.horaud", cv::CALIB_HAND_EYE_HORAUD},
                                        {"opencv.andreff", cv::CALIB_HAND_EYE_ANDREFF},
                                        {"opencv.daniilidis", cv::CALIB_HAND_EYE_DANIILIDIS}};

// cv::calibrateRobotWorldHandEye called directly: R_world2cam =
// cam_from_target, R_base2gripper = tool_from_base; out R_base2world =
// target_from_base (inv Z), R_gripper2cam = cam_from_tool (inv X).
void DirectRobotWorld(const Problem& problem, cv::RobotWorldHandEyeCalibrationMethod method,
                      Rigid* tool_from_cam, Rigid* base_from_target) {
  std::vector<cv::Mat> r_w2c, t_w2c, r_b2g, t_b2g;
  for (const View& v : problem.views) {
    r_w2c.push_back(CvRotation(v.cam_from_target));
    t_w2c.push_back(CvTranslation(v.cam_from_target));
    const Rigid tool_from_base = v.base_from_tool.inverse();
    r_b2g.push_back(CvRotation(tool_from_base));
    t_b2g.push_back(CvTranslation(tool_from_base));
  }
  cv::Mat r_b2w, t_b2w, r_g2c, t_g2c;
  cv::calibrateRobotWorldHandEye(r_w2c, t_w2c, r_b2g, t_b2g, r_b2w, t_b2w, r_g2c, t_g2c, method);
  *tool_from_cam = RigidFromCv(r_g2c, t_g2c).inverse();
  *base_from_target = RigidFromCv(r_b2w, t_b2w).inverse();
}

Estimate Solve(const std::string& name, const Problem& problem, SolverSummary* summary) {
  Estimate estimate;
  *summary = RunSolver(name, problem, &estimate);
  INFO(name << ": " << summary->message);
  REQUIRE(summary->success);
  return estimate;
}

// Every opencv.* method equals the direct call to `tol` (rad, m) and carries
// no defect note.
void CheckOpenCvIsOpenCv(const Problem& problem, double tol) {
  for (const CvMethod& m : kHandEye) {
    SolverSummary summary;
    const Estimate e = Solve(m.name, problem, &summary);
    const Rigid direct = DirectHandEye(problem, m.method);
    INFO(m.name << ": " << summary.message);
    CHECK_THAT(e.tool_from_cam, RigidNear(direct, tol, tol));
    CHECK(summary.message.find("defect") == std::string::npos);
  }
  for (const bool shah : {true, false}) {
    const std::string name = shah ? "opencv.shah" : "opencv.li";
    SolverSummary summary;
    const Estimate e = Solve(name, problem, &summary);
    Rigid x, z;
    DirectRobotWorld(problem,
                     shah ? cv::CALIB_ROBOT_WORLD_HAND_EYE_SHAH : cv::CALIB_ROBOT_WORLD_HAND_EYE_LI,
                     &x, &z);
    INFO(name << ": " << summary.message);
    REQUIRE(e.base_from_target.has_value());
    CHECK_THAT(e.tool_from_cam, RigidNear(x, tol, tol));
    CHECK_THAT(*e.base_from_target, RigidNear(z, tol, tol));
  }
}

// rwhe.park, rwhe.horaud, rwhe.daniilidis and Tsai's core (no filter, no
// turn) equal OpenCV 4.6's to `tol`; returns the registered rwhe.tsai's X.
Rigid CheckRwheIsOpenCv(const Problem& problem, double tol) {
  const std::vector<std::pair<std::string, cv::HandEyeCalibrationMethod>> same = {
      {"rwhe.park", cv::CALIB_HAND_EYE_PARK},
      {"rwhe.horaud", cv::CALIB_HAND_EYE_HORAUD},
      {"rwhe.daniilidis", cv::CALIB_HAND_EYE_DANIILIDIS}};
  for (const auto& [name, method] : same) {
    SolverSummary summary;
    const Estimate e = Solve(name, problem, &summary);
    const Rigid direct = DirectHandEye(problem, method);
    INFO(name << ": " << summary.message << "; " << RotationError(e.tool_from_cam, direct)
              << " rad, " << TranslationError(e.tool_from_cam, direct) << " m");
    CHECK_THAT(e.tool_from_cam, RigidNear(direct, tol, tol));
  }
  hand_eye::TsaiOptions raw;
  raw.filter_pairs = false;
  raw.turn_near_180 = false;
  hand_eye::HandEyeResult core;
  std::string why;
  REQUIRE(hand_eye::Tsai(hand_eye::AllPairMotions(problem), raw, &core, &why));
  const Rigid direct = DirectHandEye(problem, cv::CALIB_HAND_EYE_TSAI);
  INFO("Tsai core: " << RotationError(core.tool_from_cam, direct) << " rad, "
                     << TranslationError(core.tool_from_cam, direct) << " m");
  CHECK_THAT(core.tool_from_cam, RigidNear(direct, tol, tol));
  SolverSummary summary;
  return Solve("rwhe.tsai", problem, &summary).tool_from_cam;
}

// Seven camera orientations, the board's normal and six turns of 40 degrees
// about +-x, +-y, +-z of it: every pair of views turns between 40 and 80
// degrees, inside the Tsai filter's 17.3..116.4, so rwhe.tsai keeps all.
Problem WideMotionProblem(uint64_t seed, const Rigid& tool_from_cam) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  const Rigid base_from_target = DefaultBaseFromTarget();
  const Mat3 facing = RotationFromAxisAngle(Vec3(kPi, 0, 0));
  std::vector<Vec3> turns = {Vec3::Zero()};
  for (int axis = 0; axis < 3; ++axis) {
    for (const double sign : {1.0, -1.0}) turns.push_back(sign * Rad(40) * Vec3::Unit(axis));
  }
  std::vector<Rigid> target_from_cam;
  for (const Vec3& turn : turns) {
    target_from_cam.push_back(
        MakeRigid(facing * RotationFromAxisAngle(turn),
                  Vec3(0.1 * uni(rng), 0.1 * uni(rng), -0.6 + 0.1 * uni(rng))));
  }
  return ProblemFromCameraPoses(target_from_cam, tool_from_cam, base_from_target);
}

}  // namespace

TEST_CASE("rwhe's AX=XB closed forms give OpenCV 4.6's result on sound data",
          "[classical][solver]") {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    INFO("seed " << seed);
    SceneSpec spec;
    spec.seed = seed;
    const Problem noisy = WithPoseNoise(MakeSyntheticProblem(spec), Rad(0.05), 1e-4, seed);
    // Measured: ~1e-15 rad and m.
    CheckRwheIsOpenCv(noisy, 1e-9);
    CheckOpenCvIsOpenCv(noisy, 1e-12);

    // Where the filter keeps every pair and X turns less than 90 degrees,
    // rwhe.tsai is OpenCV's Tsai.
    const Rigid x = MakeRigid(RotationFromAxisAngle(Vec3(0.4, -0.7, 0.3)), Vec3(0.05, -0.03, 0.09));
    const Problem wide = WithPoseNoise(WideMotionProblem(seed, x), Rad(0.05), 1e-4, 10 + seed);
    SolverSummary summary;
    const Rigid tsai = Solve("rwhe.tsai", wide, &summary).tool_from_cam;
    INFO(summary.message);
    CHECK_THAT(summary.message, Catch::Contains("21 of 21 motion pairs"));
    const Rigid direct = DirectHandEye(wide, cv::CALIB_HAND_EYE_TSAI);
    CHECK_THAT(tsai, RigidNear(direct, 1e-9, 1e-9));
  }
}

TEST_CASE("kuka_1: every opencv.* method is OpenCV's own result, rwhe's forms match it",
          "[classical][dataset][shared][kuka_1]") {
  if (!rwhe_test::RequireShared("kuka_1")) return;
  const Dataset dataset = LoadDataset(rwhe_test::SharedDataset("kuka_1"));
  const PreparedData data = PrepareProblem(dataset, PrepareOptions());
  REQUIRE(data.problem.views.size() == 30);
  CheckOpenCvIsOpenCv(data.problem, 1e-9);
  const Rigid tsai = CheckRwheIsOpenCv(data.problem, 1e-9);
  // rwhe.tsai leaves out the 116 pairs that turn less than 17.3 degrees
  // (OpenCV 4.10's filter). Measured: 0.0067 deg and 0.33 mm from OpenCV
  // 4.6's Tsai; rrmse 2.5239 px against its 2.5267 (Park 2.5239).
  const Rigid direct = DirectHandEye(data.problem, cv::CALIB_HAND_EYE_TSAI);
  INFO("rwhe.tsai - OpenCV Tsai: " << Deg(RotationError(tsai, direct)) << " deg, "
                                   << 1e3 * TranslationError(tsai, direct) << " mm");
  CHECK_THAT(tsai, RigidNear(direct, Rad(0.05), 2e-3));
  const MethodResult r = RunMethod("rwhe.tsai", data.problem, dataset.ground_truth);
  const MethodResult cv_tsai = RunMethod("opencv.tsai", data.problem, dataset.ground_truth);
  INFO(r.message << "; rrmse " << r.OwnMetrics().rrmse_px << " px, opencv.tsai "
                 << cv_tsai.OwnMetrics().rrmse_px);
  CHECK_THAT(r.message, Catch::Contains("319 of 435 motion pairs"));
  CHECK(r.OwnMetrics().rrmse_px < 1.01 * cv_tsai.OwnMetrics().rrmse_px);
}

TEST_CASE("pose-only dataset: every opencv.* method is OpenCV's own result",
          "[classical][dataset]") {
  SceneSpec spec;
  spec.num_views = 20;
  spec.seed = 3;
  const Problem noisy = WithPoseNoise(MakeSyntheticProblem(spec), Rad(0.05), 2e-4, 5);
  const std::string dir = rwhe_test::TempDir("pose_only_opencv");
  const Dataset dataset = LoadDataset(rwhe_test::WritePoseOnlyDataset(dir, noisy));
  const PreparedData data = PrepareProblem(dataset, PrepareOptions());
  REQUIRE(data.problem.views.size() >= 15);
  CheckOpenCvIsOpenCv(data.problem, 1e-9);
  CheckRwheIsOpenCv(data.problem, 1e-9);
}

// Under strong noise (1 deg, 1 mm) a motion near 180 degrees has a
// quaternion sign that the noise decides. rwhe.horaud and rwhe.daniilidis set such pairs' signs
// from a first solve without them and say so; the result stays at the level
// of Park.
TEST_CASE("rwhe's quaternion methods sign motions near 180 degrees by a first solve", "[solver]") {
  SceneSpec spec;
  spec.max_roll_deg = 180.0;
  spec.tool_from_cam =
      MakeRigid(RotationFromAxisAngle(Vec3(1.5, 0.1, 0.05)), Vec3(0.05, -0.03, 0.09));
  int reported = 0;
  for (uint64_t seed = 1; seed <= 40; ++seed) {
    spec.seed = seed;
    const Problem noisy = WithPoseNoise(MakeSyntheticProblem(spec), Rad(1.0), 1e-3, seed);
    const double park = RotationError(SolveToolFromCam("opencv.park", noisy), spec.tool_from_cam);
    for (const std::string name : {"rwhe.horaud", "rwhe.daniilidis"}) {
      Estimate estimate;
      const SolverSummary summary = RunSolver(name, noisy, &estimate);
      INFO(name << " seed " << seed << ": " << summary.message);
      REQUIRE(summary.success);
      if (summary.message.find("signs come from a first solve") != std::string::npos) ++reported;
      CHECK(RotationError(estimate.tool_from_cam, spec.tool_from_cam) < 2 * park + Rad(0.2));
    }
  }
  INFO(reported << " reports");
  CHECK(reported > 0);  // the path is exercised
}
