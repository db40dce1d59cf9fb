// The one serialiser of a calibration (rwhe/calibration_json.h): numbers
// kept as they are (NaN written as null by the dump), the units of the
// covariances, and a whole calibration's top-level keys.
#include "rwhe/calibration_json.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "rwhe/calibration_settings.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

using namespace rwhe;

TEST_CASE("CalibrationJson pieces: NaN kept in the value, null in the text, deg and mm",
          "[calibration_json]") {
  Metrics m;
  m.rrmse_px = 0.25;
  const nlohmann::json j = MetricsJson(m);
  REQUIRE(j.size() == MetricFields().size());
  CHECK(j["rrmse_px"].get<double>() == 0.25);
  CHECK(std::isnan(j["e_rR_deg"].get<double>()));
  CHECK(j.dump().find("\"e_rR_deg\":null") != std::string::npos);

  Mat6 c = Mat6::Zero();
  c.diagonal() << 1e-6, 4e-6, 9e-6, 1e-6, 4e-6, 9e-6;  // rad^2, m^2
  const nlohmann::json cj = CovarianceJson(c);
  CHECK(cj["sigma"][0].get<double>() == Approx(1e-3 * 180 / kPi));
  CHECK(cj["sigma"][5].get<double>() == Approx(3.0));          // mm
  CHECK(cj["covariance"][4][4].get<double>() == Approx(4.0));  // mm^2

  const Rigid t = RigidFromMatrix(Mat4::Identity());
  const nlohmann::json p = PoseJson(t, std::nullopt);
  CHECK(p["translation_mm"].size() == 3);
  CHECK(p["quaternion_xyzw"][3].get<double>() == Approx(1.0));
  CHECK(p["sigma_rpy_deg"].is_null());
}

TEST_CASE("CalibrationJson of a pose-only calibration: every block, per-view residuals",
          "[calibration_json]") {
  SceneSpec spec;
  spec.num_views = 8;
  const Problem problem = MakeSyntheticProblem(spec);
  Dataset d;
  d.name = "json_test";
  d.setup = Setup::kEyeInHand;
  d.robot_pose_frame = "base_from_tool";
  d.camera_pose_frame = "cam_from_target";
  d.robot_pose_units = d.camera_pose_units = "m";
  for (const View& v : problem.views) {
    d.base_from_tool.push_back(v.base_from_tool);
    d.cam_from_target.push_back(v.cam_from_target);
  }
  CalibrationSettings s;
  s.methods = {"rwhe.li", "opencv.park"};
  s.holdout = false;
  const Calibration c = CalibrateDataset(d, MakeCalibrationOptions(s));
  const nlohmann::json j = CalibrationJson(d, c);
  for (const char* key :
       {"dataset", "setup", "unknowns", "views", "intrinsics", "warnings",
        "board_scale_from_motions", "results", "recommended", "outlier_screening", "pose_advice"}) {
    CHECK(j.contains(key));
  }
  REQUIRE(j["results"].size() == 2);
  CHECK(j["results"][0]["method"] == "rwhe.li");
  CHECK(j["views"]["list"].size() == 8);
  CHECK(j["views"]["list"][0]["cv_rrmse_px"].empty());  // no held-out folds
  // The recovered X under the setup's own name, as the 4x4 rows.
  const nlohmann::json& x = j["results"][0]["tool_from_cam"];
  CHECK(x[0][3].get<double>() == Approx(spec.tool_from_cam.translation()[0]).margin(1e-9));
}
