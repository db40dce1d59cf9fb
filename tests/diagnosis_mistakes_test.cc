// The user's mistakes that the motion diagnosis names (issue 22): a board
// size off (refused far off, a warning at a few percent, the views screened
// at the size the motions give), images and poses paired a line or two
// apart, two views swapped, an image or a pose given twice, and pose-file
// angles read the wrong way. Each on a dataset with a known answer: the
// shipped sim_franka and sim_chessboard, or a pose-only scene.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <regex>
#include <sstream>

#include "rwhe/board_check.h"
#include "rwhe/motion_check.h"
#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;

namespace {

std::string Shipped(const std::string& name) {
  return std::string(RWHE_SOURCE_DIR) + "/datasets/" + name + "/dataset.yaml";
}

// A shipped image dataset copied to a temp folder, with `from` replaced by
// `to` in its manifest (once). Returns the manifest's path.
std::string CopyWith(const std::string& name, const std::string& tag, const std::string& from,
                     const std::string& to) {
  const fs::path dir = rwhe_test::TempDir(tag);
  fs::copy(fs::path(Shipped(name)).parent_path(), dir,
           fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  const std::string manifest = (dir / "dataset.yaml").string();
  std::string text = rwhe_test::ReadFile(manifest);
  const size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  text.replace(at, from.size(), to);
  std::ofstream(manifest, std::ios::trunc) << text;
  return manifest;
}

// The number after `prefix` in `text` (e.g. "is probably 0.02500 m").
double NumberAfter(const std::string& text, const std::string& prefix) {
  const size_t at = text.find(prefix);
  if (at == std::string::npos) return kNaN;
  return std::stod(text.substr(at + prefix.size()));
}

// The message of the InputError PrepareProblem throws ("" when none).
std::string PrepareError(const Dataset& d, const PrepareOptions& o = PrepareOptions()) {
  try {
    PrepareProblem(d, o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// A pose-only scene with a robot that is not perfect (0.3 mm and 0.02 deg
// per pose, a camera 0.3 mm), as a real arm and board give it.
Problem NoisyScene(int views, uint64_t seed) {
  SceneSpec spec;
  spec.num_views = views;
  spec.seed = seed;
  Problem p = MakeSyntheticProblem(spec);
  std::mt19937 rng(static_cast<unsigned>(seed));
  std::normal_distribution<double> n(0.0, 1.0);
  for (View& v : p.views) {
    v.base_from_tool.translation() += 3e-4 * Vec3(n(rng), n(rng), n(rng));
    v.base_from_tool.linear() =
        v.base_from_tool.linear() * RotationFromAxisAngle(Rad(0.02) * Vec3(n(rng), n(rng), n(rng)));
    v.cam_from_target.translation() += 3e-4 * Vec3(n(rng), n(rng), n(rng));
  }
  return p;
}

}  // namespace

TEST_CASE("board scale: the motions give the camera's scale and its sigma",
          "[consistency][diagnosis][board_scale]") {
  for (uint64_t seed : {1, 2, 3}) {
    const Problem p = NoisyScene(20, seed);
    const ScaleFit given = FitCameraScale(p, ConsistencyOptions());
    INFO("seed " << seed << ": factor " << given.factor << " +- " << given.sigma);
    REQUIRE(given.valid);
    CHECK(std::abs(given.factor - 1.0) < 4 * given.sigma + 1e-3);
    CHECK(given.sigma < 0.005);
    for (double f : {0.5, 0.88, 1.03, 1.8}) {
      Problem q = p;
      for (View& v : q.views) v.cam_from_target.translation() *= f;
      const ScaleFit fit = FitCameraScale(q, ConsistencyOptions());
      INFO("scaled by " << f << ": " << fit.factor << " +- " << fit.sigma);
      REQUIRE(fit.valid);
      CHECK(fit.factor == Approx(f).epsilon(0.003));
      CHECK(std::abs(fit.factor - f) < 4 * fit.sigma + 1e-3 * f);
      CHECK(fit.agree == fit.pairs);
    }
  }
}

TEST_CASE("board scale: a size 1.8x or 0.88x off is refused with the size the motions give",
          "[consistency][diagnosis][board_scale]") {
  for (const char* given : {"0.045", "0.022"}) {
    const std::string manifest = CopyWith("sim_franka", "scale_far", "square_size: 0.025",
                                          std::string("square_size: ") + given);
    const Dataset d = LoadDataset(manifest);
    const std::string error = PrepareError(d);
    INFO(error);
    CHECK_THAT(error, Catch::Contains(manifest + ": board.square_size is probably") &&
                          Catch::Contains(std::string("(you gave ") + given) &&
                          Catch::Contains("set board.square_size") &&
                          Catch::Contains("--fit-board-scale"));
    CHECK(NumberAfter(error, "is probably ") == Approx(0.025).epsilon(0.01));
    // With --accept-inconsistent the run goes on, the finding a warning.
    PrepareOptions accept;
    accept.accept_inconsistent = true;
    const PreparedData prep = PrepareProblem(d, accept);
    REQUIRE(prep.warnings.size() >= 1);
    CHECK(prep.warnings[0].code == "inconsistent_accepted");
    CHECK_THAT(prep.warnings[0].message,
               Catch::Contains("board.square_size is probably") && Catch::Contains("accepted"));
    CHECK(prep.problem.views.size() == 8);
    fs::remove_all(fs::path(manifest).parent_path());
  }
}

TEST_CASE("board scale: 2.5% off drops no view and warns with the estimate",
          "[consistency][diagnosis][board_scale]") {
  // sim_franka: known camera, 8 views; sim_chessboard: Zhang's camera, 12.
  for (const auto& [name, size, truth] : std::vector<std::tuple<std::string, std::string, double>>{
           {"sim_franka", "0.025", 0.025}, {"sim_chessboard", "0.03", 0.03}}) {
    const double off = 1.025 * truth;
    const std::string manifest = CopyWith(name, "scale_near", "square_size: " + size,
                                          "square_size: " + rwhe_test::Num17(off));
    const PreparedData prep = PrepareProblem(LoadDataset(manifest), PrepareOptions());
    INFO(name);
    CHECK(prep.dropped.empty());
    CHECK(prep.problem.views.size() == prep.total_views);
    REQUIRE(prep.board_scale.valid);
    CHECK(prep.board_scale.factor == Approx(1.025).epsilon(0.005));
    std::string warning;
    for (const Warning& w : prep.warnings)
      if (w.code == "board_scale") warning = w.message;
    INFO(warning);
    CHECK(NumberAfter(warning, "is probably ") == Approx(truth).epsilon(0.005));
    CHECK_THAT(warning, Catch::Contains("X's translation moves by") &&
                            Catch::Contains("screened at that size"));
    // At the true size: no warning, factor 1.
    const PreparedData right = PrepareProblem(LoadDataset(Shipped(name)), PrepareOptions());
    for (const Warning& w : right.warnings)
      CHECK(w.message.find("board.square_size") == std::string::npos);
    CHECK(right.board_scale.factor == Approx(1.0).epsilon(0.002));
    fs::remove_all(fs::path(manifest).parent_path());
  }
}

TEST_CASE("order: images and poses a line apart, swapped, or given twice name the fix",
          "[consistency][diagnosis][order]") {
  const Dataset shipped = LoadDataset(Shipped("sim_chessboard"));
  const Problem& clean = rwhe_test::UncheckedProblem(Shipped("sim_chessboard"));
  REQUIRE(clean.views.size() == 12);
  const ConsistencyOptions consistency;
  const MotionCheckOptions options;
  CHECK(CheckMotions(shipped, clean, consistency, options).warnings.empty());
  const auto error = [&](const Dataset& d, const Problem& p) {
    try {
      CheckMotions(d, p, consistency, options);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  // The robot poses as the file would give them, applied to the problem.
  const auto with_poses = [&](const std::vector<Rigid>& poses, Dataset* d, Problem* p) {
    *d = shipped;
    d->base_from_tool = poses;
    *p = clean;
    for (View& v : p->views) v.base_from_tool = poses[v.dataset_index];
  };
  const std::vector<Rigid>& a = shipped.base_from_tool;
  Dataset d;
  Problem p;
  SECTION("the poses start one line early: an extra first pose") {
    std::vector<Rigid> poses{a.back()};
    poses.insert(poses.end(), a.begin(), a.end() - 1);
    with_poses(poses, &d, &p);
    const std::string e = error(d, p);
    INFO(e);
    CHECK_THAT(
        e, Catch::Contains("paired 1 line apart") &&
               Catch::Contains("the i-th image fits the (i+1)-th pose") &&
               Catch::Contains("the first pose of " + shipped.robot_pose_file + " has no image"));
    CHECK(DiagnoseMotions(d, p, consistency).shift == 1);
  }
  SECTION("the poses two lines late: the first two images have none") {
    std::vector<Rigid> poses(a.begin() + 2, a.end());
    poses.push_back(a[0]);
    poses.push_back(a[1]);
    with_poses(poses, &d, &p);
    const std::string e = error(d, p);
    INFO(e);
    CHECK_THAT(e, Catch::Contains("paired 2 lines apart") &&
                      Catch::Contains("the first 2 images have no robot pose"));
    CHECK(DiagnoseMotions(d, p, consistency).shift == -2);
  }
  SECTION("two views swapped") {
    std::vector<Rigid> poses = a;
    std::swap(poses[3], poses[4]);
    with_poses(poses, &d, &p);
    const std::string e = error(d, p);
    INFO(e);
    CHECK_THAT(e, Catch::Contains("im_04.png and im_05.png look swapped") &&
                      Catch::Contains("the 4th and 5th poses of " + shipped.robot_pose_file));
    // Accepted: a warning, and the screening drops the two.
    MotionCheckOptions accept;
    accept.accept_inconsistent = true;
    const MotionCheck check = CheckMotions(d, p, consistency, accept);
    REQUIRE(check.warnings.size() == 1);
    CHECK(check.warnings[0].code == "inconsistent_accepted");
    CHECK_THAT(check.warnings[0].message,
               Catch::Contains("look swapped") && Catch::Contains("accepted"));
    CHECK_FALSE(check.skip_screening);
  }
  SECTION("an image given twice, in place of the next") {
    d = shipped;
    p = clean;
    d.image_files[5] = d.image_files[4];
    p.views[5].cam_from_target = p.views[4].cam_from_target;
    p.views[5].name = p.views[4].name;
    const std::string e = error(d, p);
    INFO(e);
    CHECK_THAT(e, Catch::Contains("im_05.png is given twice (the 5th and 6th images)") &&
                      Catch::Contains("the 6th entry of images:"));
  }
  SECTION("a pose line repeated") {
    std::vector<Rigid> poses = a;
    poses[7] = poses[6];
    with_poses(poses, &d, &p);
    const std::string e = error(d, p);
    INFO(e);
    CHECK_THAT(e, Catch::Contains("the 7th and 8th robot poses are the same") &&
                      Catch::Contains("the 8th does not fit its image (im_08.png)"));
  }
  SECTION("the same view twice: a warning") {
    d = shipped;
    p = clean;
    d.image_files[5] = d.image_files[4];
    d.base_from_tool[5] = d.base_from_tool[4];
    p.views[5] = p.views[4];
    p.views[5].dataset_index = 5;
    const MotionCheck check = CheckMotions(d, p, consistency, options);
    REQUIRE(check.warnings.size() == 1);
    CHECK(check.warnings[0].code == "duplicate_view");
    CHECK_THAT(check.warnings[0].message,
               Catch::Contains("the 5th and 6th views") && Catch::Contains("counts twice"));
  }
}

TEST_CASE("order: calibrate exits 2 with one line for poses a line apart",
          "[consistency][diagnosis][order][cli]") {
  const fs::path dir = rwhe_test::TempDir("order_cli");
  fs::copy(fs::path(Shipped("sim_franka")).parent_path(), dir,
           fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  std::vector<std::string> lines;
  {
    std::ifstream in(dir / "RobotPosesVec.txt");
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  {
    std::ofstream out(dir / "RobotPosesVec.txt", std::ios::trunc);
    out << lines.back() << "\n";
    for (size_t i = 0; i + 1 < lines.size(); ++i) out << lines[i] << "\n";
  }
  const rwhe_test::ToolRun r = rwhe_test::RunTool(
      RWHE_CALIBRATE, "--dataset " + (dir / "dataset.yaml").string() + " --quiet --no-holdout");
  INFO(r.err);
  CHECK(r.code == 2);
  CHECK(rwhe_test::CountLines(r.err) == 1);
  CHECK_THAT(r.err, Catch::Contains("paired 1 line apart"));
  fs::remove_all(dir);
}

TEST_CASE("angles: rotation vectors in degrees, KUKA angles in radians or C B A name the fix",
          "[consistency][diagnosis][angles]") {
  SceneSpec spec;
  spec.num_views = 10;
  const Problem scene = MakeSyntheticProblem(spec);
  // The robot file written in `format` by `row`, declared as `declared`.
  const auto run = [&](PoseFormat declared, PoseFormat format,
                       const std::function<void(std::vector<double>*)>& row) {
    const fs::path dir = rwhe_test::TempDir("angles");
    const std::string manifest = rwhe_test::WritePoseOnlyDataset(dir.string(), scene);
    {
      std::ofstream f(dir / "robot.txt", std::ios::trunc);
      for (const View& v : scene.views) {
        std::vector<double> r = PoseToRow(v.base_from_tool, format);
        row(&r);
        for (double x : r) f << rwhe_test::Num17(x) << " ";
        f << "\n";
      }
    }
    std::string text = rwhe_test::ReadFile(manifest);
    const std::string from = "robot.txt, format: matrix4x4_rowmajor";
    text.replace(text.find(from), from.size(),
                 std::string("robot.txt, format: ") + PoseFormatName(declared));
    std::ofstream(manifest, std::ios::trunc) << text;
    const std::string e = PrepareError(LoadDataset(manifest));
    fs::remove_all(dir);
    return e;
  };
  const auto none = [](std::vector<double>*) {};
  const auto degrees = [](std::vector<double>* r) {
    for (int k = 3; k < 6; ++k) (*r)[k] = Deg((*r)[k]);
  };
  const auto radians = [](std::vector<double>* r) {
    for (int k = 3; k < 6; ++k) (*r)[k] = Rad((*r)[k]);
  };
  const auto cba = [](std::vector<double>* r) { std::swap((*r)[3], (*r)[5]); };
  std::string e = run(PoseFormat::kXyzRotvec, PoseFormat::kXyzRotvec, degrees);
  CHECK_THAT(e, Catch::Contains("rotation vectors look like degrees") &&
                    Catch::Contains("robot_poses.format xyz_rotvec takes radians"));
  e = run(PoseFormat::kXyzAbcKuka, PoseFormat::kXyzAbcKuka, radians);
  CHECK_THAT(e, Catch::Contains("A B C look like radians") &&
                    Catch::Contains("robot_poses.format xyz_abc_kuka takes degrees"));
  e = run(PoseFormat::kXyzAbcKuka, PoseFormat::kXyzAbcKuka, cba);
  CHECK_THAT(e, Catch::Contains("look like C B A") && Catch::Contains("swap the 4th and 6th"));
  e = run(PoseFormat::kXyzRotvec, PoseFormat::kXyzAbcKuka, none);
  CHECK_THAT(e, Catch::Contains("set robot_poses.format: xyz_abc_kuka"));
  e = run(PoseFormat::kXyzAbcKuka, PoseFormat::kXyzRotvec, none);
  CHECK_THAT(e, Catch::Contains("set robot_poses.format: xyz_rotvec"));
  // As written: no error.
  CHECK(run(PoseFormat::kXyzAbcKuka, PoseFormat::kXyzAbcKuka, none).empty());
}

TEST_CASE("board layout: a ChArUco or AprilTag board given transposed is refused by its field",
          "[diagnosis][board_layout]") {
  const auto error = [](const std::string& manifest) {
    return PrepareError(LoadDataset(manifest));
  };
  std::string m = CopyWith("sim_charuco", "layout", "squares: [7, 5]", "squares: [5, 7]");
  std::string e = error(m);
  CHECK_THAT(e, Catch::Contains(m + ": board.squares [5, 7] looks transposed") &&
                    Catch::Contains("set board.squares: [7, 5] in " + m));
  fs::remove_all(fs::path(m).parent_path());
  m = CopyWith("sim_apriltag", "layout", "tags: [4, 3]", "tags: [3, 4]");
  e = error(m);
  CHECK_THAT(e, Catch::Contains("board.tags [3, 4] looks transposed") &&
                    Catch::Contains("set board.tags: [4, 3]"));
  fs::remove_all(fs::path(m).parent_path());
  // A chessboard is found either way: a note says where Z's x axis runs.
  m = CopyWith("sim_chessboard", "layout", "inner_corners: [9, 6]", "inner_corners: [6, 9]");
  PrepareOptions o;
  o.intrinsics_sensitivity = false;
  const PreparedData prep = PrepareProblem(LoadDataset(m), o);
  REQUIRE(prep.warnings.size() == 1);
  CHECK(prep.warnings[0].code == "board_frame");
  CHECK_THAT(prep.warnings[0].message, Catch::Contains("board.inner_corners [6, 9]") &&
                                           Catch::Contains("turns by 90 deg") &&
                                           Catch::Contains("set board.inner_corners: [9, 6]"));
  fs::remove_all(fs::path(m).parent_path());
  // The boards as shipped fit their planes to a hundredth of a pitch.
  for (const char* name : {"sim_charuco", "sim_apriltag", "sim_franka"}) {
    const Dataset d = LoadDataset(Shipped(name));
    DetectOptions detect;
    const DetectionResult det = DetectBoards(d, detect);
    CHECK(CheckBoardLayout(d, det.views, detect).empty());
    const double pitch =
        d.board->type == BoardType::kAprilTag ? d.board->TagPitch() : d.board->square_size;
    for (const BoardView& v : det.views) {
      const PlaneFit fit = FitBoardPlane(v, pitch);
      INFO(name << " view " << v.index << ": " << fit.rms_px << " px of " << fit.pitch_px);
      CHECK(fit.rms_px < 0.05 * fit.pitch_px);
    }
  }
}

TEST_CASE("bad input catalogue 2: the diagnosis names the mistake in one line",
          "[catalogue][cli][errors][diagnosis]") {
  // Each case edits a copy of sim_franka (8 views of a 9 x 6 chessboard,
  // poses x y z qx qy qz qw, a camera file) and runs calibrate on it.
  struct Case {
    std::string name;
    std::function<void(const fs::path&)> edit;
    std::vector<std::string> message;
  };
  const auto edit_manifest = [](const fs::path& dir, const std::string& from,
                                const std::string& to) {
    std::string text = rwhe_test::ReadFile((dir / "dataset.yaml").string());
    const size_t at = text.find(from);
    REQUIRE(at != std::string::npos);
    text.replace(at, from.size(), to);
    std::ofstream(dir / "dataset.yaml", std::ios::trunc) << text;
  };
  const auto edit_lines = [](const fs::path& dir,
                             const std::function<void(std::vector<std::string>*)>& edit) {
    std::vector<std::string> lines;
    {
      std::ifstream in(dir / "RobotPosesVec.txt");
      for (std::string l; std::getline(in, l);) lines.push_back(l);
    }
    edit(&lines);
    std::ofstream out(dir / "RobotPosesVec.txt", std::ios::trunc);
    for (const std::string& l : lines) out << l << "\n";
  };
  // The robot poses rewritten in `format`, angles in degrees for a rotation
  // vector (`degrees`) or in C B A order for KUKA (`cba`), the manifest
  // saying `format`.
  const Dataset franka = LoadDataset(Shipped("sim_franka"));
  const auto write_poses = [&](const fs::path& dir, PoseFormat format, bool degrees, bool cba) {
    std::ofstream out(dir / "RobotPosesVec.txt", std::ios::trunc);
    for (const Rigid& a : franka.base_from_tool) {
      std::vector<double> row = PoseToRow(a, format);
      if (degrees) {
        for (int k = 3; k < 6; ++k) row[k] = Deg(row[k]);
      }
      if (cba) std::swap(row[3], row[5]);
      for (double x : row) out << rwhe_test::Num17(x) << " ";
      out << "\n";
    }
    out.close();
    edit_manifest(dir, "format: xyz_quat_xyzw", std::string("format: ") + PoseFormatName(format));
  };
  const std::vector<Case> cases = {
      {"board size 1.8x too large",
       [&](const fs::path& d) { edit_manifest(d, "square_size: 0.025", "square_size: 0.045"); },
       {"board.square_size is probably 0.02500 m (you gave 0.04500 m)", "--fit-board-scale"}},
      {"board size 12% too small",
       [&](const fs::path& d) { edit_manifest(d, "square_size: 0.025", "square_size: 0.022"); },
       {"board.square_size is probably 0.02500 m"}},
      {"poses one line late",
       [&](const fs::path& d) {
         edit_lines(d, [](std::vector<std::string>* l) {
           l->insert(l->begin(), l->back());
           l->pop_back();
         });
       },
       {"paired 1 line apart", "the first pose of", "has no image"}},
      {"two images swapped",
       [&](const fs::path& d) { edit_manifest(d, "im_03.png, im_04.png", "im_04.png, im_03.png"); },
       {"im_04.png and im_03.png look swapped", "exchange them in images:"}},
      {"an image listed twice",
       [&](const fs::path& d) { edit_manifest(d, "im_05.png, im_06.png", "im_05.png, im_05.png"); },
       {"im_05.png is given twice (the 5th and 6th images)", "the 6th entry of images:"}},
      {"quaternions scalar-first declared xyzw",
       [&](const fs::path& d) {
         edit_lines(d, [](std::vector<std::string>* lines) {
           for (std::string& l : *lines) {
             std::istringstream in(l);
             std::vector<std::string> f(7);
             for (std::string& x : f) in >> x;
             l = f[0] + " " + f[1] + " " + f[2] + " " + f[6] + " " + f[3] + " " + f[4] + " " + f[5];
           }
         });
       },
       {"robot_poses.format: xyz_quat_wxyz"}},
      {"rotation vectors in degrees",
       [&](const fs::path& d) { write_poses(d, PoseFormat::kXyzRotvec, true, false); },
       {"RobotPosesVec.txt: the robot poses' rotation vectors look like degrees",
        "robot_poses.format xyz_rotvec takes radians"}},
      {"KUKA angles in C B A order",
       [&](const fs::path& d) { write_poses(d, PoseFormat::kXyzAbcKuka, false, true); },
       {"look like C B A", "robot_poses.format xyz_abc_kuka takes A B C"}},
  };
  for (const Case& c : cases) {
    const fs::path dir = rwhe_test::TempDir("catalogue2_diag");
    fs::copy(fs::path(Shipped("sim_franka")).parent_path(), dir,
             fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    c.edit(dir);
    const rwhe_test::ToolRun r = rwhe_test::RunTool(
        RWHE_CALIBRATE, "--dataset " + (dir / "dataset.yaml").string() + " --quiet --no-holdout");
    INFO("case: " << c.name << "\nstderr: " << r.err);
    CHECK(r.code == 2);
    CHECK(rwhe_test::CountLines(r.err) == 1);
    for (const std::string& part : c.message) CHECK_THAT(r.err, Catch::Contains(part));
    // --accept-inconsistent runs it, the finding a warning in the JSON.
    const rwhe_test::ToolRun accepted = rwhe_test::RunTool(
        RWHE_CALIBRATE, "--dataset " + (dir / "dataset.yaml").string() +
                            " --quiet --no-holdout --methods opencv.park --accept-inconsistent "
                            "--json " +
                            (dir / "out.json").string());
    CHECK(accepted.code == 0);
    CHECK_THAT(rwhe_test::ReadFile((dir / "out.json").string()),
               Catch::Contains("accepted: --accept-inconsistent"));
    fs::remove_all(dir);
  }
}
