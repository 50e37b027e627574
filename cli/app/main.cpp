// flotsam: runs and checks scene files (shared/scene-format.md).
// Exit codes: 0 finished, 1 other failure, 2 bad input, 3 diverged, 130/143
// interrupted (SIGINT/SIGTERM).

#include <flotsam/cli/runner.h>
#include <flotsam/cli/scene.h>
#include <flotsam/cli/world_builder.h>
#include <flotsam/real.h>
#include <flotsam/sampling.h>
#include <flotsam/snapshot.h>

#include "app/command_line.h"
#include "app/exit_codes.h"
#include "app/signals.h"
#include "app/sweep/sweep.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <iterator>
#include <new>
#include <optional>
#include <string>
#include <thread>

#ifndef FLOTSAM_VERSION
#define FLOTSAM_VERSION "unknown"
#endif

namespace {

using namespace flotsam;
using namespace flotsam::cli;

void printErrors(const std::vector<std::string>& lines) {
  for (const std::string& line : lines) std::fprintf(stderr, "%s\n", line.c_str());
}

std::string vecText(const SceneVec& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "[%g, %g, %g]", v.x(), v.y(), v.z());
  return buf;
}

// A scene the world builder refused: the same line from check and run.
// The scene as the user gave it, for checkpoints: the scene file's bytes (as
// read once: a pipe cannot be read again) and the --set overrides in order.
// A checkpoint with another is refused.
std::uint64_t sceneFingerprint(const Scene& scene) {
  std::string text = std::to_string(scene.sourceHash);
  for (const std::string& o : scene.overrides) text += "\n--set " + o;
  return fnv1a64(std::as_bytes(std::span(text.data(), text.size())));
}

int setupFailed(const Scene& scene, const std::string& problem) {
  std::fprintf(stderr, "error: %s: %s\n", scene.sourceName.c_str(), problem.c_str());
  return kExitBadInput;
}

// Reads the scene and prints its warnings; prints its errors and returns nullopt when it is bad.
std::optional<Scene> readScene(const CommandLine& cl) {
  SceneResult loaded = loadScene(cl.scene, cl.overrides);
  if (!loaded.ok()) {
    printErrors(loaded.errors);
    return std::nullopt;
  }
  printErrors(loaded.scene->warnings);
  return std::move(loaded.scene);
}

// "open top (the y max face, against gravity)" or "closed": the lid that
// open_top leaves out is the face against gravity (+y when there is none).
std::string containerTopText(const Scene& scene) {
  if (!scene.container->openTop) return "closed";
  const auto face = static_cast<std::uint32_t>(topFace(scene.simulation.gravity.cast<Real>()));
  const int bit = std::countr_zero(face);
  const char* axis[] = {"x", "y", "z"};
  return std::string("open top (the ") + axis[bit / 2] + (bit % 2 ? " max" : " min") +
         " face, against gravity)";
}

// One line per body: what check knows of it once the world is built.
void printBodies(const Scene& scene, const SceneWorld& world) {
  const double rho0 = scene.fluid.restDensity;
  for (std::size_t i = 0; i < scene.bodies.size(); ++i) {
    const BodySettings& b = scene.bodies[i];
    const double volume = b.geometry.volume;
    const double mass = b.dynamic ? (b.mass ? *b.mass : *b.density * volume) : 0;
    const std::size_t samples = i < world.samplesByBody.size() ? world.samplesByBody[i] : 0;
    const std::size_t displaced = i < world.displacedByBody.size() ? world.displacedByBody[i] : 0;
    std::string shape = shapeTypeName(b.shape.type);
    if (b.shape.type == ShapeType::Convex || b.shape.type == ShapeType::Mesh)
      shape.append(" ").append(b.shape.file.filename().string());
    if (b.dynamic)
      std::printf(
          "  body %-12s dynamic, %s, mass %.4g kg, volume %.4g m³, density %.4g kg/m³ = %.3g ρ0, "
          "%zu boundary samples, %zu fluid particles displaced\n",
          b.name.c_str(), shape.c_str(), mass, volume, volume > 0 ? mass / volume : 0.0,
          volume > 0 ? mass / volume / rho0 : 0.0, samples, displaced);
    else
      std::printf(
          "  body %-12s static, %s, volume %.4g m³, %zu boundary samples, %zu fluid particles "
          "displaced\n",
          b.name.c_str(), shape.c_str(), volume, samples, displaced);
  }
}

