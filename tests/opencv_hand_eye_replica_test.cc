// The held-out folds of opencv.tsai, .park, .horaud, .andreff, .daniilidis by
// rwhe's Eigen replica of OpenCV 4.6 (plugins/solvers/opencv/
// opencv_hand_eye_replica.h): each replica fold equals a direct
// cv::calibrateHandEye call on the fold's views, and the planned folds'
// held-out errors and jackknife sigmas equal OpenCV's own (exact) folds, on
// a synthetic problem and on kuka_1; where the full data show one of OpenCV
// 4.6's defects, the folds stay OpenCV's own.
#include "../plugins/solvers/opencv/opencv_hand_eye_replica.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "hand_eye_direct.h"
#include "rwhe/fold_replica.h"
#include "rwhe/holdout.h"
#include "rwhe/pipeline.h"
#include "rwhe/recommend.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

using namespace rwhe;

namespace {

struct Method {
  std::string name;   // opencv.<name>
  std::string paper;  // as the fold note names it
  OpenCvHandEye replica;
  cv::HandEyeCalibrationMethod cv_method;
};
const std::vector<Method> kMethods = {
    {"opencv.tsai", "Tsai", OpenCvHandEye::kTsai, cv::CALIB_HAND_EYE_TSAI},
    {"opencv.park", "Park", OpenCvHandEye::kPark, cv::CALIB_HAND_EYE_PARK},
    {"opencv.horaud", "Horaud", OpenCvHandEye::kHoraud, cv::CALIB_HAND_EYE_HORAUD},
    {"opencv.andreff", "Andreff", OpenCvHandEye::kAndreff, cv::CALIB_HAND_EYE_ANDREFF},
    {"opencv.daniilidis", "Daniilidis", OpenCvHandEye::kDaniilidis, cv::CALIB_HAND_EYE_DANIILIDIS}};

// Largest entry of the difference of two transforms' [R | t].
double MaxDiff(const Rigid& a, const Rigid& b) {
  return (a.matrix() - b.matrix()).topRows<3>().cwiseAbs().maxCoeff();
}

double Rel(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

// The replica on every leave-one-out fold equals cv::calibrateHandEye on
// the fold's views to `tol`.
void CheckReplicaFolds(const Problem& problem, double tol) {
  for (const Method& m : kMethods) {
    const OpenCvHandEyeReplica replica(m.replica, problem);
    for (size_t left_out = 0; left_out < problem.views.size(); ++left_out) {
      std::vector<char> keep(problem.views.size(), 1);
      keep[left_out] = 0;
      Rigid x;
      std::string why;
      INFO(m.name << " without view " << left_out);
      REQUIRE(replica.Solve(keep, &x, &why));
      const Rigid direct = rwhe_test::DirectHandEye(WithoutView(problem, left_out), m.cv_method);
      INFO(MaxDiff(x, direct));
      CHECK(MaxDiff(x, direct) < tol);
    }
  }
}

// Planned (replica) folds against exact (OpenCV) folds: the fold note, and
// the held-out errors and X's jackknife sigmas to `rel`.
void CheckPlannedIsExact(const Problem& problem, int max_folds, double rel) {
  for (const Method& m : kMethods) {
    const MethodResult full = SolveMethod(m.name, problem, SolverOptions());
    INFO(m.name << ": " << full.message);
    REQUIRE(full.status == MethodStatus::kOk);
    const HoldoutResult exact = LeaveOneViewOut(m.name, problem, *full.estimate, SolverOptions(), 1,
                                                max_folds, FoldSolve::kExact);
    const HoldoutResult planned =
        LeaveOneViewOut(m.name, problem, *full.estimate, SolverOptions(), 1, max_folds);
    std::string declined;
    FoldReplicaRegistry().Create(m.name)->Prepare(problem, *full.estimate, SolverOptions(),
                                                  &declined);
    INFO(planned.note << " (the replica's Prepare: " << declined << ")");
    CHECK_THAT(planned.note, Catch::StartsWith("folds by rwhe's replica of OpenCV's " + m.paper +
                                               ", equal to OpenCV on the full data to "));
    CHECK(exact.note.empty());
    REQUIRE(planned.folds == exact.folds);
    CHECK(planned.folds_solved == exact.folds_solved);
    for (const auto& [p, e] :
         {std::make_pair(planned.axzb, exact.axzb), std::make_pair(planned.axxb, exact.axxb)}) {
      CHECK(p.corners == e.corners);
      CHECK(Rel(p.rrmse_px, e.rrmse_px) < rel);
      CHECK(Rel(p.mm, e.mm) < rel);
      CHECK(Rel(p.deg, e.deg) < rel);
    }
    REQUIRE(planned.jackknife.has_value());
    REQUIRE(exact.jackknife.has_value());
    const auto sp = SigmaDegMm(planned.jackknife->tool_from_cam);
    const auto se = SigmaDegMm(exact.jackknife->tool_from_cam);
    for (int k = 0; k < 6; ++k) {
      INFO("sigma " << k << ": " << sp(k) << " vs " << se(k));
      CHECK(Rel(sp(k), se(k)) < rel);
    }
  }
}

Problem NoisySynthetic() {
  SceneSpec spec;
  spec.num_views = 15;
  spec.seed = 4;
  spec.pixel_noise = 0.3;
  return rwhe_test::WithPoseNoise(MakeSyntheticProblem(spec), Rad(0.05), 1e-4, 9);
}

}  // namespace

TEST_CASE("opencv.* replica folds: each fold is cv::calibrateHandEye on its views",
          "[classical][holdout]") {
  // Measured: ~1e-15.
  CheckReplicaFolds(NoisySynthetic(), 1e-9);
}

TEST_CASE("opencv.* replica folds: held-out error and jackknife equal OpenCV's own folds",
          "[classical][holdout]") {
  const Problem problem = NoisySynthetic();
  CheckPlannedIsExact(problem, 0, 1e-6);
  CheckPlannedIsExact(problem, 5, 1e-6);
}

TEST_CASE("kuka_1: opencv.* replica folds equal OpenCV's own folds",
          "[classical][holdout][dataset][shared][kuka_1]") {
  if (!rwhe_test::RequireShared("kuka_1")) return;
  const Dataset dataset = LoadDataset(rwhe_test::SharedDataset("kuka_1"));
  const PreparedData data = PrepareProblem(dataset, PrepareOptions());
  REQUIRE(data.problem.views.size() == 30);
  CheckReplicaFolds(data.problem, 1e-9);
  CheckPlannedIsExact(data.problem, 0, 1e-6);
  CheckPlannedIsExact(data.problem, 10, 1e-6);
}

TEST_CASE("opencv.* folds stay OpenCV's own where the full data show an OpenCV 4.6 defect",
          "[classical][holdout]") {
  // Defect 2 (opencv_solvers_test.cc): rolls up to 180 degrees, 22 of 66
  // motion pairs with opposite quaternion signs; defect 1: a 180-degree X.
  SceneSpec rolls;
  rolls.max_roll_deg = 180.0;
  rolls.tool_from_cam =
      MakeRigid(RotationFromAxisAngle(Vec3(1.5, 0.1, 0.05)), Vec3(0.05, -0.03, 0.09));
  SceneSpec turned;
  turned.tool_from_cam = MakeRigid(Mat3(Vec3(1, -1, -1).asDiagonal()), Vec3(0.05, -0.03, 0.09));
  struct Case {
    Problem problem;
    std::vector<std::string> methods;
    std::string defect;
  };
  const std::vector<Case> cases = {
      {rwhe_test::WithPoseNoise(MakeSyntheticProblem(rolls), Rad(0.02), 5e-5, 3),
       {"opencv.tsai", "opencv.horaud", "opencv.daniilidis"},
       "with opposite quaternion signs"},
      {rwhe_test::WithPoseNoise(MakeSyntheticProblem(turned), Rad(0.02), 5e-5, 4),
       {"opencv.tsai"},
       "X turns 1"}};
  for (const Case& c : cases) {
    for (const std::string& name : c.methods) {
      const MethodResult full = SolveMethod(name, c.problem, SolverOptions());
      INFO(name << ": " << full.message);
      REQUIRE(full.status == MethodStatus::kOk);
      REQUIRE_THAT(full.message, Catch::Contains("OpenCV 4.6 defect") && Catch::Contains(c.defect));
      // The replica declines, saying why.
      const std::unique_ptr<FoldReplica> replica = FoldReplicaRegistry().Create(name);
      std::string note;
      CHECK_FALSE(replica->Prepare(c.problem, *full.estimate, SolverOptions(), &note));
      INFO(note);
      CHECK_THAT(note, Catch::StartsWith("OpenCV's own folds: OpenCV 4.6 defect") &&
                           Catch::Contains(c.defect));
      // The planned folds are OpenCV's own: no note, the exact folds' numbers.
      const HoldoutResult exact = LeaveOneViewOut(name, c.problem, *full.estimate, SolverOptions(),
                                                  1, 0, FoldSolve::kExact);
      const HoldoutResult planned = LeaveOneViewOut(name, c.problem, *full.estimate);
      CHECK(planned.note.empty());
      CHECK(planned.axzb.rrmse_px == exact.axzb.rrmse_px);
      CHECK(planned.axxb.mm == exact.axxb.mm);
      REQUIRE(planned.jackknife.has_value());
      REQUIRE(exact.jackknife.has_value());
      CHECK(planned.jackknife->tool_from_cam == exact.jackknife->tool_from_cam);
    }
  }
  // Park and Andreff have neither defect: their replica folds stand.
  const MethodResult park = SolveMethod("opencv.park", cases[0].problem, SolverOptions());
  REQUIRE(park.status == MethodStatus::kOk);
  CHECK_THAT(LeaveOneViewOut("opencv.park", cases[0].problem, *park.estimate).note,
             Catch::StartsWith("folds by rwhe's replica of OpenCV's Park"));
}
