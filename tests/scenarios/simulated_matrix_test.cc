// The test matrix of the frontends issue: every method on generated data for
// all three board types in both setups, at two noise levels, against the
// ground truth. Datasets are rendered into temporary folders by the
// generator (rwhe/sim/simulator.h) and run through the whole
// pipeline: detection (--detector auto), intrinsics, PnP, every method.
#include <catch2/catch.hpp>
#include <filesystem>

#include "rwhe/pipeline.h"
#include "rwhe/sim/generated_files.h"
#include "rwhe/sim/simulator.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;

namespace {

// Bounds per noise level on e_aR (deg) and e_at (mm), for every method (Li
// gets its own e_at bound).
struct Bound {
  double noise_grey;
  double e_aR_deg;
  double e_at_mm;
};

}  // namespace

TEST_CASE("generated datasets: every method recovers the truth, all boards, both setups",
          "[simulator][matrix]") {
  // Measured worst (8 views, 640x480): 0.043 deg / 0.68 mm clean, 0.087 deg / 0.89 mm at 3 grey.
  const Bound bounds[] = {{0.0, 0.05, 1.0}, {3.0, 0.15, 1.5}};
  for (const std::string type : {"chessboard", "charuco", "apriltag"}) {
    for (const Setup setup : {Setup::kEyeInHand, Setup::kEyeToHand}) {
      for (const Bound& bound : bounds) {
        DYNAMIC_SECTION(type << " " << SetupName(setup) << " noise " << bound.noise_grey) {
          GeneratorOptions o;
          o.views = 8;
          o.seed = 7;
          o.camera = Camera::Make(640, 480, 560, 560, 320, 240, {-0.12, 0.04, 0.0005, -0.0005, 0});
          o.board = rwhe_test::TestBoard(type);
          o.setup = setup;
          o.SetDefaultTruth();
          o.render.blur_sigma = 0.8;
          o.render.noise_sigma = bound.noise_grey;
          INFO(o.Check());
          REQUIRE(o.Check().empty());
          const GeneratedDataset g = GenerateDataset(o, nullptr);
          REQUIRE(g.ok());
          const fs::path dir = rwhe_test::TempDir("matrix");
          WriteGeneratedDataset(dir.string(), "matrix", o, g, "simulated_matrix_test");
          const Dataset d = LoadDataset((dir / "dataset.yaml").string());
          REQUIRE(d.setup == setup);
          const PreparedData prep = PrepareProblem(d, PrepareOptions());
          CHECK(prep.problem.views.size() == 8);
          for (const MethodResult& r :
               RunMethods(rwhe_test::ProjectSolvers(), prep.problem, d.ground_truth)) {
            INFO(r.method << ": " << rwhe::MethodStatusName(r.status) << " " << r.message
                          << "; e_aR " << r.OwnMetrics().e_aR_deg << " deg, e_at "
                          << r.OwnMetrics().e_at_mm << " mm");
            REQUIRE(r.status == rwhe::MethodStatus::kOk);
            CHECK(r.OwnMetrics().e_aR_deg < bound.e_aR_deg);
            // Li's translation is not re-solved after its rotation is
            // orthonormalised: up to 2.0 mm measured here.
            CHECK(r.OwnMetrics().e_at_mm < (r.method == "opencv.li" ? 3.0 : bound.e_at_mm));
          }
          fs::remove_all(dir);
        }
      }
    }
  }
}
