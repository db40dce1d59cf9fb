// The ChArUco frontend (plugins/detectors/charuco/charuco_detector.cc):
// corner ids and target points against OpenCV's board, the ArUco dictionary
// list, every corner at its known projection on boards drawn by OpenCV,
// partial and empty views, kuka_3 end to end, and ExplainMiss and the
// reason naming the markers the image shows.
#include <catch2/catch.hpp>
#include <memory>
#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/detector.h"
#include "rwhe/pipeline.h"
#include "test_util.h"

using namespace rwhe;

namespace {

using rwhe_test::Apply;
using rwhe_test::CharucoFlat;
using rwhe_test::CharucoSpec;
using rwhe_test::Contains;
using rwhe_test::CornerErrors;
using rwhe_test::Errors;
using rwhe_test::FlatBoard;
using rwhe_test::kDatasets;
using rwhe_test::Read;
using rwhe_test::RenderSpec;
using rwhe_test::RenderView;
using rwhe_test::Run;
using rwhe_test::Scene;
using rwhe_test::TagBoard;
using rwhe_test::ViewOf;

}  // namespace

TEST_CASE("ChArUco corner ids and target points are OpenCV's chessboardCorners",
          "[detector][charuco]") {
  for (const auto& [cols, rows] : std::vector<std::pair<int, int>>{{12, 9}, {5, 3}, {4, 7}}) {
    const BoardSpec b = CharucoSpec(cols, rows);
    const auto board = cv::aruco::CharucoBoard::create(
        cols, rows, static_cast<float>(b.square_size), static_cast<float>(b.marker_size),
        cv::aruco::getPredefinedDictionary(cv::aruco::DICT_5X5_100));
    REQUIRE(static_cast<int>(board->chessboardCorners.size()) == b.NumCorners());
    REQUIRE(static_cast<int>(board->ids.size()) == b.NumCodes());
    for (int k = 0; k < b.NumCorners(); ++k) {
      const cv::Point3f& p = board->chessboardCorners[k];
      CHECK((b.CornerPoint(k) - Vec3(p.x, p.y, p.z)).norm() < 1e-6);
    }
  }
}

TEST_CASE("ArUco dictionary list follows OpenCV's enum", "[detector][charuco]") {
  for (size_t i = 0; i < ArucoDictionaries().size(); ++i) {
    INFO(ArucoDictionaries()[i].name);
    const auto dict = cv::aruco::getPredefinedDictionary(static_cast<int>(i));
    CHECK(dict->bytesList.rows == ArucoDictionaries()[i].codes);
  }
  CHECK(ArucoDictionaries()[cv::aruco::DICT_5X5_100].name == "DICT_5X5_100");
  CHECK(ArucoDictionaries()[cv::aruco::DICT_APRILTAG_36h11].name == "DICT_APRILTAG_36h11");
}

TEST_CASE("ChArUco: every corner found at its known projection", "[detector][charuco]") {
  const BoardSpec b = CharucoSpec(7, 5);
  const FlatBoard flat = CharucoFlat(b, 240);
  const Vec3 centre(0.5 * b.cols * b.square_size, 0.5 * b.rows * b.square_size, 0);
  RenderSpec spec;
  spec.blur_sigma = 0.7;
  spec.noise_sigma = 2.0;
  for (double tilt : {0.0, 35.0}) {
    INFO("tilt " << tilt);
    const Scene scene = ViewOf(centre, 0.55, tilt);
    const cv::Mat image = RenderView(flat, scene.H, spec);
    const Detection d = Run("charuco", image, b);
    INFO(d.reason);
    REQUIRE(d.found);
    REQUIRE(static_cast<int>(d.ids.size()) == b.NumCorners());
    for (size_t i = 0; i < d.ids.size(); ++i) CHECK(d.ids[i] == static_cast<int>(i));
    // Measured: mean 0.015 / max 0.036 px (frontal), 0.030 / 0.053 px (35
    // deg); OpenCV's interpolated corners alone are ~0.5 px off along each
    // axis (see charuco_detector.cc).
    const CornerErrors e = Errors(d, scene.H);
    // OpenCV alone, for comparison: markers, then interpolateCornersCharuco.
    const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_5X5_100);
    const auto board =
        cv::aruco::CharucoBoard::create(b.cols, b.rows, b.square_size, b.marker_size, dict);
    std::vector<std::vector<cv::Point2f>> markers;
    std::vector<int> marker_ids, ids;
    std::vector<cv::Point2f> corners;
    cv::aruco::detectMarkers(image, dict, markers, marker_ids);
    cv::aruco::interpolateCornersCharuco(markers, marker_ids, image, board, corners, ids);
    Detection opencv;
    for (size_t i = 0; i < ids.size(); ++i) {
      opencv.ids.push_back(ids[i]);
      opencv.pixels.emplace_back(corners[i].x, corners[i].y);
      opencv.target_points.push_back(b.CornerPoint(ids[i]));
    }
    const CornerErrors o = Errors(opencv, scene.H);
    INFO("ours: mean " << e.mean << " max " << e.max << "; OpenCV's: mean " << o.mean << " max "
                       << o.max << " bias " << o.bias.transpose());
    CHECK(e.max < 0.3);
    CHECK(e.mean < 0.1);
    CHECK(e.mean < o.mean);
  }
}

