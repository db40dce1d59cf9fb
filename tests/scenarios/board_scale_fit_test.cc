// The board's scale as one more unknown (issue 22, point 2): a board printed
// at another scale, or a square size measured wrongly, scales every PnP
// translation by one factor. With SolverOptions::fit_board_scale the ceres
// methods recover it, and X with it.
// Ceres (through ceres_costs.h) brings glog's CHECK; Catch's, included
// after it, replaces it.
#include "ceres_costs.h"
// clang-format off
#include <catch2/catch.hpp>
// clang-format on
#include <cmath>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rwhe/calibration.h"
#include "rwhe/dataset.h"
#include "rwhe/pipeline.h"
#include "rwhe/prepare.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

namespace {

using namespace rwhe;

// A scene whose printed board is `true_scale` times the nominal one, seen
// with 0.3 px of pixel noise, as PrepareProblem would give it: the target
// points are the nominal board's and cam_from_target is PnP on them.
Problem MisprintedProblem(double true_scale, uint64_t seed, int views = 12) {
  SceneSpec spec;
  spec.num_views = views;
  spec.seed = seed;
  spec.pixel_noise = 0.3;
  spec.board.square_size = 0.03 * true_scale;
  Problem problem = MakeSyntheticProblem(spec);
  for (View& v : problem.views) {
    for (Vec3& p : v.target_points) p /= true_scale;
    REQUIRE(PoseFromPixels(v.target_points, v.pixels, problem.camera->K, &v.cam_from_target));
  }
  return problem;
}

const std::vector<std::string> kMethods = {"ceres.xc1", "ceres.zc2_block", "ceres.rx", "ceres.rp1"};
// Every ceres method; the reprojection kind see the board in every corner.
const std::vector<std::string> kAllCeres = {
    "ceres.xc1",       "ceres.xc2",       "ceres.zc1",       "ceres.zc2", "ceres.xc1_block",
    "ceres.xc2_block", "ceres.zc1_block", "ceres.zc2_block", "ceres.rx",  "ceres.rp1",
    "ceres.rz",        "ceres.rp1k",      "ceres.rp1_ml"};
bool IsReprojection(const std::string& method) {
  for (const char* name : {"ceres.rx", "ceres.rp1", "ceres.rz", "ceres.rp1k", "ceres.rp1_ml"}) {
    if (method == name) return true;
  }
  return false;
}

std::vector<MethodResult> Solve(const Problem& problem, bool fit,
                                const std::vector<std::string>& methods = kMethods) {
  RunOptions run;
  run.solver.fit_board_scale = fit;
  return RunMethods(methods, problem, std::nullopt, run);
}

double ScaleSigma(const MethodResult& r) {
  return r.estimate->uncertainty && r.estimate->uncertainty->board_scale_variance
             ? std::sqrt(*r.estimate->uncertainty->board_scale_variance)
             : kNaN;
}

}  // namespace

TEST_CASE("ScaleBoard scales the target points and camera translations alone", "[board_scale]") {
  const Problem problem = MisprintedProblem(1.0, 3, 4);
  const Problem scaled = ScaleBoard(problem, 1.5);
  const View& a = problem.views[1];
  const View& b = scaled.views[1];
  CHECK((b.target_points[7] - 1.5 * a.target_points[7]).norm() < 1e-15);
  CHECK((b.cam_from_target.translation() - 1.5 * a.cam_from_target.translation()).norm() < 1e-15);
  CHECK((b.cam_from_target.linear() - a.cam_from_target.linear()).norm() == 0.0);
  CHECK((b.base_from_tool.matrix() - a.base_from_tool.matrix()).norm() == 0.0);
  CHECK((b.pixels[7] - a.pixels[7]).norm() == 0.0);
}

