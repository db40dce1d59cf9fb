// calibrate: runs a dataset end to end and prints the methods' comparison.
//
//   calibrate --dataset datasets/sim_chessboard/dataset.yaml --methods all --json out.json
//
// Exit 0 on success, 2 on bad input with one line on stderr naming the problem.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "calibrate_output.h"
#include "rwhe/calibration.h"
#include "rwhe/camera_file.h"
#include "rwhe/dataset.h"
#include "rwhe/detector.h"
#include "rwhe/outliers.h"
#include "rwhe/output_file.h"
#include "rwhe/pipeline.h"
#include "rwhe/pose_advice.h"
#include "rwhe/recommend.h"
#include "rwhe/report/calibration_report.h"
#include "rwhe/solver.h"
#include "rwhe/verdict.h"
#include "tool_main.h"

namespace {

using nlohmann::json;
using rwhe_calibrate::CalibrationJson;
using rwhe_calibrate::CameraLine;
using rwhe_calibrate::PrintRecommendation;
using rwhe_calibrate::PrintTable;
using rwhe_calibrate::VerdictJson;
using rwhe_calibrate::WriteRos;
using rwhe_tools::MakeProgress;

int Run(int argc, char** argv) {
  CLI::App app{"rwhe calibrate: robot-world / hand-eye calibration of a dataset"};
  std::string dataset_path, methods_arg = "all", detector = "auto", json_path, intrinsics;
  std::string init = rwhe::RunOptions().init;
  std::vector<std::string> plugins;
  bool list_methods = false, use_sb = false, quiet = false;
  double consistency_tol = 1.0;
  int max_iterations = rwhe::SolverOptions().max_iterations;
  double subpix_fraction = rwhe::ChessboardOptions().subpix_window_fraction;
  std::string corner_refine = "model";
  bool keep_all_views = false, no_holdout = false, timings = false, accept_inconsistent = false;
  bool fit_board_scale = false;
  int folds = 10;
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::string ros_path, ros2_path, frames_spec, export_method, report_dir, link_from_optical;
  bool camera_is_optical = false;
  app.add_option("--dataset", dataset_path, "dataset manifest (dataset.yaml)");
  app.add_option("--intrinsics", intrinsics,
                 "known camera (OpenCV YAML/XML, ROS camera_info YAML or ViSP XML): Zhang "
                 "calibration is skipped; overrides the manifest's camera: block");
  app.add_option("--methods", methods_arg, "all, or a comma-separated list of method names");
  app.add_option("--detector", detector,
                 "board detector, or auto (default): the one named by board.type");
  app.add_option("--init", init,
                 "closed-form method at the root of the iterative methods' initialisation "
                 "chain (default rwhe.shah; the study used opencv.li)");
  app.add_flag("--sb", use_sb, "chessboard: use OpenCV's SB detector (slower)");
  app.add_option("--max-iterations", max_iterations, "iterative methods: iteration limit")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--json", json_path, "write the results as JSON to this file");
  app.add_flag("--list-methods", list_methods, "list the registered methods and exit");
  app.add_flag("--quiet", quiet, "no progress on stderr (warnings and errors still show)");
  app.add_option("--plugin", plugins, "load a solver plugin (shared module) first")->take_all();
  app.add_option("--consistency-tol", consistency_tol, "motion-consistency tolerance, degrees")
      ->check(rwhe_tools::PositiveFinite());
  app.add_option("--subpix-fraction", subpix_fraction,
                 "chessboard: cornerSubPix half-window as a fraction of the imaged square "
                 "(capped below half a square)")
      ->check(CLI::Range(0.01, 0.5));
  app.add_option("--corner-refine", corner_refine,
                 "chessboard: final sub-pixel step, model (a blurred X-junction fitted to each "
                 "corner, default) or cornersubpix (cv::cornerSubPix alone)")
      ->check(CLI::IsMember({"model", "cornersubpix"}));
  app.add_flag("--fit-board-scale", fit_board_scale,
               "fit the board's scale s (true size = s x the manifest's; a board printed at "
               "another scale, a square size measured wrongly) with the iterative methods, "
               "reported with its 1-sigma; the same as board.fit_scale: true in the manifest");
  app.add_flag(
      "--keep-all-views", keep_all_views,
      "do not drop the views that do not fit the others (outlier screening: each view "
      "predicted by rwhe.li from the rest, dropped above median + 5 MAD and 3x the median)");
  app.add_flag("--accept-inconsistent", accept_inconsistent,
               "run although the motion diagnosis refuses the data (motions that disagree, a "
               "board size off, swapped or repeated views, a known camera the views "
               "contradict): its finding becomes a warning in the table, the JSON and the "
               "report; inconsistent data are then solved with no view dropped for it");
  app.add_flag(
      "--no-holdout", no_holdout,
      "skip the held-out solves (held-out error, jackknife error bars; one solve per fold "
      "and method): the recommendation then uses the in-sample error and the error bars are "
      "the Jacobian's, where a method has them");
  app.add_option("--folds", folds,
                 "held-out folds per method (default 10; 0: one per view, leave-one-view-out); "
                 "view i is left out in fold i % N")
      ->check(CLI::Range(0, 1000000));
  app.add_flag("--timings", timings,
               "print the wall time of each stage (load, detection with corner refinement, the "
               "camera, consistency, screening, solving, held-out folds, output) and the "
               "process's peak RSS at its end on stderr; the JSON has them always (timings_ms)");
  app.add_option("--threads", threads,
                 "threads for the image detection, the solves and the held-out folds (default: all "
                 "cores)")
      ->check(CLI::Range(1, 1024));
  app.add_option("--ros", ros_path,
                 "write the result as easy_handeye's calibration YAML to this file and print the "
                 "static_transform_publisher commands (ROS 1, ROS 2) and a URDF joint");
  app.add_option("--ros2", ros2_path,
                 "write the result as easy_handeye2's NAME.calib to this file (ROS 2; copy it to "
                 "~/.ros2/easy_handeye2/calibrations/, where easy_handeye2 loads it) and print "
                 "the same commands");
  app.add_option(
      "--frames", frames_spec,
      "ROS frame names for --ros/--ros2, e.g. base=base_link,tool=tool0,"
      "cam=camera_optical_frame,target=calib_target (the defaults); cam is the camera's "
      "optical frame (z along the optical axis, x right, y down): a name without 'optical' is "
      "refused unless --camera-link-from-optical or --camera-frame-is-optical says what it is");
  app.add_option("--camera-link-from-optical", link_from_optical,
                 "the --frames cam= frame is the camera's body frame (camera_link, x forward, z "
                 "up): publish X to it through link_from_optical, 'rep103' (REP 103: the optical "
                 "frame turned by rpy(-pi/2, 0, -pi/2), same origin) or x,y,z,qx,qy,qz,qw as "
                 "tf2_echo LINK OPTICAL prints it");
  app.add_flag("--camera-frame-is-optical", camera_is_optical,
               "the --frames cam= frame is an optical frame although its name does not say so");
  app.add_option("--report", report_dir,
                 "write DIR/report.html: one self-contained page (images inline) with the "
                 "methods, the recommendation, per-view residuals, each view's corners and "
                 "error vectors, the poses in 3-D and the pose-set advice (plots: gnuplot)");
  app.add_option("--method", export_method,
                 "the method whose result --ros exports (default: the recommended one)");
  if (const int code = rwhe_tools::Parse(app, argc, argv, "calibrate"); code >= 0) return code;

  if (folds == 1 || folds == 2) {
    std::fprintf(stderr,
                 "calibrate: --folds must be 0 (one view left out at a time) or at least "
                 "3, got %d\n",
                 folds);
    return 2;
  }
  for (const std::string& p : plugins) rwhe::LoadPlugin(p);
  if (list_methods) {
    for (const std::string& name : rwhe::SolverRegistry().Names()) {
      const auto traits = rwhe::SolverRegistry().Create(name)->Traits();
      std::printf("%-20s %s%s\n", name.c_str(), rwhe::FormulationName(traits.formulation),
                  traits.needs_pixels ? " (needs image corners)" : "");
    }
    return 0;
  }
  if (dataset_path.empty()) {
    std::fprintf(stderr, "calibrate: --dataset PATH/dataset.yaml is required (see --help)\n");
    return 2;
  }
  // Every output before any work: a folder missing, a file where a folder
  // goes, a device, /proc; detection and solving may take minutes.
  rwhe::CheckOutputPath("--json", json_path);
  rwhe::CheckOutputPath("--ros", ros_path);
  rwhe::CheckOutputPath("--ros2", ros2_path);
  rwhe::CheckOutputPath("--report", report_dir, rwhe::OutputKind::kFolder, "report.html");
  std::vector<std::string> methods = rwhe_tools::ExpandMethods(methods_arg);
  if (detector != "auto" && !rwhe::DetectorRegistry().Has(detector)) {
    rwhe::DetectorRegistry().Create(detector);  // throws with the list of known names
  }
  if (!init.empty() && !rwhe::SolverRegistry().Has(init)) rwhe::SolverRegistry().Create(init);

  // The CPU the process spent before reaching here: the dynamic linker's
  // loading and relocations, static initialisers, the options' parsing.
  const double startup_cpu = rwhe_tools::ProcessCpuMs();
  rwhe_tools::StageTimer timer;
  const auto load_start = rwhe_tools::StageTimer::Clock::now();
  const double load_cpu = rwhe_tools::ProcessCpuMs();
  rwhe::Dataset dataset = rwhe::LoadDataset(dataset_path);
  if (!intrinsics.empty()) rwhe::SetKnownCamera(&dataset, rwhe::ReadCameraFile(intrinsics));
  if (fit_board_scale) dataset.fit_board_scale = true;
  std::vector<std::pair<std::string, std::string>> inputs = rwhe::DatasetInputs(dataset);
  inputs.emplace_back("--intrinsics file", intrinsics);
  rwhe::CheckOutputIsNotInput("--json", json_path, inputs);
  inputs.emplace_back("--json file", json_path);  // the outputs must differ too
  rwhe::CheckOutputIsNotInput("--ros", ros_path, inputs);
  inputs.emplace_back("--ros file", ros_path);
  rwhe::CheckOutputIsNotInput("--ros2", ros2_path, inputs);
  inputs.emplace_back("--ros2 file", ros2_path);
  const std::string report_path =
      report_dir.empty() ? "" : (std::filesystem::path(report_dir) / "report.html").string();
  rwhe::CheckOutputIsNotInput("--report", report_path, inputs);
  // Refused rather than ignored, as --method is: frames typed for a file that
  // is not written mean the user thinks they went somewhere.
  const bool ros = !ros_path.empty() || !ros2_path.empty();
  if (!ros && (!frames_spec.empty() || !link_from_optical.empty() || camera_is_optical)) {
    throw rwhe::InputError(std::string(!frames_spec.empty() ? "--frames"
                                       : camera_is_optical  ? "--camera-frame-is-optical"
                                                            : "--camera-link-from-optical") +
                           " names the frames of the --ros file: give --ros FILE.yaml (or "
                           "--ros2 NAME.calib)");
  }
  if (!ros2_path.empty() && std::filesystem::path(ros2_path).extension() != ".calib") {
    throw rwhe::InputError("--ros2 " + ros2_path +
                           ": easy_handeye2 loads only NAME.calib files "
                           "(~/.ros2/easy_handeye2/calibrations/NAME.calib): give a .calib file");
  }
  if (!ros_path.empty()) rwhe::RosCalibrationName("--ros", ros_path);
  if (!ros2_path.empty()) rwhe::RosCalibrationName("--ros2", ros2_path);
  rwhe::RosFrames frames = rwhe::ParseRosFrames(frames_spec);
  const std::vector<std::string> frame_notes =
      ros ? rwhe::SetCameraFrame(&frames, link_from_optical, camera_is_optical)
          : std::vector<std::string>();
  for (const std::string& note : frame_notes)
    std::fprintf(stderr, "calibrate: warning: %s\n", note.c_str());
  if (!export_method.empty()) {
    if (!ros) throw rwhe::InputError("--method chooses what --ros exports: give --ros");
    if (std::find(methods.begin(), methods.end(), export_method) == methods.end()) {
      throw rwhe::InputError("--method " + export_method +
                             " is not among the methods run (--methods): add it there");
    }
  }
  rwhe::CalibrationOptions options;
  rwhe::PrepareOptions& prep = options.prepare;
  prep.detector = detector;
  prep.detector_options.chessboard.use_sb = use_sb;
  prep.detector_options.chessboard.subpix_window_fraction = subpix_fraction;
  prep.detector_options.corner_refinement =
      corner_refine == "model" ? rwhe::DetectorOptions::CornerRefinement::kModel
                               : rwhe::DetectorOptions::CornerRefinement::kCornerSubPix;
  prep.consistency_tol_deg = consistency_tol;
  prep.accept_inconsistent = accept_inconsistent;
  prep.threads = threads;
  timer.Add("load", load_start, load_cpu, rwhe_tools::StageTimer::Clock::now());
  prep.progress = timer.Wrap(MakeProgress("calibrate", quiet));
  options.screen_outliers = !keep_all_views;
  options.methods = methods;
  options.methods_are_all = methods_arg == "all";
  options.run.init = init;
  options.run.solver.max_iterations = max_iterations;
  options.run.holdout =
      no_holdout ? rwhe::RunOptions::Holdout::kOff : rwhe::RunOptions::Holdout::kAll;
  options.run.threads = threads;
  options.run.max_folds = folds;
  // Before the solves, which may take minutes: what the user should know now.
  options.before_solving = [](const rwhe::Calibration& c) {
    rwhe_tools::ClearProgressLine();
    for (const rwhe::Warning& w : c.data.warnings)
      std::fprintf(stderr, "calibrate: warning: %s\n", w.message.c_str());
    for (const rwhe::PoseWarning& w : c.advice.warnings) {
      std::fprintf(stderr, "calibrate: warning: weak pose set: %s: %s\n", w.message.c_str(),
                   w.advice.c_str());
    }
  };
  const rwhe::Calibration calibration = rwhe::CalibrateDataset(dataset, options);
  rwhe_tools::FinishProgress();  // before the results on stdout
  const rwhe::PreparedData& data = calibration.data;
  const std::optional<rwhe::ScreenResult>& screen = calibration.screen;
  const rwhe::PoseSetAdvice& advice = calibration.advice;
  const std::vector<rwhe::MethodResult>& results = calibration.results;
  const rwhe::Recommendation& recommendation = calibration.recommendation;

  std::printf("dataset %s (%s; X = %s, Z = %s): %zu of %zu views used", dataset.name.c_str(),
              rwhe::SetupName(dataset.setup), rwhe::HandEyeName(dataset.setup),
              rwhe::RobotWorldName(dataset.setup), data.problem.views.size(), data.total_views);
  if (data.intrinsics) std::printf(", %s", CameraLine(*data.intrinsics).c_str());
  std::printf("\n");
  for (const rwhe::Warning& w : data.warnings) std::printf("  warning: %s\n", w.message.c_str());
  for (const auto& d : data.dropped)
    std::printf("  dropped %s: %s\n", d.image.c_str(), d.reason.c_str());
  for (const auto& c : data.corrected)
    std::printf("  corrected %s: %s\n", c.image.c_str(), c.what.c_str());
  PrintTable(results, dataset.ground_truth.has_value(), recommendation.index);
  PrintRecommendation(results, recommendation, rwhe::HandEyeName(dataset.setup),
                      rwhe::RobotWorldName(dataset.setup));
  const rwhe::Verdict verdict = rwhe::JudgeCalibration(calibration);
  std::printf("\nverdict: %s\n  %s\n", verdict.headline.c_str(), verdict.reason.c_str());
  for (const std::string& n : verdict.next) std::printf("  next: %s\n", n.c_str());
  std::printf("\n");
  for (const std::string& line : rwhe::PoseAdviceLines(advice)) std::printf("%s\n", line.c_str());

  if (ros) {
    WriteRos(ros_path, ros2_path, export_method, results, recommendation, dataset.setup, frames);
  }
  if (!report_dir.empty()) {
    const auto report_start = rwhe_tools::StageTimer::Clock::now();
    const double report_cpu = rwhe_tools::ProcessCpuMs();
    rwhe::ReportOptions report_options;
    report_options.threads = threads;
    const std::string path =
        rwhe::WriteCalibrationReport(report_dir, dataset, calibration, report_options);
    timer.Add("report", report_start, report_cpu, rwhe_tools::StageTimer::Clock::now());
    if (!quiet) std::fprintf(stderr, "calibrate: report written to %s\n", path.c_str());
  }
  if (!json_path.empty()) {
    const auto output_start = rwhe_tools::StageTimer::Clock::now();
    const double output_cpu = rwhe_tools::ProcessCpuMs();
    json j = CalibrationJson(dataset, data, results, recommendation, screen, advice);
    j["verdict"] = VerdictJson(verdict);
    timer.Add("output", output_start, output_cpu, rwhe_tools::StageTimer::Clock::now());
    json t = json::array();
    for (const rwhe_tools::StageTimer::Timing& s : timer.Timings())
      t.push_back(
          {{"stage", s.stage}, {"ms", s.ms}, {"cpu_ms", s.cpu_ms}, {"peak_rss_mb", s.peak_rss_mb}});
    j["timings_ms"] = t;  // in the order the stages ran; each solve's time is in its result
    j["startup_cpu_ms"] = startup_cpu;
    rwhe::WriteFileAtomically(json_path, j.dump(2) + "\n");
  }
  if (timings) {
    std::fprintf(stderr,
                 "calibrate: stage times (wall; the process's CPU, every thread) and the "
                 "process's peak RSS at their end:\n");
    for (const rwhe_tools::StageTimer::Timing& s : timer.Timings()) {
      std::fprintf(stderr, "  %-28s %10.1f ms %10.1f ms CPU %8.1f MB\n", s.stage.c_str(), s.ms,
                   s.cpu_ms, s.peak_rss_mb);
    }
    std::fprintf(stderr, "  %-28s %10s    %10.1f ms CPU\n", "(start-up before the load)", "",
                 startup_cpu);
    for (const rwhe::MethodResult& r : results) {
      std::fprintf(
          stderr, "  solve %-22s %10.2f ms%s\n", r.method.c_str(), r.time_ms,
          r.holdout ? (", folds " + rwhe_tools::Fixed(r.holdout->time_ms, 1) + " ms").c_str() : "");
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return rwhe_tools::Main("calibrate", Run, argc, argv); }
