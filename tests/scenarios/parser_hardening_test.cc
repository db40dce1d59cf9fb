// The parsers of user files against hostile or mistyped input, across the
// manifest, board, camera, pose and image readers: unknown and duplicate
// keys, sizes that overflow, images that are folders, devices or cut short,
// non-finite numbers, and the fuzzers' findings. Every case is one
// rwhe::InputError naming the file, the field and the fix. (Cases of one
// reader alone are in its own test file: board_test, board_file_test,
// camera_file_test, image_file_test.)
#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "rwhe/camera_file.h"
#include "rwhe/dataset.h"
#include "rwhe/image_file.h"
#include "rwhe/pipeline.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;
using rwhe_test::WriteText;

namespace {

// A folder with 3 identity poses (poses.txt), three 80x60 grey PNGs
// (a.png, b.png, c.png) and a ROS camera file (camera.yaml), and the
// manifest `text` as dataset.yaml. Returns the manifest's path.
std::string Manifest(const fs::path& dir, const std::string& text) {
  std::string poses;
  for (int i = 0; i < 3; ++i) poses += rwhe_test::PoseLine(Rigid::Identity());
  WriteText(dir / "poses.txt", poses);
  WriteText(dir / "cam.txt", poses);
  const cv::Mat blank(60, 80, CV_8UC1, cv::Scalar(128));
  for (const char* name : {"a.png", "b.png", "c.png"}) cv::imwrite((dir / name).string(), blank);
  WriteText(dir / "camera.yaml",
            "image_width: 80\nimage_height: 60\ncamera_matrix: {rows: 3, cols: 3, data: [100, 0, "
            "40, 0, 100, 30, 0, 0, 1]}\n");
  WriteText(dir / "dataset.yaml", text);
  return (dir / "dataset.yaml").string();
}

const std::string kImages =
    "images: [a.png, b.png, c.png]\nimage_size: [80, 60]\n"
    "robot_poses: {file: poses.txt, format: matrix4x4_rowmajor, frame: base_from_tool, units: "
    "m}\n";
const std::string kChessboard =
    "board: {type: chessboard, inner_corners: [9, 6], square_size: 0.03}\n";
const std::string kIdentity = "[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]";

std::string Board(const std::string& fields) { return "board: {" + fields + "}\n"; }

}  // namespace

// ---------------------------------------------------------------- 1. unknown keys

TEST_CASE("manifest: an unknown key at the top level is refused with the nearest known key",
          "[parser_hardening][dataset]") {
  const fs::path dir = rwhe_test::TempDir("hard_unknown_top");
  // 'setpu: eye_to_hand' was ignored: the data were silently taken as eye-in-hand.
  std::string m = Manifest(dir, "setpu: eye_to_hand\n" + kImages + kChessboard);
  CHECK_INPUT_ERROR(LoadDataset(m), "dataset.yaml:1: unknown key 'setpu' (did you mean 'setup'?)");
  m = Manifest(dir, kImages + kChessboard + "ground_thruth: null\n");
  CHECK_INPUT_ERROR(LoadDataset(m), "dataset.yaml:", "unknown key 'ground_thruth'",
                    "did you mean 'ground_truth'?");
  m = Manifest(dir, kImages + kChessboard + "imagesize: [80, 60]\n");
  CHECK_INPUT_ERROR(LoadDataset(m), "did you mean 'image_size'?");
  // Nothing close: the known keys are listed.
  m = Manifest(dir, kImages + kChessboard + "colour: blue\n");
  CHECK_INPUT_ERROR(LoadDataset(m), "dataset.yaml:", "unknown key 'colour'",
                    "known keys:", "'setup'", "'notes'");
  // A key that is not a plain name.
  m = Manifest(dir, kImages + kChessboard + "? [a, b]\n: 1\n");
  CHECK_INPUT_ERROR(LoadDataset(m), "dataset.yaml:", "a key must be a plain name");
  fs::remove_all(dir);
}