TEST_CASE("the reprojection cost's board-scale Jacobian matches central differences",
          "[board_scale]") {
  const Problem problem = MisprintedProblem(1.0, 5, 4);
  const View& v = problem.views[2];
  const SceneSpec spec;
  double q_x[4], t_x[3], q_z[4], t_z[3];
  const auto write = [](const Rigid& r, double* q, double* t) {
    const Eigen::Quaterniond quaternion(r.linear());
    for (int k = 0; k < 4; ++k) q[k] = quaternion.coeffs()[k];
    for (int k = 0; k < 3; ++k) t[k] = r.translation()(k);
  };
  write(spec.tool_from_cam *
            MakeRigid(RotationFromAxisAngle(Vec3(0.01, -0.02, 0.01)), Vec3(0.003, -0.002, 0.001)),
        q_x, t_x);
  write(spec.base_from_target, q_z, t_z);
  for (bool log_cosh : {false, true}) {
    const std::unique_ptr<ceres::CostFunction> plain(ceres_costs::NewViewReprojectionCost(
        problem.camera->K, v.base_from_tool, {v.target_points, v.pixels}, log_cosh));
    const std::unique_ptr<ceres::CostFunction> fitted(ceres_costs::NewViewReprojectionCost(
        problem.camera->K, v.base_from_tool, {v.target_points, v.pixels}, log_cosh, true));
    REQUIRE(fitted->parameter_block_sizes().back() == 1);
    const int n = plain->num_residuals();
    double s = 1.0;
    const double* with_scale[] = {q_x, t_x, q_z, t_z, &s};
    std::vector<double> r0(n), r1(n), rp(n), rm(n), j_s(n), j_t_plain(3 * n), j_t_fitted(3 * n);
    double* jac_plain[] = {nullptr, j_t_plain.data(), nullptr, nullptr};
    double* jac_fitted[] = {nullptr, j_t_fitted.data(), nullptr, nullptr, j_s.data()};
    REQUIRE(plain->Evaluate(with_scale, r0.data(), jac_plain));
    REQUIRE(fitted->Evaluate(with_scale, r1.data(), jac_fitted));
    // At s = 1 the same residuals and Jacobians as without the fit.
    for (int k = 0; k < n; ++k) CHECK(r1[k] == r0[k]);
    for (int k = 0; k < 3 * n; ++k) CHECK(j_t_fitted[k] == j_t_plain[k]);
    const double h = 1e-6;
    s = 1.02 + h;
    REQUIRE(fitted->Evaluate(with_scale, rp.data(), nullptr));
    s = 1.02 - h;
    REQUIRE(fitted->Evaluate(with_scale, rm.data(), nullptr));
    s = 1.02;
    REQUIRE(fitted->Evaluate(with_scale, r1.data(), jac_fitted));
    double worst = 0, largest = 0;
    for (int k = 0; k < n; ++k) {
      worst = std::max(worst, std::abs(j_s[k] - (rp[k] - rm[k]) / (2 * h)));
      largest = std::max(largest, std::abs(j_s[k]));
    }
    CHECK(largest > 1.0);  // pixels per unit of scale: it matters
    CHECK(worst < 1e-5 * largest);
  }
}

TEST_CASE("a board printed 3% too large is recovered to 0.1%, a true board stays at 1",
          "[board_scale]") {
  // The reprojection methods see the board's size in every corner: 0.1%
  // (their sigma about 2e-4). The pose methods see it only through the PnP
  // translations, whose depth is the least certain part of a board pose:
  // zc2_block's sigma is about 1.7e-3, and it lands within 4 of them;
  // the n(E) methods (no error bars of their own) within 0.5%.
  for (const double truth : {1.03, 1.0}) {
    const std::vector<MethodResult> results = Solve(MisprintedProblem(truth, 11), true, kAllCeres);
    for (const MethodResult& r : results) {
      INFO(r.method << " " << r.message);
      REQUIRE(r.status == MethodStatus::kOk);
      REQUIRE(r.estimate->board_scale);
      const double s = *r.estimate->board_scale;
      const double sigma = ScaleSigma(r);
      const bool reprojection = IsReprojection(r.method);
      CHECK(std::abs(s / truth - 1.0) < (reprojection ? 1e-3 : 5e-3));
      // n(E) methods have no Jacobian error bars; rp1_ml's are whitened by
      // the study's robot noise prior, which these exact robot poses lack.
      const bool nE = r.method.find("_block") == std::string::npos && !reprojection;
      if (!nE && r.method != "ceres.rp1_ml") {
        REQUIRE(std::isfinite(sigma));
        CHECK(sigma < (reprojection ? 5e-4 : 3e-3));
        CHECK(std::abs(s - truth) < 4 * sigma);
      }
      // Scored on the board it found: its reprojection error is the noise's.
      if (r.method == "ceres.rp1") CHECK(r.metrics_axzb.rrmse_px < 0.5);
    }
  }
}

TEST_CASE("without the fit nothing changes: no scale is reported", "[board_scale]") {
  for (const MethodResult& r : Solve(MisprintedProblem(1.0, 11, 8), false)) {
    REQUIRE(r.status == MethodStatus::kOk);
    CHECK_FALSE(r.estimate->board_scale);
    const bool variance = r.estimate->uncertainty && r.estimate->uncertainty->board_scale_variance;
    CHECK_FALSE(variance);
  }
}

TEST_CASE("a square size given 2.5% off: with the fit, X within 2x of its error at the true size",
          "[board_scale]") {
  // Over five scenes (the error of one scene is one draw): the rms of X's
  // translation error against the truth. rp1 (the recommended kind) keeps
  // its error (measured 0.094 mm at the true size, 0.092 mm fitted, 9.9 mm
  // unfitted); zc2_block, whose scale rests on the PnP depths, doubles it
  // (0.63 -> 1.34 mm; 11.7 mm unfitted).
  const Rigid truth = SceneSpec().tool_from_cam;
  for (const std::string& method : {std::string("ceres.rp1"), std::string("ceres.zc2_block")}) {
    double at_true = 0, fitted = 0, unfitted = 0;
    for (uint64_t seed = 21; seed < 26; ++seed) {
      // The size given is 2.5% too small: the true board is 1/0.975 of it.
      const Problem off = MisprintedProblem(1.0 / 0.975, seed);
      const Problem exact = MisprintedProblem(1.0, seed);
      const auto x_error = [&](const Problem& p, bool fit) {
        RunOptions run;
        run.solver.fit_board_scale = fit;
        const MethodResult r = RunMethods({method}, p, std::nullopt, run)[0];
        REQUIRE(r.status == MethodStatus::kOk);
        return rwhe_test::TranslationError(r.estimate->tool_from_cam, truth);
      };
      at_true += std::pow(x_error(exact, false), 2);
      fitted += std::pow(x_error(off, true), 2);
      unfitted += std::pow(x_error(off, false), 2);
    }
    INFO(method << ": X error rms at the true size " << 1e3 * std::sqrt(at_true / 5)
                << " mm, 2.5% off with the fit " << 1e3 * std::sqrt(fitted / 5) << " mm, without "
                << 1e3 * std::sqrt(unfitted / 5) << " mm");
    if (method == "ceres.rp1") CHECK(fitted <= 4 * at_true);  // rms within 2x
    CHECK(fitted <= 9 * at_true);                             // and within 3x for all
    CHECK(unfitted > 25 * fitted);  // the fit is what makes the difference
  }
}

