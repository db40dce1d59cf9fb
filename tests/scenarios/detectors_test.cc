// The coded boards end to end, across sources: the manifest's ChArUco and
// AprilTag board fields and board files (rwhe/board.h, rwhe/dataset.h),
// detector selection (rwhe/detector.h), every frontend's board check, and the
// detect tool. The frontends themselves are tested in
// apriltag_detector_test.cc, charuco_detector_test.cc and
// chessboard_detector_test.cc.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "rwhe/dataset.h"
#include "rwhe/detector.h"
#include "rwhe/pipeline.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;

namespace {

using rwhe_test::Apply;
using rwhe_test::AprilTagFlat;
using rwhe_test::CharucoSpec;
using rwhe_test::RenderSpec;
using rwhe_test::RenderView;
using rwhe_test::Run;
using rwhe_test::Scene;
using rwhe_test::TagBoard;
using rwhe_test::ViewOf;

void WriteText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

}  // namespace

// ===========================================================================
// Manifest, board files, detector selection

namespace {

// One blank image and one pose; the manifest's board block is `board`.
std::string WriteOneImageDataset(const fs::path& dir, const std::string& board) {
  cv::imwrite((dir / "a.png").string(), cv::Mat(60, 80, CV_8UC1, cv::Scalar(128)));
  WriteText(dir / "poses.txt", rwhe_test::PoseLine(Rigid::Identity()));
  WriteText(dir / "dataset.yaml",
            "images: [a.png]\nimage_size: [80, 60]\n"
            "robot_poses: {file: poses.txt, frame: base_from_tool, units: m}\n" +
                board);
  return (dir / "dataset.yaml").string();
}

}  // namespace

TEST_CASE("ChArUco and AprilTag board fields load and bad ones name the field",
          "[detector][dataset][errors]") {
  const fs::path dir = rwhe_test::TempDir("boardfields");
  auto load = [&](const std::string& board) {
    return LoadDataset(WriteOneImageDataset(dir, board));
  };

  const Dataset c = load(
      "board: {type: charuco, squares: [12, 9], square_size: 0.06, "
      "marker_size: 0.045, dictionary: DICT_5X5_100}\n");
  REQUIRE(c.board);
  CHECK(c.board->cols == 12);
  CHECK(c.board->rows == 9);
  CHECK(c.board->NumCorners() == 88);
  CHECK(c.board->NumCodes() == 54);
  CHECK((c.board->CornerPoint(12) - Vec3(0.12, 0.12, 0)).norm() < 1e-12);  // second row, col 1
  CHECK(c.board->Describe() == "ChArUco 12 x 9 squares of 60 mm, 45 mm DICT_5X5_100 markers");

  const Dataset a = load(
      "board: {type: apriltag, tags: [6, 4], tag_size: 0.08, "
      "tag_spacing: 0.02, first_id: 5}\n");
  REQUIRE(a.board);
  CHECK(a.board->family == "tag36h11");  // the default
  CHECK(a.board->NumCorners() == 96);
  CHECK(a.board->first_id == 5);
  // Tag t = 7 (id 12) sits at column 1, row 1; its corner k = 2 (top-right).
  CHECK((a.board->CornerPoint(4 * 7 + 2) - Vec3(0.1 + 0.08, 0.1, 0)).norm() < 1e-12);
  CHECK((a.board->CornerPoint(0) - Vec3(0, 0.08, 0)).norm() < 1e-12);  // bottom-left of tag 0
  const Dataset one =
      load("board: {type: apriltag, family: tag16h5, tags: [1, 1], tag_size: 0.1}\n");
  CHECK(one.board->NumCorners() == 4);

  const std::string charuco_ok =
      "type: charuco, squares: [12, 9], square_size: 0.06, "
      "marker_size: 0.045";
  CHECK_INPUT_ERROR(load("board: {" + charuco_ok + ", dictionary: DICT_9X9_1}\n"), "dataset.yaml",
                    "field 'board.dictionary'", "unknown ArUco dictionary 'DICT_9X9_1'",
                    "(known: DICT_4X4_50, DICT_4X4_100");
  CHECK_INPUT_ERROR(load("board: {" + charuco_ok + "}\n"), "board.dictionary", "missing");
  CHECK_INPUT_ERROR(load("board: {" + charuco_ok + ", dictionary: DICT_4X4_50}\n"),
                    "board.dictionary", "holds 50 markers", "needs 54");
  CHECK_INPUT_ERROR(load("board: {type: charuco, squares: [12, 8], square_size: 0.06, "
                         "marker_size: 0.045, dictionary: DICT_5X5_100}\n"),
                    "board.squares", "even number of rows", "OpenCV 4.6");
  CHECK_INPUT_ERROR(load("board: {type: charuco, squares: [2, 9], square_size: 0.06, "
                         "marker_size: 0.045, dictionary: DICT_5X5_100}\n"),
                    "board.squares", "at least 3 x 3");
  CHECK_INPUT_ERROR(load("board: {type: charuco, inner_corners: [11, 8], square_size: 0.06, "
                         "marker_size: 0.045, dictionary: DICT_5X5_100}\n"),
                    "unknown key 'board.inner_corners'", "a key of 'chessboard' boards",
                    "'squares'");
  CHECK_INPUT_ERROR(load("board: {type: charuco, square_size: 0.06, "
                         "marker_size: 0.045, dictionary: DICT_5X5_100}\n"),
                    "board.squares", "missing");
  CHECK_INPUT_ERROR(load("board: {type: charuco, squares: [12, 9], square_size: 0.06, "
                         "marker_size: 0.06, dictionary: DICT_5X5_100}\n"),
                    "board.marker_size", "smaller than the squares");
  CHECK_INPUT_ERROR(load("board: {type: charuco, squares: [12, 9], square_size: 0.06, "
                         "marker_size: -1, dictionary: DICT_5X5_100}\n"),
                    "board.marker_size", "metres");

  CHECK_INPUT_ERROR(load("board: {type: apriltag, family: tag99h1, tags: [1, 1], tag_size: 0.1}\n"),
                    "board.family", "tag99h1",
                    "supported: tag36h11, tag25h9, tag16h5, tagStandard41h12");
  CHECK_INPUT_ERROR(load("board: {type: apriltag, tags: [3, 2], tag_size: 0.1}\n"),
                    "board.tag_spacing", "missing");
  CHECK_INPUT_ERROR(
      load("board: {type: apriltag, tags: [3, 2], tag_size: 0.1, tag_spacing: -0.01}\n"),
      "board.tag_spacing", "metres");
  CHECK_INPUT_ERROR(load("board: {type: apriltag, tags: [1, 1]}\n"), "board.tag_size", "missing");
  CHECK_INPUT_ERROR(load("board: {type: apriltag, tags: [0, 1], tag_size: 0.1}\n"),
                    "board.tags[0]");
  CHECK_INPUT_ERROR(load("board: {type: apriltag, tags: [1, 1], tag_size: 0.1, first_id: -2}\n"),
                    "board.first_id", ">= 0");
  CHECK_INPUT_ERROR(load("board: {type: apriltag, family: tag16h5, tags: [2, 2], tag_size: 0.1, "
                         "tag_spacing: 0.02, first_id: 28}\n"),
                    "board.first_id", "28..31", "30 tags of tag16h5");
  CHECK_INPUT_ERROR(load("board: {type: apriltag, family: tag25h9, tags: [6, 6], tag_size: 0.1, "
                         "tag_spacing: 0.02}\n"),
                    "board.tags", "0..35", "35 tags of tag25h9");
  CHECK_INPUT_ERROR(load("board: {type: hexagons}\n"), "board.type",
                    "'chessboard', 'charuco' or 'apriltag'", "hexagons");
  fs::remove_all(dir);
}

