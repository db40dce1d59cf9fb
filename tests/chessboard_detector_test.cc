// The chessboard frontend (plugins/detectors/chessboard/chessboard_detector.cc
// with its grid pre-check, chessboard_grid.cc): ExplainMiss, what the image
// shows when Detect finds no board, and the grid pre-check (a board of another size is
// turned down without cv::findChessboardCorners' slow search), which must
// leave every detection of the right size as it was.
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "rwhe/detector.h"
#include "test_util.h"

using namespace rwhe;

namespace {

using rwhe_test::Contains;
using rwhe_test::kDatasets;
using rwhe_test::Read;

BoardSpec Chessboard(int cols, int rows) {
  BoardSpec b;
  b.type = rwhe::BoardType::kChessboard;
  b.cols = cols;
  b.rows = rows;
  b.square_size = 0.03;
  return b;
}

}  // namespace

TEST_CASE("chessboard ExplainMiss names the shipped boards' 9 x 6", "[detector]") {
  const auto detector = DetectorRegistry().Create("chessboard");
  for (const std::string name : {"sim_chessboard", "sim_eye_to_hand"}) {
    const Dataset d = LoadDataset(kDatasets + name + "/dataset.yaml");
    REQUIRE(d.image_files.size() >= 10);
    for (const std::string& file : d.image_files) {
      const cv::Mat img = Read(file);
      INFO(file);
      const std::string squares = detector->ExplainMiss(img, Chessboard(10, 7));
      CHECK(Contains(squares, "shows a chessboard of 9 x 6 (or 6 x 9) inner corners, not 10 x 7"));
      CHECK(Contains(squares, "10 x 7 is its number of squares"));
      CHECK(Contains(detector->ExplainMiss(img, Chessboard(8, 6)), "9 x 6 (or 6 x 9)"));
      // The manifest's order is kept: the short side first when it gives it first.
      CHECK(Contains(detector->ExplainMiss(img, Chessboard(5, 9)), "6 x 9 (or 9 x 6)"));
      CHECK(Contains(detector->ExplainMiss(img, Chessboard(9, 6)), "as board.inner_corners says"));
    }
  }
}

TEST_CASE("chessboard ExplainMiss names kuka_1's 28 x 17", "[detector][shared]") {
  if (!rwhe_test::RequireShared("kuka_1")) return;
  const Dataset d = LoadDataset(rwhe_test::SharedDataset("kuka_1"));
  const auto detector = DetectorRegistry().Create("chessboard");
  // 01: upright; 16: turned by about 15 degrees; 30: the last view.
  for (const size_t i : {size_t{0}, size_t{15}, d.image_files.size() - 1}) {
    const cv::Mat img = Read(d.image_files[i]);
    INFO(d.image_files[i]);
    const std::string hint = detector->ExplainMiss(img, Chessboard(27, 17));
    CHECK(Contains(hint, "shows a chessboard of 28 x 17 (or 17 x 28) inner corners, not 27 x 17"));
    CHECK(Contains(detector->ExplainMiss(img, Chessboard(9, 6)), "28 x 17"));
    CHECK(Contains(detector->ExplainMiss(img, Chessboard(17, 27)), "17 x 28 (or 28 x 17)"));
  }
}

TEST_CASE("chessboard ExplainMiss says nothing without a chessboard", "[detector]") {
  const auto detector = DetectorRegistry().Create("chessboard");
  const BoardSpec board = Chessboard(9, 6);
  CHECK(detector->ExplainMiss(cv::Mat(1208, 1928, CV_8UC1, cv::Scalar(128)), board).empty());
  CHECK(detector->ExplainMiss(cv::Mat(), board).empty());
  cv::Mat noise(768, 1024, CV_8UC1);
  cv::randu(noise, 0, 256);
  CHECK(detector->ExplainMiss(noise, board).empty());
  // AprilTag grids are no chessboard.
  const Dataset tags = LoadDataset(kDatasets + "sim_apriltag/dataset.yaml");
  for (const std::string& file : tags.image_files) {
    INFO(file);
    CHECK(detector->ExplainMiss(Read(file), board).empty());
  }
  // ChArUco boards: "" or a hint that names ChArUco, never a chessboard size.
  const Dataset charuco = LoadDataset(kDatasets + "sim_charuco/dataset.yaml");
  for (const std::string& file : charuco.image_files) {
    const std::string hint = detector->ExplainMiss(Read(file), board);
    INFO(file << ": " << hint);
    CHECK((hint.empty() || Contains(hint, "ChArUco board of")));
    CHECK(!Contains(hint, "inner corners"));
  }
}

TEST_CASE("chessboard ExplainMiss on kuka_3's ChArUco board", "[detector][shared]") {
  if (!rwhe_test::RequireShared("kuka_3")) return;
  const Dataset d = LoadDataset(rwhe_test::SharedDataset("kuka_3"));
  const auto detector = DetectorRegistry().Create("chessboard");
  for (size_t i = 0; i < d.image_files.size(); i += 7) {
    const std::string hint = detector->ExplainMiss(Read(d.image_files[i]), Chessboard(9, 6));
    INFO(d.image_files[i] << ": " << hint);
    CHECK((hint.empty() || Contains(hint, "ChArUco board of 12 x 9 (or 9 x 12) squares")));
  }
}

// The pre-check turns a board of another size down at once, with the hint.
TEST_CASE("chessboard Detect turns another size down with the hint", "[detector]") {
  const auto detector = DetectorRegistry().Create("chessboard");
  const Dataset d = LoadDataset(kDatasets + "sim_chessboard/dataset.yaml");
  const Detection det = detector->Detect(Read(d.image_files[0]), Chessboard(10, 7), {});
  CHECK(!det.found);
  CHECK(Contains(det.reason,
                 "chessboard with 10x7 inner corners not found: the image shows a "
                 "chessboard of 9 x 6 (or 6 x 9) inner corners"));
}

// Every shipped view of the right size is found exactly where
// cv::findChessboardCorners alone (the detector's first step) finds it.
TEST_CASE("chessboard pre-check keeps every right-size detection", "[detector]") {
  const auto detector = DetectorRegistry().Create("chessboard");
  for (const std::string name : {"sim_chessboard", "sim_eye_to_hand"}) {
    const Dataset d = LoadDataset(kDatasets + name + "/dataset.yaml");
    const BoardSpec& board = *d.board;
    for (const std::string& file : d.image_files) {
      const cv::Mat img = Read(file);
      INFO(file);
      std::vector<cv::Point2f> raw;
      const bool raw_found =
          cv::findChessboardCorners(img, cv::Size(board.cols, board.rows), raw,
                                    cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
      DetectorOptions options;
      options.corner_refinement = DetectorOptions::CornerRefinement::kCornerSubPix;
      const Detection det = detector->Detect(img, board, options);
      REQUIRE(det.found == raw_found);
      CHECK(det.found);
      REQUIRE(det.pixels.size() == raw.size());
      for (size_t k = 0; k < raw.size(); ++k) {
        CHECK(std::hypot(det.pixels[k].x() - raw[k].x, det.pixels[k].y() - raw[k].y) < 1.5);
      }
    }
  }
}
