#pragma once
/// @file ply_writer.h
/// Particle frames as PLY point clouds (binary little-endian), which
/// Blender, Houdini, MeshLab and Open3D read: one vertex per particle with
/// its position (x, y, z) and point data as further vertex properties.

#include "output/vtk_writer.h"

namespace flotsam::cli {

/// Writes `points` (m) and `data` to `path` as a binary little-endian PLY
/// file with no faces (through a temporary and a rename). A scalar array
/// becomes the property of its name, a vector array three (NAME_x, NAME_y,
/// NAME_z); Reals as float (double in the double build), ids as uint.
/// `fields` go into the header as `comment NAME VALUE` lines (PLY has no
/// other place for them). An error when a size disagrees or the file
/// cannot be written.
[[nodiscard]] Result<void> writePlyPoints(const std::filesystem::path& path,
                                          std::span<const Vec3> points,
                                          std::span<const VtkPointData> data,
                                          std::span<const VtkFieldValue> fields);

}  // namespace flotsam::cli
