#include "rwhe/image_file.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "rwhe/errors.h"

namespace fs = std::filesystem;

namespace rwhe {

namespace {

// Up to n bytes of `in` from `offset` (fewer at the end of the file).
std::vector<unsigned char> Bytes(std::ifstream& in, long long offset, size_t n) {
  std::vector<unsigned char> b(n);
  in.clear();
  in.seekg(offset);
  if (!in) return {};
  in.read(reinterpret_cast<char*>(b.data()), static_cast<std::streamsize>(n));
  b.resize(static_cast<size_t>(in.gcount()));
  return b;
}

uint32_t Be32(const unsigned char* p) {
  return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3];
}
uint32_t Le32(const unsigned char* p) {
  return uint32_t(p[3]) << 24 | uint32_t(p[2]) << 16 | uint32_t(p[1]) << 8 | p[0];
}
uint16_t Be16(const unsigned char* p) { return uint16_t(p[0] << 8 | p[1]); }
uint16_t Le16(const unsigned char* p) { return uint16_t(p[1] << 8 | p[0]); }

bool Has(const std::vector<unsigned char>& b, size_t from, const std::string& magic) {
  return b.size() >= from + magic.size() &&
         std::equal(magic.begin(), magic.end(), b.begin() + static_cast<long>(from),
                    [](char m, unsigned char c) { return static_cast<unsigned char>(m) == c; });
}

// True when `tail` (the file's last bytes) holds `marker`.
bool TailHas(const std::vector<unsigned char>& tail, const std::string& marker) {
  if (tail.size() < marker.size()) return false;
  for (size_t i = 0; i + marker.size() <= tail.size(); ++i) {
    if (Has(tail, i, marker)) return true;
  }
  return false;
}

// JPEG: the first start-of-frame segment (SOF0..SOF15 but DHT, JPG, DAC)
// gives height and width; segments before it are skipped by their lengths.
std::string JpegSize(std::ifstream& in, long long file_size, ImageHeader* h) {
  long long pos = 2;
  while (pos + 4 <= file_size) {
    std::vector<unsigned char> b = Bytes(in, pos, 4);
    if (b.size() < 4) break;
    if (b[0] != 0xFF) return "the JPEG header is damaged (no marker where a segment should start)";
    const unsigned char m = b[1];
    if (m == 0xFF) {  // fill byte
      ++pos;
      continue;
    }
    if (m == 0xD8 || m == 0x01 || (m >= 0xD0 && m <= 0xD7)) {  // no length
      pos += 2;
      continue;
    }
    if (m == 0xD9 || m == 0xDA) return "the JPEG header has no frame size (no SOF segment)";
    const long long len = Be16(&b[2]);
    if (len < 2) return "the JPEG header is damaged (a segment of length < 2)";
    if (m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC) {
      const std::vector<unsigned char> sof = Bytes(in, pos + 4, 5);
      if (sof.size() < 5) break;
      h->height = Be16(&sof[1]);
      h->width = Be16(&sof[3]);
      return "";
    }
    pos += 2 + len;
  }
  return "the JPEG file is cut short before its frame size";
}

// TIFF: ImageWidth (256) and ImageLength (257) of the first directory.
std::string TiffSize(std::ifstream& in, bool le, ImageHeader* h) {
  auto u16 = [le](const unsigned char* p) { return le ? Le16(p) : Be16(p); };
  auto u32 = [le](const unsigned char* p) { return le ? Le32(p) : Be32(p); };
  const std::vector<unsigned char> head = Bytes(in, 0, 8);
  if (head.size() < 8) return "the TIFF header is cut short";
  const long long ifd = u32(&head[4]);
  const std::vector<unsigned char> count = Bytes(in, ifd, 2);
  if (count.size() < 2) return "the TIFF file is cut short before its first directory";
  const size_t n = u16(&count[0]);
  const std::vector<unsigned char> e = Bytes(in, ifd + 2, 12 * n);
  if (e.size() < 12 * n) return "the TIFF file is cut short in its first directory";
  for (size_t i = 0; i < n; ++i) {
    const unsigned char* p = &e[12 * i];
    const uint16_t tag = u16(p), type = u16(p + 2);
    if (tag != 256 && tag != 257) continue;
    const long long v = type == 3 ? u16(p + 8) : type == 4 ? u32(p + 8) : -1;
    if (v < 0) return "the TIFF header's image size has an unexpected type";
    (tag == 256 ? h->width : h->height) = v;
  }
  return "";
}

// PGM/PPM/PBM: "P5", blanks and #-comments, width, height.
std::string PnmSize(const std::vector<unsigned char>& b, ImageHeader* h) {
  size_t i = 2;
  long long v[2] = {0, 0};
  for (long long& out : v) {
    while (i < b.size() && (std::isspace(b[i]) || b[i] == '#')) {
      if (b[i] == '#') {
        while (i < b.size() && b[i] != '\n') ++i;
      } else {
        ++i;
      }
    }
    if (i >= b.size() || !std::isdigit(b[i])) return "the PNM header has no image size";
    while (i < b.size() && std::isdigit(b[i]) && out < (1LL << 40)) out = out * 10 + (b[i++] - '0');
  }
  h->width = v[0];
  h->height = v[1];
  return "";
}

}  // namespace

