// Reading images (rwhe/image_file.h): the size from the header before
// decoding, against what OpenCV writes, and the file named in every error.
#include "rwhe/image_file.h"

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "test_util.h"

using namespace rwhe;
namespace fs = std::filesystem;
using rwhe_test::WriteText;

namespace {

// An 8-bit PNG header claiming width x height with no pixel data: what a
// 400-megapixel file's first bytes say, in 45 bytes.
std::string PngHeaderOnly(uint32_t width, uint32_t height) {
  std::string s("\x89PNG\r\n\x1a\n", 8);
  s += std::string("\0\0\0\x0dIHDR", 8);
  for (uint32_t v : {width, height}) {
    for (int shift = 24; shift >= 0; shift -= 8) s += static_cast<char>((v >> shift) & 0xff);
  }
  s += std::string("\x08\x00\x00\x00\x00", 5);  // 8-bit grey, no interlace
  s += std::string("\0\0\0\0", 4);              // CRC (not checked before decoding)
  s += std::string("\0\0\0\0IEND\xae\x42\x60\x82", 12);
  return s;
}

}  // namespace

TEST_CASE("images: the header's size is checked before decoding", "[parser_hardening][image]") {
  const fs::path dir = rwhe_test::TempDir("hard_images");
  const std::string huge = (dir / "huge.png").string();
  WriteText(huge, PngHeaderOnly(20000, 20000));  // 400 megapixels
  const auto start = std::chrono::steady_clock::now();
  CHECK_INPUT_ERROR(ReadGrayImage(huge, 80, 60, "m.yaml", "fix it"), "huge.png",
                    "image is 20000x20000 (from its PNG header), 400 megapixels",
                    "limit of 150 megapixels; not decoded");
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < 1.0);
  WriteText(huge, PngHeaderOnly(1024, 768));
  CHECK_INPUT_ERROR(ReadGrayImage(huge, 80, 60, "m.yaml", ""),
                    "huge.png: image is 1024x768 (from its PNG header) but image_size in m.yaml "
                    "says 80x60");

  // Headers of the formats read, against what OpenCV writes.
  const cv::Mat img(37, 53, CV_8UC1, cv::Scalar(90));
  for (const char* ext : {".png", ".jpg", ".bmp", ".pgm", ".tiff"}) {
    INFO(ext);
    const std::string file = (dir / (std::string("x") + ext)).string();
    REQUIRE(cv::imwrite(file, img));
    ImageHeader h;
    CHECK(ReadImageHeader(file, &h) == "");
    CHECK(h.width == 53);
    CHECK(h.height == 37);
    CHECK_FALSE(h.format.empty());
    CHECK(ReadGrayImage(file, 53, 37, "m.yaml", "").size() == cv::Size(53, 37));
    CHECK_INPUT_ERROR(ReadGrayImage(file, 80, 60, "m.yaml", ""), "image is 53x37 (from its",
                      "but image_size in m.yaml says 80x60");
  }
  fs::remove_all(dir);
}
