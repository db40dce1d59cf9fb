// The study's public datasets (../shared/datasets) held against the paper's
// published tables (Ali et al., Sensors 2019). Skips with a message where
// ../shared is absent; CI (RWHE_REQUIRE_SHARED=1) insists on it.
#include <catch2/catch.hpp>
#include <map>

#include "rwhe/pipeline.h"
#include "test_util.h"

using namespace rwhe;

namespace {

struct DatasetRun {
  Dataset dataset;
  PreparedData data;
  std::map<std::string, MethodResult> results;
};

// Detection and intrinsics run once per dataset for all test cases.
const DatasetRun& Run(const std::string& name) {
  static std::map<std::string, DatasetRun> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  DatasetRun run;
  run.dataset = LoadDataset(rwhe_test::SharedDataset(name));
  run.data = PrepareProblem(run.dataset, PrepareOptions());
  // Every method, iterative ones seeded along the default chain.
  for (MethodResult& r :
       RunMethods(rwhe_test::ProjectSolvers(), run.data.problem, run.dataset.ground_truth)) {
    run.results[r.method] = std::move(r);
  }
  return cache.emplace(name, std::move(run)).first->second;
}

const MethodResult& Result(const DatasetRun& run, const std::string& method) {
  auto it = run.results.find(method);
  REQUIRE(it != run.results.end());
  INFO(method << ": " << it->second.message);
  REQUIRE(it->second.status == rwhe::MethodStatus::kOk);
  return it->second;
}

}  // namespace

TEST_CASE("kuka_1: classical methods match Table 2", "[dataset][shared][kuka_1]") {
  if (!rwhe_test::RequireShared("kuka_1")) return;
  const DatasetRun& run = Run("kuka_1");
  CHECK(run.data.problem.views.size() == 30);
  CHECK(run.data.dropped.empty());
  REQUIRE(run.data.intrinsics.has_value());
  CHECK(run.data.intrinsics->rms_px < 0.2);
  // Table 2 rrmse in each method's own form; ours within 5% or better.
  const std::map<std::string, double> table2 = {{"opencv.tsai", 2.5386},
                                                {"opencv.horaud", 2.5102},
                                                {"opencv.park", 2.5091},
                                                {"opencv.shah", 2.4828}};
  for (const auto& [method, paper] : table2) {
    const MethodResult& r = Result(run, method);
    INFO(method << " rrmse " << r.OwnMetrics().rrmse_px << " px, paper " << paper);
    CHECK(r.OwnMetrics().rrmse_px <= 1.05 * paper);
  }
  for (const std::string method : {"opencv.andreff", "opencv.daniilidis", "visp.handeye"}) {
    const MethodResult& r = Result(run, method);
    INFO(method << " rrmse " << r.OwnMetrics().rrmse_px << " px");
    CHECK(r.OwnMetrics().rrmse_px <= 2.7);
  }
  // Li is reported as it is (its Z is not re-solved after orthonormalising).
  const MethodResult& li = Result(run, "opencv.li");
  CHECK(std::isfinite(li.OwnMetrics().rrmse_px));
  CHECK(li.form == Formulation::kAXZB);
}

