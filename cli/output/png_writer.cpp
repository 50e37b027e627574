// PNG (ISO/IEC 15948): signature, IHDR, one IDAT holding the zlib stream of
// the filtered scanlines, IEND. Filters (§9.2) work on bytes, with the
// previous pixel 3 bytes back for RGB.

#include "output/png_writer.h"

#include "output/output_files.h"

#include <zlib.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace flotsam::cli {

namespace {

constexpr int kBytesPerPixel = 3;

void putU32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  out.push_back(std::uint8_t(v >> 24));
  out.push_back(std::uint8_t(v >> 16));
  out.push_back(std::uint8_t(v >> 8));
  out.push_back(std::uint8_t(v));
}

void putChunk(std::vector<std::uint8_t>& out, const char type[4],
              std::span<const std::uint8_t> data) {
  putU32(out, static_cast<std::uint32_t>(data.size()));
  const std::size_t typeAt = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), data.begin(), data.end());
  // The CRC covers the type and the data, not the length.
  const auto covered = std::span(out).subspan(typeAt);
  putU32(out, std::uint32_t(::crc32(::crc32(0, nullptr, 0), covered.data(), uInt(covered.size()))));
}

std::uint8_t paeth(int a, int b, int c) {
  const int p = a + b - c;
  const int pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return std::uint8_t(a);
  return std::uint8_t(pb <= pc ? b : c);
}

// Filters `row` (previous row `up`, zeros for the first) with filter type
// `type` (0 none, 1 sub, 2 up, 3 average, 4 Paeth) into `out`.
void filterRow(int type, std::span<const std::uint8_t> row, std::span<const std::uint8_t> up,
               std::span<std::uint8_t> out) {
  for (std::size_t i = 0; i < row.size(); ++i) {
    const int a = i >= kBytesPerPixel ? row[i - kBytesPerPixel] : 0;
    const int b = up[i];
    const int c = i >= kBytesPerPixel ? up[i - kBytesPerPixel] : 0;
    int predicted = 0;
    switch (type) {
      case 1:
        predicted = a;
        break;
      case 2:
        predicted = b;
        break;
      case 3:
        predicted = (a + b) / 2;
        break;
      case 4:
        predicted = paeth(a, b, c);
        break;
      default:
        break;
    }
    out[i] = std::uint8_t(row[i] - predicted);
  }
}

// Sum of the filtered bytes read as signed: small when the filter predicts well.
std::uint64_t cost(std::span<const std::uint8_t> filtered) {
  std::uint64_t sum = 0;
  for (std::uint8_t v : filtered) sum += std::uint64_t(std::abs(int(std::int8_t(v))));
  return sum;
}

}  // namespace

std::vector<std::uint8_t> encodePng(int width, int height, std::span<const std::uint8_t> rgb) {
  if (width <= 0 || height <= 0 ||
      rgb.size() != std::size_t(width) * std::size_t(height) * kBytesPerPixel)
    return {};
  const std::size_t rowBytes = std::size_t(width) * kBytesPerPixel;

  // Scanlines, each led by the type of the filter that suits it best.
  std::vector<std::uint8_t> raw((rowBytes + 1) * std::size_t(height));
  const std::vector<std::uint8_t> zeros(rowBytes, 0);
  std::array<std::vector<std::uint8_t>, 5> trial;
  for (auto& t : trial) t.resize(rowBytes);
  for (int y = 0; y < height; ++y) {
    const auto row = rgb.subspan(std::size_t(y) * rowBytes, rowBytes);
    const auto up = y > 0 ? rgb.subspan(std::size_t(y - 1) * rowBytes, rowBytes) : std::span(zeros);
    int best = 0;
    std::uint64_t bestCost = ~std::uint64_t(0);
    for (int type = 0; type < 5; ++type) {
      filterRow(type, row, up, trial[std::size_t(type)]);
      const std::uint64_t c = cost(trial[std::size_t(type)]);
      if (c < bestCost) best = type, bestCost = c;
    }
    std::uint8_t* out = &raw[std::size_t(y) * (rowBytes + 1)];
    out[0] = std::uint8_t(best);
    std::memcpy(out + 1, trial[std::size_t(best)].data(), rowBytes);
  }

  uLongf zSize = compressBound(uLong(raw.size()));
  std::vector<std::uint8_t> z(zSize);
  if (compress2(z.data(), &zSize, raw.data(), uLong(raw.size()), Z_DEFAULT_COMPRESSION) != Z_OK)
    return {};
  z.resize(zSize);
  constexpr std::size_t kMaxChunk = 0x7FFFFFFF;  // PNG chunk lengths are 31-bit
  if (z.size() > kMaxChunk) return {};

  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::vector<std::uint8_t> ihdr;
  putU32(ihdr, std::uint32_t(width));
  putU32(ihdr, std::uint32_t(height));
  ihdr.insert(ihdr.end(),
              {8, 2, 0, 0, 0});  // 8 bits, RGB, deflate, adaptive filtering, no interlace
  putChunk(png, "IHDR", ihdr);
  putChunk(png, "IDAT", z);
  putChunk(png, "IEND", {});
  return png;
}

Result<void> writePng(const std::filesystem::path& path, int width, int height,
                      std::span<const std::uint8_t> rgb) {
  const std::vector<std::uint8_t> png = encodePng(width, height, rgb);
  if (png.empty())
    return fail("cannot encode a " + std::to_string(width) + "x" + std::to_string(height) + " PNG");
  // Through a temporary and a rename: never a truncated frame under its name.
  return writeFileAtomically(
      path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace flotsam::cli
