// CheckMotions (rwhe/motion_check.h), the checks of the robot's motions
// against the camera's before the screening (issue 22): a board size far
// off refused with the size the motions give, a few percent off a warning
// (the views screened at the size the motions give); images and poses paired
// a line or two apart, two views swapped, an image or a pose given twice,
// each named with the fix. On the shipped sim_franka and sim_chessboard.
#include "rwhe/motion_check.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <string>
#include <tuple>
#include <vector>

#include "rwhe/diagnosis.h"
#include "rwhe/pipeline.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;

namespace {

using rwhe_test::CopyWith;
using rwhe_test::PrepareError;
using rwhe_test::Shipped;

// The number after `prefix` in `text` (e.g. "is probably 0.02500 m").
double NumberAfter(const std::string& text, const std::string& prefix) {
  const size_t at = text.find(prefix);
  if (at == std::string::npos) return kNaN;
  return std::stod(text.substr(at + prefix.size()));
}

}  // namespace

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
