#pragma once
/// @file vtk_writer.h
/// Particle frames for ParaView: VTK XML UnstructuredGrid files (.vtu) with
/// one vertex cell per point, so that ParaView shows the points without a
/// Glyph filter, and a .pvd collection that gives each frame its time.
/// Arrays are stored once, raw, in the file's appended section: each the
/// machine's little- or big-endian values behind a UInt64 byte count (VTK
/// XML "appended raw", which ParaView and meshio read; a third the size of
/// inline base64 and written at the speed of a copy).

#include <flotsam/real.h>
#include <flotsam/result.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace flotsam::cli {

/// One point-data array of a .vtu file.
struct VtkPointData {
  /// Array name as ParaView lists it ("velocity", "density").
  std::string name;
  /// Values per point: 1 (a scalar) or 3 (a vector).
  int components = 1;
  /// components × point count values, point by point: Reals (Float32, or
  /// Float64 in the double build) or unsigned integers (UInt32, e.g. ids).
  std::variant<std::span<const Real>, std::span<const std::uint32_t>> values;
};

/// One value of a .vtu file's field data (a Float64 array of one tuple,
/// e.g. the frame's "time" in s or the "particle_radius" in m).
struct VtkFieldValue {
  std::string name;
  double value = 0;
};

/// Writes `points` (m), `data` and `fields` to `path` as a .vtu file with one
/// vertex cell per point (through a temporary and a rename). An error when
/// a size disagrees, there are 2^31 points or more (the cells' Int32
/// indices), or the file cannot be written.
[[nodiscard]] Result<void> writeVtuPoints(const std::filesystem::path& path,
                                          std::span<const Vec3> points,
                                          std::span<const VtkPointData> data,
                                          std::span<const VtkFieldValue> fields = {});

/// A .pvd collection: the list of frames with their times. The file is valid
/// after every add(): each entry is written over the closing tags, which are
/// then written again (a run that stops early leaves a collection ParaView
/// opens, and a long run does not rewrite the whole list per frame).
class PvdCollection {
 public:
  /// A collection with no file yet; call open().
  PvdCollection() = default;
  /// Closes the file; what was added stays valid.
  ~PvdCollection();
  PvdCollection(const PvdCollection&) = delete;
  PvdCollection& operator=(const PvdCollection&) = delete;

  /// Creates (or truncates) the collection at `path`, empty; the error says why not.
  [[nodiscard]] Result<void> open(const std::filesystem::path& path);
  /// Adds a frame: `file` relative to the collection's folder, at `time` s.
  /// On failure, an error, and the collection is put back as it was (the
  /// frames added before, closed by its trailer).
  [[nodiscard]] Result<void> add(double time, std::string_view file);
  /// Closes the file.
  void close();

 private:
  int m_fd = -1;
  std::uint64_t m_size = 0;  // bytes in the file, trailer included
  std::filesystem::path m_path;
};

}  // namespace flotsam::cli