TEST_CASE("ChArUco: partial views, too few corners, blank and tiny images", "[detector][charuco]") {
  const BoardSpec b = CharucoSpec(7, 5);
  const FlatBoard flat = CharucoFlat(b, 160);
  const Vec3 centre(0.5 * b.cols * b.square_size, 0.5 * b.rows * b.square_size, 0);
  const Scene scene = ViewOf(centre, 0.55, 15);
  const cv::Mat whole = RenderView(flat, scene.H, RenderSpec());

  // Cover all but the top-left 4 x 3 squares' markers: the 6 corners between
  // them remain (each needs both of its diagonal markers), not on one line.
  cv::Mat part = whole.clone();
  const Vec2 mid = Apply(scene.H, Vec3(4.5 * b.square_size, 3.5 * b.square_size, 0));
  part(cv::Rect(static_cast<int>(mid.x()), 0, part.cols - static_cast<int>(mid.x()), part.rows))
      .setTo(110);
  part(cv::Rect(0, static_cast<int>(mid.y()), part.cols, part.rows - static_cast<int>(mid.y())))
      .setTo(110);
  const Detection d = Run("charuco", part, b);
  INFO(d.reason);
  REQUIRE(d.found);
  CHECK(d.ids == std::vector<int>({0, 1, 2, 6, 7, 8}));
  CHECK(Errors(d, scene.H).max < 0.3);

  // Only the first square pair in view: at most a corner or two.
  cv::Mat corner = whole.clone();
  const Vec2 near = Apply(scene.H, Vec3(2.2 * b.square_size, 1.5 * b.square_size, 0));
  corner(cv::Rect(static_cast<int>(near.x()), 0, corner.cols - static_cast<int>(near.x()),
                  corner.rows))
      .setTo(110);
  corner(cv::Rect(0, static_cast<int>(near.y()), corner.cols,
                  corner.rows - static_cast<int>(near.y())))
      .setTo(110);
  const Detection few = Run("charuco", corner, b);
  CHECK_FALSE(few.found);
  INFO(few.reason);
  CHECK((few.reason.find("need 4 for PnP") != std::string::npos ||
         few.reason.find("no ChArUco corner") != std::string::npos));
  CHECK(few.ids.size() < 4u);

  for (const cv::Mat& img :
       {cv::Mat(), cv::Mat(1, 1, CV_8UC1, cv::Scalar(0)), cv::Mat(3, 500, CV_8UC1, cv::Scalar(0)),
        cv::Mat(480, 640, CV_8UC1, cv::Scalar(128))}) {
    const Detection e = Run("charuco", img, b);
    CHECK_FALSE(e.found);
    CHECK_FALSE(e.reason.empty());
  }
  // A board spec of another type or a dictionary too small is refused, not thrown.
  BoardSpec small = b;
  small.dictionary = "DICT_4X4_50";
  small.cols = 11;
  small.rows = 11;  // 60 markers
  CHECK_THAT(Run("charuco", whole, small).reason, Catch::Contains("DICT_4X4_50 holds 50 markers"));
  CHECK_THAT(Run("charuco", whole, TagBoard("tag36h11", 1, 1)).reason,
             Catch::Contains("not a ChArUco board"));
}

