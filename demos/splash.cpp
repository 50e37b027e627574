// Splash: a heavy brick dropped from height into a pool. Prints the brick's
// height and speed and the highest fluid particle every 0.1 s.
//
//   splash [SCENE.json] [OUT_DIR]
#include <flotsam/cli/runner.h>
#include <flotsam/cli/scene.h>

#include <cstdio>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  const std::string scenePath = argc > 1 ? argv[1] : FLOTSAM_ASSETS_DIR "/scenes/splash.json";
  const std::string outDir = argc > 2 ? argv[2] : "out/splash";
  const auto loaded = flotsam::cli::loadScene(scenePath);
  if (!loaded.ok()) {
    for (const std::string& e : loaded.errors) std::fprintf(stderr, "%s\n", e.c_str());
    return 2;
  }
  flotsam::cli::RunOptions options;
  options.outDir = outDir;
  options.progress = true;
  const auto run = flotsam::cli::runScene(*loaded.scene, options);
  if (run.status != flotsam::cli::RunStatus::Ok) {
    std::fprintf(stderr, "error: %s\n", run.message.c_str());
    return run.status == flotsam::cli::RunStatus::Diverged ? 3 : 1;
  }
  // bodies.csv columns: time,name,x,y,z,...,vx,vy,vz (9-11); fluid.csv: max_y is column 14.
  const auto bodies = flotsam::cli::readCsvRows(outDir + "/bodies.csv");
  const auto fluid = flotsam::cli::readCsvRows(outDir + "/fluid.csv");
  std::printf("\n%8s %12s %14s %16s\n", "t [s]", "brick y [m]", "brick vy [m/s]",
              "top of fluid [m]");
  for (std::size_t k = 0; k < bodies.size() && k < fluid.size(); k += 5)
    std::printf("%8.2f %12.3f %14.3f %16.3f\n", std::stod(bodies[k][0]), std::stod(bodies[k][3]),
                std::stod(bodies[k][10]), std::stod(fluid[k][14]));
  std::printf("\noutputs: %s/{bodies.csv,fluid.csv,summary.json}\n", outDir.c_str());
  return 0;
}
