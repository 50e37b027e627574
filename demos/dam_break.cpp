// Dam break: a water column collapses into a tank. Runs the project's scene
// file through the same reader and run loop as the `flotsam` program and
// prints a table of what happened.
//
//   dam_break [SCENE.json] [OUT_DIR]
#include <flotsam/cli/runner.h>
#include <flotsam/cli/scene.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Row {
  double time = 0, maxSpeed = 0, avgError = 0, front = 0, height = 0;
};

// The surge front (largest x) and the column height (largest y) per frame,
// read back from fluid.csv.
std::vector<Row> readFluidCsv(const std::string& path) {
  std::vector<Row> rows;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    if (v.size() < 16) continue;
    rows.push_back({v[0], v[8], v[5], v[13], v[14]});
  }
  return rows;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string scenePath = argc > 1 ? argv[1] : FLOTSAM_ASSETS_DIR "/scenes/dam_break.json";
  const std::string outDir = argc > 2 ? argv[2] : "out/dam_break";

  const flotsam::cli::SceneResult loaded = flotsam::cli::loadScene(scenePath);
  if (!loaded.ok()) {
    for (const std::string& e : loaded.errors) std::fprintf(stderr, "%s\n", e.c_str());
    return 2;
  }
  flotsam::cli::RunOptions options;
  options.outDir = outDir;
  options.progress = true;
  const flotsam::cli::RunResult run = flotsam::cli::runScene(*loaded.scene, options);
  if (run.status != flotsam::cli::RunStatus::Ok) {
    std::fprintf(stderr, "error: %s\n", run.message.c_str());
    return run.status == flotsam::cli::RunStatus::Diverged ? 3 : 1;
  }

  const auto& s = run.summary;
  std::printf("\nDam break: %zu fluid particles, %zu boundary particles, %u threads\n",
              s.fluidParticles, s.boundaryParticles, unsigned(s.threads));
  std::printf("%8s %10s %10s %12s %12s\n", "t [s]", "front [m]", "height [m]", "max v [m/s]",
              "avg rho err");
  const std::vector<Row> rows = readFluidCsv(outDir + "/fluid.csv");
  for (std::size_t k = 0; k < rows.size(); k += 5) {
    const Row& r = rows[k];
    std::printf("%8.2f %10.3f %10.3f %12.3f %11.3f%%\n", r.time, r.front, r.height, r.maxSpeed,
                100 * r.avgError);
  }
  std::printf("\n%llu steps in %.1f s wall: %.3f simulated s per wall s, %.0f particle-steps/s\n",
              static_cast<unsigned long long>(s.steps), s.wallSeconds,
              s.simulatedSeconds / s.wallSeconds,
              double(s.steps) * double(s.fluidParticles) / s.wallSeconds);
  std::printf("outputs: %s/{fluid.csv,bodies.csv,summary.json}\n", outDir.c_str());
  return 0;
}
