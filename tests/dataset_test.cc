// The manifest loader and every bad-input case: one clear error naming the
// file and the field, never a crash.
#include <catch2/catch.hpp>

#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <iomanip>

#include "rwhe/dataset.h"
#include "rwhe/pipeline.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

using namespace rwhe;
using rwhe_test::WritePoseOnlyDataset;
namespace fs = std::filesystem;

namespace {

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
}

// An image dataset with n blank images and n identity poses.
std::string WriteImageDataset(const fs::path& dir, int n, const std::string& board_block,
                              const std::string& pose_text = "") {
  std::string images, poses;
  const cv::Mat blank(60, 80, CV_8UC1, cv::Scalar(128));
  for (int i = 0; i < n; ++i) {
    const std::string name = "im" + std::to_string(i) + ".png";
    cv::imwrite((dir / name).string(), blank);
    images += (i ? ", " : "") + name;
    poses += rwhe_test::PoseLine(Rigid::Identity());
  }
  WriteText(dir / "poses.txt", pose_text.empty() ? poses : pose_text);
  WriteText(dir / "dataset.yaml",
            "name: imgs\nimages: [" + images + "]\nimage_size: [80, 60]\n"
            "robot_poses: {file: poses.txt, format: matrix4x4_rowmajor, frame: base_from_tool, units: m}\n" +
                board_block);
  return (dir / "dataset.yaml").string();
}

const char* kBoard = "board: {type: chessboard, inner_corners: [9, 6], square_size: 0.03}\n";

}  // namespace

TEST_CASE("pose-only dataset loads, in m and mm, either frame direction", "[dataset]") {
  const fs::path dir = rwhe_test::TempDir("poseonly");
  SceneSpec spec;
  spec.num_views = 6;
  const Problem p = MakeSyntheticProblem(spec);
  const Dataset d = LoadDataset(WritePoseOnlyDataset(dir.string(), p));
  REQUIRE(d.NumViews() == 6);
  CHECK_FALSE(d.HasImages());
  CHECK((d.cam_from_target[2].matrix() - p.views[2].cam_from_target.matrix()).norm() < 1e-9);

  // Same robot poses written in mm and as tool_from_base.
  std::string robot_mm;
  for (const View& v : p.views) {
    Rigid inv = v.base_from_tool.inverse();
    inv.translation() *= 1000.0;
    robot_mm += rwhe_test::PoseLine(inv);
  }
  WriteText(dir / "robot.txt", robot_mm);
  std::string manifest;
  {
    std::ifstream in(dir / "dataset.yaml");
    manifest.assign(std::istreambuf_iterator<char>(in), {});
  }
  manifest.replace(manifest.find("frame: base_from_tool, units: m"), 31,
                   "frame: tool_from_base, units: mm");
  WriteText(dir / "dataset.yaml", manifest);
  const Dataset d2 = LoadDataset((dir / "dataset.yaml").string());
  CHECK((d2.base_from_tool[4].matrix() - p.views[4].base_from_tool.matrix()).norm() < 1e-8);

  const PreparedData prep = PrepareProblem(d, PrepareOptions());
  CHECK(prep.problem.views.size() == 6);
  CHECK_FALSE(prep.problem.HasPixels());
  CHECK_FALSE(prep.intrinsics.has_value());
  fs::remove_all(dir);
}