TEST_CASE("board files for the detect tool, and WriteDataset round trips every type",
          "[detector][dataset]") {
  const fs::path dir = rwhe_test::TempDir("boardfile");
  WriteText(dir / "board.yaml",
            "board:\n  type: apriltag\n  family: tagStandard41h12\n"
            "  tags: [2, 3]\n  tag_size: 0.05\n  tag_spacing: 0.01\n");
  const BoardSpec b = LoadBoardFile((dir / "board.yaml").string());
  CHECK(b.family == "tagStandard41h12");
  CHECK(b.NumCorners() == 24);
  CHECK_INPUT_ERROR(LoadBoardFile((dir / "none.yaml").string()), "none.yaml", "no such file");
  WriteText(dir / "bad.yaml", "name: x\n");
  CHECK_INPUT_ERROR(LoadBoardFile((dir / "bad.yaml").string()), "bad.yaml", "'board'", "missing");
  WriteText(dir / "bad.yaml",
            "board: {type: charuco, squares: [5, 5], square_size: 0.04, "
            "marker_size: 0.03, dictionary: nope}\n");
  CHECK_INPUT_ERROR(LoadBoardFile((dir / "bad.yaml").string()), "bad.yaml", "board.dictionary");

  for (const BoardSpec& spec : {CharucoSpec(), TagBoard("tag25h9", 3, 2, 4)}) {
    INFO(BoardTypeName(spec.type));
    DatasetWriteSpec w;
    w.name = "rt";
    w.image_names = {"a.png", "b.png", "c.png"};
    w.image_width = 80;
    w.image_height = 60;
    w.board = spec;
    w.base_from_tool.assign(3, Rigid::Identity());
    const fs::path out = dir / BoardTypeName(spec.type);
    WriteDataset(out.string(), w);
    for (const std::string& n : w.image_names)
      cv::imwrite((out / n).string(), cv::Mat(60, 80, CV_8UC1, cv::Scalar(0)));
    const Dataset d = LoadDataset((out / "dataset.yaml").string());
    REQUIRE(d.board);
    CHECK(d.board->Describe() == spec.Describe());
    for (int id = 0; id < spec.NumCorners(); ++id)
      CHECK((d.board->CornerPoint(id) - spec.CornerPoint(id)).norm() < 1e-12);
  }
  fs::remove_all(dir);
}

