// Tests of the OpenCV solver plugin (plugins/solvers/opencv/opencv_solvers.cc)
// and, with it, the other classical solvers (visp.handeye in the loops over
// every classical method): the truth on noise-free data, clean failures, and
// reproductions of the OpenCV 4.6
// hand-eye defects (opencv issue 24871 / PR 24897). Each defect test calls
// cv::calibrateHandEye directly to show the defect on its input, checks that
// opencv.* returns exactly that and notes the defect with its number, and
// that rwhe's guarded form (rwhe.tsai, rwhe.horaud, rwhe.daniilidis) is exact.
#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>
#include <string>
#include <vector>

#include "../plugins/solvers/rwhe/hand_eye_closed_forms.h"
#include "hand_eye_direct.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/solver.h"
#include "test_util.h"

using namespace rwhe;

namespace {

using rwhe_test::DirectHandEye;
using rwhe_test::ProblemFromCameraPoses;
using rwhe_test::RigidNear;
using rwhe_test::RotationError;
using rwhe_test::RunSolver;
using rwhe_test::SolveToolFromCam;
using rwhe_test::WithPoseNoise;

const std::vector<std::string> kHandEyeSolvers = {"opencv.tsai",       "opencv.park",
                                                  "opencv.horaud",     "opencv.andreff",
                                                  "opencv.daniilidis", "visp.handeye"};
const std::vector<std::string> kRobotWorldSolvers = {"opencv.shah", "opencv.li"};

std::vector<std::string> AllClassicalSolvers() {
  std::vector<std::string> names = kHandEyeSolvers;
  names.insert(names.end(), kRobotWorldSolvers.begin(), kRobotWorldSolvers.end());
  return names;
}

}  // namespace

TEST_CASE("classical solvers are registered with their traits", "[solver]") {
  for (const std::string& name : kHandEyeSolvers) {
    INFO(name);
    REQUIRE(SolverRegistry().Has(name));
    const SolverTraits traits = SolverRegistry().Create(name)->Traits();
    CHECK(traits.formulation == Formulation::kAXXB);
    CHECK_FALSE(traits.estimates_base_from_target);
    CHECK_FALSE(traits.needs_pixels);
    CHECK_FALSE(traits.needs_initial_guess);
    CHECK(traits.min_views == 3);
  }
  for (const std::string& name : kRobotWorldSolvers) {
    INFO(name);
    REQUIRE(SolverRegistry().Has(name));
    const SolverTraits traits = SolverRegistry().Create(name)->Traits();
    CHECK(traits.formulation == Formulation::kAXZB);
    CHECK(traits.estimates_base_from_target);
    CHECK(traits.min_views == 3);
  }
}

TEST_CASE("classical solvers recover the truth on noise-free data", "[solver]") {
  const SceneSpec spec;  // default scene, 12 views
  const Problem problem = MakeSyntheticProblem(spec);
  REQUIRE(problem.views.size() == 12);
  for (const std::string& name : AllClassicalSolvers()) {
    Estimate estimate;
    const SolverSummary summary = RunSolver(name, problem, &estimate);
    INFO(name << ": " << summary.message);
    REQUIRE(summary.success);
    CHECK_THAT(estimate.tool_from_cam, RigidNear(spec.tool_from_cam, 1e-9, 1e-9));
    const bool estimates_z = SolverRegistry().Create(name)->Traits().estimates_base_from_target;
    CHECK(estimate.base_from_target.has_value() == estimates_z);
    if (estimates_z) {
      // Li solves a linear system and orthonormalises afterwards; on exact
      // data the linear solution is already exact, so 1e-9 holds for it too
      // (measured for X and Z: ~5e-16 rad, ~4e-15 m; Shah ~3e-15 rad and m).
      CHECK_THAT(*estimate.base_from_target, RigidNear(spec.base_from_target, 1e-9, 1e-9));
    }
  }
}

TEST_CASE("classical solvers fail cleanly with fewer than three views", "[solver]") {
  Problem problem = MakeSyntheticProblem(SceneSpec());
  problem.views.resize(2);
  for (const std::string& name : AllClassicalSolvers()) {
    Estimate estimate;
    SolverSummary summary;
    REQUIRE_NOTHROW(summary = RunSolver(name, problem, &estimate));
    INFO(name << ": " << summary.message);
    CHECK_FALSE(summary.success);
    CHECK_THAT(summary.message, Catch::Contains("at least 3 views"));
  }
}

