// calibrate: runs a dataset end to end and prints the methods' comparison.
//
//   calibrate --dataset datasets/sim_chessboard/dataset.yaml --methods all --json out.json
//
// Exit 0 on success, 2 on bad input with one line on stderr naming the problem.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calibrate_flags.h"
#include "calibrate_output.h"
#include "rwhe/calibration.h"
#include "rwhe/calibration_json.h"
#include "rwhe/calibration_settings.h"
#include "rwhe/detector.h"
#include "rwhe/output_file.h"
#include "rwhe/report/calibration_report.h"
#include "rwhe/solver.h"
#include "rwhe/verdict.h"
#include "tool_main.h"

namespace {

using nlohmann::json;
using rwhe_tools::StageTimer;

// What calibrate writes besides the table: --json, --report and the ROS
// files with their frames.
struct OutputFlags {
  std::string json_path, ros_path, ros2_path, frames_spec, export_method, report_dir;
  std::string link_from_optical;
  bool camera_is_optical = false;

  bool Ros() const { return !ros_path.empty() || !ros2_path.empty(); }

  void Add(CLI::App& app) {
    app.add_option("--json", json_path, "write the results as JSON to this file");
    app.add_option("--ros", ros_path,
                   "write the result as easy_handeye's calibration YAML to this file and print "
                   "the static_transform_publisher commands (ROS 1, ROS 2) and a URDF joint");
    app.add_option("--ros2", ros2_path,
                   "write the result as easy_handeye2's NAME.calib to this file (ROS 2; copy it "
                   "to ~/.ros2/easy_handeye2/calibrations/, where easy_handeye2 loads it) and "
                   "print the same commands");
    app.add_option(
        "--frames", frames_spec,
        "ROS frame names for --ros/--ros2, e.g. base=base_link,tool=tool0,"
        "cam=camera_optical_frame,target=calib_target (the defaults); cam is the camera's "
        "optical frame (z along the optical axis, x right, y down): a name without 'optical' is "
        "refused unless --camera-link-from-optical or --camera-frame-is-optical says what it is");
    app.add_option("--camera-link-from-optical", link_from_optical,
                   "the --frames cam= frame is the camera's body frame (camera_link, x forward, z "
                   "up): publish X to it through link_from_optical, 'rep103' (REP 103: the "
                   "optical frame turned by rpy(-pi/2, 0, -pi/2), same origin) or "
                   "x,y,z,qx,qy,qz,qw as tf2_echo LINK OPTICAL prints it");
    app.add_flag("--camera-frame-is-optical", camera_is_optical,
                 "the --frames cam= frame is an optical frame although its name does not say so");
    app.add_option("--report", report_dir,
                   "write DIR/report.html: one self-contained page (images inline) with the "
                   "methods, the recommendation, per-view residuals, each view's corners and "
                   "error vectors, the poses in 3-D and the pose-set advice (plots: gnuplot)");
    app.add_option("--method", export_method,
                   "the method whose result --ros exports (default: the recommended one)");
  }

  // Every output before any work: a folder missing, a file where a folder
  // goes, a device, /proc; detection and solving may take minutes.
  void CheckPaths() const {
    rwhe::CheckOutputPath("--json", json_path);
    rwhe::CheckOutputPath("--ros", ros_path);
    rwhe::CheckOutputPath("--ros2", ros2_path);
    rwhe::CheckOutputPath("--report", report_dir, rwhe::OutputKind::kFolder, "report.html");
  }

  // No output overwrites an input of `dataset` or another output.
  void CheckNotInputs(const rwhe::Dataset& dataset, const std::string& intrinsics) const {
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
  }

