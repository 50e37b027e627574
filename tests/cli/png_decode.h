#pragma once
// A PNG decoder for the tests (ISO/IEC 15948): 8-bit greyscale, RGB, grey
// with alpha and RGBA, not interlaced — what the preview writer and
// Chromium's screenshots write. Independent of cli/output/png_writer.cpp.

#include <zlib.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace flotsam::test {

/// A decoded image, 3 bytes per pixel (alpha dropped), rows top to bottom.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
  /// Pixel (x, y), channel c.
  [[nodiscard]] std::uint8_t at(int x, int y, int c) const {
    return rgb[3 * (std::size_t(y) * std::size_t(width) + std::size_t(x)) + std::size_t(c)];
  }
};

/// The image in `png`, or an empty one (width 0) and `error` when it is not
/// a PNG this decoder reads.
inline RgbImage decodePng(const std::string& png, std::string& error) {
  RgbImage img;
  const auto u32 = [&](std::size_t at) {
    return std::uint32_t(std::uint8_t(png[at])) << 24 |
           std::uint32_t(std::uint8_t(png[at + 1])) << 16 |
           std::uint32_t(std::uint8_t(png[at + 2])) << 8 | std::uint32_t(std::uint8_t(png[at + 3]));
  };
  if (png.size() < 8 || std::memcmp(png.data(), "\x89PNG\r\n\x1a\n", 8) != 0) {
    error = "no PNG signature";
    return img;
  }
  int width = 0, height = 0, channels = 0;
  std::string idat;
  for (std::size_t at = 8; at + 12 <= png.size();) {
    const std::uint32_t len = u32(at);
    const std::string type = png.substr(at + 4, 4);
    if (at + 12 + len > png.size()) break;
    if (type == "IHDR") {
      width = int(u32(at + 8));
      height = int(u32(at + 12));
      const int depth = std::uint8_t(png[at + 16]), colour = std::uint8_t(png[at + 17]);
      const int interlace = std::uint8_t(png[at + 20]);
      channels = colour == 0 ? 1 : colour == 2 ? 3 : colour == 4 ? 2 : colour == 6 ? 4 : 0;
      if (depth != 8 || channels == 0 || interlace != 0) {
        error = "unsupported PNG: depth " + std::to_string(depth) + ", colour type " +
                std::to_string(colour) + ", interlace " + std::to_string(interlace);
        return img;
      }
    } else if (type == "IDAT") {
      idat += png.substr(at + 8, len);
    }
    at += 12 + len;
  }
  if (width <= 0 || height <= 0) {
    error = "no IHDR";
    return img;
  }
  const std::size_t stride = std::size_t(width) * std::size_t(channels);
  std::vector<std::uint8_t> raw((stride + 1) * std::size_t(height));
  uLongf rawSize = uLongf(raw.size());
  if (uncompress(raw.data(), &rawSize, reinterpret_cast<const Bytef*>(idat.data()),
                 uLong(idat.size())) != Z_OK ||
      rawSize != raw.size()) {
    error = "the image data does not inflate to its size";
    return img;
  }
  std::vector<std::uint8_t> pixels(stride * std::size_t(height));
  for (int y = 0; y < height; ++y) {
    const std::uint8_t filter = raw[std::size_t(y) * (stride + 1)];
    const std::uint8_t* in = &raw[std::size_t(y) * (stride + 1) + 1];
    std::uint8_t* out = &pixels[std::size_t(y) * stride];
    const std::uint8_t* up = y > 0 ? out - stride : nullptr;
    for (std::size_t i = 0; i < stride; ++i) {
      const int a = i >= std::size_t(channels) ? out[i - std::size_t(channels)] : 0;
      const int b = up ? up[i] : 0;
      const int c = up && i >= std::size_t(channels) ? up[i - std::size_t(channels)] : 0;
      int pred = 0;
      if (filter == 1) pred = a;
      if (filter == 2) pred = b;
      if (filter == 3) pred = (a + b) / 2;
      if (filter == 4) {
        const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
        pred = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      if (filter > 4) {
        error = "unknown filter " + std::to_string(filter);
        return img;
      }
      out[i] = std::uint8_t(in[i] + pred);
    }
  }
  img.width = width;
  img.height = height;
  img.rgb.resize(std::size_t(width) * std::size_t(height) * 3);
  for (std::size_t p = 0; p < std::size_t(width) * std::size_t(height); ++p)
    for (int k = 0; k < 3; ++k)
      img.rgb[3 * p + std::size_t(k)] =
          pixels[p * std::size_t(channels) + (channels < 3 ? 0 : std::size_t(k))];
  return img;
}

}  // namespace flotsam::test
