#pragma once
/// @file png_writer.h
/// A PNG encoder for preview frames: 8-bit RGB, each row filtered with the
/// PNG filter that makes it smallest (the usual minimum-sum-of-absolute-
/// differences heuristic), the filtered rows deflated by zlib.

#include <flotsam/result.h>

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace flotsam::cli {

/// The PNG file for an RGB image of `width` × `height` pixels, `rgb` holding
/// 3 bytes per pixel, rows top to bottom. Empty when the sizes disagree or
/// are not positive.
[[nodiscard]] std::vector<std::uint8_t> encodePng(int width, int height,
                                                  std::span<const std::uint8_t> rgb);

/// Encodes and writes a PNG to `path` (through `path.tmp` and a rename, so no
/// truncated file is ever left under `path`); the error says why not.
[[nodiscard]] Result<void> writePng(const std::filesystem::path& path, int width, int height,
                                    std::span<const std::uint8_t> rgb);

}  // namespace flotsam::cli