namespace {
class AnyBoardDetector : public Detector {
 public:
  Detection Detect(const cv::Mat&, const BoardSpec&, const DetectorOptions&) const override {
    return Detection();
  }
};
RWHE_REGISTER_DETECTOR(AnyBoardDetector, "test.any_board");
}  // namespace

TEST_CASE("detector auto is the board's type, and a mismatched board type is refused",
          "[detector][core]") {
  const BoardSpec charuco = CharucoSpec();
  CHECK(ResolveDetectorName("auto", charuco, "m.yaml") == "charuco");
  CHECK(ResolveDetectorName("auto", TagBoard("tag36h11", 1, 1), "m.yaml") == "apriltag");
  CHECK(ResolveDetectorName("auto", BoardSpec(), "m.yaml") == "chessboard");
  CHECK(ResolveDetectorName("charuco", charuco, "m.yaml") == "charuco");
  CHECK(ResolveDetectorName("test.any_board", charuco, "m.yaml") == "test.any_board");
  CHECK_INPUT_ERROR(ResolveDetectorName("chessboard", charuco, "x/dataset.yaml"),
                    "--detector chessboard cannot read board.type 'charuco' in x/dataset.yaml "
                    "(use --detector auto or charuco)");
  CHECK_INPUT_ERROR(ResolveDetectorName("apriltag.fast", charuco, "m.yaml"), "cannot read",
                    "'charuco'");
  CHECK_THROWS_AS(ResolveDetectorName("nosuch", charuco, "m.yaml"), std::invalid_argument);
  CHECK_THROWS_WITH(ResolveDetectorName("nosuch", charuco, "m.yaml"),
                    Catch::Contains("unknown detector 'nosuch'") && Catch::Contains("apriltag"));
}

TEST_CASE("every frontend refuses an invalid board with BoardSpec::Check's reason", "[detector]") {
  // Boards made in code skip the manifest's checks: each frontend applies
  // BoardSpec::Check itself, and says what it says, naming the field.
  const cv::Mat image(480, 640, CV_8UC1, cv::Scalar(128));
  BoardSpec chess;
  chess.cols = 9;
  chess.rows = 6;
  chess.square_size = 0;
  BoardSpec charuco = CharucoSpec(7, 6);  // an even number of rows
  BoardSpec tags = TagBoard("tag36h11", 2, 2);
  tags.tag_size = 0;
  for (const auto& [name, board] : std::vector<std::pair<std::string, BoardSpec>>{
           {"chessboard", chess}, {"charuco", charuco}, {"apriltag", tags}}) {
    INFO(name);
    REQUIRE_FALSE(board.Check().empty());
    const Detection d = Run(name, image, board);
    CHECK_FALSE(d.found);
    CHECK(d.reason == board.Check());
  }
  CHECK_THAT(charuco.Check(), Catch::Contains("board.squares"));
  CHECK_THAT(tags.Check(), Catch::Contains("board.tag_size"));
  // A board of another type is refused by type first.
  CHECK(Run("chessboard", image, CharucoSpec()).reason ==
        "board type 'charuco' is not a chessboard");
}

// ===========================================================================
// The detect tool

namespace {

rwhe_test::ToolRun RunDetect(const std::string& args) {
  return rwhe_test::RunTool(RWHE_DETECT, args);
}

}  // namespace

