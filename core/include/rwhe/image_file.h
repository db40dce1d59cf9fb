// Reading the dataset's images with checks before decoding: the file is a
// regular, non-empty file, and its header (PNG, JPEG, BMP, PGM/PPM, TIFF)
// gives the size the manifest says, within a pixel limit; only then is it
// decoded. A 400-megapixel PNG is refused after reading 24 bytes instead of
// minutes and gigabytes of decoding.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace rwhe {

// The most pixels an image (and the manifest's image_size) may have: 150
// megapixels, above any machine-vision camera in use (the largest sensors
// are about 150 MP). Decoding one takes about 1 GB.
constexpr long long kMaxImagePixels = 150000000;

// What an image file's header says, read without decoding.
struct ImageHeader {
  std::string format;               // "PNG", "JPEG", "BMP", "PNM", "TIFF"; "" when not recognised
  long long width = 0, height = 0;  // 0 when the header does not say
};

// Reads the first bytes of `path` (a file that exists). Returns "" with
// *header filled (format "" for a format it does not parse), or what is
// wrong: a header that is cut short, or sizes of 0.
std::string ReadImageHeader(const std::string& path, ImageHeader* header);

// The image at `path` in 8-bit grey (cv::IMREAD_GRAYSCALE), checked before
// decoding: it must be a regular, non-empty file, its header's size must be
// width x height (the manifest's image_size; 0 x 0 skips that check) and at
// most kMaxImagePixels; PNG and JPEG files must not be cut short. Formats
// whose header is not parsed are decoded and then checked. Throws
// InputError naming the file, with `fix` (e.g. "replace it or remove it from
// 'images' in dataset.yaml ...") after the reason; `manifest` names the
// image_size's source in a size mismatch.
cv::Mat ReadGrayImage(const std::string& path, int width, int height, const std::string& manifest,
                      const std::string& fix);

}  // namespace rwhe