// One line per emitter and drain.
void printSources(const Scene& scene) {
  const double r = scene.simulation.particleRadius;
  const double d3 = std::pow(2 * r, 3);
  for (std::size_t i = 0; i < scene.fluid.emitters.size(); ++i) {
    const EmitterSettings& e = scene.fluid.emitters[i];
    char shape[96];
    if (e.rectangle)
      std::snprintf(shape, sizeof shape, "rectangle %g x %g m", e.width, e.height);
    else
      std::snprintf(shape, sizeof shape, "disc of radius %g m", e.radius);
    const double rate = emitterRate(e, r);
    std::printf(
        "  emitter %zu  %s at %s, normal %s, %g m/s, %zu particles a layer, %.6g particles/s = "
        "%.4g m³/s, from %g s to %g s\n",
        i, shape, vecText(e.center).c_str(), vecText(e.normal).c_str(), e.speed,
        emitterLayerCount(e, r), rate, rate * d3, e.start,
        e.stop ? *e.stop : scene.simulation.duration);
  }
  for (std::size_t i = 0; i < scene.fluid.drains.size(); ++i)
    std::printf("  drain %zu    %s to %s\n", i, vecText(scene.fluid.drains[i].min).c_str(),
                vecText(scene.fluid.drains[i].max).c_str());
}

int checkScene(const CommandLine& cl) {
  const std::optional<Scene> read = readScene(cl);
  if (!read) return kExitBadInput;
  const Scene& scene = *read;
  const SceneWorldResult built = buildSceneWorld(scene);
  if (!built.ok()) return setupFailed(scene, built.error());
  printErrors(built->warnings);
  if (cl.quiet) return kExitOk;
  const SimulationSettings& sim = scene.simulation;
  const FluidWorld& world = *built->world;
  const FrameSchedule schedule{sim.duration, sim.outputFps};
  std::printf("scene:              %s (%s)\n", scene.name.c_str(), scene.sourceName.c_str());
  std::printf("solver:             %s\n", sim.solver.c_str());
  std::printf("kernel:             %s\n", kernelName(sim.kernel));
  std::printf("sleep:              %s\n", sim.sleep ? "on" : "off");
  if (!scene.bodies.empty()) {
    if (sim.addedMass > 0)
      std::printf(
          "coupling:           %s, bodies lighter than %g ρ0 meet the fluid with the "
          "inertia of %g of the water they displace\n",
          sim.strongCoupling ? "strong" : "weak", sim.addedMass, sim.addedMass);
    else
      std::printf("coupling:           %s\n", sim.strongCoupling ? "strong" : "weak");
  }
  if (const auto& air = scene.fluid.airDrag)
    std::printf("air drag:           on, wind %s m/s\n", vecText(air->wind).c_str());
  if (const auto& vort = scene.fluid.vorticity)
    std::printf("vorticity:          micropolar, coefficient %g m²/s, inertia %g m²\n",
                vort->coefficient, vort->inertia);
  std::printf("particle radius:    %g m\n", sim.particleRadius);
  std::printf("fluid particles:    %zu\n", world.particleCount());
  std::printf("boundary particles: %zu\n", world.boundaryParticleCount());
  std::printf("skipped in bodies:  %zu\n", built->skippedInBodies);
  if (scene.container)
    std::printf("container:          %s to %s, %s\n", vecText(scene.container->min).c_str(),
                vecText(scene.container->max).c_str(), containerTopText(scene).c_str());
  else
    std::printf("container:          none\n");
  std::printf("bodies:             %zu\n", scene.bodies.size());
  printBodies(scene, *built);
  printSources(scene);
  if (!scene.probes.empty()) {
    std::printf("probes:             %zu, written to probes.csv\n", scene.probes.size());
    for (const ProbeSettings& p : scene.probes)
      std::printf("  probe %-12s %s at %s\n", p.name.c_str(),
                  p.kind == ProbeKind::Height     ? "height"
                  : p.kind == ProbeKind::Pressure ? "pressure"
                                                  : "velocity",
                  vecText(p.at).c_str());
  }
  std::printf("duration:           %g s, %llu output frames at %g frames/s\n", sim.duration,
              static_cast<unsigned long long>(schedule.count()), sim.outputFps);
  return kExitOk;
}

