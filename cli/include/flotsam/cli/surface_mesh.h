#pragma once
/// @file surface_mesh.h
/// The water surface as a closed triangle mesh, for renderers (`--surface`),
/// and triangle meshes written as Wavefront OBJ.
///
/// The surface is the level 1/2 of the fluid's colour field
///   c(x) = Σ_j W(|x − x_j|) / Σ_k W(|x_k|),
/// the kernel sum of the particles normalised by its value inside a block
/// at rest (the sum over the rest lattice of spacing 2r, so c = 1 in the
/// bulk and 1/2 on a flat free surface, a lattice spacing's half beyond the
/// outermost centres, where the fluid's volume N (2r)³ ends). The field is
/// sampled on a dense block of voxels over the particles, handed to OpenVDB
/// as a sparse grid and meshed with openvdb::tools::volumeToMesh. The kernel's support smooths the particles' lattice out of
/// the surface, where a union of spheres (OpenVDB's ParticlesToLevelSet)
/// keeps a bump per particle unless it is eroded and filtered at many times
/// the cost.

#include <flotsam/real.h>
#include <flotsam/result.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace flotsam::cli {

/// Ranges of SurfaceSettings' voxel size and smoothing, in particle radii.
inline constexpr double kMinSurfaceVoxel = 0.1;
inline constexpr double kMaxSurfaceVoxel = 4;
inline constexpr double kMinSurfaceSmoothing = 2;
inline constexpr double kMaxSurfaceSmoothing = 8;

/// Settings of the reconstruction; every field has a tested default.
struct SurfaceSettings {
  /// Voxel edge, in particle radii r, in [0.1, 4]. Default 0.5. The cost
  /// grows as its inverse cube (fewer, coarser triangles above it; details
  /// below a voxel are lost).
  double voxelSize = 0.5;
  /// Support radius of the smoothing kernel (cubic spline), in r, in [2, 8].
  /// Default 4, the simulation's own. Larger smooths more (drops and thin
  /// sheets thin out and vanish, edges round off) and costs as its cube.
  double smoothing = 4;
  /// The colour-field level meshed, in (0, 1). Default 0.5: a flat surface
  /// lands where the fluid's volume ends; lower values fatten the fluid.
  double isoValue = 0.5;
};

/// A triangle mesh: vertices (m), unit normals per vertex and triangles
/// of vertex indices, counter-clockwise seen from outside.
struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<Vec3> normals;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  /// Optional flat normals, one per triangle (unit): when there are as many
  /// as triangles, writers give each face its own normal in place of
  /// `normals` (a box's corners are shared by faces facing apart).
  std::vector<Vec3> faceNormals;
};

/// Whether surfaces can be reconstructed: this build has OpenVDB and its
/// module (loaded here, on the first call of this or reconstructSurface)
/// could be opened.
[[nodiscard]] bool surfaceReconstructionAvailable();
/// Why not, when surfaceReconstructionAvailable() is false (empty otherwise).
[[nodiscard]] std::string surfaceReconstructionProblem();

/// The surface of the fluid particles at `positions` (m) of radius
/// `particleRadius` (m, > 0). Normals are the area-weighted average of the
/// triangles' around each vertex. An error when the build has no OpenVDB, a
/// setting is out of its range, a position is not finite, or the particles'
/// box would need more than `maxVoxels` voxels (default 2^27, 512 MiB of
/// field: a splash spread over a large domain at a fine voxel size). No
/// particles give an empty mesh.
[[nodiscard]] Result<TriangleMesh> reconstructSurface(std::span<const Vec3> positions,
                                                      double particleRadius,
                                                      const SurfaceSettings& settings,
                                                      std::uint64_t maxVoxels = std::uint64_t(1)
                                                                                << 27);

/// One named mesh of an OBJ file (an object, e.g. "water" or a body's name).
struct NamedMesh {
  std::string name;
  const TriangleMesh* mesh = nullptr;
};

/// Writes the meshes to `path` as one Wavefront OBJ file, each an object
/// (`o NAME`) with vertices, normals and faces `f a//a b//b c//c`, or
/// `f a//n b//n c//n` with one normal per face when the mesh has
/// `faceNormals`; corners are shared as the mesh shares them (Blender,
/// Houdini and MeshLab import each object on its own), through a temporary
/// and a rename. An error when it cannot be written.
[[nodiscard]] Result<void> writeObj(const std::filesystem::path& path,
                                    std::span<const NamedMesh> meshes);

/// One file of a series: its name, relative to the series file's folder,
/// and its time, s.
struct SeriesFile {
  std::string name;
  double time = 0;
};

/// Writes `files` to `path` as ParaView's JSON file-series meta file
/// (`{"file-series-version": "1.0", "files": [{"name": …, "time": …}, …]}`;
/// the name is the series' file name followed by `.series`, e.g.
/// `surface.obj.series`, so ParaView opens the numbered OBJ files as one
/// time series), through a temporary and a rename. An error when it cannot
/// be written.
[[nodiscard]] Result<void> writeFileSeries(const std::filesystem::path& path,
                                           std::span<const SeriesFile> files);

}  // namespace flotsam::cli