TEST_CASE("board.fit_scale in the manifest, and square_size: fit refused with the fix",
          "[board_scale]") {
  const std::string source = std::string(RWHE_SOURCE_DIR) + "/datasets/sim_chessboard/";
  const std::string dir = rwhe_test::TempDir("board_scale");
  std::string manifest = rwhe_test::ReadFile(source + "dataset.yaml");
  const std::string size_line = "square_size: 0.03";
  REQUIRE(manifest.find(size_line) != std::string::npos);
  const auto write = [&](const std::string& board_lines) {
    std::string text = manifest;
    text.replace(text.find(size_line), size_line.size(), board_lines);
    std::ofstream(dir + "/dataset.yaml") << text;
    return dir + "/dataset.yaml";
  };
  // The images and the pose file, beside the manifest.
  for (const std::string& f : LoadDataset(source + "dataset.yaml").image_files) {
    std::ifstream in(f, std::ios::binary);
    std::ofstream(dir + "/" + f.substr(f.find_last_of('/') + 1), std::ios::binary) << in.rdbuf();
  }
  {
    std::ifstream in(source + "RobotPosesVec.txt", std::ios::binary);
    std::ofstream(dir + "/RobotPosesVec.txt", std::ios::binary) << in.rdbuf();
  }

  SECTION("the key") {
    CHECK_FALSE(LoadDataset(write(size_line)).fit_board_scale);
    CHECK(LoadDataset(write(size_line + "\n  fit_scale: true")).fit_board_scale);
    CHECK_FALSE(LoadDataset(write(size_line + "\n  fit_scale: false")).fit_board_scale);
    CHECK_INPUT_ERROR(LoadDataset(write(size_line + "\n  fit_scale: yes please")),
                      "board.fit_scale", "true or false");
    CHECK_INPUT_ERROR(LoadDataset(write("square_size: fit")), "board.square_size",
                      "fit_scale: true", "nominal");
  }

  SECTION("end to end: the square size given 3% small, fitted") {
    // The printed squares are 30 mm; the manifest says 29.1 mm.
    const Dataset dataset = LoadDataset(write("square_size: 0.0291\n  fit_scale: true"));
    CalibrationOptions options;
    options.methods = {"ceres.rp1"};
    options.prepare.intrinsics_sensitivity = false;
    const Calibration c = CalibrateDataset(dataset, options);
    REQUIRE(c.results.size() == 1);
    const MethodResult& r = c.results[0];
    INFO(r.message);
    REQUIRE(r.status == MethodStatus::kOk);
    REQUIRE(r.estimate->board_scale);
    CHECK(std::abs(*r.estimate->board_scale / (0.03 / 0.0291) - 1.0) < 1e-3);
    REQUIRE(dataset.ground_truth);
    CHECK(rwhe_test::TranslationError(r.estimate->tool_from_cam,
                                      dataset.ground_truth->tool_from_cam) < 1e-3);
  }

  SECTION("calibrate --fit-board-scale: the table, the recommendation and --json") {
    const std::string manifest_path = write("square_size: 0.0291");
    const std::string json_path = dir + "/out.json";
    const rwhe_test::ToolRun run =
        rwhe_test::RunTool(RWHE_CALIBRATE, "--dataset " + manifest_path +
                                               " --methods rwhe.shah,ceres.rp1 --no-holdout "
                                               "--quiet --fit-board-scale --json " +
                                               json_path);
    INFO(run.out << run.err);
    REQUIRE(run.code == 0);
    CHECK(run.out.find("board scale s fitted") != std::string::npos);
    CHECK(run.out.find("board scale: 1.0309") != std::string::npos);
    const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile(json_path));
    const nlohmann::json& results = j["results"];
    REQUIRE(results.size() == 2);
    CHECK(results[0]["board_scale"].is_null());  // rwhe.shah: a closed form
    const nlohmann::json& scale = results[1]["board_scale"];
    REQUIRE(scale.is_object());
    CHECK(std::abs(scale["value"].get<double>() / (0.03 / 0.0291) - 1.0) < 1e-3);
    CHECK(scale["sigma"].get<double>() > 0);
    CHECK(scale["sigma"].get<double>() < 1e-3);
  }
}