// --profile: the run's wall time by phase, on stdout; set-up (reading
// meshes, sampling, filling) is what the phases leave of the whole.
void printProfile(const RunSummary& s) {
  const StepTimes& p = s.fluidPhases;
  const double setup = std::max(
      0.0, s.wallSeconds - s.fluidSeconds - s.couplingSeconds - s.bulletSeconds - s.outputSeconds);
  const struct {
    const char* name;
    double seconds;
  } rows[] = {{"neighbour search", p.search},
              {"density", p.density},
              {"non-pressure forces", p.nonPressure},
              {"pressure solve", p.pressure},
              {"integration, loads", p.integrate},
              // What a fluid step spends outside its timed phases (choosing
              // the step, the solver's set-up), so that the rows add up.
              {"fluid, other", std::max(0.0, s.fluidSeconds - p.search - p.density - p.nonPressure -
                                                 p.pressure - p.integrate)},
              {"coupling", s.couplingSeconds},
              {"Bullet", s.bulletSeconds},
              {"output", s.outputSeconds},
              {"set-up and the rest", setup}};
  std::printf("profile (wall s, share of %.3g s):\n", s.wallSeconds);
  for (const auto& r : rows)
    std::printf("  %-22s %9.3f  %5.1f %%\n", r.name, r.seconds,
                s.wallSeconds > 0 ? 100 * r.seconds / s.wallSeconds : 0.0);
  // The fluid's arrays at the end (summary.json's memory_bytes).
  static constexpr const char* kGroups[] = {"particles",        "fluid pairs", "boundary pairs",
                                            "boundary samples", "grid cells",  "other"};
  std::size_t total = 0;
  for (std::size_t bytes : s.memoryBytes) total += bytes;
  const double perParticle = s.fluidParticles > 0 ? double(s.fluidParticles) : 1;
  std::printf("memory (the fluid's arrays, MB, bytes per fluid particle):\n");
  for (std::size_t k = 0; k < s.memoryBytes.size(); ++k)
    std::printf("  %-22s %9.1f  %7.0f\n", kGroups[k], double(s.memoryBytes[k]) / 1e6,
                double(s.memoryBytes[k]) / perParticle);
  std::printf("  %-22s %9.1f  %7.0f\n", "total", double(total) / 1e6, double(total) / perParticle);
}