TEST_CASE("CS_synthetic_3: classical methods against ground truth", "[dataset][shared][cs3]") {
  if (!rwhe_test::RequireShared("CS_synthetic_3")) return;
  const DatasetRun& run = Run("CS_synthetic_3");
  CHECK(run.data.problem.views.size() == 30);
  // The foundation issue's bounds: 1.0 mm, Li 1.5 mm (the paper: Shah 1.02,
  // Li 1.09). With cv::cornerSubPix corners (0.040 px from the exact ones)
  // Shah measured 1.20 mm, ordinary scatter at that corner noise (a Monte
  // Carlo put it below 1.0 mm in under a quarter of trials); the X-junction
  // fit (0.008 px) brings every method to ~0.3 mm, Li to ~0.5 mm.
  for (const std::string method : {"opencv.park", "opencv.horaud", "opencv.andreff",
                                   "opencv.daniilidis", "opencv.shah", "visp.handeye"}) {
    const MethodResult& r = Result(run, method);
    INFO(method << " e_at " << r.OwnMetrics().e_at_mm << " mm, e_aR " << r.OwnMetrics().e_aR_deg);
    CHECK(r.OwnMetrics().e_at_mm <= 1.0);
  }
  const MethodResult& li = Result(run, "opencv.li");
  INFO("li e_at " << li.OwnMetrics().e_at_mm);
  CHECK(li.OwnMetrics().e_at_mm <= 1.5);
  // X is a 180-degree rotation here, where Tsai's parametrisation is
  // singular: OpenCV 4.6's Tsai (opencv.tsai) is 180 degrees off and says
  // so; rwhe.tsai is guarded.
  CHECK_THAT(Result(run, "opencv.tsai").message,
             Catch::Contains("OpenCV 4.6 defect: X turns 180.0 deg"));
  const MethodResult& tsai = Result(run, "rwhe.tsai");
  INFO("tsai e_aR " << tsai.OwnMetrics().e_aR_deg << " e_at " << tsai.OwnMetrics().e_at_mm);
  CHECK(tsai.OwnMetrics().e_aR_deg < 2.0);
  CHECK(tsai.OwnMetrics().e_at_mm < 25.0);
}

TEST_CASE("CS_synthetic_1: every classical method solves", "[dataset][shared][cs1]") {
  if (!rwhe_test::RequireShared("CS_synthetic_1")) return;
  const DatasetRun& run = Run("CS_synthetic_1");
  CHECK(run.data.problem.views.size() + run.data.dropped.size() == 15);
  for (const std::string method :
       {"opencv.tsai", "opencv.park", "opencv.horaud", "opencv.andreff", "opencv.daniilidis",
        "opencv.shah", "opencv.li", "visp.handeye"}) {
    const MethodResult& r = Result(run, method);
    INFO(method << " e_aR " << r.OwnMetrics().e_aR_deg << " e_at " << r.OwnMetrics().e_at_mm);
    CHECK(r.OwnMetrics().e_aR_deg < 1.0);
  }
}

TEST_CASE("kuka_1: reprojection methods reach Table 2's figures", "[dataset][shared][kuka_1]") {
  if (!rwhe_test::RequireShared("kuka_1")) return;
  const DatasetRun& run = Run("kuka_1");
  // rrmse in each method's own form (Table 2: RX 2.3673, rp1 2.4004, RZ 2.4114).
  const std::map<std::string, double> bound = {
      {"ceres.rx", 2.37},
      {"ceres.rp1", 2.41},
      {"ceres.rz", 2.42},
      // rp1k refines K as well and should not overfit: ~2.38 px expected.
      {"ceres.rp1k", 2.40}};
  for (const auto& [method, limit] : bound) {
    const MethodResult& r = Result(run, method);
    INFO(method << " rrmse " << r.OwnMetrics().rrmse_px << " px");
    CHECK(r.OwnMetrics().rrmse_px <= limit);
  }
  CHECK(Result(run, "ceres.rx").form == Formulation::kAXXB);
  CHECK(Result(run, "ceres.rp1").form == Formulation::kAXZB);
  // The study's pose methods, from the default chain, against Table 2's
  // rrmse: beaten, except zc1. The released n(E) = 1 + |e| fits the
  // translation columns only; zc1's minimum of it, reached from every root,
  // is 2.811 px against the paper's 2.5796 (within 10%).
  const std::map<std::string, double> table2 = {{"ceres.xc1", 17.806},
                                                {"ceres.xc2", 3.3834},
                                                {"ceres.zc1", 1.10 * 2.5796},
                                                {"ceres.zc2", 5.2324}};
  for (const auto& [method, bound] : table2) {
    const MethodResult& r = Result(run, method);
    INFO(method << " rrmse " << r.OwnMetrics().rrmse_px << " px, bound " << bound);
    CHECK(r.OwnMetrics().rrmse_px <= bound);
  }
}