TEST_CASE("classical solvers report degenerate data instead of throwing", "[solver]") {
  // Every view the same: no motion at all, X is not observable. OpenCV throws
  // (Andreff, Shah, Li) or computes NaNs (Park, Daniilidis), ViSP returns -1,
  // and Tsai and Horaud would return an arbitrary rotation; every adapter
  // must turn this into a failed summary that says why.
  Problem problem = MakeSyntheticProblem(SceneSpec());
  problem.views.resize(4);
  for (View& v : problem.views) v = problem.views[0];
  for (const std::string& name : AllClassicalSolvers()) {
    Estimate estimate;
    SolverSummary summary;
    REQUIRE_NOTHROW(summary = RunSolver(name, problem, &estimate));
    INFO(name << ": " << summary.message);
    CHECK_FALSE(summary.success);
    CHECK_THAT(summary.message, Catch::StartsWith(name + ": "));
    CHECK(summary.message.find('\n') == std::string::npos);
  }
}

// Defect 1: Tsai's tan(angle / 2) rotation parameter is singular at a
// 180-degree X. The CS_synthetic_* datasets have X = diag(1, -1, -1).
// opencv.tsai is OpenCV's result and says so; rwhe.tsai is exact.
TEST_CASE("a 180-degree hand-eye rotation: opencv.tsai notes OpenCV 4.6 defect 1, rwhe.tsai exact",
          "[solver]") {
  SceneSpec spec;
  spec.tool_from_cam = MakeRigid(Mat3(Vec3(1, -1, -1).asDiagonal()), Vec3(0.05, -0.03, 0.09));
  const Problem problem = MakeSyntheticProblem(spec);
  REQUIRE(problem.views.size() == 12);

  // Measured: raw Tsai is 180 degrees and 0.69 m off; opencv.tsai is it.
  const Rigid raw = DirectHandEye(problem, cv::CALIB_HAND_EYE_TSAI);
  CHECK(RotationError(raw, spec.tool_from_cam) > Rad(90));
  Estimate estimate;
  const SolverSummary summary = RunSolver("opencv.tsai", problem, &estimate);
  INFO(summary.message);
  REQUIRE(summary.success);
  CHECK_THAT(estimate.tool_from_cam, RigidNear(raw, 1e-9, 1e-9));
  CHECK_THAT(summary.message, Catch::Contains("OpenCV 4.6 defect: X turns 180.0 deg"));

  // Measured: rwhe.tsai ~1e-16 rad and m; every other solver ~1e-15.
  std::vector<std::string> exact = {"rwhe.tsai", "rwhe.horaud", "rwhe.daniilidis", "rwhe.park"};
  for (const std::string& name : AllClassicalSolvers()) {
    if (name != "opencv.tsai") exact.push_back(name);
  }
  for (const std::string& name : exact) {
    INFO(name);
    const Rigid x = SolveToolFromCam(name, problem);
    CHECK_THAT(x, RigidNear(spec.tool_from_cam, 1e-9, 1e-9));
  }

  // Pose noise (0.05 deg, 0.1 mm) moves the data off the exact singularity,
  // yet raw Tsai stays far off. Measured: raw 1.9 deg, rwhe.tsai 0.053 deg,
  // Park 0.052 deg.
  const Problem noisy = WithPoseNoise(problem, Rad(0.05), 1e-4, 7);
  const double raw_noisy =
      RotationError(DirectHandEye(noisy, cv::CALIB_HAND_EYE_TSAI), spec.tool_from_cam);
  const double park = RotationError(SolveToolFromCam("opencv.park", noisy), spec.tool_from_cam);
  const double tsai = RotationError(SolveToolFromCam("rwhe.tsai", noisy), spec.tool_from_cam);
  INFO("raw " << Deg(raw_noisy) << " deg, rwhe.tsai " << Deg(tsai) << ", park " << Deg(park));
  CHECK(raw_noisy > Rad(1));
  CHECK(raw_noisy > 10 * tsai);
  CHECK(tsai < Rad(0.1));
  CHECK(tsai < 2 * park + 1e-6);
  CHECK(RotationError(SolveToolFromCam("opencv.tsai", noisy),
                      DirectHandEye(noisy, cv::CALIB_HAND_EYE_TSAI)) < 1e-9);
}