TEST_CASE("manifest: unknown keys in every block are refused with the nearest known key",
          "[parser_hardening][dataset]") {
  const fs::path dir = rwhe_test::TempDir("hard_unknown_blocks");
  std::string m =
      Manifest(dir, kImages + Board("type: chessboard, inner_corners: [9, 6], sqare_size: 0.03"));
  // Before: "field 'board.square_size': missing (required)".
  CHECK_INPUT_ERROR(LoadDataset(m), "dataset.yaml:",
                    "unknown key 'board.sqare_size' (did you mean 'board.square_size'?)");
  m = Manifest(dir, kImages + Board("typ: chessboard, inner_corners: [9, 6], square_size: 0.03"));
  CHECK_INPUT_ERROR(LoadDataset(m), "unknown key 'board.typ' (did you mean 'board.type'?)");
  m = Manifest(dir, kImages + Board("type: chessboard, inner_corners: [9, 6], square_size: 0.03, "
                                    "marker_size: 0.02"));
  CHECK_INPUT_ERROR(LoadDataset(m), "unknown key 'board.marker_size'", "a key of 'charuco'",
                    "not of chessboard boards", "'inner_corners'");
  m = Manifest(dir, kImages + Board("type: apriltag, tags: [2, 2], tag_size: 0.05, "
                                    "tag_spacing: 0.01, firstid: 3"));
  CHECK_INPUT_ERROR(LoadDataset(m), "did you mean 'board.first_id'?");
  m = Manifest(dir,
               "images: [a.png, b.png, c.png]\nimage_size: [80, 60]\n"
               "robot_poses: {file: poses.txt, frame: base_from_tool, unit: m}\n" +
                   kChessboard);
  CHECK_INPUT_ERROR(LoadDataset(m),
                    "unknown key 'robot_poses.unit' (did you mean "
                    "'robot_poses.units'?)");
  m = Manifest(dir,
               "robot_poses: {file: poses.txt, frame: base_from_tool, units: m}\n"
               "camera_poses: {file: cam.txt, frmae: cam_from_target, units: m}\n");
  CHECK_INPUT_ERROR(LoadDataset(m), "did you mean 'camera_poses.frame'?");
  m = Manifest(dir,
               kImages + kChessboard +
                   "camera: {K: [[100, 0, 40], [0, 100, 30], [0, 0, 1]], dst: [0, 0, 0, 0]}\n");
  CHECK_INPUT_ERROR(LoadDataset(m), "unknown key 'camera.dst' (did you mean 'camera.dist'?)");
  m = Manifest(dir, kImages + kChessboard + "ground_truth: {tool_from_cm: " + kIdentity +
                        ", base_from_target: " + kIdentity + "}\n");
  CHECK_INPUT_ERROR(LoadDataset(m), "did you mean 'ground_truth.tool_from_cam'?");
  // The other setup's names say so.
  m = Manifest(dir, "setup: eye_to_hand\n" + kImages + kChessboard +
                        "ground_truth: {tool_from_cam: " + kIdentity +
                        ", base_from_target: " + kIdentity + "}\n");
  CHECK_INPUT_ERROR(LoadDataset(m), "unknown key 'ground_truth.tool_from_cam'",
                    "the eye_in_hand name", "'base_from_cam' and 'tool_from_target'");
  fs::remove_all(dir);
}

TEST_CASE("manifest: informative keys and notes are accepted, and shipped manifests load",
          "[parser_hardening][dataset]") {
  const fs::path dir = rwhe_test::TempDir("hard_known");
  const std::string m =
      Manifest(dir, "name: x\nsource: s\nkind: k\nimage_note: grey\nlens_focal_length_mm: 12\n" +
                        kImages + kChessboard +
                        "camera_truth: {K: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], whatever: 1}\n"
                        "generator: {seed: 1}\nnotes: {operator: me, date: 2026-01-01}\n"
                        "camera: {file: camera.yaml}\nground_truth: null\n");
  CHECK_NOTHROW(LoadDataset(m));
  for (const fs::directory_entry& e :
       fs::directory_iterator(fs::path(RWHE_SOURCE_DIR) / "datasets")) {
    if (!fs::exists(e.path() / "dataset.yaml")) continue;
    INFO(e.path());
    CHECK_NOTHROW(LoadDataset((e.path() / "dataset.yaml").string()));
  }
  for (const char* name : {"kuka_1", "kuka_3", "CS_synthetic_1", "CS_synthetic_3"}) {
    if (!rwhe_test::RequireShared(name)) continue;
    INFO(name);
    CHECK_NOTHROW(LoadDataset(rwhe_test::SharedDataset(name)));
  }
  fs::remove_all(dir);
}

