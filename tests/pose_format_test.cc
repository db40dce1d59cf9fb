// Pose file formats (robot_poses.format / camera_poses.format) and the images
// glob of the manifest: round trips, the conventions against hand-built
// rotations, the error messages, and the image pipeline on the shipped
// dataset with its poses in every format.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <random>
#include <sstream>

#include "rwhe/dataset.h"
#include "rwhe/pipeline.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;
using rwhe_test::RigidNear;
using rwhe_test::WriteText;

namespace {

const std::string kShippedDir = std::string(RWHE_SOURCE_DIR) + "/datasets/sim_chessboard";

// One line of numbers, full precision, joined by `sep`.
std::string Line(const std::vector<double>& row, const std::string& sep = " ") {
  std::ostringstream s;
  s << std::setprecision(17);
  for (size_t k = 0; k < row.size(); ++k) s << (k ? sep : "") << row[k];
  return s.str() + "\n";
}

std::string PoseText(const std::vector<Rigid>& poses, PoseFormat f, double scale = 1.0) {
  std::string text;
  for (const Rigid& p : poses) text += Line(PoseToRow(p, f, scale));
  return text;
}

double MaxDiff(const Rigid& a, const Rigid& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

// Random poses, and the hard cases: the identity, half turns about several
// axes, rotations a hair short of a half turn, KUKA's gimbal lock (B = +-90).
std::vector<Rigid> TestPoses() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Rigid> poses;
  for (int i = 0; i < 40; ++i) {
    const Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
    poses.push_back(MakeRigid(q.normalized(), Vec3(u(rng), u(rng), u(rng)) * 2.0));
  }
  poses.push_back(Rigid::Identity());
  const Vec3 t(0.1, -0.2, 0.3);
  for (const Vec3& axis : {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(1, -2, 3)}) {
    const Vec3 n = axis.normalized();
    poses.push_back(MakeRigid(RotationFromAxisAngle(n * kPi), t));
    poses.push_back(MakeRigid(RotationFromAxisAngle(n * (kPi - 1e-7)), t));
    poses.push_back(MakeRigid(RotationFromAxisAngle(n * 1e-9), t));
  }
  for (double b : {90.0, -90.0}) {
    poses.push_back(
        MakeRigid(Eigen::AngleAxisd(0.3, Vec3::UnitZ()) * Eigen::AngleAxisd(Rad(b), Vec3::UnitY()) *
                      Eigen::AngleAxisd(-0.2, Vec3::UnitX()).toRotationMatrix(),
                  t));
  }
  return poses;
}

// Hand-built elementary rotations (not Eigen's AngleAxis).
Mat3 Rx(double a) {
  Mat3 r;
  r << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return r;
}
Mat3 Ry(double a) {
  Mat3 r;
  r << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return r;
}
Mat3 Rz(double a) {
  Mat3 r;
  r << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return r;
}

}  // namespace

TEST_CASE("pose format names parse and list", "[dataset]") {
  REQUIRE(PoseFormats().size() == 5);
  for (PoseFormat f : PoseFormats()) {
    PoseFormat g = PoseFormat::kMatrix4x4RowMajor;
    CHECK(ParsePoseFormat(PoseFormatName(f), &g));
    CHECK(g == f);
    CHECK(PoseToRow(Rigid::Identity(), f).size() == static_cast<size_t>(PoseFormatCount(f)));
  }
  CHECK(std::string(PoseFormatName(PoseFormat::kXyzQuatXyzw)) == "xyz_quat_xyzw");
  CHECK(std::string(PoseFormatName(PoseFormat::kXyzAbcKuka)) == "xyz_abc_kuka");
  PoseFormat g = PoseFormat::kXyzRotvec;
  CHECK_FALSE(ParsePoseFormat("xyzquat", &g));
  CHECK(g == PoseFormat::kXyzRotvec);
  CHECK(PoseToRow(Rigid::Identity(), PoseFormat::kXyzQuatXyzw) ==
        std::vector<double>{0, 0, 0, 0, 0, 0, 1});
  CHECK(PoseToRow(Rigid::Identity(), PoseFormat::kXyzQuatWxyz) ==
        std::vector<double>{0, 0, 0, 1, 0, 0, 0});
}

