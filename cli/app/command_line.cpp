#include "app/command_line.h"

#include "app/options.h"

#include <flotsam/cli/surface_mesh.h>

#include <cmath>
#include <cstdio>
#include <string_view>
#include <thread>

namespace flotsam::cli {

namespace {

std::string formatRange(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

std::string shown(std::string_view text) {
  std::string out = "\"";
  for (char c : text.substr(0, 100)) out += (static_cast<unsigned char>(c) < 0x20) ? '?' : c;
  if (text.size() > 100) out += "...";
  return out + "\"";
}

}  // namespace

const char* usageText() {
  return "usage:\n"
         "  flotsam run SCENE.json [--out DIR] [--set KEY=VALUE]... [--threads N] [--vtk] [--ply] "
         "[--surface] [--png] [--html] [--quiet] [--profile]\n"
         "              [--checkpoint-every SECONDS] [--resume]\n"
         "  flotsam check SCENE.json [--set KEY=VALUE]...\n"
         "  flotsam sweep SCENE.json --vary KEY=V1,V2,... [--vary ...] --out DIR [--jobs N]\n"
         "        [--threads N] [--expect NAME.COLUMN[@T0:T1]=VALUE]...\n"
         "        [--expect-curve NAME.COLUMN=FILE]... [--within TOL]\n"
         "        [--emit-jobs FILE] [--emit-slurm FILE] [--quiet]\n"
         "  flotsam sweep --collect DIR [--expect ...]... [--expect-curve ...]... [--within TOL]\n"
         "  flotsam --help | --version\n"
         "\n"
         "run     simulates the scene and writes fluid.csv, bodies.csv and summary.json\n"
         "check   validates the scene and prints what it holds; simulates nothing\n"
         "sweep   runs the scene once per combination of the --vary values (each a run\n"
         "        into DIR/<configuration>), then collects DIR/sweep.csv, sweep.png and\n"
         "        sweep.txt: cost, and the difference from each solver/kernel family's\n"
         "        finest run; run again, it resumes. --jobs N runs N at a time;\n"
         "        --emit-jobs FILE writes one command per run for GNU parallel and\n"
         "        --emit-slurm FILE a Slurm array script instead of running; --collect DIR\n"
         "        gathers what has finished; --within TOL names the cheapest run whose\n"
         "        bodies stay within TOL m of the reference; --expect boat.y=0.17 adds\n"
         "        the difference of a last-frame value from a known answer (boat.y@2:3=0.17:\n"
         "        of its mean over 2-3 s); --expect-curve fluid.max_x=FILE the mean\n"
         "        difference from a time,value curve\n"
         "\n"
         "  --out DIR          output folder (default out/<scene name>); created if missing\n"
         "  --set KEY=VALUE    override a scene value by its dotted path, e.g.\n"
         "                     --set simulation.particle_radius=0.03 --set bodies.0.density=800\n"
         "                     (VALUE is JSON, or a string when it is not JSON); repeatable\n"
         "  --threads N        threads of the fluid (N >= 1; default: all)\n"
         "  --vtk              write frames/fluid_NNNNN.vtu, bodies_NNNNN.vtu and .pvd "
         "collections\n"
         "  --ply              write frames/fluid_NNNNN.ply point clouds (binary PLY)\n"
         "  --surface          write frames/surface_NNNNN.obj: the water surface and the bodies\n"
         "                     as triangle meshes\n"
         "  --surface-voxel R  the surface's voxel edge, in particle radii (default 0.5)\n"
         "  --surface-smoothing R\n"
         "                     the surface's kernel support, in particle radii (default 4)\n"
         "  --png              write frames/frame_NNNNN.png previews\n"
         "  --html             write view.html, a page that plays the run back in a browser\n"
         "                     (three.js from libjs-three, or the file FLOTSAM_THREE_JS names)\n"
         "  --quiet            no progress bar and no report on stdout\n"
         "  --profile          print where the wall time went, phase by phase\n"
         "  --checkpoint-every SECONDS\n"
         "                     every SECONDS simulated (at the first output frame at or after\n"
         "                     each multiple) write the run's whole state to DIR/checkpoint.bin\n"
         "  --resume           continue the run in the --out folder from its checkpoint.bin:\n"
         "                     the CSV files are cut back to it and continued, bit for bit\n"
         "                     as a run that never stopped (same scene, --set and build)\n"
         "\n"
         "exit codes: 0 finished, 1 other failure, 2 bad input, 3 the simulation diverged,\n"
         "            130 and 143 interrupted by SIGINT and SIGTERM\n";
}

ParsedCommandLine parseCommandLine(int argc, const char* const* argv) {
  ParsedCommandLine result;
  std::vector<std::string_view> args(argv + 1, argv + argc);
  for (std::string_view a : args) {
    if (a == "--") break;
    if (a == "--help" || a == "-h") {
      result.value = CommandLine{};
      result.value->command = Command::Help;
      return result;
    }
    if (a == "--version") {
      result.value = CommandLine{};
      result.value->command = Command::Version;
      return result;
    }
  }
  const auto fail = [&](std::string message) {
    result.error = std::move(message) + " (see flotsam --help)";
    result.value.reset();
    return result;
  };
  if (args.empty()) return fail("no command given: expected run, check or sweep");

  CommandLine cl;
  if (args[0] == "run")
    cl.command = Command::Run;
  else if (args[0] == "check")
    cl.command = Command::Check;
  else if (args[0] == "sweep")
    cl.command = Command::Sweep;
  else if (args[0] == "help")
    cl.command = Command::Help;
  else if (!args[0].empty() && args[0][0] == '-')
    return fail("unknown option " + shown(args[0]) +
                ": expected the command run, check or sweep first");
  else
    return fail("unknown command " + shown(args[0]) + " (expected run, check or sweep)");
  if (cl.command == Command::Sweep) cl.sweepArgs.assign(args.begin() + 1, args.end());
  if (cl.command == Command::Help || cl.command == Command::Sweep) {
    result.value = cl;
    return result;
  }
  const bool run = cl.command == Command::Run;

  std::string surfaceOption;  // the last --surface-* setting given
  bool optionsEnded = false;
  std::vector<std::string_view> positional;
  for (std::size_t i = 1; i < args.size(); ++i) {
    std::string_view a = args[i];
    if (optionsEnded || a.empty() || a[0] != '-' || a == "-") {
      positional.push_back(a);
      continue;
    }
    if (a == "--") {
      optionsEnded = true;
      continue;
    }
    // --name=value or --name value
    const OptionWord option = splitOption(a);
    const std::string_view name = option.name, inlineValue = option.value;
    const bool hasInline = option.hasValue;
    const bool takesValue = name == "--out" || name == "--set" || name == "--threads" ||
                            name == "--surface-voxel" || name == "--surface-smoothing" ||
                            name == "--checkpoint-every";
    std::string_view value;
    if (takesValue) {
      if (hasInline) {
        value = inlineValue;
      } else if (i + 1 < args.size()) {
        value = args[++i];
      } else {
        return fail(std::string(name) + " needs a value");
      }
    } else if (hasInline) {
      return fail("option " + shown(name) + " takes no value");
    }
    const auto onlyRun = [&]() {
      return fail("option " + std::string(name) + " is for run, not check");
    };
    if (name == "--set") {
      cl.overrides.emplace_back(value);
    } else if (name == "--out") {
      if (!run) return onlyRun();
      if (value.empty()) return fail("--out needs a folder");
      cl.outDir = std::string(value);
    } else if (name == "--threads") {
      if (!run) return onlyRun();
      const auto n = parseWholeNumber(value, 1, kMaxThreads);
      if (!n)
        return fail("--threads: expected a whole number from 1 to " + std::to_string(kMaxThreads) +
                    ", got " + shown(value));
      cl.threads = *n;
      const unsigned hardware = std::thread::hardware_concurrency();
      if (hardware > 0 && unsigned(cl.threads) > hardware) {
        result.warnings.push_back("warning: --threads " + std::to_string(cl.threads) +
                                  ": this machine has " + std::to_string(hardware) +
                                  " hardware threads; using " + std::to_string(hardware));
        cl.threads = int(hardware);
      }
    } else if (name == "--vtk") {
      if (!run) return onlyRun();
      cl.vtk = true;
    } else if (name == "--png") {
      if (!run) return onlyRun();
      cl.png = true;
    } else if (name == "--html") {
      if (!run) return onlyRun();
      cl.html = true;
    } else if (name == "--ply") {
      if (!run) return onlyRun();
      cl.ply = true;
    } else if (name == "--surface") {
      if (!run) return onlyRun();
      if (!surfaceReconstructionAvailable()) return fail("--" + surfaceReconstructionProblem());
      cl.surface = true;
    } else if (name == "--surface-voxel" || name == "--surface-smoothing") {
      if (!run) return onlyRun();
      const bool voxel = name == "--surface-voxel";
      const double lo = voxel ? kMinSurfaceVoxel : kMinSurfaceSmoothing;
      const double hi = voxel ? kMaxSurfaceVoxel : kMaxSurfaceSmoothing;
      const auto x = parseFiniteNumber(value);
      if (!x || *x < lo || *x > hi)
        return fail(std::string(name) + ": expected a number of particle radii from " +
                    formatRange(lo) + " to " + formatRange(hi) + ", got " + shown(value));
      (voxel ? cl.surfaceSettings.voxelSize : cl.surfaceSettings.smoothing) = *x;
      surfaceOption = std::string(name);
    } else if (name == "--checkpoint-every") {
      if (!run) return onlyRun();
      const auto x = parseFiniteNumber(value);
      if (!x || !(*x > 0) || !std::isfinite(*x))
        return fail("--checkpoint-every: expected a number of simulated seconds > 0, got " +
                    shown(value));
      cl.checkpointEvery = *x;
    } else if (name == "--resume") {
      if (!run) return onlyRun();
      cl.resume = true;
    } else if (name == "--profile") {
      if (!run) return onlyRun();
      cl.profile = true;
    } else if (name == "--quiet" || name == "-q") {
      cl.quiet = true;
    } else {
      return fail("unknown option " + shown(a));
    }
  }
  if (!surfaceOption.empty() && !cl.surface) return fail(surfaceOption + " needs --surface");
  if (positional.empty()) return fail("missing the scene file");
  if (positional.size() > 1)
    return fail("unexpected argument " + shown(positional[1]) + " (one scene file at a time)");
  cl.scene = std::string(positional[0]);
  result.value = std::move(cl);
  return result;
}

}  // namespace flotsam::cli
