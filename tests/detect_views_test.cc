// DetectBoards (rwhe/detect_views.h) on the shipped datasets/sim_chessboard:
// detection that fails fast and explains itself, and the same views in the
// same order on any number of threads.
#include "rwhe/detect_views.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <regex>

#include "rwhe/dataset.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;

namespace {

using rwhe_test::CopyShipped;

}  // namespace

TEST_CASE("DetectBoards: a wrong chessboard size stops after three images, naming the size seen",
          "[pipeline][detector]") {
  const fs::path dir = CopyShipped("wrongsize", [](std::string s) {
    return std::regex_replace(s, std::regex("inner_corners: \\[9, 6\\]"), "inner_corners: [8, 6]");
  });
  const Dataset d = LoadDataset((dir / "dataset.yaml").string());
  REQUIRE(d.board->cols == 8);
  CHECK_INPUT_ERROR(DetectBoards(d, DetectOptions()), "no board in the first 3 images", "9 x 6",
                    "board.inner_corners", "dataset.yaml");
  fs::remove_all(dir);
}

TEST_CASE("DetectBoards: too few boards found gives the detector's reasons per image",
          "[pipeline][detector]") {
  const fs::path dir = CopyShipped("fewboards");
  Dataset d = LoadDataset((dir / "dataset.yaml").string());
  const cv::Mat blank(d.image_height, d.image_width, CV_8UC1, cv::Scalar(90));
  for (size_t i = 0; i + 2 < d.NumViews(); ++i) cv::imwrite(d.image_files[i], blank);
  DetectOptions o;
  o.fail_fast_after = 0;  // the summary at the end, not the early stop
  CHECK_INPUT_ERROR(DetectBoards(d, o), "found in only 2 of 12 images",
                    "The detector said: 10 images", "not found");
  fs::remove_all(dir);
}

TEST_CASE("DetectBoards: the same views in the same order on 1 and 2 threads",
          "[prepare][detect]") {
  for (const std::string name : {"sim_chessboard", "sim_charuco", "sim_apriltag"}) {
    INFO(name);
    const Dataset d =
        LoadDataset((fs::path(RWHE_SOURCE_DIR) / "datasets" / name / "dataset.yaml").string());
    DetectOptions one, two;
    one.threads = 1;
    two.threads = 2;
    const DetectionResult a = DetectBoards(d, one);
    const DetectionResult b = DetectBoards(d, two);
    REQUIRE(a.views.size() == b.views.size());
    REQUIRE(a.dropped.size() == b.dropped.size());
    for (size_t k = 0; k < a.views.size(); ++k) {
      CHECK(a.views[k].index == b.views[k].index);
      CHECK(a.views[k].ids == b.views[k].ids);
      REQUIRE(a.views[k].raw_pixels.size() == b.views[k].raw_pixels.size());
      for (size_t c = 0; c < a.views[k].raw_pixels.size(); ++c) {
        CHECK(a.views[k].raw_pixels[c] == b.views[k].raw_pixels[c]);  // bit for bit
      }
    }
  }
}

TEST_CASE("DetectBoards: on 2 threads an unreadable image is reported in input order",
          "[prepare][detect][errors]") {
  const fs::path dir = CopyShipped("detect_order");
  const Dataset d = LoadDataset((dir / "dataset.yaml").string());
  REQUIRE(d.image_files.size() >= 6);
  std::ofstream(d.image_files[5], std::ios::trunc) << "not a png";
  std::ofstream(d.image_files[4], std::ios::trunc) << "not a png either";
  DetectOptions o;
  o.threads = 2;
  const std::string fifth = fs::path(d.image_files[4]).filename().string();
  CHECK_INPUT_ERROR(DetectBoards(d, o), fifth, std::string("cannot read the image"));
  fs::remove_all(dir);
}