TEST_CASE("detect: bad invocations exit 2 with one line naming the problem", "[detector][cli]") {
  const fs::path dir = rwhe_test::TempDir("detect_bad");
  WriteText(dir / "board.yaml",
            "board: {type: charuco, squares: [7, 5], square_size: 0.04, "
            "marker_size: 0.03, dictionary: DICT_5X5_100}\n");
  const std::string board = (dir / "board.yaml").string();
  cv::imwrite((dir / "a.png").string(), cv::Mat(60, 80, CV_8UC1, cv::Scalar(128)));
  const std::string image = (dir / "a.png").string();

  rwhe_test::ToolRun r = RunDetect("");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("--board"));
  CHECK(rwhe_test::CountLines(r.err) == 1);

  r = RunDetect("--board /nonexistent/board.yaml " + image);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("/nonexistent/board.yaml"));
  CHECK(rwhe_test::CountLines(r.err) == 1);

  r = RunDetect("--board " + board);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("no images"));

  r = RunDetect("--board " + board + " " + (dir / "missing.png").string());
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("missing.png"));
  CHECK(rwhe_test::CountLines(r.err) == 1);

  r = RunDetect("--board " + board + " --detector chessboard " + image);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("--detector chessboard cannot read board.type 'charuco'"));
  CHECK(rwhe_test::CountLines(r.err) == 1);

  r = RunDetect("--board " + board + " --detector nosuch " + image);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("unknown detector 'nosuch'"));

  r = RunDetect("--board " + board + " --dataset x.yaml " + image);
  CHECK(r.code == 2);
  CHECK(rwhe_test::CountLines(r.err) == 1);

  WriteText(dir / "bad.yaml",
            "board: {type: apriltag, family: tag99h1, tags: [1, 1], tag_size: 0.1}\n");
  r = RunDetect("--board " + (dir / "bad.yaml").string() + " " + image);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("board.family"));
  CHECK(rwhe_test::CountLines(r.err) == 1);

  r = RunDetect("--bogus");
  CHECK(r.code == 2);
  fs::remove_all(dir);
}

TEST_CASE("detect: JSON per image and overlays", "[detector][cli]") {
  const fs::path dir = rwhe_test::TempDir("detect_json");
  const BoardSpec b = TagBoard("tag36h11", 2, 2);
  WriteText(dir / "board.yaml",
            "board:\n  type: apriltag\n  tags: [2, 2]\n  tag_size: " + std::to_string(b.tag_size) +
                "\n  tag_spacing: " + std::to_string(b.tag_spacing) + "\n");
  const Vec3 centre(0.5 * (b.tag_size + b.tag_spacing + b.tag_size),
                    0.5 * (b.tag_size + b.tag_spacing + b.tag_size), 0);
  const Scene scene = ViewOf(centre, 0.5, 20);
  cv::imwrite((dir / "tags.png").string(), RenderView(AprilTagFlat(b, 40), scene.H, RenderSpec()));
  cv::imwrite((dir / "blank.png").string(), cv::Mat(120, 160, CV_8UC1, cv::Scalar(200)));

  const rwhe_test::ToolRun r =
      RunDetect("--board " + (dir / "board.yaml").string() + " --json " +
                (dir / "out.json").string() + " --overlay " + (dir / "ov").string() + " " +
                (dir / "tags.png").string() + " " + (dir / "blank.png").string());
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(r.err.empty());
  CHECK_THAT(r.out, Catch::Contains("tags.png: 16 corners"));
  CHECK_THAT(r.out, Catch::Contains("blank.png: not found"));

  const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile((dir / "out.json").string()));
  CHECK(j["detector"] == "apriltag");
  REQUIRE(j["images"].size() == 2);
  const auto& tags = j["images"][0];
  CHECK(tags["image"] == (dir / "tags.png").string());
  CHECK(tags["detected"] == true);
  CHECK(tags["reason"] == "");
  REQUIRE(tags["corners"].size() == 16);
  for (const auto& c : tags["corners"]) {
    REQUIRE(c["id"].is_number_integer());
    REQUIRE(c["px"].size() == 2);
    REQUIRE(c["target"].size() == 3);
    const int id = c["id"];
    const Vec3 t(c["target"][0], c["target"][1], c["target"][2]);
    CHECK((t - b.CornerPoint(id)).norm() < 1e-9);
    const Vec2 px(c["px"][0], c["px"][1]);
    CHECK((px - Apply(scene.H, t)).norm() < 0.3);
  }
  const auto& blank = j["images"][1];
  CHECK(blank["detected"] == false);
  CHECK(blank["reason"] == "no tag36h11 tags found");
  CHECK(blank["corners"].empty());
  CHECK(fs::exists(dir / "ov" / "tags_corners.png"));
  CHECK(fs::exists(dir / "ov" / "blank_corners.png"));
  const cv::Mat ov = cv::imread((dir / "ov" / "tags_corners.png").string());
  CHECK(ov.channels() == 3);
  CHECK(ov.cols == 1280);
  fs::remove_all(dir);
}

TEST_CASE("detect: a dataset's own images", "[detector][cli][shared][kuka_3]") {
  if (!rwhe_test::RequireShared("kuka_3")) return;
  const fs::path dir = rwhe_test::TempDir("detect_kuka3");
  const rwhe_test::ToolRun r = RunDetect("--dataset " + rwhe_test::SharedDataset("kuka_3") +
                                         " --json " + (dir / "k.json").string());
  REQUIRE(r.code == 0);
  const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile((dir / "k.json").string()));
  CHECK(j["detector"] == "charuco");
  REQUIRE(j["images"].size() == 29);
  for (const auto& im : j["images"]) {
    INFO(im["image"]);
    CHECK(im["detected"] == true);
    CHECK(im["corners"].size() == 88);
  }
  fs::remove_all(dir);
}