// Defect 2: OpenCV's rot2quat takes the quaternion sign from the branch it
// picks, so for motions over 120 degrees the tool and camera quaternions of a
// pair can have opposite signs. Large rolls about the optical axis with an X
// that turns the camera z axis into the tool's -y axis make many pairs
// disagree (22 of 66 here); Daniilidis and Tsai break on any disagreement,
// Horaud only when there are many (a disagreeing pair keeps the true
// quaternion an eigenvector of Horaud's matrix, with eigenvalue 4 instead of
// 0, so a few do not move the smallest one). opencv.* keep OpenCV's result
// and count the pairs; rwhe.* are exact.
TEST_CASE("motions over 120 degrees: opencv.* note OpenCV 4.6 defect 2, rwhe.* exact", "[solver]") {
  SceneSpec spec;
  spec.max_roll_deg = 180.0;
  spec.tool_from_cam =
      MakeRigid(RotationFromAxisAngle(Vec3(1.5, 0.1, 0.05)), Vec3(0.05, -0.03, 0.09));
  const Problem problem = MakeSyntheticProblem(spec);
  REQUIRE(problem.views.size() == 12);

  struct Case {
    std::string name;
    cv::HandEyeCalibrationMethod method;
  };
  // Measured raw errors on this input: Tsai 101 deg, Horaud 180 deg,
  // Daniilidis 167 deg. rwhe.*: ~2e-16 rad, ~3e-16 m.
  for (const Case& c :
       {Case{"tsai", cv::CALIB_HAND_EYE_TSAI}, Case{"horaud", cv::CALIB_HAND_EYE_HORAUD},
        Case{"daniilidis", cv::CALIB_HAND_EYE_DANIILIDIS}}) {
    INFO(c.name);
    const Rigid raw = DirectHandEye(problem, c.method);
    CHECK(RotationError(raw, spec.tool_from_cam) > Rad(60));
    Estimate estimate;
    const SolverSummary summary = RunSolver("opencv." + c.name, problem, &estimate);
    INFO(summary.message);
    REQUIRE(summary.success);
    CHECK_THAT(estimate.tool_from_cam, RigidNear(raw, 1e-9, 1e-9));
    CHECK_THAT(summary.message,
               Catch::Contains("OpenCV 4.6 defect: 22 of 66 motion pairs with opposite "
                               "quaternion signs") &&
                   Catch::Contains("rwhe." + c.name));
    const Rigid ours = SolveToolFromCam("rwhe." + c.name, problem);
    CHECK_THAT(ours, RigidNear(spec.tool_from_cam, 1e-9, 1e-9));
  }
  for (const std::string name : {"opencv.park", "opencv.andreff", "rwhe.park"}) {
    INFO(name);
    CHECK(RotationError(SolveToolFromCam(name, problem), spec.tool_from_cam) < 1e-9);
  }

  // With pose noise (0.05 deg, 0.1 mm): at the level of the sign-robust Park.
  // Measured: Tsai and Horaud 0.053 deg, Daniilidis 0.052 deg, Park 0.055 deg.
  const Problem noisy = WithPoseNoise(problem, Rad(0.05), 1e-4, 11);
  const double park = RotationError(SolveToolFromCam("opencv.park", noisy), spec.tool_from_cam);
  for (const std::string name : {"rwhe.tsai", "rwhe.horaud", "rwhe.daniilidis"}) {
    const double ours = RotationError(SolveToolFromCam(name, noisy), spec.tool_from_cam);
    INFO(name << " " << Deg(ours) << " deg, park " << Deg(park));
    CHECK(ours < Rad(0.1));
    CHECK(ours < 2 * park + 1e-6);
  }
}