// ---------------------------------------------------------------- 2. duplicate keys

TEST_CASE("duplicate keys are refused with both lines", "[parser_hardening][dataset]") {
  const fs::path dir = rwhe_test::TempDir("hard_duplicates");
  // yaml-cpp 0.7 keeps the first silently: the ground truth of line 3 was used.
  std::string m = Manifest(dir,
                           "name: d\nimage_size: [80, 60]\nground_truth: null\n"
                           "images: [a.png, b.png, c.png]\n"
                           "robot_poses: {file: poses.txt, frame: base_from_tool, units: m}\n" +
                               kChessboard + "\n\n\nground_truth: {}\n");
  CHECK_INPUT_ERROR(LoadDataset(m), "dataset.yaml: duplicate key 'ground_truth' (lines 3 and 10)",
                    "remove or rename one");
  m = Manifest(dir, kImages +
                        "board:\n  type: chessboard\n  inner_corners: [9, 6]\n"
                        "  square_size: 0.03\n  square_size: 0.3\n");
  CHECK_INPUT_ERROR(LoadDataset(m), "duplicate key 'board.square_size' (lines 7 and 8)");
  // In a list, and through an alias (visited once).
  m = Manifest(dir, kImages + kChessboard + "notes: &n [{a: 1, a: 2}]\ngenerator: *n\n");
  CHECK_INPUT_ERROR(LoadDataset(m), "duplicate key 'notes[0].a' (lines 5 and 5)");

  const std::string board = (dir / "board.yaml").string();
  WriteText(board, kChessboard + kChessboard);
  CHECK_INPUT_ERROR(LoadBoardFile(board), "board.yaml: duplicate key 'board' (lines 1 and 2)");

  const std::string cam = (dir / "cam.yaml").string();
  WriteText(cam,
            "image_width: 640\nimage_height: 480\nimage_width: 320\ncamera_matrix: {rows: 3, "
            "cols: 3, data: [600, 0, 320, 0, 600, 240, 0, 0, 1]}\n");
  CHECK_INPUT_ERROR(ReadCameraFile(cam), "cam.yaml", "duplicate key 'image_width' (lines 1 and 3)");
  WriteText(cam,
            "%YAML:1.0\ncamera_matrix: [600, 0, 320, 0, 600, 240, 0, 0, 1]\n"
            "camera_matrix: [700, 0, 320, 0, 700, 240, 0, 0, 1]\n");
  CHECK_INPUT_ERROR(ReadCameraFile(cam), "cam.yaml", "duplicate key 'camera_matrix'");
  const std::string visp = (dir / "cam.xml").string();
  WriteText(visp,
            "<root><camera><name>c</name><model><type>perspectiveProjWithoutDistortion</type>"
            "\n<px>600</px>\n<px>700</px><py>600</py><u0>320</u0><v0>240</v0></model>"
            "</camera></root>\n");
  CHECK_INPUT_ERROR(ReadCameraFile(visp), "cam.xml", "camera/model/px",
                    "given twice (lines 2 and 3)");
  fs::remove_all(dir);
}

// ---------------------------------------------------------------- 3. sizes