TEST_CASE("CS_synthetic_3: reprojection methods against ground truth", "[dataset][shared][cs3]") {
  if (!rwhe_test::RequireShared("CS_synthetic_3")) return;
  const DatasetRun& run = Run("CS_synthetic_3");
  for (const std::string method : {"ceres.rp1", "ceres.rz"}) {
    const MethodResult& r = Result(run, method);
    INFO(method << " e_at " << r.OwnMetrics().e_at_mm << " mm");
    CHECK(r.OwnMetrics().e_at_mm <= 1.0);
  }
  // Refining K removes calibrateCamera's principal-point error (paper rp1: 0.19 mm).
  const MethodResult& rp1k = Result(run, "ceres.rp1k");
  INFO("rp1k e_at " << rp1k.OwnMetrics().e_at_mm << " mm");
  CHECK(rp1k.OwnMetrics().e_at_mm <= 0.20);
  REQUIRE(rp1k.estimate->refined_camera.has_value());
}

TEST_CASE("CS_synthetic_3: --detector chessboard gives the same results as before",
          "[dataset][shared][cs3][regression]") {
  if (!rwhe_test::RequireShared("CS_synthetic_3")) return;
  const Dataset d = LoadDataset(rwhe_test::SharedDataset("CS_synthetic_3"));
  PrepareOptions named;
  named.detector = "chessboard";
  // cv::cornerSubPix alone: recorded with the chessboard frontend before
  // the other frontends landed; e_at re-recorded when cornerSubPix took the
  // stock pipeline's criteria (30 iterations, 1e-3 px, for 100 and 1e-4:
  // corners within 0.0034 px, e_at 0.9656 -> 0.9644 mm).
  named.detector_options.corner_refinement = DetectorOptions::CornerRefinement::kCornerSubPix;
  {
    const PreparedData subpix = PrepareProblem(d, named);
    REQUIRE(subpix.intrinsics.has_value());
    CHECK(subpix.intrinsics->rms_px == Approx(0.03867).margin(5e-5));
    CHECK(subpix.intrinsics->camera.K(0, 0) == Approx(1080.1748).margin(1e-3));
    const MethodResult park = RunMethod("opencv.park", subpix.problem, d.ground_truth);
    REQUIRE(park.status == rwhe::MethodStatus::kOk);
    CHECK(park.OwnMetrics().e_at_mm == Approx(0.9644).margin(5e-4));
    CHECK(park.OwnMetrics().rrmse_px == Approx(0.2037).margin(5e-4));
  }
  // The default, the X-junction model fit: recorded when it landed. The
  // camera is then within 0.01 px of the render's (f 1080, centre
  // (959.5, 539.5)): f 1079.986, principal point (959.554, 539.483).
  named.detector_options.corner_refinement = DetectorOptions::CornerRefinement::kModel;
  const PreparedData prep = PrepareProblem(d, named);
  REQUIRE(prep.problem.views.size() == 30);
  REQUIRE(prep.intrinsics.has_value());
  CHECK(prep.intrinsics->rms_px == Approx(0.00765).margin(5e-5));
  CHECK(prep.intrinsics->camera.K(0, 0) == Approx(1079.986).margin(1e-3));
  CHECK(prep.intrinsics->camera.K(0, 2) == Approx(959.554).margin(1e-3));
  CHECK(prep.intrinsics->camera.K(1, 2) == Approx(539.483).margin(1e-3));
  const MethodResult park = RunMethod("opencv.park", prep.problem, d.ground_truth);
  REQUIRE(park.status == rwhe::MethodStatus::kOk);
  CHECK(park.OwnMetrics().e_at_mm == Approx(0.2594).margin(5e-4));
  CHECK(park.OwnMetrics().rrmse_px == Approx(0.0430).margin(5e-4));
  // auto picks the same frontend: identical corners.
  const DatasetRun& run = Run("CS_synthetic_3");
  for (size_t v = 0; v < prep.problem.views.size(); ++v) {
    REQUIRE(run.data.problem.views[v].pixels.size() == prep.problem.views[v].pixels.size());
    CHECK((run.data.problem.views[v].pixels[7] - prep.problem.views[v].pixels[7]).norm() == 0.0);
  }
}
