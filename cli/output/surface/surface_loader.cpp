// reconstructSurface through the OpenVDB module (surface_mesh.cpp), opened
// with dlopen on first use: OpenVDB, TBB, Boost and Blosc cost every run
// 0.2 s of start-up and 29 MB of memory when linked into the program, and
// only --surface needs them. The module is looked for next to the program
// (the build's bin/), then where `cmake --install` puts it, then where this
// build made it (the tests run from other folders).
#include "output/surface/surface_module.h"

#include <dlfcn.h>
#include <unistd.h>

#include <filesystem>
#include <mutex>

namespace flotsam::cli {

namespace {

using Entry = bool (*)(const SurfaceCall*);

struct Module {
  Entry entry = nullptr;
  std::string error;  // why it could not be loaded
};

const Module& module() {
  static Module m;
  static std::once_flag loaded;
  std::call_once(loaded, [] {
#ifdef FLOTSAM_SURFACE_MODULE
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    std::vector<fs::path> candidates;
    if (!ec) {
      candidates.push_back(exe.parent_path() / FLOTSAM_SURFACE_MODULE);
      candidates.push_back(exe.parent_path() / FLOTSAM_SURFACE_MODULE_INSTALLED /
                           FLOTSAM_SURFACE_MODULE);
    }
    candidates.emplace_back(FLOTSAM_SURFACE_MODULE_BUILT);
    for (const fs::path& p : candidates) {
      if (!fs::exists(p, ec)) continue;
      void* handle = ::dlopen(p.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!handle) {
        const char* why = ::dlerror();
        m.error = "surface: cannot load " + p.string() + ": " + (why ? why : "unknown reason");
        continue;
      }
      m.entry = reinterpret_cast<Entry>(::dlsym(handle, kSurfaceEntryPoint));
      if (m.entry) return;
      m.error = "surface: " + p.string() + " has no " + kSurfaceEntryPoint;
    }
    if (m.error.empty())
      m.error = std::string("surface: the OpenVDB module ") + FLOTSAM_SURFACE_MODULE +
                " is not installed next to flotsam nor in " + FLOTSAM_SURFACE_MODULE_BUILT;
#else
    m.error =
        "surface: this build of flotsam has no OpenVDB (install libopenvdb-dev and build again)";
#endif
  });
  return m;
}

}  // namespace

bool surfaceReconstructionAvailable() { return module().entry != nullptr; }

std::string surfaceReconstructionProblem() {
  return module().entry ? std::string() : module().error;
}

Result<TriangleMesh> reconstructSurface(std::span<const Vec3> positions, double particleRadius,
                                        const SurfaceSettings& settings, std::uint64_t maxVoxels) {
  const Module& m = module();
  if (!m.entry) return fail(m.error);
  TriangleMesh mesh;
  std::string error;
  SurfaceCall call;
  call.positions = positions;
  call.particleRadius = particleRadius;
  call.settings = &settings;
  call.mesh = &mesh;
  call.error = &error;
  call.maxVoxels = maxVoxels;
  if (!m.entry(&call)) return fail(std::move(error));
  return mesh;
}

}  // namespace flotsam::cli