TEST_CASE("every pose format round trips through a file, in m and mm", "[dataset]") {
  const fs::path dir = rwhe_test::TempDir("posefmt");
  const std::vector<Rigid> poses = TestPoses();
  for (PoseFormat f : PoseFormats()) {
    INFO(PoseFormatName(f));
    const fs::path m = dir / (std::string(PoseFormatName(f)) + "_m.txt");
    WriteText(m, "# a comment\n\n" + PoseText(poses, f));
    const std::vector<Rigid> back = ReadPoseFile(m.string(), f, "m");
    REQUIRE(back.size() == poses.size());
    double worst = 0;
    for (size_t i = 0; i < poses.size(); ++i) worst = std::max(worst, MaxDiff(back[i], poses[i]));
    CHECK(worst < 1e-12);

    const fs::path mm = dir / (std::string(PoseFormatName(f)) + "_mm.txt");
    WriteText(mm, PoseText(poses, f, 1000.0));
    const std::vector<Rigid> back_mm = ReadPoseFile(mm.string(), f, "mm");
    REQUIRE(back_mm.size() == poses.size());
    worst = 0;
    for (size_t i = 0; i < poses.size(); ++i) {
      worst = std::max(worst, MaxDiff(back_mm[i], poses[i]));
    }
    CHECK(worst < 1e-12);

    // CSV: commas, with or without spaces.
    const fs::path csv = dir / (std::string(PoseFormatName(f)) + ".csv");
    WriteText(csv, Line(PoseToRow(poses[0], f), ",") + Line(PoseToRow(poses[1], f), ", "));
    const std::vector<Rigid> back_csv = ReadPoseFile(csv.string(), f, "m");
    REQUIRE(back_csv.size() == 2);
    CHECK_THAT(back_csv[0], RigidNear(poses[0], 1e-12, 1e-12));
    CHECK_THAT(back_csv[1], RigidNear(poses[1], 1e-12, 1e-12));
  }
  // The 2-argument form reads row-major matrices.
  const std::vector<Rigid> old = ReadPoseFile((dir / "matrix4x4_rowmajor_mm.txt").string(), "mm");
  CHECK_THAT(old[3], RigidNear(poses[3], 1e-12, 1e-12));
}

