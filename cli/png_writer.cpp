// PNG (ISO/IEC 15948) with zlib (RFC 1950) around deflate stored blocks
// (RFC 1951 §3.2.4): each block is a 1-byte header (BFINAL in bit 0, BTYPE
// 00), LEN and NLEN = ~LEN as little-endian 16-bit words, then LEN raw bytes.

#include <flotsam/cli/png_writer.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace flotsam::cli {

namespace {

constexpr std::array<std::uint32_t, 256> makeCrcTable() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t n = 0; n < 256; ++n) {
    std::uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[n] = c;
  }
  return table;
}

constexpr auto kCrcTable = makeCrcTable();

void putU32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  out.push_back(std::uint8_t(v >> 24));
  out.push_back(std::uint8_t(v >> 16));
  out.push_back(std::uint8_t(v >> 8));
  out.push_back(std::uint8_t(v));
}

void putChunk(std::vector<std::uint8_t>& out, const char type[4], std::span<const std::uint8_t> data) {
  putU32(out, static_cast<std::uint32_t>(data.size()));
  const std::size_t typeAt = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), data.begin(), data.end());
  // The CRC covers the type and the data, not the length.
  putU32(out, crc32(std::span(out).subspan(typeAt)));
}

}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc) {
  crc = ~crc;
  for (std::uint8_t b : bytes) crc = kCrcTable[(crc ^ b) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

std::uint32_t adler32(std::span<const std::uint8_t> bytes, std::uint32_t adler) {
  constexpr std::uint32_t kMod = 65521;
  // 5552 is the most bytes that can be summed before s2 could overflow 32 bits.
  constexpr std::size_t kBlock = 5552;
  std::uint32_t s1 = adler & 0xFFFF, s2 = adler >> 16;
  for (std::size_t i = 0; i < bytes.size();) {
    const std::size_t end = std::min(bytes.size(), i + kBlock);
    for (; i < end; ++i) {
      s1 += bytes[i];
      s2 += s1;
    }
    s1 %= kMod;
    s2 %= kMod;
  }
  return (s2 << 16) | s1;
}

std::vector<std::uint8_t> encodePng(int width, int height, std::span<const std::uint8_t> rgb) {
  if (width <= 0 || height <= 0 ||
      rgb.size() != std::size_t(width) * std::size_t(height) * 3)
    return {};
  const std::size_t rowBytes = std::size_t(width) * 3;

  // Scanlines, each led by filter type 0 (none).
  std::vector<std::uint8_t> raw;
  raw.reserve((rowBytes + 1) * std::size_t(height));
  for (int y = 0; y < height; ++y) {
    raw.push_back(0);
    const auto row = rgb.subspan(std::size_t(y) * rowBytes, rowBytes);
    raw.insert(raw.end(), row.begin(), row.end());
  }

  constexpr std::size_t kMaxStored = 65535;
  std::vector<std::uint8_t> z;
  z.reserve(raw.size() + raw.size() / kMaxStored * 5 + 16);
  z.push_back(0x78);  // CMF: deflate, 32 KiB window
  z.push_back(0x01);  // FLG: no dictionary, fastest; (0x78·256 + 0x01) % 31 == 0
  std::size_t at = 0;
  do {
    const std::size_t len = std::min(kMaxStored, raw.size() - at);
    const bool last = at + len == raw.size();
    z.push_back(last ? 1 : 0);
    z.push_back(std::uint8_t(len & 0xFF));
    z.push_back(std::uint8_t(len >> 8));
    z.push_back(std::uint8_t(~len & 0xFF));
    z.push_back(std::uint8_t((~len >> 8) & 0xFF));
    z.insert(z.end(), raw.begin() + std::ptrdiff_t(at), raw.begin() + std::ptrdiff_t(at + len));
    at += len;
  } while (at < raw.size());
  putU32(z, adler32(raw));
  constexpr std::size_t kMaxChunk = 0x7FFFFFFF;  // PNG chunk lengths are 31-bit
  if (z.size() > kMaxChunk) return {};

  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::vector<std::uint8_t> ihdr;
  putU32(ihdr, std::uint32_t(width));
  putU32(ihdr, std::uint32_t(height));
  ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});  // 8 bits, RGB, deflate, adaptive filtering, no interlace
  putChunk(png, "IHDR", ihdr);
  putChunk(png, "IDAT", z);
  putChunk(png, "IEND", {});
  return png;
}

bool writePng(const std::filesystem::path& path, int width, int height,
              std::span<const std::uint8_t> rgb, std::string& error) {
  const std::vector<std::uint8_t> png = encodePng(width, height, rgb);
  if (png.empty()) {
    error = "cannot encode a " + std::to_string(width) + "x" + std::to_string(height) + " PNG";
    return false;
  }
  errno = 0;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) {
    error = "cannot create " + path.string() + ": " + std::strerror(errno);
    return false;
  }
  const bool written = std::fwrite(png.data(), 1, png.size(), f) == png.size();
  if (std::fclose(f) != 0 || !written) {
    error = "cannot write " + path.string() + ": " + std::strerror(errno);
    return false;
  }
  return true;
}

}  // namespace flotsam::cli
