#include "calibrate_output.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rwhe/calibration_json.h"
#include "rwhe/output_file.h"
#include "rwhe/pose_advice.h"
#include "tool_util.h"

namespace rwhe_calibrate {

namespace {

// "1.02998 +- 0.00012", or "1.02998" without a sigma.
std::string BoardScaleText(const rwhe::MethodResult& r) {
  const double sigma = rwhe::BoardScaleSigma(r);
  return rwhe_tools::Fixed(*r.estimate->board_scale, 5) +
         (std::isfinite(sigma) ? " +- " + rwhe_tools::Fixed(sigma, 5) : "");
}

}  // namespace

void PrintTable(const std::vector<rwhe::MethodResult>& results, bool has_truth, int recommended) {
  std::printf("  %-20s %-5s %-7s", "method", "form", "status");
  for (const rwhe::MetricField& f : rwhe::MetricFields()) {
    if (!f.needs_truth || has_truth) std::printf(" %9s", f.header);
  }
  std::printf(" %9s %9s %9s %9s\n", "cv px", "cv mm", "time ms", "cv ms");
  for (size_t k = 0; k < results.size(); ++k) {
    const rwhe::MethodResult& r = results[k];
    const rwhe::Metrics& m = r.OwnMetrics();
    std::printf("%s %-20s %-5s %-7s", static_cast<int>(k) == recommended ? "*" : " ",
                r.method.c_str(), rwhe::FormulationName(r.form), rwhe::MethodStatusName(r.status));
    for (const rwhe::MetricField& f : rwhe::MetricFields()) {
      if (!f.needs_truth || has_truth)
        std::printf(" %9s", rwhe_tools::Fixed(m.*f.value, f.digits).c_str());
    }
    const rwhe::PredictionError cv = r.holdout ? r.holdout->axzb : rwhe::PredictionError();
    std::printf(" %9s %9s %9s %9s\n", rwhe_tools::Fixed(cv.rrmse_px, 4).c_str(),
                rwhe_tools::Fixed(cv.mm, 3).c_str(), rwhe_tools::Fixed(r.time_ms, 2).c_str(),
                r.holdout ? rwhe_tools::Fixed(r.holdout->time_ms, 0).c_str() : "-");
  }
  std::printf(
      "  (metrics in each method's own form; cv: held-out AXZB error at the board's "
      "corners, each view predicted through the robot by a solve without it; "
      "* recommended)\n");
  // How the folds were solved where not exactly as asked (rwhe/holdout.h,
  // PlanFolds), the methods with the same note on one line.
  std::vector<std::pair<std::string, std::string>> notes;  // note, methods
  for (const rwhe::MethodResult& r : results) {
    if (!r.holdout || r.holdout->note.empty()) continue;
    auto it = std::find_if(notes.begin(), notes.end(),
                           [&](const auto& n) { return n.first == r.holdout->note; });
    if (it == notes.end()) {
      notes.emplace_back(r.holdout->note, r.method);
    } else {
      it->second += ", " + r.method;
    }
  }
  for (const auto& [note, methods] : notes) {
    std::printf("  cv of %s: %s\n", methods.c_str(), note.c_str());
  }
  bool scale_header = false;
  for (const rwhe::MethodResult& r : results) {
    if (!r.estimate || !r.estimate->board_scale) continue;
    if (!scale_header) {
      std::printf("  board scale s fitted (true size = s x the manifest's; 1-sigma):\n");
      scale_header = true;
    }
    std::printf("    %-20s %s\n", r.method.c_str(), BoardScaleText(r).c_str());
  }
  for (const rwhe::MethodResult& r : results) {
    if (r.status != rwhe::MethodStatus::kOk) {
      std::printf("  %s: %s: %s\n", r.method.c_str(), rwhe::MethodStatusName(r.status),
                  r.message.c_str());
    } else if (const size_t at = r.message.find("OpenCV 4.6 defect"); at != std::string::npos) {
      // An opencv.* row keeps OpenCV's result; its note says where a defect bit.
      std::printf("  %s: note: %s\n", r.method.c_str(), r.message.substr(at).c_str());
    }
  }
}

namespace {

std::string Triple(const rwhe::Vec3& v, int digits) {
  return rwhe_tools::Fixed(v[0], digits) + " " + rwhe_tools::Fixed(v[1], digits) + " " +
         rwhe_tools::Fixed(v[2], digits);
}

void PrintPose(const std::string& name, const rwhe::Rigid& t,
               const std::optional<rwhe::Mat6>& covariance) {
  const rwhe::PoseReport p = rwhe::MakePoseReport(t, covariance);
  std::printf("  %s:\n", name.c_str());
  const rwhe::Mat4 m = t.matrix();
  for (int r = 0; r < 4; ++r) {
    std::printf("    [%12.8f %12.8f %12.8f %14.8f]\n", m(r, 0), m(r, 1), m(r, 2), m(r, 3));
  }
  const auto pm = [](const std::optional<rwhe::Vec3>& s, int digits) {
    return s ? "  +- " + Triple(*s, digits) : std::string("  (no error bars)");
  };
  std::printf("    translation mm        %s%s\n", Triple(p.translation_mm, 3).c_str(),
              pm(p.sigma_translation_mm, 3).c_str());
  std::printf("    quaternion x y z w    %.8f %.8f %.8f %.8f\n", p.quaternion.x(), p.quaternion.y(),
              p.quaternion.z(), p.quaternion.w());
  if (p.sigma_rotation_deg)
    std::printf("    rotation deg          +- %s (1-sigma about its own x y z axes)\n",
                Triple(*p.sigma_rotation_deg, 4).c_str());
  std::printf("    roll pitch yaw deg    %s%s\n", Triple(p.rpy_deg, 4).c_str(),
              pm(p.sigma_rpy_deg, 4).c_str());
}

}  // namespace

void PrintRecommendation(const std::vector<rwhe::MethodResult>& results,
                         const rwhe::Recommendation& rec, const std::string& hand_eye,
                         const std::string& robot_world) {
  if (rec.index < 0) {
    std::printf("\nno recommendation: %s\n", rec.note.c_str());
    return;
  }
  const rwhe::MethodResult& r = results[rec.index];
  std::printf("\nrecommended: %s (%s: %s %s)\n", r.method.c_str(), rec.rule.c_str(),
              rwhe_tools::Fixed(rec.value, 4).c_str(), rec.unit.c_str());
  if (r.holdout) {
    std::printf("  held-out error: %s px, %s mm at the board's corners (AXZB; %d of %d folds)\n",
                rwhe_tools::Fixed(r.holdout->axzb.rrmse_px, 3).c_str(),
                rwhe_tools::Fixed(r.holdout->axzb.mm, 3).c_str(), r.holdout->folds_solved,
                r.holdout->folds);
  }
  const std::optional<rwhe::Uncertainty>& u = r.uncertainty;
  std::printf(
      "  error bars: %s; 1-sigma; roll pitch yaw: R = Rz(yaw) Ry(pitch) Rx(roll), "
      "URDF's rpy\n",
      u ? (u->source == rwhe::UncertaintySource::kJacobian
               ? "from the Jacobian at the optimum (sigma^2 (J^T J)^-1)"
               : "jackknife over the held-out folds")
        : "none");
  if (r.uncertainty_jacobian && u && u->source != rwhe::UncertaintySource::kJacobian) {
    const Eigen::Matrix<double, 6, 1> s = rwhe::SigmaDegMm(r.uncertainty_jacobian->tool_from_cam);
    std::printf(
        "  (its Jacobian, which sees the pixels' spread alone, would give X +- %s mm, "
        "%s deg)\n",
        Triple(s.tail<3>(), 3).c_str(), Triple(s.head<3>(), 4).c_str());
  }
  if (r.estimate->board_scale) {
    std::printf("  board scale: %s (true size = s x the manifest's)\n", BoardScaleText(r).c_str());
  }
  PrintPose(hand_eye + " (X)", r.estimate->tool_from_cam,
            u ? std::optional<rwhe::Mat6>(u->tool_from_cam) : std::nullopt);
  PrintPose(robot_world + " (Z" + (r.base_from_target_estimated ? "" : ", chordal average") + ")",
            *r.estimate->base_from_target, u ? u->base_from_target : std::nullopt);
}

std::string CameraLine(const rwhe::CameraCalibration& cal) {
  char buf[512];
  if (!cal.estimated) {
    std::snprintf(buf, sizeof buf, "intrinsics known (%s), PnP rms %.4f px", cal.source.c_str(),
                  cal.rms_px);
    return buf;
  }
  std::snprintf(buf, sizeof buf, "intrinsics rms %.4f px (%s", cal.rms_px, cal.source.c_str());
  std::string out = buf;
  if (cal.stddev.size() >= 4) {
    std::snprintf(buf, sizeof buf, "; sigma fx %.2f fy %.2f cx %.2f cy %.2f px", cal.stddev[0],
                  cal.stddev[1], cal.stddev[2], cal.stddev[3]);
    out += buf;
  }
  return out + ")";
}

void PrintCalibration(const rwhe::Dataset& dataset, const rwhe::Calibration& c,
                      const rwhe::Verdict& verdict) {
  const rwhe::PreparedData& data = c.data;
  std::printf("dataset %s (%s; X = %s, Z = %s): %zu of %zu views used", dataset.name.c_str(),
              rwhe::SetupName(dataset.setup), rwhe::HandEyeName(dataset.setup),
              rwhe::RobotWorldName(dataset.setup), data.problem.views.size(), data.total_views);
  if (data.intrinsics) std::printf(", %s", CameraLine(*data.intrinsics).c_str());
  std::printf("\n");
  for (const rwhe::Warning& w : data.warnings) std::printf("  warning: %s\n", w.message.c_str());
  for (const auto& d : data.dropped)
    std::printf("  dropped %s: %s\n", d.image.c_str(), d.reason.c_str());
  for (const auto& v : data.corrected)
    std::printf("  corrected %s: %s\n", v.image.c_str(), v.what.c_str());
  PrintTable(c.results, dataset.ground_truth.has_value(), c.recommendation.index);
  PrintRecommendation(c.results, c.recommendation, rwhe::HandEyeName(dataset.setup),
                      rwhe::RobotWorldName(dataset.setup));
  std::printf("\nverdict: %s\n  %s\n", verdict.headline.c_str(), verdict.reason.c_str());
  for (const std::string& n : verdict.next) std::printf("  next: %s\n", n.c_str());
  std::printf("\n");
  for (const std::string& line : rwhe::PoseAdviceLines(c.advice)) std::printf("%s\n", line.c_str());
}

void WriteRos(const std::string& ros_path, const std::string& ros2_path, const std::string& method,
              const std::vector<rwhe::MethodResult>& results, const rwhe::Recommendation& rec,
              rwhe::Setup setup, const rwhe::RosFrames& frames) {
  const std::string option = ros_path.empty() ? "--ros2 " + ros2_path : "--ros " + ros_path;
  const rwhe::MethodResult* chosen = nullptr;
  for (const rwhe::MethodResult& r : results) {
    if (method.empty() ? rec.index >= 0 && &r == &results[rec.index] : r.method == method) {
      chosen = &r;
    }
  }
  if (!chosen && !method.empty()) {
    throw rwhe::InputError(option + ": --method " + method +
                           " did not run (left out of --methods all); name it in --methods");
  }
  if (!chosen) {
    throw rwhe::InputError(option + ": no method is recommended (" + rec.note +
                           "); choose one with --method NAME");
  }
  if (chosen->status != rwhe::MethodStatus::kOk || !chosen->estimate) {
    throw rwhe::InputError(option + ": " + chosen->method + " gave no result (" + chosen->message +
                           "); choose another with --method NAME");
  }
  const rwhe::Estimate& e = *chosen->estimate;
  const rwhe::Rigid* z = e.base_from_target ? &*e.base_from_target : nullptr;
  std::printf("\n");
  if (!ros_path.empty()) {
    rwhe::WriteFileAtomically(
        ros_path, rwhe::EasyHandeyeYaml(e.tool_from_cam, z, setup, frames, chosen->method,
                                        rwhe::RosCalibrationName("--ros", ros_path)));
    std::printf("ROS (%s, %s): easy_handeye's %s written\n", chosen->method.c_str(),
                rwhe::SetupName(setup), ros_path.c_str());
  }
  if (!ros2_path.empty()) {
    const std::string name = rwhe::RosCalibrationName("--ros2", ros2_path);
    rwhe::WriteFileAtomically(
        ros2_path, rwhe::EasyHandeye2Calib(e.tool_from_cam, setup, frames, chosen->method, name));
    std::printf(
        "ROS 2 (%s, %s): easy_handeye2's %s written; it loads "
        "~/.ros2/easy_handeye2/calibrations/%s.calib (ros2 launch easy_handeye2 "
        "publish.launch.py name:=%s)\n",
        chosen->method.c_str(), rwhe::SetupName(setup), ros2_path.c_str(), name.c_str(),
        name.c_str());
  }
  const rwhe::RosTransform x = rwhe::HandEyeTransform(e.tool_from_cam, setup, frames);
  std::printf("X = %s%s, %s -> %s:\n%s", rwhe::HandEyeName(setup),
              frames.camera_is_link ? " * inverse(link_from_optical)" : "", x.parent.c_str(),
              x.child.c_str(), rwhe::RosPublishLines(x).c_str());
  if (z) {
    const rwhe::RosTransform t = rwhe::RobotWorldTransform(*z, setup, frames);
    std::printf("Z = %s, %s -> %s:\n%s", rwhe::RobotWorldName(setup), t.parent.c_str(),
                t.child.c_str(), rwhe::RosPublishLines(t).c_str());
  }
}

}  // namespace rwhe_calibrate