TEST_CASE("bad manifests name the file and the field", "[dataset][errors]") {
  const fs::path dir = rwhe_test::TempDir("badmanifest");
  const std::string manifest = (dir / "dataset.yaml").string();

  CHECK_INPUT_ERROR(LoadDataset((dir / "nothing.yaml").string()), "nothing.yaml", "no such file");

  WriteText(dir / "dataset.yaml", "name: [unclosed\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "dataset.yaml", "not valid YAML");

  WriteText(dir / "dataset.yaml", "name: x\nimages: [a.png]\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "dataset.yaml", "'robot_poses'", "missing");

  WriteText(dir / "dataset.yaml",
            "robot_poses: {file: gone.txt, frame: base_from_tool, units: m}\ncamera_poses: {file: c.txt, frame: cam_from_target, units: m}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "gone.txt", "cannot open");

  WriteText(dir / "p.txt", rwhe_test::PoseLine(Rigid::Identity()));
  WriteText(dir / "dataset.yaml",
            "robot_poses: {file: p.txt, frame: base_from_tool, units: cm}\ncamera_poses: {file: p.txt, frame: cam_from_target, units: m}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "robot_poses.units", "'cm'");

  WriteText(dir / "dataset.yaml",
            "robot_poses: {file: p.txt, frame: tool_from_cam, units: m}\ncamera_poses: {file: p.txt, frame: cam_from_target, units: m}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "robot_poses.frame", "base_from_tool");

  WriteText(dir / "dataset.yaml", "robot_poses: {file: p.txt, frame: base_from_tool, units: m}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "'images'", "camera_poses");

  WriteText(dir / "dataset.yaml", "setup: eye_on_shoulder\nrobot_poses: {file: p.txt, frame: base_from_tool, units: m}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "'setup'", "eye_on_shoulder", "eye_to_hand");
  fs::remove_all(dir);
}

TEST_CASE("bad pose files name the file and the line", "[dataset][errors]") {
  const fs::path dir = rwhe_test::TempDir("badposes");
  SceneSpec spec;
  spec.num_views = 4;
  const Problem p = MakeSyntheticProblem(spec);
  const std::string manifest = WritePoseOnlyDataset(dir.string(), p);
  const std::string good = rwhe_test::PoseLine(Rigid::Identity());

  WriteText(dir / "robot.txt", good + good + "1 0 0 0 0 1 0 0 0 0 1 0\n" + good);
  CHECK_INPUT_ERROR(LoadDataset(manifest), "robot.txt:3", "expected 16 numbers", "found 12");

  WriteText(dir / "robot.txt", good + "1 0 0 nan 0 1 0 0 0 0 1 0 0 0 0 1\n" + good + good);
  CHECK_INPUT_ERROR(LoadDataset(manifest), "robot.txt:2", "NaN");

  WriteText(dir / "robot.txt", good + good + good + "1.05 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "robot.txt:4", "not a rigid transform", "orthonormal");

  WriteText(dir / "robot.txt", good + "1 0 0 0 0 1 0 0 0 0 -1 0 0 0 0 1\n" + good + good);
  CHECK_INPUT_ERROR(LoadDataset(manifest), "robot.txt:2", "reflection");

  WriteText(dir / "robot.txt", good + "1 0 0 abc 0 1 0 0 0 0 1 0 0 0 0 1\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "robot.txt:2", "'abc' is not a number");

  WriteText(dir / "robot.txt", good + good + good);  // 3 robot poses, 4 camera poses
  CHECK_INPUT_ERROR(LoadDataset(manifest), "camera_poses", "4 camera poses", "3 robot poses");

  WriteText(dir / "robot.txt", "# only a comment\n\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "robot.txt", "no poses");
  fs::remove_all(dir);
}

TEST_CASE("ground truth must be rigid", "[dataset][errors]") {
  const fs::path dir = rwhe_test::TempDir("badtruth");
  SceneSpec spec;
  spec.num_views = 4;
  const std::string manifest = WritePoseOnlyDataset(
      dir.string(), MakeSyntheticProblem(spec),
      "ground_truth:\n  tool_from_cam: [[1,0,0,0],[0,2,0,0],[0,0,1,0],[0,0,0,1]]\n"
      "  base_from_target: [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "ground_truth.tool_from_cam", "not a rigid transform");
  fs::remove_all(dir);
}

TEST_CASE("image datasets: counts, missing and unreadable files, board fields", "[dataset][errors]") {
  const fs::path dir = rwhe_test::TempDir("badimages");
  std::string good;
  for (int i = 0; i < 4; ++i) good += rwhe_test::PoseLine(Rigid::Identity());

  WriteImageDataset(dir, 3, kBoard, good);  // 3 images, 4 poses
  CHECK_INPUT_ERROR(LoadDataset((dir / "dataset.yaml").string()), "'images'", "3 images but 4 robot poses");

  const std::string manifest = WriteImageDataset(dir, 3, kBoard);
  fs::remove(dir / "im1.png");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "images[1]", "im1.png", "not found");

  WriteImageDataset(dir, 3, kBoard);
  WriteText(dir / "im2.png", "this is not a png");
  const Dataset d = LoadDataset(manifest);
  CHECK_INPUT_ERROR(PrepareProblem(d, PrepareOptions()), "im2.png", "cannot read the image");

  WriteImageDataset(dir, 3, "board: {type: hexagons, inner_corners: [9, 6], square_size: 0.03}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "board.type", "hexagons");
  WriteImageDataset(dir, 3, "board: {type: chessboard, inner_corners: [9], square_size: 0.03}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "board.inner_corners", "two numbers");
  WriteImageDataset(dir, 3, "board: {type: chessboard, inner_corners: [9, 6], square_size: -1}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "board.square_size");
  WriteImageDataset(dir, 3, "board: {type: chessboard, inner_corners: [9, 6]}\n");
  CHECK_INPUT_ERROR(LoadDataset(manifest), "board.square_size", "missing");
  fs::remove_all(dir);
}

TEST_CASE("board types by name, and BoardSpec::Check names the manifest's field",
          "[dataset][errors]") {
  for (const std::string& name : BoardSpec::Types()) {
    BoardType t = BoardType::kChessboard;
    REQUIRE(ParseBoardType(name, &t));
    CHECK(name == BoardTypeName(t));
    CHECK(rwhe_test::TestBoard(name).type == t);
    CHECK(rwhe_test::TestBoard(name).Check().empty());
  }
  BoardType untouched = BoardType::kCharuco;
  CHECK_FALSE(ParseBoardType("hexagons", &untouched));
  CHECK_FALSE(ParseBoardType("ChArUco", &untouched));
  CHECK(untouched == BoardType::kCharuco);

  auto why = [](BoardSpec b, auto change) {
    change(&b);
    return b.Check();
  };
  const BoardSpec chess = rwhe_test::TestBoard("chessboard");
  const BoardSpec charuco = rwhe_test::TestBoard("charuco");
  const BoardSpec tags = rwhe_test::TestBoard("apriltag");
  CHECK_THAT(why(chess, [](BoardSpec* b) { b->rows = 1; }),
             Catch::StartsWith("board.inner_corners: needs at least 2 x 2"));
  CHECK_THAT(why(chess, [](BoardSpec* b) { b->square_size = 0; }),
             Catch::StartsWith("board.square_size: expected a size in metres") &&
                 Catch::Contains("got '0'"));
  CHECK_THAT(why(charuco, [](BoardSpec* b) { b->cols = 2; }),
             Catch::StartsWith("board.squares: needs at least 3 x 3 squares") &&
                 Catch::Contains("got [2, 5]"));
  CHECK_THAT(why(charuco, [](BoardSpec* b) { b->rows = 6; }),
             Catch::StartsWith("board.squares: 6 rows: an even number of rows is refused"));
  CHECK_THAT(why(charuco, [](BoardSpec* b) { b->marker_size = 0.04; }),
             Catch::Contains("board.marker_size: the markers must be smaller than the squares "
                             "(marker_size 0.04 >= square_size 0.04)"));
  CHECK_THAT(why(charuco, [](BoardSpec* b) { b->dictionary = "DICT_9X9_1"; }),
             Catch::StartsWith("board.dictionary: unknown ArUco dictionary 'DICT_9X9_1'"));
  CHECK_THAT(why(tags, [](BoardSpec* b) { b->family = "tag99h1"; }),
             Catch::StartsWith("board.family: unknown or unsupported AprilTag family"));
  CHECK_THAT(why(tags, [](BoardSpec* b) { b->tag_spacing = -0.01; }),
             Catch::StartsWith("board.tag_spacing: expected a size in metres (0 <= s <= 10)"));
  CHECK(why(tags, [](BoardSpec* b) { b->tag_spacing = 0; }).empty());
  CHECK_THAT(why(tags, [](BoardSpec* b) { b->first_id = -1; }),
             Catch::StartsWith("board.first_id: expected a whole number >= 0"));
  CHECK_THAT(why(tags, [](BoardSpec* b) { b->first_id = 580; }),
             Catch::StartsWith("board.first_id: the board's tags 580..591 run past the 587"));
  CHECK_THAT(why(tags, [](BoardSpec* b) { b->cols = b->rows = 25; }),
             Catch::StartsWith("board.tags: the board's tags 0..624 run past the 587"));
}

TEST_CASE("undetectable boards and wrong image sizes give one clear error", "[dataset][errors]") {
  const fs::path dir = rwhe_test::TempDir("nodetect");
  const std::string manifest = WriteImageDataset(dir, 4, kBoard);
  const Dataset d = LoadDataset(manifest);
  CHECK_INPUT_ERROR(PrepareProblem(d, PrepareOptions()), "board was found in only 0 of 4 images",
                    "inner_corners");
  cv::imwrite((dir / "im3.png").string(), cv::Mat(70, 80, CV_8UC1, cv::Scalar(0)));
  CHECK_INPUT_ERROR(PrepareProblem(d, PrepareOptions()), "im3.png", "80x70", "image_size");
  fs::remove_all(dir);
}

TEST_CASE("degenerate robot motion is refused", "[dataset][errors]") {
  const fs::path dir = rwhe_test::TempDir("degenerate");
  // Pure translations: no rotation at all.
  Problem p;
  for (int i = 0; i < 5; ++i) {
    View v;
    v.base_from_tool = MakeRigid(Mat3::Identity(), Vec3(0.1 * i, 0.05 * i * i, 0));
    v.cam_from_target = MakeRigid(Mat3::Identity(), Vec3(0, 0.01 * i, 0.5));
    p.views.push_back(v);
  }
  Dataset d = LoadDataset(WritePoseOnlyDataset(dir.string(), p));
  PrepareOptions opt;
  opt.check_consistency = false;
  CHECK_INPUT_ERROR(PrepareProblem(d, opt), "robot.txt", "degenerate robot motion");
  // Rotations about one axis only.
  for (int i = 0; i < 5; ++i) {
    p.views[i].base_from_tool = MakeRigid(RotationFromAxisAngle(Vec3(0, 0, 0.3 * i)), Vec3(0.1 * i, 0, 0));
  }
  d = LoadDataset(WritePoseOnlyDataset(dir.string(), p));
  CHECK_INPUT_ERROR(PrepareProblem(d, opt), "degenerate robot motion", "non-parallel");
  fs::remove_all(dir);
}
