#pragma once
/// @file png_writer.h
/// A dependency-free PNG encoder: 8-bit RGB, no filtering, the image data in
/// "stored" (uncompressed) deflate blocks inside a zlib stream. Files are
/// larger than compressed ones (about width·height·3 bytes) but need no zlib.

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace flotsam::cli {

/// CRC-32 (ISO-HDLC, as PNG chunks use) of `bytes`, continuing from `crc`
/// (pass 0 to start).
[[nodiscard]] std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);

/// Adler-32 (as zlib streams end with) of `bytes`, continuing from `adler` (pass 1 to start).
[[nodiscard]] std::uint32_t adler32(std::span<const std::uint8_t> bytes, std::uint32_t adler = 1);

/// The PNG file for an RGB image of `width` × `height` pixels, `rgb` holding
/// 3 bytes per pixel, rows top to bottom. Empty when the sizes disagree or
/// are not positive.
[[nodiscard]] std::vector<std::uint8_t> encodePng(int width, int height,
                                                  std::span<const std::uint8_t> rgb);

/// Encodes and writes a PNG to `path`. False and a message in `error` on failure.
[[nodiscard]] bool writePng(const std::filesystem::path& path, int width, int height,
                            std::span<const std::uint8_t> rgb, std::string& error);

}  // namespace flotsam::cli
