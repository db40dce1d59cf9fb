#include "rwhe/diagnosis.h"

#include <cmath>
#include <functional>
#include <iomanip>
#include <sstream>
#include <vector>

#include "text.h"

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

// A length in metres with 4 significant digits ("0.01950 m").
std::string Metres(double v) {
  std::ostringstream s;
  s << std::setprecision(4) << std::showpoint << v << " m";
  return s.str();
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
  // Image i pairs with robot pose i + shift (views without a partner leave).
  int shift = 0;
};

bool OtherQuaternionOrder(PoseFormat f, PoseFormat* other) {
  if (f != PoseFormat::kXyzQuatXyzw && f != PoseFormat::kXyzQuatWxyz) return false;
  *other = f == PoseFormat::kXyzQuatXyzw ? PoseFormat::kXyzQuatWxyz : PoseFormat::kXyzQuatXyzw;
  return true;
}

// A pose file's lines (`rows`, as the loader read them) read again with
// `format`, inverted when `invert`; empty when they cannot be read so.
std::vector<Rigid> Reread(const std::vector<PoseRow>& rows, const std::string& file,
                          PoseFormat format, const std::string& units, bool invert) {
  try {
    std::vector<Rigid> poses = PosesFromRows(rows, format, units, file);
    if (invert) {
      for (Rigid& a : poses) a = a.inverse();
    }
    return poses;
  } catch (const InputError&) {
    return {};
  }
}

// The numbers of each pose line as written, translations times `to_metres`.
std::vector<std::vector<double>> RawRows(const std::vector<PoseRow>& rows, double to_metres) {
  std::vector<std::vector<double>> out;
  for (const PoseRow& row : rows) {
    out.push_back(row.numbers);
    for (int k = 0; k < 3; ++k) out.back()[k] *= to_metres;
  }
  return out;
}

// Another reading of the robot file's angles: the fix's name and how a
// line's numbers become a pose.
struct AngleReading {
  std::string fix;
  std::function<bool(std::vector<double>, Rigid*)> pose;
};

// The readings of the angles that a pose file in `format` is commonly
// mistaken for: rotation vectors in degrees or a KUKA line as a rotation
// vector; KUKA angles in radians, in C B A order, or a rotation vector.
std::vector<AngleReading> AngleReadings(PoseFormat format) {
  const auto as = [](PoseFormat f) {
    return [f](std::vector<double> row, Rigid* pose) {
      std::string why;
      return PoseFromRow(row, f, pose, &why);
    };
  };
  const auto kuka = [](bool radians, bool cba) {
    return [radians, cba](std::vector<double> row, Rigid* pose) {
      if (radians) {
        for (int k = 3; k < 6; ++k) row[k] = Deg(row[k]);
      }
      if (cba) std::swap(row[3], row[5]);
      std::string why;
      return PoseFromRow(row, PoseFormat::kXyzAbcKuka, pose, &why);
    };
  };
  std::vector<AngleReading> out;
  if (format == PoseFormat::kXyzRotvec) {
    out.push_back({"rotvec_degrees", [](std::vector<double> row, Rigid* pose) {
                     for (int k = 3; k < 6; ++k) row[k] = Rad(row[k]);
                     std::string why;
                     return PoseFromRow(row, PoseFormat::kXyzRotvec, pose, &why);
                   }});
    out.push_back({"format_kuka", as(PoseFormat::kXyzAbcKuka)});
    out.push_back({"format_rpy", kuka(true, true)});
  } else if (format == PoseFormat::kXyzAbcKuka) {
    out.push_back({"kuka_radians", kuka(true, false)});
    out.push_back({"kuka_cba", kuka(false, true)});
    out.push_back({"kuka_cba_radians", kuka(true, true)});
    out.push_back({"format_rotvec", as(PoseFormat::kXyzRotvec)});
  }
  return out;
}