TEST_CASE("board sizes are counted in 64 bits and limited", "[parser_hardening][board]") {
  const fs::path dir = rwhe_test::TempDir("hard_sizes");
  // Before: accepted, and cols * rows overflowed int (UBSan: signed overflow).
  std::string m = Manifest(
      dir,
      kImages + Board("type: chessboard, inner_corners: [1000000, 1000000], square_size: 0.03"));
  CHECK_INPUT_ERROR(LoadDataset(m), "field 'board.inner_corners'", "1000000000000 inner corners",
                    "at most 100000");
  m = Manifest(dir, kImages + Board("type: apriltag, tags: [46341, 46341], tag_size: 0.05"));
  CHECK_INPUT_ERROR(LoadDataset(m), "field 'board.tags'", "2147488281 tags", "at most 100000");
  m = Manifest(dir, kImages + Board("type: charuco, squares: [100001, 3], square_size: 0.04, "
                                    "marker_size: 0.03, dictionary: DICT_5X5_100"));
  CHECK_INPUT_ERROR(LoadDataset(m), "field 'board.squares'", "at most 100000");
  BoardSpec big = rwhe_test::TestBoard("chessboard");
  big.cols = big.rows = 1000000;
  CHECK_THAT(big.Check(), Catch::StartsWith("board.inner_corners: [1000000, 1000000] is"));
  big = rwhe_test::TestBoard("apriltag");
  big.cols = big.rows = 46341;
  CHECK_THAT(big.Check(), Catch::Contains("at most 100000"));
  CHECK_THAT(big.Describe(), Catch::Contains("ids 0..2147488280"));

  // Sizes in metres, 0.1 mm .. 10 m.
  for (const char* bad : {"1e-300", "0.00001", "1e300"}) {
    INFO(bad);
    m = Manifest(dir, kImages + Board(std::string("type: chessboard, inner_corners: [9, 6], "
                                                  "square_size: ") +
                                      bad));
    CHECK_INPUT_ERROR(LoadDataset(m), "field 'board.square_size'",
                      "0.0001 <= s <= 10, i.e. 0.1 mm to 10 m");
  }
  m = Manifest(dir, kImages + Board("type: chessboard, inner_corners: [9, 6], square_size: 30"));
  CHECK_INPUT_ERROR(LoadDataset(m), "board.square_size", "30 mm is 0.03");
  m = Manifest(dir, kImages + Board("type: charuco, squares: [7, 5], square_size: 0.04, "
                                    "marker_size: 1e-9, dictionary: DICT_5X5_100"));
  CHECK_INPUT_ERROR(LoadDataset(m), "board.marker_size", "0.1 mm to 10 m");
  m = Manifest(dir, kImages + Board("type: apriltag, tags: [1, 1], tag_size: 1e-200"));
  CHECK_INPUT_ERROR(LoadDataset(m), "board.tag_size", "0.1 mm to 10 m");
  m = Manifest(dir,
               "images: [a.png, b.png, c.png]\nimage_size: [100000, 100000]\n"
               "robot_poses: {file: poses.txt, frame: base_from_tool, units: m}\n" +
                   kChessboard);
  CHECK_INPUT_ERROR(LoadDataset(m), "field 'image_size'", "limit of 150 megapixels");
  fs::remove_all(dir);
}

// ---------------------------------------------------------------- 4. images

