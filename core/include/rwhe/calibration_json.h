// The one serialiser of a Calibration (rwhe/calibration.h): calibrate's
// --json file is CalibrationJson plus the tool's verdict and timings, and
// the Python module's result dicts are built from the same pieces
// (core/python/json_to_python.h converts them). Numbers are stored as they
// are: NaN and infinities stay in the value and nlohmann's dump writes them
// as null, as strict JSON needs.
//
// Users of this header need nlohmann_json (header-only) on their include
// path; librwhe itself does not expose it otherwise.
//
//   nlohmann::json j = rwhe::CalibrationJson(dataset, calibration);
//   j["verdict"] = rwhe::VerdictJson(rwhe::JudgeCalibration(calibration));
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "rwhe/calibration.h"
#include "rwhe/verdict.h"

namespace rwhe {

// A 4x4 (rows) and a 3x3 (rows).
nlohmann::json MatrixJson(const Rigid& t);
nlohmann::json Matrix3Json(const Mat3& k);
// One value per MetricFields() key.
nlohmann::json MetricsJson(const Metrics& m);
// rrmse_px, mm, deg, corners, predictions.
nlohmann::json PredictionJson(const PredictionError& e);
nlohmann::json HoldoutJson(const HoldoutResult& h);
// {"sigma": [rx ry rz deg, tx ty tz mm], "covariance": 6x6 in deg and mm}.
nlohmann::json CovarianceJson(const Mat6& c);
// source, units and the two covariances under the setup's names of X and Z.
nlohmann::json UncertaintyJson(const Uncertainty& u, const std::string& hand_eye,
                               const std::string& robot_world);
// A transform as MakePoseReport gives it: matrix, translation_mm,
// quaternion_xyzw, rpy_deg (and its convention), their 1-sigma or null.
nlohmann::json PoseJson(const Rigid& t, const std::optional<Mat6>& covariance);
nlohmann::json CameraJson(const CameraCalibration& cal);
nlohmann::json PoseAdviceJson(const PoseSetAdvice& a);
// The verdict (rwhe/verdict.h): grade, limit, headline, reason, next and
// the numbers behind them.
nlohmann::json VerdictJson(const Verdict& v);
// The 1-sigma of a fitted board scale: from the result's error bars, else
// its Jacobian's (the jackknife may not have it); NaN without either.
double BoardScaleSigma(const MethodResult& r);
// {"value", "sigma"} of a fitted board scale, null when not fitted.
nlohmann::json BoardScaleJson(const MethodResult& r);

// The whole run: dataset, views (with each method's per-view residuals),
// intrinsics, warnings, every method's result, the recommendation, the
// screening and the pose-set advice.
nlohmann::json CalibrationJson(const Dataset& dataset, const Calibration& calibration);

}  // namespace rwhe