Problem Apply(const Problem& p, const Hypothesis& h, const std::vector<Rigid>& robot_form) {
  Problem q;
  for (const View& view : p.views) {
    View v = view;
    if (h.shift != 0) {
      const long j = v.dataset_index + h.shift;
      if (j < 0 || j >= static_cast<long>(robot_form.size())) continue;
      v.base_from_tool = robot_form[static_cast<size_t>(j)];
    }
    q.views.push_back(v);
  }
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

// The robot file re-read, in the problem's form: the manifest's frame,
// then the setup's inversion.
bool InvertRobotReading(const Dataset& dataset) {
  return (dataset.robot_pose_frame == "tool_from_base") != (dataset.setup == Setup::kEyeToHand);
}

// Poses inverted (the frame), scaled by a unit (x1000, x0.001), or both:
// the robot's always; the camera's for pose-only data, else the board's
// size in the wrong units (which scales the camera's translations too).
void AddFrameAndUnitHypotheses(bool pose_only, std::vector<Hypothesis>* out) {
  out->push_back({"robot_frame", true, false, 1.0, 1.0, {}, {}});
  for (double s : {1e-3, 1e3}) out->push_back({"robot_units", false, false, s, 1.0, {}, {}});
  for (double s : {1e-3, 1e3}) out->push_back({"robot_frame+units", true, false, s, 1.0, {}, {}});
  if (pose_only) {
    out->push_back({"camera_frame", false, true, 1.0, 1.0, {}, {}});
    for (double s : {1e-3, 1e3}) out->push_back({"camera_units", false, false, 1.0, s, {}, {}});
    for (double s : {1e-3, 1e3})
      out->push_back({"camera_frame+units", false, true, 1.0, s, {}, {}});
  } else {
    for (double s : {1e-3, 1e3}) out->push_back({"board_units", false, false, 1.0, s, {}, {}});
  }
}

// The pose files' quaternions read in the other order (the camera's for
// pose-only data), when they can be read so.
void AddQuaternionHypotheses(const Dataset& dataset, bool pose_only, std::vector<Hypothesis>* out) {
  PoseFormat other;
  if (OtherQuaternionOrder(dataset.robot_pose_format, &other)) {
    Hypothesis h{"robot_quaternion_order", false, false, 1.0, 1.0, {}, {}};
    h.robot_poses = Reread(dataset.robot_pose_rows, dataset.robot_pose_file, other,
                           dataset.robot_pose_units, InvertRobotReading(dataset));
    if (h.robot_poses.size() == dataset.NumViews()) out->push_back(std::move(h));
  }
  if (pose_only && OtherQuaternionOrder(dataset.camera_pose_format, &other)) {
    Hypothesis h{"camera_quaternion_order", false, false, 1.0, 1.0, {}, {}};
    h.camera_poses =
        Reread(dataset.camera_pose_rows, dataset.camera_pose_file, other, dataset.camera_pose_units,
               dataset.camera_pose_frame == "target_from_cam");
    if (h.camera_poses.size() == dataset.NumViews()) out->push_back(std::move(h));
  }
}

// The robot file's angles read another way (AngleReadings).
void AddAngleHypotheses(const Dataset& dataset, std::vector<Hypothesis>* out) {
  const std::vector<AngleReading> readings = AngleReadings(dataset.robot_pose_format);
  const std::vector<std::vector<double>> rows =
      readings.empty()
          ? std::vector<std::vector<double>>()
          : RawRows(dataset.robot_pose_rows, dataset.robot_pose_units == "mm" ? 1e-3 : 1.0);
  const bool invert_read = InvertRobotReading(dataset);
  for (const AngleReading& reading : readings) {
    if (rows.size() != dataset.NumViews()) break;
    Hypothesis h{reading.fix, false, false, 1.0, 1.0, {}, {}};
    for (const std::vector<double>& row : rows) {
      Rigid a;
      if (!reading.pose(row, &a)) break;
      h.robot_poses.push_back(invert_read ? a.inverse() : a);
    }
    if (h.robot_poses.size() == dataset.NumViews()) out->push_back(std::move(h));
  }
}

// Every reading DiagnoseMotions tries, in its fixed order; `scale` the
// board's scale as the motions see it.
std::vector<Hypothesis> Hypotheses(const Dataset& dataset, const ScaleFit& scale) {
  const bool pose_only = !dataset.HasImages();
  std::vector<Hypothesis> hypotheses;
  AddFrameAndUnitHypotheses(pose_only, &hypotheses);
  AddQuaternionHypotheses(dataset, pose_only, &hypotheses);
  // The board's size off by a factor that is not a unit's: the camera's
  // translations f times the robot's.
  const bool scale_off = scale.factor > 1.05 || scale.factor < 1 / 1.05;
  if (scale.valid && scale_off && scale.factor > 0.05 && scale.factor < 20) {
    hypotheses.push_back({"board_scale", false, false, 1.0, 1.0 / scale.factor, {}, {}});
  }
  // The images and poses paired one or two lines apart.
  for (int shift : {1, -1, 2, -2}) {
    if (dataset.NumViews() < static_cast<size_t>(std::abs(shift)) + 4) continue;
    Hypothesis h{"pose_shift", false, false, 1.0, 1.0, {}, {}};
    h.shift = shift;
    hypotheses.push_back(std::move(h));
  }
  AddAngleHypotheses(dataset, &hypotheses);
  return hypotheses;
}

// The reading that makes most pairs agree (at least 80%; the first of
// equals), its problem and share.
struct BestReading {
  const Hypothesis* hypothesis = nullptr;  // none explains the data
  Problem problem;
  double agree = 0.0;
  double camera_frame_agree = 0.0;  // pose-only: the camera poses inverted
};

BestReading FindBestReading(const Dataset& dataset, const Problem& problem,
                            const ConsistencyOptions& options,
                            const std::vector<Hypothesis>& hypotheses) {
  const std::vector<Rigid> robot_form = dataset.SolverRobotPoses();
  BestReading best;
  for (const Hypothesis& h : hypotheses) {
    Problem q = Apply(problem, h, robot_form);
    if (q.views.size() < 3) continue;
    const double agree = 1.0 - CountBrokenPairs(q, options).Fraction();
    if (h.fix == "camera_frame") best.camera_frame_agree = agree;
    if (agree >= 0.8 && agree > best.agree) {
      best.agree = agree;
      best.hypothesis = &h;
      best.problem = std::move(q);
    }
  }
  return best;
}

std::string RobotFile(const Dataset& dataset) {
  return dataset.robot_pose_file.empty() ? "the robot pose file" : dataset.robot_pose_file;
}

// No reading explains the broken pairs.
std::string UnexplainedMessage(const Dataset& dataset, const PairCount& given) {
  const bool pose_only = !dataset.HasImages();
  std::ostringstream m;
  m << dataset.manifest_path << ": the robot and camera motions disagree for "
    << Percent(given.Fraction()) << " of the pairs (" << given.broken << " of " << given.pairs
    << "; " << given.angle_broken
    << " in the rotation angle, the rest in the translation along the axis), and none of "
       "the usual mistakes (robot_poses.frame, robot_poses.units, setup, "
    << (pose_only ? "camera_poses.frame, camera_poses.units" : "board.square_size units")
    << ") explains it: check that the i-th " << (pose_only ? "camera pose" : "image")
    << " pairs with the i-th line of " << RobotFile(dataset)
    << ", that both were recorded at the same moments, and that the camera did not move "
       "on its mount";
  return m.str();
}

// The images (camera poses) paired `shift` lines off the robot poses.
std::string ShiftMessage(const Dataset& dataset, int shift, const std::string& odds) {
  const bool pose_only = !dataset.HasImages();
  const std::string& manifest = dataset.manifest_path;
  const std::string robot_file = RobotFile(dataset);
  std::ostringstream m;
  const int k = std::abs(shift);
  const std::string what = pose_only ? "camera pose" : "image";
  const std::string lines = k == 1 ? "pose" : std::to_string(k) + " poses";
  const std::string items = k == 1 ? what : std::to_string(k) + " " + what + "s";
  m << manifest << ": the " << what << "s and the robot poses look paired " << k
    << (k == 1 ? " line" : " lines") << " apart: the i-th " << what << " fits the "
    << (shift > 0 ? "(i+" : "(i-") << k << ")-th pose of " << robot_file << " (read so, " << odds
    << "): ";
  const std::string has = k == 1 ? " has" : " have";
  if (shift > 0) {
    m << "the first " << lines << " of " << robot_file << has << " no " << what << ": remove "
      << (k == 1 ? "it" : "them") << " (and the last " << items << ", which then" << has
      << " no pose), or add the missing first " << items;
  } else {
    m << "the first " << items << has << " no robot pose: remove " << (k == 1 ? "it" : "them")
      << " from " << (pose_only ? dataset.camera_pose_file : "images: in " + manifest)
      << " (and the last " << lines << " of " << robot_file << "), or add the missing first "
      << lines;
  }
  return m.str();
}

// The robot file's angles read another way (AngleReadings' fixes); empty
// for another fix.
std::string AngleMessage(const Dataset& dataset, const std::string& fix, const std::string& odds) {
  const std::string& manifest = dataset.manifest_path;
  const std::string robot_file = RobotFile(dataset);
  const std::string given_format = PoseFormatName(dataset.robot_pose_format);
  const std::string read_so = " (read so, " + odds + ")";
  std::ostringstream m;
  if (fix == "rotvec_degrees") {
    m << robot_file << ": the robot poses' rotation vectors look like degrees, and "
      << "robot_poses.format " << given_format << " takes radians (as UR and ViSP give them): "
      << "convert rx ry rz to radians (times pi/180)" << read_so;
  } else if (fix == "format_kuka") {
    m << manifest << ": the robot poses look like KUKA X Y Z A B C in degrees, not rotation "
      << "vectors: set robot_poses.format: xyz_abc_kuka in " << manifest << " (given "
      << given_format << read_so << ")";
  } else if (fix == "format_rpy") {
    m << robot_file << ": the robot poses' last three numbers look like roll pitch yaw in "
      << "radians (R = Rz(yaw) Ry(pitch) Rx(roll)), not a rotation vector: robot_poses.format "
      << given_format << " takes a rotation vector; write them as xyz_abc_kuka (A = yaw, B = "
      << "pitch, C = roll, in degrees) and set robot_poses.format: xyz_abc_kuka" << read_so;
  } else if (fix == "kuka_radians") {
    m << robot_file << ": the robot poses' A B C look like radians, and robot_poses.format "
      << given_format << " takes degrees (as the KUKA pendant shows them): convert A B C to "
      << "degrees (times 180/pi)" << read_so;
  } else if (fix == "kuka_cba" || fix == "kuka_cba_radians") {
    const bool radians = fix == "kuka_cba_radians";
    m << robot_file << ": the robot poses' angles look like C B A (about x, y, z"
      << (radians ? ", in radians" : "") << "), and robot_poses.format " << given_format
      << " takes A B C in degrees (R = Rz(A) Ry(B) Rx(C)): swap the 4th and 6th numbers of "
      << "every line" << (radians ? " and convert them to degrees" : "") << read_so;
  } else if (fix == "format_rotvec") {
    m << manifest << ": the robot poses look like rotation vectors (radians), not KUKA A B C: "
      << "set robot_poses.format: xyz_rotvec in " << manifest << " (given " << given_format
      << read_so << ")";
  }
  return m.str();
}

// Translations that must grow 1000 times were metres read as millimetres.
std::string UnitsFix(double scale) { return scale > 1.0 ? std::string("m") : std::string("mm"); }

// A pose file's quaternions in the other order.
std::string QuaternionMessage(const Dataset& dataset, const Hypothesis& best,
                              const std::string& odds) {
  const std::string& manifest = dataset.manifest_path;
  const bool robot = !best.robot_poses.empty();
  const PoseFormat given_format = robot ? dataset.robot_pose_format : dataset.camera_pose_format;
  PoseFormat fixed_format = given_format;
  OtherQuaternionOrder(given_format, &fixed_format);
  const std::string block = robot ? "robot_poses" : "camera_poses";
  std::ostringstream m;
  m << manifest << ": the " << (robot ? "robot" : "camera")
    << " poses' quaternions look like the other order: set " << block
    << ".format: " << PoseFormatName(fixed_format) << " in " << manifest << " (given "
    << PoseFormatName(given_format) << "; read so, " << odds << ")";
  return m.str();
}

// The robot poses inverted: robot_poses.frame, or the other setup (the same
// inversion), told apart by where the camera and the board then sit; sets
// d->fix to setup(+units) when the setup reads first.
std::string InversionMessage(const Dataset& dataset, const ConsistencyOptions& options,
                             const BestReading& best, const std::string& odds, Diagnosis* d) {
  const std::string& manifest = dataset.manifest_path;
  const Hypothesis& h = *best.hypothesis;
  const bool pose_only = !dataset.HasImages();
  const std::string robot_frame =
      OtherFrame(dataset.robot_pose_frame, "base_from_tool", "tool_from_base");
  const std::string camera_frame =
      OtherFrame(dataset.camera_pose_frame, "cam_from_target", "target_from_cam");
  const bool in_hand = dataset.setup == Setup::kEyeInHand;
  const std::string other_setup = in_hand ? "eye_to_hand" : "eye_in_hand";
  // In the consistent reading a camera on the tool sits near the flange and
  // the board far from the base; a fixed camera is the far one (X =
  // base_from_cam).
  double cam = 0, board = 0;
  const bool placed = Placement(best.problem, options, &cam, &board);
  const bool reads_in_hand = !placed || cam <= board;
  const bool setup_first = reads_in_hand != in_hand;
  if (setup_first) d->fix = h.robot_scale != 1.0 ? "setup+units" : "setup";
  std::string units;
  if (h.robot_scale != 1.0) units = " and robot_poses.units: " + UnitsFix(h.robot_scale);
  const std::string where =
      placed ? std::string(reads_in_hand ? "the camera then sits " + Length(cam) +
                                               " from the flange and the board's centre " +
                                               Length(board) + " from the base"
                                         : "the camera then sits " + Length(cam) +
                                               " from the base and the board's centre " +
                                               Length(board) + " from the flange")
             : std::string();
  std::ostringstream m;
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
      << " (with the robot poses inverted" << (units.empty() ? "" : " and rescaled") << ", " << odds
      << (where.empty() ? "" : "; " + where) << "); or, if the camera is "
      << (in_hand ? "fixed and the board on the tool" : "on the tool") << ", setup: " << other_setup
      << units;
  }
  // Camera poses inverted fit as well as robot poses inverted (the two
  // readings trade X for Z); only the sizes of X and Z tell them apart.
  if (pose_only && best.camera_frame_agree >= d->fixed_agree) {
    m << "; or, if the robot poses and the setup are right, the camera poses are inverted: "
      << "camera_poses.frame: " << camera_frame;
  }
  return m.str();
}