std::string ReadImageHeader(const std::string& path, ImageHeader* h) {
  *h = ImageHeader();
  std::ifstream in(path, std::ios::binary);
  if (!in) return "cannot open the file (permissions?)";
  in.seekg(0, std::ios::end);
  const long long size = static_cast<long long>(in.tellg());
  const std::vector<unsigned char> b = Bytes(in, 0, 512);
  std::string why;
  if (Has(b, 0, "\x89PNG\r\n\x1a\n")) {
    h->format = "PNG";
    if (b.size() < 24 || !Has(b, 12, "IHDR")) return "the PNG header is cut short or damaged";
    h->width = Be32(&b[16]);
    h->height = Be32(&b[20]);
    // The last chunk, IEND: its absence means the file was cut short (libpng
    // would decode the part there is, or fail deep inside).
    if (!TailHas(Bytes(in, std::max(0LL, size - 64), 64), "IEND")) {
      return "the PNG file is cut short (no IEND chunk at its end)";
    }
  } else if (Has(b, 0, "\xFF\xD8\xFF")) {
    h->format = "JPEG";
    why = JpegSize(in, size, h);
    if (why.empty() && !TailHas(Bytes(in, std::max(0LL, size - 4096), 4096), "\xFF\xD9")) {
      // libjpeg fills a cut-short image with grey and only warns.
      return "the JPEG file is cut short (no end-of-image marker)";
    }
  } else if (Has(b, 0, "BM") && b.size() >= 26) {
    h->format = "BMP";
    if (Le32(&b[14]) == 12) {  // BITMAPCOREHEADER: 16-bit sizes
      h->width = Le16(&b[18]);
      h->height = Le16(&b[20]);
    } else {
      h->width = static_cast<int32_t>(Le32(&b[18]));
      h->height = static_cast<int32_t>(Le32(&b[22]));
      if (h->height < 0) h->height = -h->height;  // top-down rows
      if (h->width < 0) return "the BMP header gives a negative width";
    }
  } else if (b.size() >= 2 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6') {
    h->format = "PNM";
    why = PnmSize(b, h);
  } else if (Has(b, 0, std::string("II*\0", 4)) || Has(b, 0, std::string("MM\0*", 4))) {
    h->format = "TIFF";
    why = TiffSize(in, b[0] == 'I', h);
  }
  if (!why.empty()) return why;
  if (!h->format.empty() && (h->width <= 0 || h->height <= 0)) {
    return "the " + h->format + " header gives an image size of " + std::to_string(h->width) + "x" +
           std::to_string(h->height);
  }
  return "";
}

cv::Mat ReadGrayImage(const std::string& path, int width, int height, const std::string& manifest,
                      const std::string& fix) {
  const std::string cannot = path + ": cannot read the image: ";
  const std::string tail = fix.empty() ? "" : " (" + fix + ")";
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw InputError(cannot + "no such file" + tail);
  if (fs::is_directory(st)) throw InputError(cannot + "it is a folder, not an image file" + tail);
  if (!fs::is_regular_file(st)) {
    throw InputError(cannot + "not a regular file (a device, pipe or socket)" + tail);
  }
  if (fs::file_size(path, ec) == 0) throw InputError(cannot + "the file is empty" + tail);
  ImageHeader h;
  if (const std::string why = ReadImageHeader(path, &h); !why.empty()) {
    throw InputError(cannot + why + tail);
  }
  auto size_text = [](long long w, long long hh) {
    return std::to_string(w) + "x" + std::to_string(hh);
  };
  const std::string want = size_text(width, height);
  if (!h.format.empty()) {
    const std::string from = " (from its " + h.format + " header)";
    if (h.width * h.height > kMaxImagePixels) {
      throw InputError(
          path + ": image is " + size_text(h.width, h.height) + from + ", " +
          std::to_string(h.width * h.height / 1000000) + " megapixels, more than the limit of " +
          std::to_string(kMaxImagePixels / 1000000) + " megapixels; not decoded" + tail);
    }
    if ((width > 0 || height > 0) && (h.width != width || h.height != height)) {
      throw InputError(path + ": image is " + size_text(h.width, h.height) + from +
                       " but image_size in " + manifest + " says " + want);
    }
  }
  cv::Mat gray;
  try {
    gray = cv::imread(path, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    throw InputError(cannot + "decoding failed (" + e.err + ")" + tail);
  }
  if (gray.empty()) {
    throw InputError(cannot +
                     (h.format.empty() ? std::string("not an image file OpenCV can read")
                                       : "the " + h.format + " data is damaged (decoding failed)") +
                     tail);
  }
  if ((width > 0 || height > 0) && (gray.cols != width || gray.rows != height)) {
    throw InputError(path + ": image is " + size_text(gray.cols, gray.rows) +
                     " but image_size in " + manifest + " says " + want);
  }
  return gray;
}

}  // namespace rwhe
