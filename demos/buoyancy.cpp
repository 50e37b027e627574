// Buoyancy: bricks of balsa-, pine-, oak-, ice- and steel-like density are
// dropped into a pool. When the run ends, each brick's submerged fraction is
// printed beside Archimedes' prediction, min(1, ρ_brick / ρ0).
//
//   buoyancy [SCENE.json] [OUT_DIR]
#include <flotsam/cli/archimedes.h>
#include <flotsam/cli/runner.h>
#include <flotsam/cli/scene.h>
#include <flotsam/cli/world_builder.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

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
    const double level = flotsam::cli::waterLevel(scene, sw.world->particleCount(), poses);
    for (std::size_t i = 0; i < scene.bodies.size() && i < poses.size(); ++i) {
      const auto& b = scene.bodies[i];
      const double rho = b.density ? *b.density : 0;
      const double ratio = rho / scene.fluid.restDensity;
      reports.push_back(
          {b.name, ratio, std::min(1.0, ratio),
           flotsam::cli::submergedFraction(b, poses[i].position, poses[i].rotation, level)});
    }
  };
  const auto run = flotsam::cli::runScene(scene, options);
  if (run.status != flotsam::cli::RunStatus::Ok) {
    std::fprintf(stderr, "error: %s\n", run.message.c_str());
    return run.status == flotsam::cli::RunStatus::Diverged ? 3 : 1;
  }
  std::printf("\nBuoyancy after %.1f s: %zu fluid particles, %zu boundary particles\n",
              run.summary.simulatedSeconds, run.summary.fluidParticles,
              run.summary.boundaryParticles);
  std::printf("%-8s %12s %12s %12s %10s\n", "brick", "rho/rho0", "submerged", "Archimedes",
              "error");
  for (const Report& r : reports)
    std::printf("%-8s %12.3f %12.3f %12.3f %+10.3f\n", r.name.c_str(), r.ratio, r.measured,
                r.expected, r.measured - r.expected);
  std::printf(
      "\n%llu fluid steps in %.1f s wall; outputs: %s/{bodies.csv,fluid.csv,summary.json}\n",
      static_cast<unsigned long long>(run.summary.steps), run.summary.wallSeconds, outDir.c_str());
  return 0;
}