int runSceneCommand(const CommandLine& cl) {
  const std::optional<Scene> read = readScene(cl);
  if (!read) return kExitBadInput;
  const Scene& scene = *read;
  RunOptions options;
  options.outDir =
      cl.outDir ? std::filesystem::path(*cl.outDir) : std::filesystem::path("out") / scene.name;
  options.threads = cl.threads;
  if (options.threads == 0) {
    // Without --threads the default applies, OMP_NUM_THREADS included:
    // more than the machine's hardware threads only oversubscribes it (and
    // hundreds fail in libgomp), so it is lowered as --threads would be.
    const unsigned hardware = std::thread::hardware_concurrency();
    const char* env = std::getenv("OMP_NUM_THREADS");
    const long asked = env ? std::strtol(env, nullptr, 10) : 0;
    if (hardware > 0 && asked > long(hardware)) {
      std::fprintf(stderr,
                   "warning: OMP_NUM_THREADS=%ld: this machine has %u hardware threads; using %u\n",
                   asked, hardware, hardware);
      options.threads = int(hardware);
    }
  }
  options.vtk = cl.vtk;
  options.png = cl.png;
  options.html = cl.html;
  // Where three.js is, when not where libjs-three puts it.
  if (const char* threeJs = std::getenv("FLOTSAM_THREE_JS"); threeJs && *threeJs)
    options.threeJs = threeJs;
  options.ply = cl.ply;
  options.surface = cl.surface;
  options.surfaceSettings = cl.surfaceSettings;
  options.progress = !cl.quiet;
  options.stopSignal = &installStopSignals();
  options.checkpointEvery = cl.checkpointEvery;
  options.resume = cl.resume;
  options.sceneFingerprint = sceneFingerprint(scene);

  const RunResult result = runScene(scene, options);
  const RunSummary& s = result.summary;
  const std::string out = options.outDir.string();
  switch (result.status) {
    case RunStatus::Ok:
      if (!cl.quiet) {
        const double rate = s.wallSeconds > 0 ? s.simulatedSeconds / s.wallSeconds : 0;
        std::printf("flotsam: finished %s\n", scene.name.c_str());
        std::printf("  particles:          %zu fluid, %zu boundary\n", s.fluidParticles,
                    s.boundaryParticles);
        std::printf("  steps:              %llu in %.3g wall s (%d thread%s)\n",
                    static_cast<unsigned long long>(s.steps), s.wallSeconds, s.threads,
                    s.threads == 1 ? "" : "s");
        std::printf("  speed:              %.3g simulated s per wall s\n", rate);
        std::printf("  avg density error:  %.3g %% (max %.3g %%)\n", 100 * s.avgDensityError,
                    100 * s.maxDensityError);
        std::printf("  outputs:            %s\n", out.c_str());
      }
      if (cl.profile) printProfile(s);
      return kExitOk;
    case RunStatus::Diverged:
      if (cl.profile) printProfile(s);
      std::fprintf(stderr, "error: %s: %s\n", scene.sourceName.c_str(), result.message.c_str());
      std::fprintf(stderr,
                   "flotsam: the outputs in %s are complete up to the last frame before that\n",
                   out.c_str());
      return kExitDiverged;
    case RunStatus::BadInput:
      return setupFailed(scene, result.message);
    case RunStatus::Interrupted:
      std::fprintf(stderr, "error: %s: %s\n", scene.sourceName.c_str(), result.message.c_str());
      std::fprintf(stderr,
                   "flotsam: the outputs in %s are complete up to the last frame before that\n",
                   out.c_str());
      return exitCodeForSignal(result.signal);
    case RunStatus::BadCheckpoint:
      std::fprintf(stderr, "error: %s\n", result.message.c_str());
      return kExitBadInput;
    case RunStatus::Failed:
      break;
  }
  std::fprintf(stderr, "error: %s\n", result.message.c_str());
  return kExitFailure;
}

int flotsamMain(int argc, const char* const* argv) {
  const ParsedCommandLine parsed = parseCommandLine(argc, argv);
  if (!parsed.value) {
    std::fprintf(stderr, "error: %s\n", parsed.error.c_str());
    return kExitBadInput;
  }
  printErrors(parsed.warnings);
  const CommandLine& cl = *parsed.value;
  switch (cl.command) {
    case Command::Help:
      std::fputs(usageText(), stdout);
      return kExitOk;
    case Command::Version:
      std::printf("flotsam %s (%s precision)\n", FLOTSAM_VERSION, kPrecisionName);
      return kExitOk;
    case Command::Check:
      return checkScene(cl);
    case Command::Run:
      return runSceneCommand(cl);
    case Command::Sweep: {
      std::vector<const char*> args;
      for (const std::string& a : cl.sweepArgs) args.push_back(a.c_str());
      return sweepCommand(args);
    }
  }
  return kExitFailure;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return flotsamMain(argc, argv);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "error: out of memory\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: internal error: %s\n", e.what());
  }
  return kExitFailure;
}
