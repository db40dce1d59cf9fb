// PrepareProblem (prepare.h) on the shipped datasets/sim_chessboard: the
// per-view records and JSON of calibrate; detection, intrinsics and PnP;
// views that drop out with their poses, a flipped detection corrected by the
// motion-consistency check and a misplaced corner rejected (fixture
// detectors that spoil marked images).
#include "rwhe/prepare.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "rwhe/detector.h"
#include "rwhe/pipeline.h"
#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;

namespace {

using rwhe_test::CopyShipped;

const std::string kShipped = std::string(RWHE_SOURCE_DIR) + "/datasets/sim_chessboard/dataset.yaml";

// Images whose first four pixels read 1 2 3 4 are "marked": the fixture
// frontends below misbehave on them only.
bool IsMarked(const cv::Mat& gray) {
  return gray.at<uchar>(0, 0) == 1 && gray.at<uchar>(0, 1) == 2 && gray.at<uchar>(0, 2) == 3 &&
         gray.at<uchar>(0, 3) == 4;
}

void Mark(const std::string& image_file) {
  cv::Mat img = cv::imread(image_file, cv::IMREAD_GRAYSCALE);
  for (int k = 0; k < 4; ++k) img.at<uchar>(0, k) = static_cast<uchar>(k + 1);
  cv::imwrite(image_file, img);
}

// The chessboard frontend, with `spoil` applied to marked images' detections.
template <void (*spoil)(Detection*)>
class MarkedDetector : public Detector {
 public:
  Detection Detect(const cv::Mat& gray, const BoardSpec& board,
                   const DetectorOptions& options) const override {
    Detection d = DetectorRegistry().Create("chessboard")->Detect(gray, board, options);
    if (IsMarked(gray) && d.found) spoil(&d);
    return d;
  }
};

// A detection from the opposite corner: the corner order reversed.
void Flip(Detection* d) { std::reverse(d->pixels.begin(), d->pixels.end()); }
// A detector caught by a wrong edge, with no complaint: corner 20 off by 5 px.
void Shift(Detection* d) { d->pixels[20] += Vec2(3.0, 4.0); }

// Every corner but the first three scattered by 5 to 12 px, no pose fits.
void Scatter(Detection* d) {
  for (size_t k = 3; k < d->pixels.size(); ++k) {
    d->pixels[k] +=
        Vec2((k % 2 ? 1.0 : -1.0) * (6.0 + k % 7), (k % 3 ? 1.0 : -1.0) * (5.0 + k % 4));
  }
}

RWHE_REGISTER_DETECTOR(MarkedDetector<Flip>, "test.marked_flip");
RWHE_REGISTER_DETECTOR(MarkedDetector<Scatter>, "test.marked_scatter");
RWHE_REGISTER_DETECTOR(MarkedDetector<Shift>, "test.marked_shift");

// A X B = Z for each kept view, to within the dataset's noise.
void CheckPosesPaired(const PreparedData& prep, const GroundTruth& truth, double tol_m) {
  for (const View& v : prep.problem.views) {
    INFO(v.name);
    const Rigid z = v.base_from_tool * truth.tool_from_cam * v.cam_from_target;
    CHECK((z.translation() - truth.base_from_target.translation()).norm() < tol_m);
  }
}

}  // namespace

TEST_CASE("PrepareProblem: a record per view, and calibrate's views.list and progress",
          "[pipeline][cli]") {
  const fs::path dir = CopyShipped("records");
  Dataset d = LoadDataset((dir / "dataset.yaml").string());
  cv::imwrite(d.image_files[2], cv::Mat(d.image_height, d.image_width, CV_8UC1, cv::Scalar(90)));
  const PreparedData prep = PrepareProblem(d, PrepareOptions());
  REQUIRE(prep.views.size() == 12);
  for (size_t i = 0; i < 12; ++i) {
    INFO(i);
    const ViewRecord& r = prep.views[i];
    CHECK(r.image == d.ViewName(i));
    CHECK(r.base_from_tool.isApprox(d.base_from_tool[i]));
    CHECK(r.used == (i != 2));
    CHECK(r.cam_from_target.has_value() == (i != 2));
    CHECK(r.corners == (i != 2 ? 54 : 0));
  }
  CHECK_THAT(prep.views[2].reason, Catch::Contains("not found"));

  const fs::path json_path = dir / "out.json";
  const rwhe_test::ToolRun run = rwhe_test::RunTool(
      RWHE_CALIBRATE, "--dataset " + (dir / "dataset.yaml").string() +
                          " --methods opencv.park,opencv.shah --json " + json_path.string());
  REQUIRE(run.code == 0);
  // Not a terminal: one line as each stage starts.
  CHECK_THAT(run.err, Catch::Contains("calibrate: detecting boards (12)") &&
                          Catch::Contains("calibrate: solving (2)"));
  const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile(json_path.string()));
  const auto& list = j["views"]["list"];
  REQUIRE(list.size() == 12);
  CHECK(list[2]["used"] == false);
  CHECK_THAT(list[2]["reason"].get<std::string>(), Catch::Contains("not found"));
  CHECK(list[2]["cam_from_target"].is_null());
  for (size_t i : {0, 5, 11}) {
    INFO(i);
    CHECK(list[i]["used"] == true);
    CHECK(list[i]["base_from_tool"].size() == 4);
    CHECK(list[i]["cam_from_target"][3][3] == 1.0);
    // Each method's reprojection rms on the view: sub-pixel on clean renders.
    CHECK(list[i]["rrmse_px"]["opencv.shah"].get<double>() < 0.1);
  }
  CHECK(list[0]["rrmse_px"]["opencv.park"].is_null());  // AXXB: the first view has no motion
  CHECK(list[1]["rrmse_px"]["opencv.park"].get<double>() < 0.1);
  CHECK(j["intrinsics"]["source"] == "estimated");
  CHECK(j["intrinsics"]["stddev"]["fx"].get<double>() > 0);
  CHECK(j["warnings"].is_array());

  const rwhe_test::ToolRun quiet =
      rwhe_test::RunTool(RWHE_CALIBRATE, "--dataset " + (dir / "dataset.yaml").string() +
                                             " --methods opencv.park --quiet");
  REQUIRE(quiet.code == 0);
  CHECK(quiet.err.empty());
  fs::remove_all(dir);
}