// A unit or a frame of the camera poses, or the robot's units, or the
// board's size in the wrong units.
std::string ScaleOrCameraMessage(const Dataset& dataset, const Hypothesis& h,
                                 const std::string& odds) {
  const std::string& manifest = dataset.manifest_path;
  std::ostringstream m;
  if (h.robot_scale != 1.0) {
    m << manifest << ": the robot translations look "
      << (h.robot_scale > 1 ? "1000 times too small" : "1000 times too large")
      << ": set robot_poses.units: " << UnitsFix(h.robot_scale) << " in " << manifest << " (given "
      << dataset.robot_pose_units << "; with the robot translations x" << h.robot_scale << ", "
      << odds << ")";
  } else if (h.invert_camera) {
    std::string units;
    if (h.camera_scale != 1.0) units = " and camera_poses.units: " + UnitsFix(h.camera_scale);
    const std::string camera_frame =
        OtherFrame(dataset.camera_pose_frame, "cam_from_target", "target_from_cam");
    m << manifest << ": the camera poses look like " << camera_frame
      << ": set camera_poses.frame: " << camera_frame << units << " in " << manifest
      << " (with the camera poses inverted, " << odds << ")";
  } else if (!dataset.HasImages()) {
    m << manifest << ": the camera translations look "
      << (h.camera_scale > 1 ? "1000 times too small" : "1000 times too large")
      << ": set camera_poses.units: " << UnitsFix(h.camera_scale) << " in " << manifest
      << " (given " << dataset.camera_pose_units << "; " << odds << ")";
  } else {
    m << manifest << ": the board looks "
      << (h.camera_scale > 1 ? "1000 times larger" : "1000 times smaller")
      << " than board.square_size says: give board.square_size"
      << (h.camera_scale > 1 ? " in metres, not millimetres" : " in metres") << " in " << manifest
      << " (with the camera translations x" << h.camera_scale << ", " << odds << ")";
  }
  return m.str();
}

