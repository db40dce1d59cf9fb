// The AprilTag frontend (plugins/detectors/apriltag/apriltag_detector.cc):
// the library's corner order, its families, ids, target points and
// sub-pixel accuracy on tag grids rendered from the library's own tag images
// under a known projection, partial and empty views, and ExplainMiss naming
// the family the image shows.
#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>

#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "rwhe/apriltag_family.h"
#include "rwhe/dataset.h"
#include "rwhe/detector.h"
#include "test_util.h"

using namespace rwhe;

namespace {

using rwhe_test::AprilTagFlat;
using rwhe_test::Contains;
using rwhe_test::CornerErrors;
using rwhe_test::Errors;
using rwhe_test::FlatBoard;
using rwhe_test::Info;
using rwhe_test::kDatasets;
using rwhe_test::Read;
using rwhe_test::RenderSpec;
using rwhe_test::RenderView;
using rwhe_test::Run;
using rwhe_test::Scene;
using rwhe_test::TagBoard;
using rwhe_test::ViewOf;

using Family = rwhe::AprilTagFamilyEntry;
const std::vector<Family>& Families() { return rwhe::AprilTagLibraryFamilies(); }

}  // namespace

TEST_CASE("AprilTag library corner order: p0 bottom-left, then counter-clockwise (y down)",
          "[detector][apriltag]") {
  // The library's own tag image, upright as printed, 20 px per bit: where do
  // p[0..3] land? Expected in bits from the tag image's top-left edge, for a
  // square of width_at_border bits starting at o = (total - border) / 2.
  for (const Family& fam : Families()) {
    INFO(fam.name);
    apriltag_family_t* tf = fam.create();
    image_u8_t* tag = apriltag_to_image(tf, 3);
    const int P = 20, M = 40;
    cv::Mat flat(tag->height * P + 2 * M, tag->width * P + 2 * M, CV_8UC1, cv::Scalar(255));
    const cv::Mat bits(tag->height, tag->width, CV_8UC1, tag->buf, tag->stride);
    cv::Mat big;
    cv::resize(bits, big, cv::Size(), P, P, cv::INTER_NEAREST);
    big.copyTo(flat(cv::Rect(M, M, big.cols, big.rows)));
    apriltag_detector_t* td = apriltag_detector_create();
    apriltag_detector_add_family(td, tf);
    td->nthreads = 1;
    image_u8_t im{flat.cols, flat.rows, static_cast<int32_t>(flat.step), flat.data};
    zarray_t* dets = apriltag_detector_detect(td, &im);
    REQUIRE(zarray_size(dets) == 1);
    apriltag_detection_t* d = nullptr;
    zarray_get(dets, 0, &d);
    CHECK(d->id == 3);
    const double o = (tf->total_width - tf->width_at_border) / 2.0;
    const double e = o + tf->width_at_border;
    const double want[4][2] = {{o, e}, {e, e}, {e, o}, {o, o}};  // BL, BR, TR, TL
    for (int k = 0; k < 4; ++k) {
      INFO("p[" << k << "]");
      // Pixel centre convention: a bit edge at flat edge coordinate M + b P.
      CHECK((d->p[k][0] + 0.5 - M) / P == Approx(want[k][0]).margin(0.1));
      CHECK((d->p[k][1] + 0.5 - M) / P == Approx(want[k][1]).margin(0.1));
    }
    apriltag_detections_destroy(dets);
    apriltag_detector_destroy(td);
    image_u8_destroy(tag);
    fam.destroy(tf);
  }
}

TEST_CASE("AprilTag families: the loader's list matches the library and each detects",
          "[detector][apriltag]") {
  REQUIRE(AprilTagFamilies().size() == Families().size());
  for (const CodeSet& set : AprilTagFamilies()) {
    INFO(set.name);
    CHECK(Info(set.name).ncodes == set.codes);
    BoardSpec b = TagBoard(set.name, 1, 1, 4);  // a single tag is a board
    const FlatBoard flat = AprilTagFlat(b, 40);
    const Scene scene = ViewOf(Vec3(0.5 * b.tag_size, 0.5 * b.tag_size, 0), 0.4, 20);
    const cv::Mat image = RenderView(flat, scene.H, RenderSpec());
    const Detection d = Run("apriltag", image, b);
    INFO(d.reason);
    REQUIRE(d.found);
    REQUIRE(d.ids == std::vector<int>({0, 1, 2, 3}));
    CHECK(Errors(d, scene.H).max < 0.3);
  }
}