TEST_CASE("pose format conventions against hand-built rotations", "[dataset]") {
  const fs::path dir = rwhe_test::TempDir("poseconv");
  auto read1 = [&](const std::string& line, PoseFormat f, const std::string& units = "m") {
    const fs::path p = dir / "one.txt";
    WriteText(p, line + "\n");
    const std::vector<Rigid> v = ReadPoseFile(p.string(), f, units);
    REQUIRE(v.size() == 1);
    return v[0];
  };
  // KUKA: A B C in degrees, R = Rz(A) * Ry(B) * Rx(C), X Y Z in mm here.
  const Mat3 kuka = Rz(Rad(30)) * Ry(Rad(-20)) * Rx(Rad(75));
  const Rigid k = read1("1200.5 -300 850 30 -20 75", PoseFormat::kXyzAbcKuka, "mm");
  CHECK((k.linear() - kuka).cwiseAbs().maxCoeff() < 1e-15);
  CHECK((k.translation() - Vec3(1.2005, -0.3, 0.85)).norm() < 1e-15);
  const std::vector<double> abc = PoseToRow(k, PoseFormat::kXyzAbcKuka, 1000.0);
  CHECK(std::abs(abc[0] - 1200.5) < 1e-9);
  CHECK(std::abs(abc[3] - 30) < 1e-12);
  CHECK(std::abs(abc[4] + 20) < 1e-12);
  CHECK(std::abs(abc[5] - 75) < 1e-12);

  // Rotation vector: axis * angle in radians; pi/2 about z.
  const Rigid rv = read1("0 0 0 0 0 1.5707963267948966", PoseFormat::kXyzRotvec);
  CHECK((rv.linear() - Rz(kPi / 2)).cwiseAbs().maxCoeff() < 1e-15);
  const Rigid rv2 = read1("0 0 0 0.5 0 0", PoseFormat::kXyzRotvec);
  CHECK((rv2.linear() - Rx(0.5)).cwiseAbs().maxCoeff() < 1e-15);

  // Quaternions: 90 degrees about z; either sign; either order.
  const double h = std::sqrt(0.5);
  std::ostringstream xyzw, xyzw_neg, wxyz;
  xyzw << std::setprecision(17) << "0.1 0.2 0.3 0 0 " << h << " " << h;
  xyzw_neg << std::setprecision(17) << "0.1 0.2 0.3 -0 -0 " << -h << " " << -h;
  wxyz << std::setprecision(17) << "0.1 0.2 0.3 " << h << " 0 0 " << h;
  for (const Rigid& q : {read1(xyzw.str(), PoseFormat::kXyzQuatXyzw),
                         read1(xyzw_neg.str(), PoseFormat::kXyzQuatXyzw),
                         read1(wxyz.str(), PoseFormat::kXyzQuatWxyz)}) {
    CHECK((q.linear() - Rz(kPi / 2)).cwiseAbs().maxCoeff() < 1e-15);
    CHECK((q.translation() - Vec3(0.1, 0.2, 0.3)).norm() < 1e-15);
  }
  // A negated quaternion of every test pose reads as the same pose.
  const std::vector<Rigid> poses = TestPoses();
  for (PoseFormat f : {PoseFormat::kXyzQuatXyzw, PoseFormat::kXyzQuatWxyz}) {
    std::string text;
    for (const Rigid& p : poses) {
      std::vector<double> row = PoseToRow(p, f);
      for (int c = 3; c < 7; ++c) row[c] = -row[c];
      text += Line(row);
    }
    const fs::path p = dir / "neg.txt";
    WriteText(p, text);
    const std::vector<Rigid> back = ReadPoseFile(p.string(), f, "m");
    for (size_t i = 0; i < poses.size(); ++i)
      CHECK_THAT(back[i], RigidNear(poses[i], 1e-12, 1e-12));
  }
  // Rounded quaternions (4 decimals) are accepted and normalised.
  const Rigid r4 = read1("0 0 0 0 0 0.7071 0.7071", PoseFormat::kXyzQuatXyzw);
  CHECK((r4.linear().transpose() * r4.linear() - Mat3::Identity()).norm() < 1e-14);
  CHECK((r4.linear() - Rz(kPi / 2)).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("bad pose lines name the file, the line and the fix", "[dataset][errors]") {
  const fs::path dir = rwhe_test::TempDir("posefmterr");
  const std::string file = (dir / "poses.txt").string();
  auto read = [&](const std::string& text, PoseFormat f) {
    WriteText(file, text);
    return ReadPoseFile(file, f, "m");
  };
  const std::string good = "0 0 0 0 0 0 1\n";
  // CHECK_INPUT_ERROR's parts must all be of one type: const char*.
  const std::string at1s = file + ":1:", at2s = file + ":2:", at3s = file + ":3:";
  const char *at1 = at1s.c_str(), *at2 = at2s.c_str(), *at3 = at3s.c_str();
  CHECK_INPUT_ERROR(read(good + "# c\n0 0 0 0 0 1\n", PoseFormat::kXyzQuatXyzw), at3,
                    "expected 7 numbers (x y z qx qy qz qw: format xyz_quat_xyzw), "
                    "found 6",
                    "xyz_rotvec or xyz_abc_kuka", "set 'format'");
  CHECK_INPUT_ERROR(read(good + "0 0 0 0 0 0.9 0\n", PoseFormat::kXyzQuatXyzw), at2, "has norm 0.9",
                    "not 1", "xyz_quat_wxyz");
  CHECK_INPUT_ERROR(read("0 0 0 1 0 0 0.5\n", PoseFormat::kXyzQuatWxyz), at1, "qw qx qy qz",
                    "norm 1.11", "xyz_quat_xyzw");
  CHECK_INPUT_ERROR(read("x,y,z,qx,qy,qz,qw\n" + good, PoseFormat::kXyzQuatXyzw), at1,
                    "'x' is not a number", "'#'");
  CHECK_INPUT_ERROR(read("0 0 0 0 0 nan\n", PoseFormat::kXyzRotvec), at1,
                    "'nan' is not a finite number");
  CHECK_INPUT_ERROR(read("0 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1\n", PoseFormat::kXyzAbcKuka), at1,
                    "expected 6 numbers (X Y Z A B C: format xyz_abc_kuka)", "found 16",
                    "matrix4x4_rowmajor");
  CHECK_INPUT_ERROR(read("1 0 0 0 0 2 0 0 0 0 1 0 0 0 0 1\n", PoseFormat::kMatrix4x4RowMajor), at1,
                    "not a rigid transform");
  CHECK_INPUT_ERROR(read("# only a comment\n", PoseFormat::kXyzRotvec), "has no poses");

  // An unknown format name in the manifest lists the known ones.
  WriteText(file, good);
  WriteText(dir / "dataset.yaml",
            "robot_poses: {file: poses.txt, format: xyz_quat, frame: base_from_tool, units: m}\n"
            "camera_poses: {file: poses.txt, frame: cam_from_target, units: m}\n");
  CHECK_INPUT_ERROR(LoadDataset((dir / "dataset.yaml").string()), "dataset.yaml",
                    "'robot_poses.format'", "unknown pose format 'xyz_quat'",
                    "matrix4x4_rowmajor, xyz_quat_xyzw, xyz_quat_wxyz, xyz_rotvec, xyz_abc_kuka");
}

TEST_CASE("pose text as spreadsheets write it is read, or refused with the fix",
          "[dataset][errors]") {
  const fs::path dir = rwhe_test::TempDir("posetext");
  const std::string file = (dir / "poses.txt").string();
  auto read = [&](const std::string& text, PoseFormat f = PoseFormat::kXyzQuatXyzw,
                  const std::string& units = "m") {
    WriteText(file, text);
    return ReadPoseFile(file, f, units);
  };
  const double h = std::sqrt(0.5);
  const Rigid want = MakeRigid(Rz(kPi / 2), Vec3(0.512, -0.113, 0.25));
  auto same = [&](const std::vector<Rigid>& got, size_t n) {
    REQUIRE(got.size() == n);
    for (const Rigid& p : got) CHECK_THAT(p, RigidNear(want, 1e-9, 1e-9));
  };
  std::ostringstream q;  // x y z qx qy qz qw
  q << std::setprecision(17) << "0.512 -0.113 0.25 0 0 " << h << " " << h;
  const std::string line = q.str();
  std::string semis = line, tabs = line;
  std::replace(semis.begin(), semis.end(), ' ', ';');
  std::replace(tabs.begin(), tabs.end(), ' ', '\t');

  // Read: a UTF-8 BOM (before a number or a comment), CRLF, tabs, semicolons,
  // trailing separators, CSV with and without spaces, a trailing "# note".
  same(read("\xEF\xBB\xBF" + line + "\n"), 1);
  same(read("\xEF\xBB\xBF# x y z qx qy qz qw\r\n" + line + "\r\n"), 1);
  same(read(tabs + "\t\r\n" + semis + ";\r\n" + semis + ";;\n"), 3);
  same(read(Line(PoseToRow(want, PoseFormat::kXyzQuatXyzw), ",") + line + ",\n"), 2);
  same(read(line + " # view 1, after the lens cap came off\n" + line + "# note\n" + semis +
            ";# note\n" + line + "#note; 0,5\n"),
       4);
  // Integer CSV fields in groups of three are numbers, not digit groups.
  const std::vector<Rigid> kuka = read("100,200,300,0,0,0\n", PoseFormat::kXyzAbcKuka, "mm");
  REQUIRE(kuka.size() == 1);
  CHECK((kuka[0].translation() - Vec3(0.1, 0.2, 0.3)).norm() < 1e-15);

  // Refused, each with the file, the line, what was found and the fix.
  const std::string at1s = file + ":1:", at2s = file + ":2:";
  const char *at1 = at1s.c_str(), *at2 = at2s.c_str();
  CHECK_INPUT_ERROR(read("0,512;-0,113;0,25;0;0;0,7071068;0,7071068\n"), at1,
                    "'0,512' is written with a decimal comma", "write '0.512'",
                    "replace every ',' in the file by '.'");
  CHECK_INPUT_ERROR(read(line + "\n0,512 -0,113 0,25 0 0 0,7071068 0,7071068\n"), at2,
                    "'0,512' is written with a decimal comma", "'.' as the decimal separator");
  CHECK_INPUT_ERROR(read("0.5\t-0,113e-1\t0.2 0 0 0 1\n"), at1, "'-0,113e-1'", "decimal comma",
                    "write '-0.113e-1'");
  CHECK_INPUT_ERROR(read("1,234.5 -300 850 0 0 0 1\n", PoseFormat::kXyzQuatXyzw, "mm"), at1,
                    "'1,234.5' is written with a thousands separator",
                    "would read as more than one number", "write '1234.5'",
                    "without digit grouping");
  CHECK_INPUT_ERROR(read("-1,234,567.25;0;0;0;0;0;1\n", PoseFormat::kXyzQuatXyzw, "mm"), at1,
                    "'-1,234,567.25'", "thousands separator", "write '-1234567.25'");
  CHECK_INPUT_ERROR(read("1,234 -300 850 0 0 0 1\n", PoseFormat::kXyzQuatXyzw, "mm"), at1,
                    "'1,234' has a comma inside a number",
                    "a decimal comma or a thousands separator", "write '1.234' or '1234'");
  CHECK_INPUT_ERROR(read(line + " view 1\n"), at1, "'view' is not a number",
                    "a note after the numbers must start with '#'");
  CHECK_INPUT_ERROR(read("x y z qx qy qz qw\n" + line + "\n"), at1, "'x' is not a number",
                    "comment out header lines with '#'");
  // MSVC's infinity is not a number followed by a comment.
  CHECK_INPUT_ERROR(read("0 0 0 0 0 0 1.#INF\n"), at1, "'1.#INF' is not a number");
  CHECK_INPUT_ERROR(read(std::string("\xFF\xFE"
                                     "0\0 \0",
                                     6) +
                         "\n"),
                    at1, "UTF-16", "save it as UTF-8");
  // A huge token is shown shortened.
  try {
    read(std::string(100000, '7') + "x 0 0 0 0 0 1\n");
    FAIL("no InputError");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).size() < 300);
    CHECK_THAT(e.what(), Catch::Contains("7777...' is not a number"));
  }
}