TEST_CASE("shipped dataset: detection, intrinsics and PnP", "[pipeline]") {
  const Dataset d = LoadDataset(kShipped);
  REQUIRE(d.ground_truth.has_value());
  const PreparedData prep = PrepareProblem(d, PrepareOptions());
  CHECK(prep.dropped.empty());
  CHECK(prep.corrected.empty());
  CHECK(prep.problem.views.size() == d.NumViews());
  REQUIRE(prep.intrinsics.has_value());
  CHECK(prep.intrinsics->rms_px < 0.3);
  CheckPosesPaired(prep, *d.ground_truth, 0.002);
}

TEST_CASE("a view without a board drops out with its pose", "[pipeline]") {
  const fs::path dir = CopyShipped("dropview");
  Dataset d = LoadDataset((dir / "dataset.yaml").string());
  const std::string victim = d.image_files[2];
  cv::imwrite(victim, cv::Mat(d.image_height, d.image_width, CV_8UC1, cv::Scalar(90)));
  const PreparedData prep = PrepareProblem(d, PrepareOptions());
  REQUIRE(prep.dropped.size() == 1);
  CHECK(prep.dropped[0].image == fs::path(victim).filename().string());
  CHECK_THAT(prep.dropped[0].reason, Catch::Contains("not found"));
  CHECK(prep.problem.views.size() == d.NumViews() - 1);
  CheckPosesPaired(prep, *d.ground_truth, 0.002);
  fs::remove_all(dir);
}

TEST_CASE("a flipped detection is corrected by reversing the corner order",
          "[pipeline][consistency]") {
  const fs::path dir = CopyShipped("flipview");
  Dataset d = LoadDataset((dir / "dataset.yaml").string());
  const std::string victim = d.image_files[4];
  Mark(victim);
  PrepareOptions opt;
  opt.detector = "test.marked_flip";
  const PreparedData prep = PrepareProblem(d, opt);
  CHECK(prep.dropped.empty());
  REQUIRE(prep.corrected.size() == 1);
  CHECK(prep.corrected[0].image == fs::path(victim).filename().string());
  CHECK_THAT(prep.corrected[0].what, Catch::Contains("corner order reversed"));
  CHECK(prep.problem.views.size() == d.NumViews());
  CheckPosesPaired(prep, *d.ground_truth, 0.002);
  fs::remove_all(dir);
}

TEST_CASE("a misplaced corner is rejected and the camera calibrated again", "[pipeline]") {
  const fs::path dir = CopyShipped("shiftcorner");
  Dataset d = LoadDataset((dir / "dataset.yaml").string());
  const std::string victim = d.image_files[3];
  Mark(victim);
  PrepareOptions opt;
  opt.detector = "test.marked_shift";
  const PreparedData prep = PrepareProblem(d, opt);
  REQUIRE(prep.corrected.size() == 1);
  CHECK(prep.corrected[0].image == fs::path(victim).filename().string());
  CHECK_THAT(prep.corrected[0].what, Catch::Contains("limit 1.00 px"));
  CHECK_THAT(prep.corrected[0].what, Catch::Contains("1 corner(s) rejected: up to 4."));
  CHECK(prep.problem.views.size() == d.NumViews());
  const View& v = prep.problem.views[3];
  CHECK(v.corner_ids.size() == static_cast<size_t>(d.board->NumCorners() - 1));
  CHECK(std::find(v.corner_ids.begin(), v.corner_ids.end(), 20) == v.corner_ids.end());
  REQUIRE(prep.intrinsics.has_value());
  CHECK(prep.intrinsics->rms_px < 0.05);  // as clean as without the bad corner
  CheckPosesPaired(prep, *d.ground_truth, 0.002);
  fs::remove_all(dir);
}

TEST_CASE("a view left with fewer than 4 good corners drops out with its pose", "[pipeline]") {
  const fs::path dir = CopyShipped("scatter");
  Dataset d = LoadDataset((dir / "dataset.yaml").string());
  const std::string victim = d.image_files[5];
  Mark(victim);
  PrepareOptions opt;
  opt.detector = "test.marked_scatter";
  const PreparedData prep = PrepareProblem(d, opt);
  REQUIRE(prep.dropped.size() == 1);
  CHECK(prep.dropped[0].image == fs::path(victim).filename().string());
  CHECK_THAT(prep.dropped[0].reason, Catch::Contains("corner(s) rejected"));
  CHECK_THAT(prep.dropped[0].reason, Catch::Contains("fewer than 4 left"));
  CHECK(prep.problem.views.size() == d.NumViews() - 1);
  REQUIRE(prep.intrinsics.has_value());
  CHECK(prep.intrinsics->rms_px < 0.05);
  CheckPosesPaired(prep, *d.ground_truth, 0.002);
  fs::remove_all(dir);
}
