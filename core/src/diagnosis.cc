#include "rwhe/diagnosis.h"

#include <cmath>
#include <functional>
#include <iomanip>
#include <sstream>
#include <vector>

namespace rwhe {

namespace {

std::string Percent(double share) { return std::to_string(static_cast<int>(100 * share)) + "%"; }

std::string Length(double metres) {
  std::ostringstream s;
  s << std::fixed;
  if (metres < 1.0) {
    s << std::setprecision(0) << 100 * metres << " cm";
  } else {
    s << std::setprecision(2) << metres << " m";
  }
  return s.str();
}

std::string OtherFrame(const std::string& frame, const std::string& a, const std::string& b) {
  return frame == b ? a : b;
}

Rigid Scaled(const Rigid& t, double s) {
  Rigid out = t;
  out.translation() *= s;
  return out;
}

// One reading of the data: what to change in the problem's poses.
struct Hypothesis {
  std::string fix;
  bool invert_robot = false;
  bool invert_camera = false;
  double robot_scale = 1.0;
  double camera_scale = 1.0;
  // Poses re-read with the other quaternion order, by dataset index, in the
  // solvers' form (empty: as given).
  std::vector<Rigid> robot_poses;
  std::vector<Rigid> camera_poses;
};

bool OtherQuaternionOrder(PoseFormat f, PoseFormat* other) {
  if (f != PoseFormat::kXyzQuatXyzw && f != PoseFormat::kXyzQuatWxyz) return false;
  *other = f == PoseFormat::kXyzQuatXyzw ? PoseFormat::kXyzQuatWxyz : PoseFormat::kXyzQuatXyzw;
  return true;
}

// A pose file read again with `format`, inverted when `invert`; empty when
// it cannot be read so.
std::vector<Rigid> Reread(const std::string& file, PoseFormat format, const std::string& units,
                          bool invert) {
  try {
    std::vector<Rigid> poses = ReadPoseFile(file, format, units);
    if (invert) {
      for (Rigid& a : poses) a = a.inverse();
    }
    return poses;
  } catch (const InputError&) {
    return {};
  }
}

Problem Apply(const Problem& p, const Hypothesis& h) {
  Problem q;
  q.views = p.views;
  for (View& v : q.views) {
    const size_t i = static_cast<size_t>(v.dataset_index);
    if (i < h.robot_poses.size()) v.base_from_tool = h.robot_poses[i];
    if (i < h.camera_poses.size()) v.cam_from_target = h.camera_poses[i];
    if (h.invert_robot) v.base_from_tool = v.base_from_tool.inverse();
    if (h.invert_camera) v.cam_from_target = v.cam_from_target.inverse();
    v.base_from_tool = Scaled(v.base_from_tool, h.robot_scale);
    v.cam_from_target = Scaled(v.cam_from_target, h.camera_scale);
  }
  return q;
}

// Where the camera and the board sit in a consistent reading: |t(X)| (the
// camera from the flange, eye-in-hand form) and |Z c| (the board's centre
// from the base); false when X cannot be estimated.
bool Placement(const Problem& p, const ConsistencyOptions& options, double* camera, double* board) {
  Rigid x;
  if (!EstimateToolFromCam(p, options, &x)) return false;
  const Rigid z = AverageBaseFromTarget(p, x);
  Vec3 centre = Vec3::Zero();
  const View& v0 = p.views.front();
  for (const Vec3& w : v0.target_points) centre += w;
  if (!v0.target_points.empty()) centre /= static_cast<double>(v0.target_points.size());
  *camera = x.translation().norm();
  *board = (z * centre).norm();
  return true;
}

}  // namespace

Diagnosis DiagnoseMotions(const Dataset& dataset, const Problem& problem,
                          const ConsistencyOptions& options) {
  Diagnosis d;
  const PairCount given = CountBrokenPairs(problem, options);
  d.given_agree = 1.0 - given.Fraction();
  d.inconsistent = given.Fraction() > 0.5;
  if (!d.inconsistent) return d;

  const bool pose_only = !dataset.HasImages();
  std::vector<Hypothesis> hypotheses;
  hypotheses.push_back({"robot_frame", true, false, 1.0, 1.0, {}, {}});
  for (double s : {1e-3, 1e3}) hypotheses.push_back({"robot_units", false, false, s, 1.0, {}, {}});
  for (double s : {1e-3, 1e3})
    hypotheses.push_back({"robot_frame+units", true, false, s, 1.0, {}, {}});
  if (pose_only) {
    hypotheses.push_back({"camera_frame", false, true, 1.0, 1.0, {}, {}});
    for (double s : {1e-3, 1e3})
      hypotheses.push_back({"camera_units", false, false, 1.0, s, {}, {}});
    for (double s : {1e-3, 1e3})
      hypotheses.push_back({"camera_frame+units", false, true, 1.0, s, {}, {}});
  } else {
    for (double s : {1e-3, 1e3})
      hypotheses.push_back({"board_units", false, false, 1.0, s, {}, {}});
  }
  PoseFormat other;
  if (OtherQuaternionOrder(dataset.robot_pose_format, &other)) {
    Hypothesis h{"robot_quaternion_order", false, false, 1.0, 1.0, {}, {}};
    // In the problem's form: the manifest's frame, then the setup's inversion.
    h.robot_poses = Reread(
        dataset.robot_pose_file, other, dataset.robot_pose_units,
        (dataset.robot_pose_frame == "tool_from_base") != (dataset.setup == Setup::kEyeToHand));
    if (h.robot_poses.size() == dataset.NumViews()) hypotheses.push_back(std::move(h));
  }
  if (pose_only && OtherQuaternionOrder(dataset.camera_pose_format, &other)) {
    Hypothesis h{"camera_quaternion_order", false, false, 1.0, 1.0, {}, {}};
    h.camera_poses = Reread(dataset.camera_pose_file, other, dataset.camera_pose_units,
                            dataset.camera_pose_frame == "target_from_cam");
    if (h.camera_poses.size() == dataset.NumViews()) hypotheses.push_back(std::move(h));
  }
  const Hypothesis* best = nullptr;
  Problem best_problem;
  for (const Hypothesis& h : hypotheses) {
    Problem q = Apply(problem, h);
    const double agree = 1.0 - CountBrokenPairs(q, options).Fraction();
    if (agree >= 0.8 && agree > d.fixed_agree) {
      d.fixed_agree = agree;
      best = &h;
      best_problem = std::move(q);
    }
  }

  const std::string& manifest = dataset.manifest_path;
  std::ostringstream m;
  const std::string odds = Percent(d.fixed_agree) + " of the motion pairs agree, against " +
                           Percent(d.given_agree) + " as given";
  if (!best) {
    m << manifest << ": the robot and camera motions disagree for " << Percent(given.Fraction())
      << " of the pairs (" << given.broken << " of " << given.pairs << "; " << given.angle_broken
      << " in the rotation angle, the rest in the translation along the axis), and none of "
         "the usual mistakes (robot_poses.frame, robot_poses.units, setup, "
      << (pose_only ? "camera_poses.frame, camera_poses.units" : "board.square_size units")
      << ") explains it: check that the i-th " << (pose_only ? "camera pose" : "image")
      << " pairs with the i-th line of "
      << (dataset.robot_pose_file.empty() ? "the robot pose file" : dataset.robot_pose_file)
      << ", that both were recorded at the same moments, and that the camera did not move "
         "on its mount";
    d.message = m.str();
    return d;
  }
  d.fix = best->fix;
  const std::string robot_frame =
      OtherFrame(dataset.robot_pose_frame, "base_from_tool", "tool_from_base");
  const std::string camera_frame =
      OtherFrame(dataset.camera_pose_frame, "cam_from_target", "target_from_cam");
  const bool in_hand = dataset.setup == Setup::kEyeInHand;
  const std::string other_setup = in_hand ? "eye_to_hand" : "eye_in_hand";
  // Translations that must grow 1000 times were metres read as millimetres.
  auto units_fix = [](double scale) { return scale > 1.0 ? std::string("m") : std::string("mm"); };

  if (!best->robot_poses.empty() || !best->camera_poses.empty()) {
    const bool robot = !best->robot_poses.empty();
    const PoseFormat given_format = robot ? dataset.robot_pose_format : dataset.camera_pose_format;
    PoseFormat fixed_format = given_format;
    OtherQuaternionOrder(given_format, &fixed_format);
    const std::string block = robot ? "robot_poses" : "camera_poses";
    m << manifest << ": the " << (robot ? "robot" : "camera")
      << " poses' quaternions look like the other order: set " << block
      << ".format: " << PoseFormatName(fixed_format) << " in " << manifest << " (given "
      << PoseFormatName(given_format) << "; read so, " << odds << ")";
  } else if (best->invert_robot) {
    // Inverting the robot poses is also what the other setup does. In the
    // consistent reading a camera on the tool sits near the flange and the
    // board far from the base; a fixed camera is the far one (X = base_from_cam).
    double cam = 0, board = 0;
    const bool placed = Placement(best_problem, options, &cam, &board);
    const bool reads_in_hand = !placed || cam <= board;
    const bool setup_first = reads_in_hand != in_hand;
    if (setup_first) d.fix = best->robot_scale != 1.0 ? "setup+units" : "setup";
    std::string units;
    if (best->robot_scale != 1.0) {
      units = " and robot_poses.units: " + units_fix(best->robot_scale);
    }
    const std::string where =
        placed ? std::string(reads_in_hand ? "the camera then sits " + Length(cam) +
                                                 " from the flange and the board's centre " +
                                                 Length(board) + " from the base"
                                           : "the camera then sits " + Length(cam) +
                                                 " from the base and the board's centre " +
                                                 Length(board) + " from the flange")
               : std::string();
    if (setup_first) {
      m << manifest << ": the motions fit the other setup: set setup: " << other_setup << units
        << " in " << manifest << " (the camera looks "
        << (in_hand ? "fixed in the base frame" : "mounted on the tool") << ": read as "
        << other_setup << ", " << odds << (where.empty() ? "" : "; " + where)
        << "); or, if the camera is " << (in_hand ? "on the tool" : "fixed")
        << ", robot_poses.frame: " << robot_frame << units;
    } else {
      m << manifest << ": the robot poses look like " << robot_frame
        << ": set robot_poses.frame: " << robot_frame << units << " in " << manifest
        << " (with the robot poses inverted" << (units.empty() ? "" : " and rescaled") << ", "
        << odds << (where.empty() ? "" : "; " + where) << "); or, if the camera is "
        << (in_hand ? "fixed and the board on the tool" : "on the tool")
        << ", setup: " << other_setup << units;
    }
  } else if (best->robot_scale != 1.0) {
    m << manifest << ": the robot translations look "
      << (best->robot_scale > 1 ? "1000 times too small" : "1000 times too large")
      << ": set robot_poses.units: " << units_fix(best->robot_scale) << " in " << manifest
      << " (given " << dataset.robot_pose_units << "; with the robot translations x"
      << best->robot_scale << ", " << odds << ")";
  } else if (best->invert_camera) {
    std::string units;
    if (best->camera_scale != 1.0) {
      units = " and camera_poses.units: " + units_fix(best->camera_scale);
    }
    m << manifest << ": the camera poses look like " << camera_frame
      << ": set camera_poses.frame: " << camera_frame << units << " in " << manifest
      << " (with the camera poses inverted, " << odds << ")";
  } else if (pose_only) {
    m << manifest << ": the camera translations look "
      << (best->camera_scale > 1 ? "1000 times too small" : "1000 times too large")
      << ": set camera_poses.units: " << units_fix(best->camera_scale) << " in " << manifest
      << " (given " << dataset.camera_pose_units << "; " << odds << ")";
  } else {
    m << manifest << ": the board looks "
      << (best->camera_scale > 1 ? "1000 times larger" : "1000 times smaller")
      << " than board.square_size says: give board.square_size"
      << (best->camera_scale > 1 ? " in metres, not millimetres" : " in metres") << " in "
      << manifest << " (with the camera translations x" << best->camera_scale << ", " << odds
      << ")";
  }
  d.message = m.str();
  return d;
}

void ThrowIfMotionsInconsistent(const Dataset& dataset, const Problem& problem,
                                const ConsistencyOptions& options) {
  const Diagnosis d = DiagnoseMotions(dataset, problem, options);
  if (d.inconsistent) throw InputError(d.message);
}

}  // namespace rwhe
