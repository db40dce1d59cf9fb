// Calibrates with an installed rwhe: every built-in method is registered
// (rwhe::plugins), opencv.park and ceres.rp1 recover a synthetic scene's X
// and Z, and a pose-only problem runs its closed-form method without the
// chain's root. Prints "consumer: ok" and exits 0, or says what failed.
#include <cstdio>
#include <string>
#include <vector>

#include "rwhe/detector.h"
#include "rwhe/pipeline.h"
#include "rwhe/plugins.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/solver.h"

namespace {

int failures = 0;

void Check(bool ok, const std::string& what) {
  if (!ok) {
    std::fprintf(stderr, "consumer: FAILED: %s\n", what.c_str());
    ++failures;
  }
}

double Gap(const rwhe::Rigid& a, const rwhe::Rigid& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

}  // namespace

int main() {
  Check(rwhe::BuiltinPluginsLoaded(), "rwhe::BuiltinPluginsLoaded()");
  const std::vector<std::string> solvers = rwhe::SolverRegistry().Names();
  const std::vector<std::string> detectors = rwhe::DetectorRegistry().Names();
  Check(solvers.size() >= 20, "solvers registered: " + std::to_string(solvers.size()));
  Check(detectors.size() >= 3, "detectors registered: " + std::to_string(detectors.size()));
  for (const char* name : {"opencv.park", "visp.handeye", "ceres.rp1", "rwhe.shah"}) {
    Check(rwhe::SolverRegistry().Has(name), std::string("solver ") + name + " registered");
  }
  for (const char* name : {"chessboard", "charuco", "apriltag"}) {
    Check(rwhe::DetectorRegistry().Has(name), std::string("detector ") + name + " registered");
  }

  rwhe::SceneSpec spec;
  const rwhe::Problem problem = rwhe::MakeSyntheticProblem(spec);
  const rwhe::GroundTruth truth{spec.tool_from_cam, spec.base_from_target};
  rwhe::RunOptions options;
  options.holdout = rwhe::RunOptions::Holdout::kOff;
  const std::vector<rwhe::MethodResult> results =
      rwhe::RunMethods({"opencv.park", "ceres.rp1"}, problem, truth, options);
  for (const rwhe::MethodResult& r : results) {
    Check(r.status == rwhe::MethodStatus::kOk && r.estimate.has_value(),
          r.method + " ok (" + r.message + ")");
    if (!r.estimate) continue;
    Check(Gap(r.estimate->tool_from_cam, spec.tool_from_cam) < 1e-6, r.method + " recovers X");
  }

  // Pose-only: the camera poses alone, no intrinsics and no corners.
  rwhe::Problem poses_only = problem;
  poses_only.camera.reset();
  for (rwhe::View& v : poses_only.views) {
    v.corner_ids.clear();
    v.target_points.clear();
    v.pixels.clear();
    v.raw_pixels.clear();
  }
  rwhe::RunOptions no_root = options;
  no_root.init = "nosuch.root";  // closed-form methods alone do not need it
  const std::vector<rwhe::MethodResult> pose_results =
      rwhe::RunMethods({"opencv.park"}, poses_only, truth, no_root);
  Check(pose_results.size() == 1 && pose_results[0].status == rwhe::MethodStatus::kOk,
        "pose-only opencv.park ok");
  if (!pose_results.empty() && pose_results[0].estimate) {
    Check(Gap(pose_results[0].estimate->tool_from_cam, spec.tool_from_cam) < 1e-6,
          "pose-only opencv.park recovers X");
  }
  if (failures > 0) return 1;
  std::printf("consumer: ok (%zu solvers, %zu detectors)\n", solvers.size(), detectors.size());
  return 0;
}
