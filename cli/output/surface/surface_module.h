#pragma once
// Private to flotsam::scene: the one entry point of the OpenVDB surface
// module (surface_mesh.cpp), which surface_loader.cpp finds with dlsym.
// Both sides are built together by this project, so C++ types cross it;
// the entry point fills `*mesh`, or says why not in `*error` and returns
// false (reconstructSurface makes that a Result).

#include <flotsam/cli/surface_mesh.h>

namespace flotsam::cli {

/// The arguments of reconstructSurface, and sizeof(Real) to catch a module
/// of the other precision.
struct SurfaceCall {
  std::size_t realSize = sizeof(Real);
  std::span<const Vec3> positions;
  double particleRadius = 0;
  const SurfaceSettings* settings = nullptr;
  TriangleMesh* mesh = nullptr;
  std::string* error = nullptr;
  std::uint64_t maxVoxels = 0;
};

/// The entry point's name, versioned with SurfaceCall.
inline constexpr const char* kSurfaceEntryPoint = "flotsam_surface_reconstruct_v1";

}  // namespace flotsam::cli

extern "C" bool flotsam_surface_reconstruct_v1(const flotsam::cli::SurfaceCall* call);