TEST_CASE("AprilTag grid: ids, target points and sub-pixel accuracy under a known projection",
          "[detector][apriltag]") {
  const BoardSpec b = TagBoard("tag36h11", 4, 3, 10);  // tags 10..21, 80 mm, 30 mm gaps
  const FlatBoard flat = AprilTagFlat(b, 64);
  const Vec3 centre(0.5 * (3 * (b.tag_size + b.tag_spacing) + b.tag_size),
                    0.5 * (2 * (b.tag_size + b.tag_spacing) + b.tag_size), 0);
  const Scene scene = ViewOf(centre, 0.75, 30);
  RenderSpec spec;
  spec.blur_sigma = 0.7;
  spec.noise_sigma = 2.0;
  const cv::Mat image = RenderView(flat, scene.H, spec);

  const Detection d = Run("apriltag", image, b);
  INFO(d.reason);
  REQUIRE(d.found);
  REQUIRE(d.ids.size() == 48u);
  for (size_t i = 0; i < d.ids.size(); ++i) {
    CHECK(d.ids[i] == static_cast<int>(i));
    CHECK((d.target_points[i] - b.CornerPoint(d.ids[i])).norm() == 0);
  }
  // Measured on this render (~14.7 px per bit, blur 0.7 px, noise 2): the
  // default edge lines mean 0.016 / max 0.036 px; the library's corners moved
  // to pixel centres 0.050 / 0.18 (as returned, ~0.7 px: a half-pixel
  // convention); cv::cornerSubPix instead of the edge lines 0.17 / 0.27.
  const CornerErrors edges = Errors(d, scene.H);
  DetectorOptions none, subpix;
  none.apriltag.tag_refinement = AprilTagOptions::TagRefinement::kNone;
  subpix.apriltag.tag_refinement = AprilTagOptions::TagRefinement::kCornerSubPix;
  const CornerErrors library = Errors(Run("apriltag", image, b, none), scene.H);
  const CornerErrors corner_subpix = Errors(Run("apriltag", image, b, subpix), scene.H);
  INFO("edges mean " << edges.mean << " max " << edges.max << "; library mean " << library.mean
                     << " max " << library.max << "; cornerSubPix mean " << corner_subpix.mean
                     << " max " << corner_subpix.max);
  CHECK(edges.max < 0.1);
  CHECK(edges.mean < 0.05);
  CHECK(library.max < 0.3);  // the pixel-convention shift: otherwise ~0.7 px
  CHECK(edges.mean < library.mean);
  CHECK(edges.mean < corner_subpix.mean);
}