TEST_CASE("pose-only manifest records the format, frame and units of each block", "[dataset]") {
  const fs::path dir = rwhe_test::TempDir("posefmtblock");
  const std::vector<Rigid> poses = TestPoses();
  std::vector<Rigid> inv;
  for (const Rigid& p : poses) inv.push_back(p.inverse());
  WriteText(dir / "robot.txt", PoseText(inv, PoseFormat::kXyzAbcKuka, 1000.0));
  WriteText(dir / "cam.txt", PoseText(poses, PoseFormat::kXyzQuatWxyz));
  WriteText(
      dir / "dataset.yaml",
      "robot_poses: {file: robot.txt, format: xyz_abc_kuka, frame: tool_from_base, units: mm}\n"
      "camera_poses: {file: cam.txt, format: xyz_quat_wxyz, frame: cam_from_target, units: m}\n");
  const Dataset d = LoadDataset((dir / "dataset.yaml").string());
  CHECK(d.robot_pose_format == PoseFormat::kXyzAbcKuka);
  CHECK(d.robot_pose_frame == "tool_from_base");
  CHECK(d.robot_pose_units == "mm");
  CHECK(d.camera_pose_format == PoseFormat::kXyzQuatWxyz);
  CHECK(d.camera_pose_frame == "cam_from_target");
  CHECK(d.camera_pose_units == "m");
  REQUIRE(d.NumViews() == poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    CHECK_THAT(d.base_from_tool[i], RigidNear(poses[i], 1e-12, 1e-12));
    CHECK_THAT(d.cam_from_target[i], RigidNear(poses[i], 1e-12, 1e-12));
  }
}