  // The ROS frames (their notes printed as warnings); the ROS flags refused
  // without a ROS file (frames typed for a file that is not written mean the
  // user thinks they went somewhere), as is a --method that does not run.
  rwhe::RosFrames CheckRos(const std::vector<std::string>& methods) const {
    if (!Ros() && (!frames_spec.empty() || !link_from_optical.empty() || camera_is_optical)) {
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
    if (Ros()) {
      for (const std::string& note :
           rwhe::SetCameraFrame(&frames, link_from_optical, camera_is_optical))
        std::fprintf(stderr, "calibrate: warning: %s\n", note.c_str());
    }
    if (!export_method.empty()) {
      if (!Ros()) throw rwhe::InputError("--method chooses what --ros exports: give --ros");
      if (std::find(methods.begin(), methods.end(), export_method) == methods.end()) {
        throw rwhe::InputError("--method " + export_method +
                               " is not among the methods run (--methods): add it there");
      }
    }
    return frames;
  }
};

struct Flags {
  std::string dataset_path, intrinsics;
  std::vector<std::string> plugins;
  bool list_methods = false, quiet = false, timings = false;
  rwhe_tools::CalibrateFlags calibration;
  OutputFlags out;

  void Add(CLI::App& app) {
    app.add_option("--dataset", dataset_path, "dataset manifest (dataset.yaml)");
    app.add_option("--intrinsics", intrinsics,
                   "known camera (OpenCV YAML/XML, ROS camera_info YAML or ViSP XML): Zhang "
                   "calibration is skipped; overrides the manifest's camera: block");
    calibration.Add(app);
    app.add_flag("--list-methods", list_methods, "list the registered methods and exit");
    app.add_flag("--quiet", quiet, "no progress on stderr (warnings and errors still show)");
    app.add_option("--plugin", plugins, "load a solver plugin (shared module) first")->take_all();
    app.add_flag("--timings", timings,
                 "print the wall time of each stage (load, detection with corner refinement, "
                 "the camera, consistency, screening, solving, held-out folds, output) and the "
                 "process's peak RSS at its end on stderr; the JSON has them always (timings_ms)");
    out.Add(app);
  }
};

void ListMethods() {
  for (const std::string& name : rwhe::SolverRegistry().Names()) {
    const auto traits = rwhe::SolverRegistry().Create(name)->Traits();
    std::printf("%-20s %s%s\n", name.c_str(), rwhe::FormulationName(traits.formulation),
                traits.needs_pixels ? " (needs image corners)" : "");
  }
}

// Before the solves, which may take minutes: what the user should know now.
void PrintWarnings(const rwhe::Calibration& c) {
  rwhe_tools::ClearProgressLine();
  for (const rwhe::Warning& w : c.data.warnings)
    std::fprintf(stderr, "calibrate: warning: %s\n", w.message.c_str());
  for (const rwhe::PoseWarning& w : c.advice.warnings) {
    std::fprintf(stderr, "calibrate: warning: weak pose set: %s: %s\n", w.message.c_str(),
                 w.advice.c_str());
  }
}

void WriteReport(const Flags& f, int threads, const rwhe::Dataset& dataset,
                 const rwhe::Calibration& calibration, StageTimer* timer) {
  const auto start = StageTimer::Clock::now();
  const double cpu = rwhe_tools::ProcessCpuMs();
  rwhe::ReportOptions report_options;
  report_options.threads = threads;
  const std::string path =
      rwhe::WriteCalibrationReport(f.out.report_dir, dataset, calibration, report_options);
  timer->Add("report", start, cpu, StageTimer::Clock::now());
  if (!f.quiet) std::fprintf(stderr, "calibrate: report written to %s\n", path.c_str());
}

void WriteJson(const std::string& path, const rwhe::Dataset& dataset,
               const rwhe::Calibration& calibration, const rwhe::Verdict& verdict,
               double startup_cpu, StageTimer* timer) {
  const auto start = StageTimer::Clock::now();
  const double cpu = rwhe_tools::ProcessCpuMs();
  json j = rwhe::CalibrationJson(dataset, calibration);
  j["verdict"] = rwhe::VerdictJson(verdict);
  timer->Add("output", start, cpu, StageTimer::Clock::now());
  json t = json::array();
  for (const StageTimer::Timing& s : timer->Timings())
    t.push_back(
        {{"stage", s.stage}, {"ms", s.ms}, {"cpu_ms", s.cpu_ms}, {"peak_rss_mb", s.peak_rss_mb}});
  j["timings_ms"] = t;  // in the order the stages ran; each solve's time is in its result
  j["startup_cpu_ms"] = startup_cpu;
  rwhe::WriteFileAtomically(path, j.dump(2) + "\n");
}

void PrintTimings(const StageTimer& timer, double startup_cpu,
                  const std::vector<rwhe::MethodResult>& results) {
  std::fprintf(stderr,
               "calibrate: stage times (wall; the process's CPU, every thread) and the "
               "process's peak RSS at their end:\n");
  for (const StageTimer::Timing& s : timer.Timings()) {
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

int Run(int argc, char** argv) {
  CLI::App app{"rwhe calibrate: robot-world / hand-eye calibration of a dataset"};
  Flags f;
  f.Add(app);
  if (const int code = rwhe_tools::Parse(app, argc, argv, "calibrate"); code >= 0) return code;
  const rwhe::CalibrationSettings settings = f.calibration.Settings();
  for (const std::string& p : f.plugins) rwhe::LoadPlugin(p);
  if (f.list_methods) return ListMethods(), 0;
  if (f.dataset_path.empty()) {
    std::fprintf(stderr, "calibrate: --dataset PATH/dataset.yaml is required (see --help)\n");
    return 2;
  }
  f.out.CheckPaths();
  const std::vector<std::string> methods = rwhe_tools::ExpandMethods(f.calibration.methods);
  if (settings.detector != "auto" && !rwhe::DetectorRegistry().Has(settings.detector))
    rwhe::DetectorRegistry().Create(settings.detector);  // throws with the list of known names
  if (!settings.init.empty() && !rwhe::SolverRegistry().Has(settings.init))
    rwhe::SolverRegistry().Create(settings.init);

  // The CPU the process spent before reaching here: the dynamic linker's
  // loading and relocations, static initialisers, the options' parsing.
  const double startup_cpu = rwhe_tools::ProcessCpuMs();
  StageTimer timer;
  const auto load_start = StageTimer::Clock::now();
  const double load_cpu = rwhe_tools::ProcessCpuMs();
  const rwhe::Dataset dataset = rwhe::LoadForCalibration(f.dataset_path, f.intrinsics, settings);
  f.out.CheckNotInputs(dataset, f.intrinsics);
  const rwhe::RosFrames frames = f.out.CheckRos(methods);
  timer.Add("load", load_start, load_cpu, StageTimer::Clock::now());
  rwhe::CalibrationOptions options = rwhe::MakeCalibrationOptions(
      settings, timer.Wrap(rwhe_tools::MakeProgress("calibrate", f.quiet)));
  options.before_solving = PrintWarnings;
  const rwhe::Calibration calibration = rwhe::CalibrateDataset(dataset, options);
  rwhe_tools::FinishProgress();  // before the results on stdout
  const rwhe::Verdict verdict = rwhe::JudgeCalibration(calibration);
  rwhe_calibrate::PrintCalibration(dataset, calibration, verdict);
  if (f.out.Ros()) {
    rwhe_calibrate::WriteRos(f.out.ros_path, f.out.ros2_path, f.out.export_method,
                             calibration.results, calibration.recommendation, dataset.setup,
                             frames);
  }
  if (!f.out.report_dir.empty()) WriteReport(f, settings.threads, dataset, calibration, &timer);
  if (!f.out.json_path.empty())
    WriteJson(f.out.json_path, dataset, calibration, verdict, startup_cpu, &timer);
  if (f.timings) PrintTimings(timer, startup_cpu, calibration.results);
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return rwhe_tools::Main("calibrate", Run, argc, argv); }