TEST_CASE("kuka_3: ChArUco corners in every image, intrinsics below 0.3 px",
          "[detector][charuco][shared][kuka_3]") {
  if (!rwhe_test::RequireShared("kuka_3")) return;
  const Dataset d = LoadDataset(rwhe_test::SharedDataset("kuka_3"));
  REQUIRE(d.board);
  REQUIRE(d.board->type == BoardType::kCharuco);
  REQUIRE(d.board->NumCorners() == 88);
  const std::unique_ptr<Detector> detector = DetectorRegistry().Create("charuco");
  // Measured: all 88 corners in each of the 29 images.
  for (const std::string& file : d.image_files) {
    INFO(file);
    const Detection det =
        detector->Detect(cv::imread(file, cv::IMREAD_GRAYSCALE), *d.board, DetectorOptions());
    INFO(det.reason);
    CHECK(det.found);
    CHECK(det.ids.size() >= 80u);
    const std::set<int> unique(det.ids.begin(), det.ids.end());
    CHECK(unique.size() == det.ids.size());
    for (int id : det.ids) CHECK((id >= 0 && id < 88));
  }
  PrepareOptions options;
  options.detector = ResolveDetectorName("auto", *d.board, d.manifest_path);
  CHECK(options.detector == "charuco");
  const PreparedData prep = PrepareProblem(d, options);
  for (const DroppedView& v : prep.dropped) WARN("kuka_3 dropped " << v.image << ": " << v.reason);
  REQUIRE(prep.intrinsics);
  // Measured: 0.137 px over 29 views (OpenCV's corners without the final
  // cornerSubPix: 0.206 px).
  CHECK(prep.intrinsics->rms_px < 0.3);
  CHECK(prep.problem.views.size() == 29u);
  CHECK(prep.dropped.empty());
}

TEST_CASE("ChArUco ExplainMiss names the markers' dictionary", "[detector]") {
  const Dataset d = LoadDataset(kDatasets + "sim_charuco/dataset.yaml");
  const auto detector = DetectorRegistry().Create("charuco");
  BoardSpec board = *d.board;  // 7 x 5 squares, DICT_5X5_100: ids 0..16
  const cv::Mat img = Read(d.image_files[0]);
  CHECK(detector->ExplainMiss(img, board).empty());  // the right dictionary: no hint
  board.dictionary = "DICT_4X4_50";
  const Detection det = detector->Detect(img, board, {});
  CHECK(!det.found);
  const std::string hint = detector->ExplainMiss(img, board);
  CHECK(Contains(hint, "the image shows ArUco markers of DICT_5X5_50 ("));
  CHECK(Contains(hint, "ids 0..16), not DICT_4X4_50 (board.dictionary)"));
  CHECK(detector->ExplainMiss(cv::Mat(480, 640, CV_8UC1, cv::Scalar(200)), board).empty());
}

TEST_CASE("ChArUco reason names markers that are not the board's", "[detector]") {
  const Dataset d = LoadDataset(kDatasets + "sim_charuco/dataset.yaml");  // ids 0..16
  cv::Mat img(480, 640, CV_8UC1, cv::Scalar(255));
  const cv::Ptr<cv::aruco::Dictionary> dict =
      cv::aruco::getPredefinedDictionary(cv::aruco::DICT_5X5_100);
  for (int k = 0; k < 6; ++k) {
    cv::Mat marker;
    cv::aruco::drawMarker(dict, 40 + k, 80, marker, 1);
    marker.copyTo(img(cv::Rect(40 + 100 * k, 200, 80, 80)));
  }
  const Detection det = DetectorRegistry().Create("charuco")->Detect(img, *d.board, {});
  CHECK(!det.found);
  CHECK(Contains(det.reason,
                 "found DICT_5X5_100 markers 40, 41, 42, 43, 44, 45 but none of the "
                 "board's ids 0..16"));
}