// The message of the winning reading (d->fix), saying what to change.
std::string FixMessage(const Dataset& dataset, const ConsistencyOptions& options,
                       const BestReading& best, Diagnosis* d) {
  const Hypothesis& h = *best.hypothesis;
  const std::string odds = Percent(d->fixed_agree) + " of the motion pairs agree, against " +
                           Percent(d->given_agree) + " as given";
  if (d->fix == "board_scale") {
    return BoardScaleMessage(dataset, d->scale) + "; with that size " + Percent(d->fixed_agree) +
           " of the motion pairs agree, against " + Percent(d->given_agree) + " as given";
  }
  if (d->fix == "pose_shift") {
    d->shift = h.shift;
    return ShiftMessage(dataset, h.shift, odds);
  }
  if (std::string m = AngleMessage(dataset, d->fix, odds); !m.empty()) return m;
  if (!h.robot_poses.empty() || !h.camera_poses.empty()) return QuaternionMessage(dataset, h, odds);
  if (h.invert_robot) return InversionMessage(dataset, options, best, odds, d);
  return ScaleOrCameraMessage(dataset, h, odds);
}

}  // namespace

Diagnosis DiagnoseMotions(const Dataset& dataset, const Problem& problem,
                          const ConsistencyOptions& options) {
  Diagnosis d;
  const PairCount given = CountBrokenPairs(problem, options);
  d.given_agree = 1.0 - given.Fraction();
  d.inconsistent = given.Fraction() > 0.5;
  if (!d.inconsistent) return d;
  d.scale = FitCameraScale(problem, options);
  const std::vector<Hypothesis> hypotheses = Hypotheses(dataset, d.scale);
  const BestReading best = FindBestReading(dataset, problem, options, hypotheses);
  d.fixed_agree = best.agree;
  if (!best.hypothesis) {
    d.message = UnexplainedMessage(dataset, given);
    return d;
  }
  d.fix = best.hypothesis->fix;
  d.message = FixMessage(dataset, options, best, &d);
  return d;
}

