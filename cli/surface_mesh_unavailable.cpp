// A build without OpenVDB: no surface reconstruction (`--surface` is
// refused with exit 2 before a run starts).
#include <flotsam/cli/surface_mesh.h>

namespace flotsam::cli {

bool surfaceReconstructionAvailable() { return false; }

bool reconstructSurface(std::span<const Vec3>, double, const SurfaceSettings&, TriangleMesh& mesh,
                        std::string& error, std::uint64_t) {
  mesh = {};
  error = "surface: this build of flotsam has no OpenVDB (install libopenvdb-dev and build again)";
  return false;
}

}  // namespace flotsam::cli