TEST_CASE("images: folders, devices, empty, tiny and cut-short files name the file",
          "[parser_hardening][image]") {
  const fs::path dir = rwhe_test::TempDir("hard_bad_images");
  const cv::Mat img(60, 80, CV_8UC1, cv::Scalar(90));
  fs::create_directories(dir / "folder.png");
  CHECK_INPUT_ERROR(ReadGrayImage((dir / "folder.png").string(), 80, 60, "m", "replace it"),
                    "folder.png: cannot read the image: it is a folder", "replace it");
  CHECK_INPUT_ERROR(ReadGrayImage("/dev/zero", 80, 60, "m", ""),
                    "/dev/zero: cannot read the image: not a regular file");
  CHECK_INPUT_ERROR(ReadGrayImage((dir / "none.png").string(), 80, 60, "m", ""),
                    "none.png: cannot read the image: no such file");
  WriteText(dir / "empty.png", "");
  CHECK_INPUT_ERROR(ReadGrayImage((dir / "empty.png").string(), 80, 60, "m", ""),
                    "empty.png: cannot read the image: the file is empty");
  cv::imwrite((dir / "one.png").string(), cv::Mat(1, 1, CV_8UC1, cv::Scalar(0)));
  CHECK_INPUT_ERROR(ReadGrayImage((dir / "one.png").string(), 80, 60, "m", ""),
                    "one.png: image is 1x1 (from its PNG header) but image_size in m says 80x60");
  WriteText(dir / "text.png", "this is not a png");
  CHECK_INPUT_ERROR(ReadGrayImage((dir / "text.png").string(), 80, 60, "m", ""),
                    "text.png: cannot read the image: not an image file OpenCV can read");
  // Cut short: PNG and JPEG (libjpeg would fill the rest with grey).
  cv::Mat noise(60, 80, CV_8UC1);
  cv::randu(noise, 0, 255);
  for (const char* ext : {".png", ".jpg"}) {
    INFO(ext);
    const std::string file = (dir / (std::string("cut") + ext)).string();
    cv::imwrite(file, noise);
    const std::string bytes = rwhe_test::ReadFile(file);
    WriteText(file, bytes.substr(0, bytes.size() / 2));
    CHECK_INPUT_ERROR(ReadGrayImage(file, 80, 60, "m", ""), std::string("cut") + ext,
                      std::string("cannot read the image"), std::string("cut short"));
  }

  // In a manifest: a folder or a device in 'images' is said to be one (before: "not found").
  const std::string m = Manifest(dir,
                                 "images: [a.png, folder.png, c.png]\nimage_size: [80, 60]\n"
                                 "robot_poses: {file: poses.txt, frame: base_from_tool, "
                                 "units: m}\n" +
                                     kChessboard);
  CHECK_INPUT_ERROR(LoadDataset(m), "field 'images[1]'", "folder.png is a folder, not an image");
  const std::string dev = Manifest(dir,
                                   "images: [a.png, /dev/zero, c.png]\nimage_size: [80, 60]\n"
                                   "robot_poses: {file: poses.txt, frame: base_from_tool, "
                                   "units: m}\n" +
                                       kChessboard);
  CHECK_INPUT_ERROR(LoadDataset(dev), "field 'images[1]'", "/dev/zero is not a regular file");
  // Through the detection stage: the header check, with the manifest's fix.
  Manifest(dir, kImages + kChessboard);
  cv::imwrite((dir / "b.png").string(), cv::Mat(1, 1, CV_8UC1, cv::Scalar(0)));
  const Dataset d2 = LoadDataset((dir / "dataset.yaml").string());
  CHECK_INPUT_ERROR(PrepareProblem(d2, PrepareOptions()),
                    "b.png: image is 1x1 (from its PNG header) but image_size in");
  fs::remove_all(dir);
}

// ---------------------------------------------------------------- 5. NaN and infinity

TEST_CASE("NaN and infinity are refused in every numeric field, naming it",
          "[parser_hardening][dataset]") {
  const fs::path dir = rwhe_test::TempDir("hard_nan");
  std::string m = Manifest(dir,
                           "images: [a.png, b.png, c.png]\nimage_size: [.inf, 60]\n"
                           "robot_poses: {file: poses.txt, frame: base_from_tool, units: m}\n" +
                               kChessboard);
  CHECK_INPUT_ERROR(LoadDataset(m), "field 'image_size[0]'", "finite number");
  m = Manifest(dir, kImages + Board("type: chessboard, inner_corners: [9, 6], square_size: .nan"));
  CHECK_INPUT_ERROR(LoadDataset(m), "field 'board.square_size'", "finite number");
  m = Manifest(dir,
               kImages + kChessboard + "camera: {K: [[100, 0, 40], [0, nan, 30], [0, 0, 1]]}\n");
  CHECK_INPUT_ERROR(LoadDataset(m), "field 'camera.K[1]'", "finite number");
  m = Manifest(dir, kImages + kChessboard + "ground_truth: {tool_from_cam: " + kIdentity +
                        ", base_from_target: [[1, 0, 0, -.inf], [0, 1, 0, 0], [0, 0, 1, 0], "
                        "[0, 0, 0, 1]]}\n");
  CHECK_INPUT_ERROR(LoadDataset(m), "field 'ground_truth.base_from_target[0]'", "finite number");
  const std::string poses = (dir / "p.txt").string();
  WriteText(poses, "0.1 0.2 inf 0 0 0 1\n");
  CHECK_INPUT_ERROR(ReadPoseFile(poses, PoseFormat::kXyzQuatXyzw, "m"),
                    "p.txt:1:", "not a finite number");
  WriteText(poses, "0.1 0.2 0.3 0 0 1e999\n");
  CHECK_INPUT_ERROR(ReadPoseFile(poses, PoseFormat::kXyzRotvec, "m"),
                    "p.txt:1:", "not a finite number");
  const std::string cam = (dir / "cam.yaml").string();
  WriteText(cam,
            "image_width: 640\nimage_height: 480\ncamera_matrix: {rows: 3, cols: 3, data: "
            "[600, 0, .nan, 0, 600, 240, 0, 0, 1]}\n");
  CHECK_INPUT_ERROR(ReadCameraFile(cam), "cam.yaml", "camera_matrix.data[2]", "finite");
  WriteText(cam,
            "%YAML:1.0\ncamera_matrix: !!opencv-matrix {rows: 3, cols: 3, dt: d, data: "
            "[600, 0, 320, 0, 600, 240, 0, 0, 1]}\ndistortion_coefficients: !!opencv-matrix "
            "{rows: 1, cols: 4, dt: d, data: [.inf, 0, 0, 0]}\n");
  CHECK_INPUT_ERROR(ReadCameraFile(cam), "cam.yaml", "distortion_coefficients", "finite");
  fs::remove_all(dir);
}

