// Buoyancy: bricks of balsa-, pine-, oak-, ice- and steel-like density are
// dropped into a pool. When the run ends, each brick's submerged fraction is
// printed beside Archimedes' prediction, min(1, ρ_brick / ρ0).
//
//   buoyancy [SCENE.json] [OUT_DIR]
#include <flotsam/cli/runner.h>
#include <flotsam/cli/scene.h>
#include <flotsam/cli/world_builder.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace {

using flotsam::Vec3;

// Fraction of a box body's volume below `level`, by sampling its volume on
// a 24³ grid in its own frame (works at any tilt).
double submergedFraction(const flotsam::cli::BodySettings& b, const Vec3& centre,
                         const Eigen::Quaternion<flotsam::Real>& q, double level) {
  constexpr int kGrid = 24;
  const Vec3 e = b.shape.halfExtents.cast<flotsam::Real>();
  int below = 0;
  for (int i = 0; i < kGrid; ++i)
    for (int j = 0; j < kGrid; ++j)
      for (int k = 0; k < kGrid; ++k) {
        const Vec3 local = Vec3(-e.x() + 2 * e.x() * (i + 0.5f) / kGrid, -e.y() + 2 * e.y() * (j + 0.5f) / kGrid,
                                -e.z() + 2 * e.z() * (k + 0.5f) / kGrid);
        if ((q * local + centre).y() < level) ++below;
      }
  return double(below) / (kGrid * kGrid * kGrid);
}

// The water level from volumes: the fluid's own volume N (2r)³ plus what the
// bricks displace below the level, spread over the pool's floor. Read off
// the top particles instead, the level wanders by a quarter radius as the
// surface layer loses its lattice order and reads low beside the walls.
// Needs the scene's container (the pool); 0 without one.
double waterLevel(const flotsam::cli::SceneWorld& sw, const flotsam::cli::Scene& scene,
                  const std::vector<flotsam::cli::BodyPose>& poses) {
  const double r = scene.simulation.particleRadius;
  if (!scene.container) return 0;
  const auto& box = *scene.container;
  const double area = (box.max.x() - box.min.x()) * (box.max.z() - box.min.z());
  const double fluidVolume = double(sw.world->particleCount()) * 8 * r * r * r;
  // A·(L − floor) − Σ V_b f_b(L) − V_fluid rises with L: bisection.
  double lo = box.min.y(), hi = box.max.y() + 1;
  for (int it = 0; it < 40; ++it) {
    const double mid = 0.5 * (lo + hi);
    double displaced = 0;
    for (std::size_t i = 0; i < scene.bodies.size() && i < poses.size(); ++i)
      displaced += 8 * scene.bodies[i].shape.halfExtents.prod() *
                   submergedFraction(scene.bodies[i], poses[i].position, poses[i].rotation, mid);
    (area * (mid - box.min.y()) - displaced - fluidVolume > 0 ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string scenePath = argc > 1 ? argv[1] : FLOTSAM_ASSETS_DIR "/scenes/buoyancy.json";
  const std::string outDir = argc > 2 ? argv[2] : "out/buoyancy";
  const auto loaded = flotsam::cli::loadScene(scenePath);
  if (!loaded.ok()) {
    for (const std::string& e : loaded.errors) std::fprintf(stderr, "%s\n", e.c_str());
    return 2;
  }
  const flotsam::cli::Scene& scene = *loaded.scene;

  struct Report {
    std::string name;
    double ratio, expected, measured;
  };
  std::vector<Report> reports;
  flotsam::cli::RunOptions options;
  options.outDir = outDir;
  options.progress = true;
  options.onFinish = [&](const flotsam::cli::SceneWorld& sw) {
    const auto poses = flotsam::cli::bodyPoses(sw);
    const double level = waterLevel(sw, scene, poses);
    for (std::size_t i = 0; i < scene.bodies.size() && i < poses.size(); ++i) {
      const auto& b = scene.bodies[i];
      const double rho = b.density ? *b.density : 0;
      const double ratio = rho / scene.fluid.restDensity;
      reports.push_back({b.name, ratio, std::min(1.0, ratio),
                         submergedFraction(b, poses[i].position, poses[i].rotation, level)});
    }
  };
  const auto run = flotsam::cli::runScene(scene, options);
  if (run.status != flotsam::cli::RunStatus::Ok) {
    std::fprintf(stderr, "error: %s\n", run.message.c_str());
    return run.status == flotsam::cli::RunStatus::Diverged ? 3 : 1;
  }
  std::printf("\nBuoyancy after %.1f s: %zu fluid particles, %zu boundary particles\n",
              run.summary.simulatedSeconds, run.summary.fluidParticles, run.summary.boundaryParticles);
  std::printf("%-8s %12s %12s %12s %10s\n", "brick", "rho/rho0", "submerged", "Archimedes", "error");
  for (const Report& r : reports)
    std::printf("%-8s %12.3f %12.3f %12.3f %+10.3f\n", r.name.c_str(), r.ratio, r.measured,
                r.expected, r.measured - r.expected);
  std::printf("\n%llu fluid steps in %.1f s wall; outputs: %s/{bodies.csv,fluid.csv,summary.json}\n",
              static_cast<unsigned long long>(run.summary.steps), run.summary.wallSeconds, outDir.c_str());
  return 0;
}
