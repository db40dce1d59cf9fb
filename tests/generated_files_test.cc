// rwhe/sim/generated_files.h: the files make_dataset writes. The camera
// file's name is checked with the reason, and the camera is written as
// OpenCV's calibration sample writes it (YAML and XML) and reads back with
// cv::FileStorage. The generator's datasets themselves: simulator_test.cc.
#include "rwhe/sim/generated_files.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

#include "test_util.h"

namespace fs = std::filesystem;

TEST_CASE("generated files: the camera file's name is a plain .yaml, .yml or .xml name",
          "[simulator]") {
  for (const char* ok : {"camera.yaml", "cam #1.yml", "intrinsics.xml"}) {
    INFO(ok);
    CHECK(rwhe::CheckCameraFileName(ok).empty());
  }
  CHECK_THAT(rwhe::CheckCameraFileName("sub/camera.yaml"),
             Catch::Contains("give a plain file name"));
  CHECK_THAT(rwhe::CheckCameraFileName(""), Catch::Contains("give a plain file name"));
  CHECK_THAT(rwhe::CheckCameraFileName(".."), Catch::Contains("give a plain file name"));
  CHECK_THAT(rwhe::CheckCameraFileName("dataset.yaml"),
             Catch::Contains("the name of another output file"));
  CHECK_THAT(rwhe::CheckCameraFileName("camera.json"),
             Catch::Contains("must end in .yaml, .yml or .xml"));
}

TEST_CASE("generated files: the true camera reads back from OpenCV's YAML and XML", "[simulator]") {
  const fs::path dir = rwhe_test::TempDir("camera_file");
  const rwhe::Camera camera = rwhe::Camera::Make(640, 480, 560.5, 561.25, 321.5, 238.2,
                                                 {-0.12, 0.04, 0.0008, -0.0004, 0.01});
  for (const char* name : {"camera.yaml", "camera.xml"}) {
    INFO(name);
    const std::string path = (dir / name).string();
    rwhe::WriteOpenCvCameraFile(path, camera);
    cv::FileStorage fs(path, cv::FileStorage::READ);
    REQUIRE(fs.isOpened());
    cv::Mat K, dist;
    fs["camera_matrix"] >> K;
    fs["distortion_coefficients"] >> dist;
    CHECK(static_cast<int>(fs["image_width"]) == 640);
    CHECK(static_cast<int>(fs["image_height"]) == 480);
    REQUIRE(K.rows == 3);
    REQUIRE(K.cols == 3);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) CHECK(K.at<double>(r, c) == camera.K(r, c));
    REQUIRE(dist.total() == 5u);
    for (int k = 0; k < 5; ++k) CHECK(dist.at<double>(k) == camera.dist[k]);
  }
  CHECK_THROWS_AS(
      rwhe::WriteOpenCvCameraFile((dir / "no" / "such" / "camera.yaml").string(), camera),
      rwhe::InputError);
  fs::remove_all(dir);
}
