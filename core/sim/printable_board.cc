#include "rwhe/sim/printable_board.h"

#include <zlib.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <vector>

#include "rwhe/image_file.h"
#include "rwhe/sim/render.h"

namespace rwhe {

namespace {

constexpr double kMetresPerInch = 0.0254;

void PutBigEndian(std::string* out, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8)
    out->push_back(static_cast<char>((v >> shift) & 0xff));
}

}  // namespace

cv::Mat RenderPrintableBoard(const BoardSpec& board, double dpi, double margin) {
  if (!(dpi >= 50 && dpi <= 2400)) {
    throw std::invalid_argument("dpi must be from 50 to 2400, got " + std::to_string(dpi));
  }
  if (!(margin >= 0 && margin <= 1)) {
    throw std::invalid_argument("the margin must be from 0 to 1 m, got " + std::to_string(margin));
  }
  RenderOptions options;
  options.black = 0;
  options.white = 255;
  options.background = 255;
  options.margin_squares = 0;
  const BoardPattern pattern = BoardPattern::Make(board, options);
  const auto [x0, y0, x1, y1] = PatternExtent(board);
  const double per_metre = dpi / kMetresPerInch;
  const double width = std::ceil((x1 - x0 + 2 * margin) * per_metre - 1e-9);
  const double height = std::ceil((y1 - y0 + 2 * margin) * per_metre - 1e-9);
  if (width * height > static_cast<double>(kMaxImagePixels)) {
    throw std::invalid_argument("the board at " + std::to_string(static_cast<int>(dpi)) +
                                " dpi would be " + std::to_string(static_cast<long long>(width)) +
                                " x " + std::to_string(static_cast<long long>(height)) +
                                " pixels, over the limit of 150 megapixels: lower the dpi");
  }
  cv::Mat image(static_cast<int>(height), static_cast<int>(width), CV_8UC1);
  for (int r = 0; r < image.rows; ++r) {
    const double y = y0 - margin + (r + 0.5) / per_metre;
    uint8_t* row = image.ptr<uint8_t>(r);
    for (int c = 0; c < image.cols; ++c) {
      const double x = x0 - margin + (c + 0.5) / per_metre;
      row[c] = static_cast<uint8_t>(std::lround(pattern.GreyAt(x, y)));
    }
  }
  return image;
}

std::string EncodePngWithDpi(const cv::Mat& image, double dpi) {
  std::vector<uchar> png;
  if (!cv::imencode(".png", image, png)) throw std::runtime_error("PNG encoding failed");
  // The signature (8 bytes) and IHDR (4 length + 4 type + 13 data + 4 CRC)
  // come first; pHYs goes right after IHDR, before the image data.
  constexpr size_t kAfterIhdr = 8 + 25;
  if (png.size() < kAfterIhdr || std::string(png.begin() + 12, png.begin() + 16) != "IHDR") {
    throw std::runtime_error("unexpected PNG layout from cv::imencode");
  }
  const auto per_metre = static_cast<uint32_t>(std::lround(dpi / kMetresPerInch));
  std::string chunk = "pHYs";
  PutBigEndian(&chunk, per_metre);
  PutBigEndian(&chunk, per_metre);
  chunk.push_back(1);  // unit: the metre
  const uLong crc =
      crc32(0L, reinterpret_cast<const Bytef*>(chunk.data()), static_cast<uInt>(chunk.size()));
  std::string phys;
  PutBigEndian(&phys, 9);  // data length
  phys += chunk;
  PutBigEndian(&phys, static_cast<uint32_t>(crc));
  std::string out(png.begin(), png.begin() + kAfterIhdr);
  out += phys;
  out.append(png.begin() + kAfterIhdr, png.end());
  return out;
}

}  // namespace rwhe