TEST_CASE("AprilTag: partial views, foreign tags, blank and tiny images", "[detector][apriltag]") {
  const BoardSpec b = TagBoard("tag36h11", 4, 3);
  const FlatBoard flat = AprilTagFlat(b, 40);
  // The board's left part leaves the image: the visible tags still count.
  const Vec3 centre(0.5 * (3 * (b.tag_size + b.tag_spacing) + b.tag_size),
                    0.5 * (2 * (b.tag_size + b.tag_spacing) + b.tag_size), 0);
  const Scene shifted = ViewOf(centre, 0.6, 10, Vec2(-0.28, 0));
  const Detection part = Run("apriltag", RenderView(flat, shifted.H, RenderSpec()), b);
  INFO(part.reason);
  REQUIRE(part.found);
  CHECK(part.ids.size() % 4 == 0);
  CHECK(part.ids.size() < 48u);
  CHECK(part.ids.size() >= 16u);
  CHECK(Errors(part, shifted.H).max < 0.3);

  // The same image read with first_id 100: none of its tags belong to the board.
  BoardSpec other = b;
  other.first_id = 100;
  const Scene front = ViewOf(centre, 0.6, 10);
  const cv::Mat whole = RenderView(flat, front.H, RenderSpec());
  const Detection foreign = Run("apriltag", whole, other);
  CHECK_FALSE(foreign.found);
  CHECK_THAT(foreign.reason, Catch::Contains("first_id"));
  CHECK_THAT(foreign.reason, Catch::Contains("100..111"));

  for (const cv::Mat& img :
       {cv::Mat(), cv::Mat(1, 1, CV_8UC1, cv::Scalar(0)), cv::Mat(5, 300, CV_8UC1, cv::Scalar(0)),
        cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)), cv::Mat(480, 640, CV_8UC1, cv::Scalar(255))}) {
    const Detection d = Run("apriltag", img, b);
    CHECK_FALSE(d.found);
    CHECK_FALSE(d.reason.empty());
  }
  // Colour input is converted; a chessboard spec is refused with a reason.
  cv::Mat colour;
  cv::cvtColor(whole, colour, cv::COLOR_GRAY2BGR);
  CHECK(Run("apriltag", colour, b).ids.size() == 48u);
  BoardSpec chess;
  chess.cols = 9;
  chess.rows = 6;
  chess.square_size = 0.03;
  CHECK_THAT(Run("apriltag", whole, chess).reason, Catch::Contains("not an AprilTag board"));
}

// Not run by default: the numbers quoted in apriltag_detector.cc.
//   rwhe_tests "[measure]" -s
TEST_CASE("AprilTag corner accuracy by refinement", "[.][measure][apriltag]") {
  const BoardSpec b = TagBoard("tag36h11", 4, 3, 10);
  const FlatBoard flat = AprilTagFlat(b, 64);
  const Vec3 centre(0.5 * (3 * (b.tag_size + b.tag_spacing) + b.tag_size),
                    0.5 * (2 * (b.tag_size + b.tag_spacing) + b.tag_size), 0);
  using R = AprilTagOptions::TagRefinement;
  for (double distance : {0.6, 1.4, 2.2}) {
    for (double tilt : {0.0, 4.0, 30.0, 50.0}) {
      for (const auto& [blur, noise] : std::vector<std::pair<double, double>>{{0.7, 2}, {1.2, 5}}) {
        const Scene scene = ViewOf(centre, distance, tilt);
        RenderSpec spec;
        spec.blur_sigma = blur;
        spec.noise_sigma = noise;
        const cv::Mat image = RenderView(flat, scene.H, spec);
        std::ostringstream line;
        line << "distance " << distance << " m (" << 1100 * 0.01 / distance << " px/bit), tilt "
             << tilt << " deg, blur " << blur << " px, noise " << noise << ":";
        for (const auto& [name, how] : std::vector<std::pair<std::string, R>>{
                 {"none", R::kNone}, {"cornerSubPix", R::kCornerSubPix}, {"edges", R::kEdges}}) {
          DetectorOptions options;
          options.apriltag.tag_refinement = how;
          const CornerErrors e = Errors(Run("apriltag", image, b, options), scene.H);
          line << "  " << name << " " << e.n << " corners mean " << e.mean << " max " << e.max;
        }
        WARN(line.str());
      }
    }
  }
}

TEST_CASE("AprilTag ExplainMiss names the tags' family", "[detector]") {
  const Dataset d = LoadDataset(kDatasets + "sim_apriltag/dataset.yaml");
  const auto detector = DetectorRegistry().Create("apriltag");
  BoardSpec board = *d.board;  // tag36h11, ids 0..11
  const cv::Mat img = Read(d.image_files[0]);
  CHECK(detector->ExplainMiss(img, board).empty());
  board.family = "tag25h9";
  CHECK(!detector->Detect(img, board, {}).found);
  const std::string hint = detector->ExplainMiss(img, board);
  INFO(hint);
  CHECK(Contains(hint, "the image shows tag36h11 tags 0, 1"));
  CHECK(Contains(hint, "not tag25h9 (board.family)"));
  CHECK(detector->ExplainMiss(cv::Mat(480, 640, CV_8UC1, cv::Scalar(200)), board).empty());
}
