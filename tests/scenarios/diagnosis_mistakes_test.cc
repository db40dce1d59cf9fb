// The user's mistakes that the motion diagnosis names (issue 22), through
// calibrate: a board size off, images and poses paired a line apart, two
// images swapped, an image given twice, quaternions and pose-file angles
// read the wrong way. Each on a copy of the shipped sim_franka, with a known
// answer; calibrate exits 2 with one line naming the fix, and runs with
// --accept-inconsistent. (The checks one by one: motion_check_test.cc,
// diagnosis_test.cc, consistency_test.cc, board_check_test.cc.)
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "rwhe/pipeline.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;

namespace {

using rwhe_test::Shipped;

}  // namespace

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
