// The camera model (rwhe/camera.h): projection and its inverse with 5 and 8
// distortion coefficients, the pinhole part, and the checks naming what is
// wrong. (The distortion against cv::projectPoints: camera_model_test.cc;
// a known camera refused at load: known_camera_test.cc.)
#include "rwhe/camera.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

using namespace rwhe;

namespace {

const Camera kFiveTerm =
    Camera::Make(640, 480, 600.0, 602.0, 321.5, 238.0, {-0.21, 0.09, 0.0012, -0.0007, -0.01});
const Camera kRational = Camera::Make(640, 480, 600.0, 602.0, 321.5, 238.0,
                                      {0.6, -0.1, 0.0012, -0.0007, 0.02, 0.8, 0.05, 0.0});

}  // namespace

TEST_CASE("Camera: PixelRay inverts Project and Undistort inverts Distort, 5 and 8 terms",
          "[camera]") {
  for (const Camera& cam : {kFiveTerm, kRational}) {
    INFO(cam.dist.size() << " coefficients");
    REQUIRE(cam.Check().empty());
    double worst_ray = 0, worst_xy = 0;
    // A grid over the whole image, border included.
    for (int i = 0; i <= 16; ++i) {
      for (int j = 0; j <= 16; ++j) {
        const Vec2 pixel(-0.5 + cam.width * i / 16.0, -0.5 + cam.height * j / 16.0);
        Vec3 ray;
        REQUIRE(cam.PixelRay(pixel, &ray));
        CHECK(ray.z() == 1.0);
        // The ray's point, at any depth, projects back onto the pixel.
        Vec2 back;
        REQUIRE(cam.Project(0.7 * ray, &back));
        worst_ray = std::max(worst_ray, (back - pixel).norm());
        // And the normalised coordinates round trip through Distort.
        Vec2 xy;
        REQUIRE(cam.Undistort(cam.Distort(ray.head<2>()), &xy));
        worst_xy = std::max(worst_xy, (xy - ray.head<2>()).norm());
      }
    }
    INFO("largest pixel error " << worst_ray << ", largest normalised error " << worst_xy);
    CHECK(worst_ray < 1e-8);
    CHECK(worst_xy < 1e-11);
  }
}

TEST_CASE("Camera: the pinhole part, the coefficients padded, points behind the camera refused",
          "[camera]") {
  const Vec3 p(0.3, -0.2, 0.8);
  Vec2 pinhole;
  REQUIRE(kFiveTerm.ProjectPinhole(p, &pinhole));
  // fx x / z + cx, fy y / z + cy.
  CHECK(pinhole.x() == Approx(600.0 * 0.3 / 0.8 + 321.5).epsilon(1e-14));
  CHECK(pinhole.y() == Approx(602.0 * -0.2 / 0.8 + 238.0).epsilon(1e-14));
  // Pinhole() drops the distortion alone: its Project is ProjectPinhole.
  const Camera bare = kFiveTerm.Pinhole();
  CHECK_FALSE(bare.HasDistortion());
  CHECK(bare.K == kFiveTerm.K);
  CHECK(bare.width == 640);
  Vec2 bare_px;
  REQUIRE(bare.Project(p, &bare_px));
  CHECK((bare_px - pinhole).norm() < 1e-12);
  // The distortion moves this point by the model's amount.
  Vec2 distorted;
  REQUIRE(kFiveTerm.Project(p, &distorted));
  const Vec2 d = kFiveTerm.Distort(Vec2(0.3 / 0.8, -0.2 / 0.8));
  CHECK((distorted - Vec2(600.0 * d.x() + 321.5, 602.0 * d.y() + 238.0)).norm() < 1e-12);
  CHECK((distorted - pinhole).norm() > 5);  // k1 r^2 about -0.04 at r 0.45

  CHECK(kFiveTerm.HasDistortion());
  CHECK(Camera::Make(640, 480, 600, 600, 320, 240, {0, 0, 0, 0, 0}).HasDistortion() == false);
  CHECK(kFiveTerm.Coefficients8() ==
        std::vector<double>{-0.21, 0.09, 0.0012, -0.0007, -0.01, 0.0, 0.0, 0.0});
  CHECK(bare.Coefficients8() == std::vector<double>(8, 0.0));

  // At or behind the camera plane: no pixel.
  Vec2 none(7, 7);
  CHECK_FALSE(kFiveTerm.Project(Vec3(0.1, 0.1, 0.0), &none));
  CHECK_FALSE(kFiveTerm.Project(Vec3(0.1, 0.1, -1.0), &none));
  CHECK_FALSE(kFiveTerm.ProjectPinhole(Vec3(0.1, 0.1, -1.0), &none));
  CHECK(none == Vec2(7, 7));
}

TEST_CASE("Camera checks name what is wrong: the model, a fold, a lens no camera has", "[camera]") {
  auto with = [](Camera c, auto change) {
    change(&c);
    return c;
  };
  CHECK(kFiveTerm.CheckModel().empty());
  CHECK(with(kFiveTerm, [](Camera* c) { c->width = 0; }).CheckModel() ==
        "image size must be positive");
  CHECK(with(kFiveTerm, [](Camera* c) { c->K(1, 1) = -1; }).CheckModel() ==
        "focal lengths must be positive");
  CHECK(with(kFiveTerm, [](Camera* c) { c->K(0, 0) = std::nan(""); }).CheckModel() ==
        "camera matrix must be finite");
  CHECK_THAT(with(kFiveTerm, [](Camera* c) { c->K(0, 1) = 0.5; }).CheckModel(),
             Catch::StartsWith("the camera matrix has a skew K[0][1] = 0.5") &&
                 Catch::Contains("recalibrate without skew or set it to 0"));
  CHECK(with(kFiveTerm, [](Camera* c) { c->K(2, 0) = 0.1; }).CheckModel() ==
        "the camera matrix must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]");
  CHECK_THAT(with(kFiveTerm,
                  [](Camera* c) {
                    c->dist = {0.1, 0.0, 0.0};
                  })
                 .CheckModel(),
             Catch::StartsWith("expected 0, 4, 5 or 8 distortion coefficients") &&
                 Catch::EndsWith("got 3"));
  CHECK(with(kFiveTerm, [](Camera* c) { c->dist[2] = INFINITY; }).CheckModel() ==
        "distortion coefficients must be finite");
  // Check refuses a lens model that folds over inside the image.
  const Camera folded = with(kFiveTerm, [](Camera* c) { c->dist = {-1.5, 0.0, 0.0, 0.0, 0.0}; });
  CHECK(folded.CheckModel().empty());
  CHECK_THAT(folded.Check(), Catch::Contains("use milder coefficients"));
  // CheckImage: focal lengths of no real lens, and pixels far from square.
  CHECK(kFiveTerm.CheckImage().empty());
  bool distortion = true;
  CHECK_THAT(
      with(kFiveTerm, [](Camera* c) { c->K(0, 0) = c->K(1, 1) = 20; }).CheckImage(&distortion),
      Catch::StartsWith("the focal lengths fx 20.0 fy 20.0 px give a field of view of") &&
          Catch::Contains("focal lengths are in pixels"));
  CHECK_FALSE(distortion);
  CHECK_THAT(with(kFiveTerm, [](Camera* c) { c->K(0, 0) = c->K(1, 1) = 1e6; }).CheckImage(),
             Catch::Contains("narrower than any lens a board can be calibrated with"));
  CHECK_THAT(with(kFiveTerm, [](Camera* c) { c->K(0, 0) = 1800; }).CheckImage(),
             Catch::StartsWith("fx 1800.0 and fy 602.0 px differ by a factor of 2.99"));
}