// "Tsai goes wrong on motions with tiny rotation": OpenCV forms all pairs of
// views, so the input here has many pure-translation pairs (three views per
// orientation) and small rotations between the five orientations (within 2
// degrees), with pose noise, and X turns 175 degrees. Raw Tsai is far off;
// opencv.tsai is it and notes X's angle. rwhe.tsai, with OpenCV 4.10's
// filter, finds no pair turning 17.3 degrees or more and refuses; without
// the filter, its turned frames bring it to Park's level (the noise of small
// motions is what tan(angle / 2) amplifies near 180 degrees).
TEST_CASE("Tsai on tiny-rotation motions with noise", "[solver]") {
  const Rigid tool_from_cam = MakeRigid(
      RotationFromAxisAngle(Vec3(0.3, -0.5, 0.8).normalized() * Rad(175)), Vec3(0.05, -0.03, 0.09));
  const Rigid base_from_target = DefaultBaseFromTarget();
  double raw_sum = 0, unfiltered_sum = 0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> uni(-1.0, 1.0);
    std::vector<Rigid> target_from_cam;
    for (int orientation = 0; orientation < 5; ++orientation) {
      // Camera 0.5 m in front of the board, turned by up to 2 degrees.
      const Vec3 axis = Vec3(uni(rng), uni(rng), uni(rng)).normalized();
      const Mat3 r = RotationFromAxisAngle(Vec3(kPi, 0, 0)) *
                     RotationFromAxisAngle(axis * Rad(2) * std::abs(uni(rng)));
      for (int k = 0; k < 3; ++k) {
        target_from_cam.push_back(
            MakeRigid(r, Vec3(0.1 * uni(rng), 0.1 * uni(rng), -0.5 + 0.1 * uni(rng))));
      }
    }
    const Problem exact = ProblemFromCameraPoses(target_from_cam, tool_from_cam, base_from_target);
    // Noise-free, raw Tsai is exact: noise is the trigger.
    CHECK(RotationError(DirectHandEye(exact, cv::CALIB_HAND_EYE_TSAI), tool_from_cam) < 1e-6);

    const Problem noisy = WithPoseNoise(exact, Rad(0.02), 1e-4, 100 + seed);
    const Rigid raw = DirectHandEye(noisy, cv::CALIB_HAND_EYE_TSAI);
    Estimate estimate;
    const SolverSummary cv_summary = RunSolver("opencv.tsai", noisy, &estimate);
    INFO(cv_summary.message);
    REQUIRE(cv_summary.success);
    CHECK(RotationError(estimate.tool_from_cam, raw) < 1e-9);
    CHECK_THAT(cv_summary.message, Catch::Contains("OpenCV 4.6 defect: X turns 17"));

    const SolverSummary rw_summary = RunSolver("rwhe.tsai", noisy, &estimate);
    INFO(rw_summary.message);
    CHECK_FALSE(rw_summary.success);
    CHECK_THAT(rw_summary.message, Catch::Contains("only 0 of 105 motion pairs turn between"));

    hand_eye::TsaiOptions unfiltered;
    unfiltered.filter_pairs = false;
    hand_eye::HandEyeResult r;
    std::string why;
    REQUIRE(hand_eye::Tsai(hand_eye::AllPairMotions(noisy), unfiltered, &r, &why));
    Estimate park;
    if (RunSolver("opencv.park", noisy, &park).success) {
      CHECK(RotationError(r.tool_from_cam, tool_from_cam) <
            1.05 * RotationError(park.tool_from_cam, tool_from_cam) + 1e-6);
    }
    raw_sum += RotationError(raw, tool_from_cam);
    unfiltered_sum += RotationError(r.tool_from_cam, tool_from_cam);
  }
  // Measured over the 8 seeds (mean): raw Tsai 4.1 deg, unfiltered turned
  // rwhe Tsai 0.93 deg (= Park).
  INFO("mean raw " << Deg(raw_sum / 8) << " deg, unfiltered rwhe Tsai " << Deg(unfiltered_sum / 8)
                   << " deg");
  CHECK(raw_sum > 2.5 * unfiltered_sum);
  CHECK(unfiltered_sum / 8 < Rad(2));
}

// opencv.* are OpenCV's own numbers on any data (no change of frames, no
// pair dropped): on benign noisy data, every one equals the direct call and
// carries no defect note.
TEST_CASE("opencv.* hand-eye methods are OpenCV's own results", "[solver]") {
  struct Case {
    std::string name;
    cv::HandEyeCalibrationMethod method;
  };
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    SceneSpec spec;
    spec.seed = seed;
    const Problem noisy = WithPoseNoise(MakeSyntheticProblem(spec), Rad(0.05), 1e-4, seed);
    for (const Case& c : {Case{"opencv.park", cv::CALIB_HAND_EYE_PARK},
                          Case{"opencv.horaud", cv::CALIB_HAND_EYE_HORAUD},
                          Case{"opencv.andreff", cv::CALIB_HAND_EYE_ANDREFF},
                          Case{"opencv.daniilidis", cv::CALIB_HAND_EYE_DANIILIDIS},
                          Case{"opencv.tsai", cv::CALIB_HAND_EYE_TSAI}}) {
      Estimate estimate;
      const SolverSummary summary = RunSolver(c.name, noisy, &estimate);
      INFO(c.name << " seed " << seed << ": " << summary.message);
      REQUIRE(summary.success);
      const Rigid raw = DirectHandEye(noisy, c.method);
      CHECK_THAT(estimate.tool_from_cam, RigidNear(raw, 1e-12, 1e-12));
      CHECK(summary.message.find("defect") == std::string::npos);
    }
  }
}