// The shipped dataset with its robot poses converted into each format (and
// frame and units): the same poses to 1e-12, and through the whole image
// pipeline the same hand-eye X to 1e-9 (one run for the original file and
// one for a converted file: detection takes a few seconds a run).
TEST_CASE("shipped dataset with its poses in every format gives the same X", "[dataset]") {
  const Dataset ref = LoadDataset(kShippedDir + "/dataset.yaml");
  REQUIRE(ref.NumViews() == 12);
  const fs::path dir = rwhe_test::TempDir("posefmt_e2e");
  struct Variant {
    PoseFormat format;
    std::string frame;
    std::string units;
  };
  std::vector<Variant> variants;
  for (PoseFormat f : PoseFormats()) variants.push_back({f, "base_from_tool", "m"});
  variants.push_back({PoseFormat::kXyzAbcKuka, "base_from_tool", "mm"});
  variants.push_back({PoseFormat::kXyzQuatWxyz, "tool_from_base", "mm"});
  auto manifest_for = [&](const Variant& v, const std::string& tag) {
    std::string text;
    for (const Rigid& p : ref.base_from_tool) {
      const Rigid q = v.frame == "tool_from_base" ? p.inverse() : p;
      text += Line(PoseToRow(q, v.format, v.units == "mm" ? 1000.0 : 1.0));
    }
    WriteText(dir / (tag + ".txt"), text);
    WriteText(dir / (tag + ".yaml"),
              "images: \"" + kShippedDir +
                  "/im_*.png\"\nimage_size: [1024, 768]\n"
                  "robot_poses: {file: " +
                  tag + ".txt, format: " + PoseFormatName(v.format) + ", frame: " + v.frame +
                  ", units: " + v.units +
                  "}\n"
                  "board: {type: chessboard, inner_corners: [9, 6], square_size: 0.03}\n");
    return (dir / (tag + ".yaml")).string();
  };
  std::string full_run;
  for (size_t k = 0; k < variants.size(); ++k) {
    const Variant& v = variants[k];
    const std::string tag = std::string(PoseFormatName(v.format)) + "_" + v.frame + "_" + v.units;
    INFO(tag);
    const Dataset d = LoadDataset(manifest_for(v, tag));
    CHECK(d.robot_pose_format == v.format);
    CHECK(d.robot_pose_frame == v.frame);
    CHECK(d.robot_pose_units == v.units);
    REQUIRE(d.image_files == ref.image_files);
    double worst = 0;
    for (size_t i = 0; i < d.NumViews(); ++i) {
      worst = std::max(worst, MaxDiff(d.base_from_tool[i], ref.base_from_tool[i]));
    }
    CHECK(worst < 1e-12);
    if (v.format == PoseFormat::kXyzAbcKuka && v.units == "mm") full_run = d.manifest_path;
  }
  REQUIRE_FALSE(full_run.empty());

  auto x_of = [](const Dataset& d) {
    const PreparedData prep = PrepareProblem(d, PrepareOptions());
    const MethodResult r = RunMethod("opencv.park", prep.problem, std::nullopt);
    REQUIRE(r.status == rwhe::MethodStatus::kOk);
    REQUIRE(r.estimate.has_value());
    return r.estimate->tool_from_cam;
  };
  const Rigid x_ref = x_of(ref);
  const Rigid x_kuka = x_of(LoadDataset(full_run));
  CHECK(GeodesicAngle(x_ref.linear(), x_kuka.linear()) < 1e-9);
  CHECK((x_ref.translation() - x_kuka.translation()).norm() < 1e-9);
  // And the pipeline found the truth, so the comparison means something.
  REQUIRE(ref.ground_truth.has_value());
  CHECK((x_ref.translation() - ref.ground_truth->tool_from_cam.translation()).norm() < 0.01);
}