// ---------------------------------------------------------------- 6. fuzz findings

TEST_CASE("fuzz findings: each one a clear InputError now", "[parser_hardening][fuzz]") {
  const fs::path dir = rwhe_test::TempDir("hard_fuzz");
  // fuzz_camera_file: a FileStorage document that is a list made
  // cv::FileStorage::operator[] throw cv::Exception (isMap() assertion).
  const std::string cam = (dir / "cam.yaml").string();
  WriteText(cam, "%YAML:1.0\n- 1\n- 2\n");
  CHECK_INPUT_ERROR(ReadCameraFile(cam), "cam.yaml", "expected keys at the top level");
  // A pose file that is a device was read for ever; a folder read as empty.
  CHECK_INPUT_ERROR(ReadPoseFile("/dev/zero", "m"), "/dev/zero", "not a regular file");
  CHECK_INPUT_ERROR(ReadPoseFile(dir.string(), "m"), "is a folder, not a pose file");
  fs::remove_all(dir);
}

TEST_CASE("fuzz findings: the corpus's finding_* inputs give an InputError",
          "[parser_hardening][fuzz]") {
  const fs::path corpus = fs::path(RWHE_SOURCE_DIR) / "tests" / "fuzz" / "corpus";
  const fs::path dir = rwhe_test::TempDir("hard_fuzz_corpus");
  int found = 0;
  for (const char* target :
       {"fuzz_manifest", "fuzz_pose_file", "fuzz_board_file", "fuzz_camera_file"}) {
    for (const fs::directory_entry& e : fs::directory_iterator(corpus / target)) {
      if (e.path().filename().string().rfind("finding_", 0) != 0) continue;
      INFO(e.path());
      ++found;
      const std::string text = rwhe_test::ReadFile(e.path().string());
      const std::string target_name = target;
      if (target_name == "fuzz_manifest") {
        CHECK_THROWS_AS(LoadDataset(Manifest(dir, text)), InputError);
      } else if (target_name == "fuzz_pose_file") {
        WriteText(dir / "p.txt", text);
        for (PoseFormat f : PoseFormats()) {
          CHECK_THROWS_AS(ReadPoseFile((dir / "p.txt").string(), f, "m"), InputError);
        }
      } else if (target_name == "fuzz_board_file") {
        WriteText(dir / "b.yaml", text);
        CHECK_THROWS_AS(LoadBoardFile((dir / "b.yaml").string()), InputError);
      } else {
        WriteText(dir / "c.yaml", text);
        CHECK_THROWS_AS(ReadCameraFile((dir / "c.yaml").string()), InputError);
      }
    }
  }
  CHECK(found >= 3);
  fs::remove_all(dir);
}