// "board.square_size is probably 0.01950 m (you gave 0.03500 m): the
// camera's translations are 1.795 +- 0.004 times the robot's": the board
// size that the motions give, for a message.
std::string BoardScaleMessage(const Dataset& d, const ScaleFit& fit) {
  std::ostringstream m;
  const double f = fit.factor;
  // The sigma to two significant digits, the factor to the same decimals
  // (at least 3).
  const int digits =
      fit.sigma > 0 ? std::max(3, 1 - static_cast<int>(std::floor(std::log10(fit.sigma)))) : 3;
  const std::string times = FixedText(f, std::min(digits, 6)) + " +- " +
                            FixedText(fit.sigma, std::min(digits, 6)) + " times";
  if (!d.HasImages() || !d.board) {
    m << (d.camera_pose_file.empty() ? d.manifest_path : d.camera_pose_file)
      << ": the camera translations are " << times << " the robot's: the camera poses look "
      << "computed with a board size " << FixedText(f, 3) << " times the true one: recompute "
      << "them with the board's true size, or scale their translations by " << FixedText(1 / f, 4);
    return m.str();
  }
  const BoardSpec& b = *d.board;
  const bool tags = b.type == BoardType::kAprilTag;
  const std::string field = tags ? "board.tag_size" : "board.square_size";
  const double given = tags ? b.tag_size : b.square_size;
  std::string also;
  if (b.type == BoardType::kCharuco) also = " and board.marker_size " + Metres(b.marker_size / f);
  if (tags && b.tag_spacing > 0) also = " and board.tag_spacing " + Metres(b.tag_spacing / f);
  m << d.manifest_path << ": " << field << " is probably " << Metres(given / f) << " (you gave "
    << Metres(given) << "): the camera's translations are " << times
    << " the robot's: measure a printed " << (tags ? "tag" : "square") << " and set " << field
    << " " << Metres(given / f) << also << " in " << d.manifest_path
    << ", or, for a board printed at an unknown scale, let the methods fit it: board.fit_scale: "
       "true (calibrate --fit-board-scale)";
  return m.str();
}

}  // namespace rwhe
