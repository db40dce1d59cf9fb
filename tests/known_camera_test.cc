// UseKnownCamera (rwhe/known_camera.h): a given camera checked against the
// shipped datasets/sim_chessboard's detections.
#include "rwhe/known_camera.h"

#include <catch2/catch.hpp>

#include "rwhe/detect_views.h"
#include "test_util.h"

using namespace rwhe;

namespace {

using rwhe_test::ShippedDetections;

}  // namespace

TEST_CASE("UseKnownCamera: the right camera fits, one of another lens warns",
          "[pipeline][camera]") {
  const DetectionResult& det = ShippedDetections();
  KnownCamera known;
  known.camera = Camera::Make(1024, 768, 900, 900, 512, 384, {-0.15, 0.05, 0.001, -0.0005, 0.0});
  known.source = "truth.yaml";
  const CameraCalibration good = UseKnownCamera(known, det.views);
  CHECK_FALSE(good.estimated);
  CHECK(good.rms_px < 0.05);
  CHECK(good.warnings.empty());
  // The same camera calibrated at half the resolution (K halved): a wrong file.
  known.camera = Camera::Make(1024, 768, 450, 450, 256, 192, {-0.15, 0.05, 0.001, -0.0005, 0.0});
  const CameraCalibration bad = UseKnownCamera(known, det.views);
  CHECK(bad.rms_px > 1.0);
  REQUIRE(bad.warnings.size() == 1);
  CHECK_THAT(bad.warnings[0],
             Catch::Contains("truth.yaml") && Catch::Contains("belong to this camera"));
}
