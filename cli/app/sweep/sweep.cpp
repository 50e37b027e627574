// `flotsam sweep`: the command line, the check of every configuration before
// any runs, the manifest, and the three ways to run it (locally, N at a time;
// a job file for GNU parallel; a Slurm array script). All three run the same
// `flotsam sweep --run-one DIR K` step or its body, so their outputs agree.

#include "app/sweep/sweep.h"

#include "app/exit_codes.h"
#include "app/options.h"
#include "app/sweep/sweep_args.h"

#include "app/sweep/sweep_process.h"
#include "output/output_files.h"
#include "run/csv_rows.h"
#include "scene/json_reader.h"

#include <flotsam/cli/scene.h>

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <string_view>
#include <thread>

namespace flotsam::cli {

namespace {

using OrderedJson = nlohmann::ordered_json;
// More runs than this in one sweep is a typo in a --vary, not a study.
constexpr std::size_t kMaxConfigurations = 10000;

// A word for a POSIX shell: single-quoted.
std::string shellQuoted(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'')
      out += "'\\''";
    else
      out += c;
  }
  return out + "'";
}

// Whether NAME.COLUMN names a column of the scene's outputs; its problem otherwise.
std::string checkSeries(const std::string& who, const std::string& column, const Scene& scene) {
  const bool fluid = who == "fluid";
  const std::string_view header = fluid ? kFluidCsvHeader : kBodiesCsvHeader;
  bool known = false;
  for (std::size_t start = 0; start <= header.size();) {
    const std::size_t comma = std::min(header.find(',', start), header.size());
    if (header.substr(start, comma - start) == column) known = true;
    start = comma + 1;
  }
  if (!known || column == "time" || column == "name")
    return "\"" + column + "\" is not a column of " + (fluid ? "fluid.csv" : "bodies.csv");
  if (!fluid && std::none_of(scene.bodies.begin(), scene.bodies.end(),
                             [&](const BodySettings& b) { return b.name == who; }))
    return "no body named \"" + who + "\" in the scene (or \"fluid\" for fluid.csv)";
  return {};
}

// The problem of an --expect, or empty.
std::string checkExpect(const std::string& text, const Scene& scene) {
  const Result<SweepExpect> e = parseSweepExpect(text);
  return e ? checkSeries(e->name, e->column, scene) : e.error();
}

// The problem of an --expect-curve (its file read), or empty.
std::string checkCurve(const std::string& text, const Scene& scene) {
  const Result<SweepCurve> c = parseSweepCurve(text);
  return c ? checkSeries(c->name, c->column, scene) : c.error();
}

// Reads every configuration's scene and fills in its family and coarseness.
// Prints every problem once (a bad value shows in many configurations) and
// returns false when there were any.
bool checkConfigurations(SweepManifest& manifest, const std::string& sceneArg) {
  std::vector<std::string> lines;
  std::set<std::string> seen;
  const auto add = [&](const std::string& line) {
    if (seen.insert(line).second) lines.push_back(line);
  };
  std::set<std::string> dynamic;
  bool first = true;
  for (SweepConfiguration& c : manifest.configurations) {
    SceneResult loaded = loadScene(sceneArg, c.overrides);
    for (const std::string& e : loaded.errors) add(e);
    if (!loaded.ok()) continue;
    const Scene& scene = *loaded.scene;
    const SimulationSettings& sim = scene.simulation;
    c.family = sim.solver + "/" + kernelName(sim.kernel);
    c.coarseness = {sim.particleRadius, sim.maxDensityError,      sim.maxDivergenceError, sim.cfl,
                    sim.dtMax,          sim.fixedDt.value_or(0.0)};
    for (const BodySettings& b : scene.bodies)
      if (b.dynamic && dynamic.insert(b.name).second) manifest.dynamicBodies.push_back(b.name);
    if (first) {
      for (const std::string& e : manifest.expect)
        if (const std::string problem = checkExpect(e, scene); !problem.empty())
          add("error: --expect " + echoedText(e) + ": " + problem);
      for (const std::string& e : manifest.expectCurves)
        if (const std::string problem = checkCurve(e, scene); !problem.empty())
          add("error: --expect-curve " + echoedText(e) + ": " + problem);
    }
    first = false;
  }
  for (const std::string& line : lines) std::fprintf(stderr, "%s\n", line.c_str());
  return lines.empty();
}

// Holds DIR/.sweep.lock for the rest of the process (closed at exit), so
// that two sweeps never run into one folder; the runs lock their own.
bool lockSweepFolder(const std::filesystem::path& dir) {
  const std::filesystem::path path = dir / ".sweep.lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd < 0) {
    std::fprintf(stderr, "error: cannot create %s: %s\n", path.string().c_str(),
                 std::strerror(errno));
    return false;
  }
  while (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (errno == EINTR) continue;
    std::fprintf(stderr,
                 "error: the sweep folder %s is in use by another sweep: wait for it to end or "
                 "give this one another --out\n",
                 dir.string().c_str());
    ::close(fd);
    return false;
  }
  return true;
}

bool writeText(const std::filesystem::path& path, const std::string& text) {
  const Result<void> written = writeFileAtomically(path, text);
  if (!written) std::fprintf(stderr, "error: %s\n", written.error().c_str());
  return written.ok();
}

bool writeJobFile(const std::filesystem::path& file, const SweepManifest& m,
                  const std::filesystem::path& dir, const std::string& program) {
  std::string text;
  for (std::size_t k = 0; k < m.configurations.size(); ++k)
    text += shellQuoted(program) + " sweep --run-one " + shellQuoted(dir.string()) + " " +
            std::to_string(k) + "\n";
  return writeText(file, text);
}

// DIR for a `#SBATCH --output="..."` line, its opening quote included and
// not its closing one: '%' doubled (Slurm's file name patterns), the rest as
// is (the caller refuses '"' and line breaks).
std::string slurmQuoted(const std::filesystem::path& dir) {
  std::string out = "\"";
  for (char c : dir.string()) {
    if (c == '%') out += '%';
    out += c;
  }
  return out;
}

bool writeSlurmScript(const std::filesystem::path& file, const SweepManifest& m,
                      const std::filesystem::path& dir, const std::string& program) {
  std::ostringstream s;
  s << "#!/bin/sh\n"
    << "# The " << m.configurations.size() << " runs of the sweep in " << dir.string()
    << " (sweep.json) as a Slurm array.\n"
    << "# Submit with: sbatch " << file.filename().string() << "; then: flotsam sweep --collect "
    << dir.string() << "\n"
    << "#SBATCH --job-name=flotsam-sweep\n"
    << "#SBATCH --array=0-" << (m.configurations.size() - 1) << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=" << m.threads << "\n"
    << "#SBATCH --output=" << slurmQuoted(dir) << "/slurm-%A_%a.out\"\n"
    << "exec " << shellQuoted(program) << " sweep --run-one " << shellQuoted(dir.string())
    << " \"$SLURM_ARRAY_TASK_ID\"\n";
  return writeText(file, s.str());
}

int sweepRunOne(const SweepArgs& a) {
  const std::filesystem::path dir = absolutePath(*a.runOneDir);
  const Result<SweepManifest> m = readManifest(dir);
  if (!m) {
    std::fprintf(stderr, "error: %s\n", m.error().c_str());
    return kExitBadInput;
  }
  if (a.runOneIndex >= m->configurations.size()) {
    std::fprintf(stderr, "error: --run-one %s %zu: the sweep has configurations 0 to %zu\n",
                 dir.string().c_str(), a.runOneIndex, m->configurations.size() - 1);
    return kExitBadInput;
  }
  const std::size_t index[] = {a.runOneIndex};
  const SweepRunReport report = runSweepConfigurations(*m, dir, index, 1, a.quiet);
  if (report.signal != 0) return exitCodeForSignal(report.signal);
  // A diverged run is a finished result of the sweep (its row says so), not
  // a failed job for parallel or Slurm to retry or report.
  return report.lastExitCode == kExitDiverged ? kExitOk : report.lastExitCode;
}

int sweepCreate(const SweepArgs& a) {
  if (!a.scene) {
    std::fprintf(stderr, "error: sweep: missing the scene file\n%s", sweepUsage());
    return kExitBadInput;
  }
  if (a.variations.empty()) {
    std::fprintf(stderr, "error: sweep: nothing to vary: give --vary KEY=V1,V2,...\n");
    return kExitBadInput;
  }
  if (!a.outDir) {
    std::fprintf(stderr, "error: sweep: --out DIR is required (the sweep's folder)\n");
    return kExitBadInput;
  }
  double total = 1;
  for (const SweepVariation& v : a.variations) total *= double(v.values.size());
  if (total > double(kMaxConfigurations)) {
    std::fprintf(stderr, "error: sweep: %.0f configurations: more than %zu\n", total,
                 kMaxConfigurations);
    return kExitBadInput;
  }
  for (const std::string& o : a.overrides) {
    const std::string key = o.substr(0, o.find('='));
    for (const SweepVariation& v : a.variations)
      if (v.key == key) {
        std::fprintf(stderr, "error: sweep: --set %s: %s is also varied (--vary)\n",
                     echoedText(o).c_str(), echoedText(key).c_str());
        return kExitBadInput;
      }
  }
  const bool emitted = a.emitJobs || a.emitSlurm;
  const std::filesystem::path dir = absolutePath(*a.outDir);
  if (emitted && dir.string().find_first_of("\n\r\"") != std::string::npos) {
    std::fprintf(stderr,
                 "error: sweep: --out %s: a folder whose name holds a line break or '\"' cannot "
                 "be written into a job file or a Slurm script\n",
                 echoedText(dir.string()).c_str());
    return kExitBadInput;
  }
  SweepManifest m;
  m.scene = absolutePath(*a.scene);
  m.variations = a.variations;
  m.overrides = a.overrides;
  m.configurations = sweepProduct(m.variations);
  // --set first, so that each configuration's own values follow it.
  for (SweepConfiguration& c : m.configurations)
    c.overrides.insert(c.overrides.begin(), a.overrides.begin(), a.overrides.end());
  m.expect = a.expect;
  m.expectCurves = a.expectCurves;
  m.within = a.within;
  const int hardware = std::max(1, int(std::thread::hardware_concurrency()));
  // Emitted jobs run on machines this one knows nothing of: without
  // --threads each run takes one thread, and parallel or Slurm share the
  // cores out (a count of this machine's cores would be asked of every node).
  m.threads = a.threads > 0 ? a.threads : emitted ? 1 : std::max(1, hardware / a.jobs);
  // The scene as typed, so that its lines read as `flotsam check` prints them.
  if (!checkConfigurations(m, *a.scene)) return kExitBadInput;

  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    std::fprintf(stderr, "error: %s: cannot create the folder: %s\n", dir.string().c_str(),
                 ec.message().c_str());
    return kExitFailure;
  }
  if (!lockSweepFolder(dir)) return kExitFailure;
  if (std::filesystem::exists(dir / "sweep.json")) {
    const Result<SweepManifest> old = readManifest(dir);
    const auto sameSweep = [&] {
      if (!old || old->scene != m.scene || old->configurations.size() != m.configurations.size())
        return false;
      for (std::size_t k = 0; k < m.configurations.size(); ++k)
        if (old->configurations[k].overrides != m.configurations[k].overrides) return false;
      return true;
    };
    if (!sameSweep()) {
      std::fprintf(stderr,
                   "error: %s: holds another sweep (%s); resume it with its own command, or "
                   "choose another --out\n",
                   (dir / "sweep.json").string().c_str(),
                   old ? (old->scene.string() + ", " + std::to_string(old->configurations.size()) +
                          " configurations")
                             .c_str()
                       : old.error().c_str());
      return kExitBadInput;
    }
  }
  if (!writeText(dir / "sweep.json", manifestText(m))) return kExitFailure;

  const std::string program = selfExecutable();
  if (a.emitJobs || a.emitSlurm) {
    if (a.emitJobs) {
      if (!writeJobFile(*a.emitJobs, m, dir, program)) return kExitFailure;
      // --jobs when given; otherwise as many runs as the running machine's
      // cores hold at --threads each (parallel's own default is one per core).
      std::string parallel = "parallel";
      if (a.jobsGiven)
        parallel += " -j " + std::to_string(a.jobs);
      else if (m.threads > 1)
        parallel += " -j $(( ($(nproc) + " + std::to_string(m.threads - 1) + ") / " +
                    std::to_string(m.threads) + " ))";
      if (!a.quiet)
        std::printf("wrote %s: %zu runs; e.g. %s < %s, then flotsam sweep --collect %s\n",
                    a.emitJobs->c_str(), m.configurations.size(), parallel.c_str(),
                    shellQuoted(*a.emitJobs).c_str(), shellQuoted(dir.string()).c_str());
    }
    if (a.emitSlurm) {
      if (!writeSlurmScript(*a.emitSlurm, m, dir, program)) return kExitFailure;
      if (!a.quiet)
        std::printf(
            "wrote %s: a Slurm array of %zu runs; sbatch %s, then flotsam sweep --collect %s\n",
            a.emitSlurm->c_str(), m.configurations.size(), a.emitSlurm->c_str(),
            dir.string().c_str());
    }
    return kExitOk;
  }

  std::vector<std::size_t> all(m.configurations.size());
  for (std::size_t k = 0; k < all.size(); ++k) all[k] = k;
  const SweepRunReport report = runSweepConfigurations(m, dir, all, a.jobs, a.quiet);
  if (report.signal != 0) {
    std::fprintf(stderr,
                 "flotsam: sweep interrupted: %zu of %zu runs finished; the same command resumes "
                 "it\n",
                 report.finished + report.skipped, m.configurations.size());
    return exitCodeForSignal(report.signal);
  }
  if (!a.quiet)
    std::fprintf(stderr, "sweep: %zu run, %zu finished earlier and skipped, %zu failed\n",
                 report.ran, report.skipped, report.failed);
  const int collected = collectSweep(dir, {}, {}, std::nullopt, a.quiet);
  if (report.failed > 0) return kExitFailure;
  return collected;
}

}  // namespace

int sweepCommand(std::span<const char* const> args) {
  SweepArgs a;
  if (const std::string problem = parseSweepArgs(args, a); !problem.empty()) {
    std::fprintf(stderr, "error: %s (see flotsam --help)\n", problem.c_str());
    return kExitBadInput;
  }
  if (a.runOneDir) return sweepRunOne(a);
  if (a.collectDir) {
    if (a.scene || !a.variations.empty()) {
      std::fprintf(stderr, "error: sweep: --collect DIR takes no scene and no --vary\n");
      return kExitBadInput;
    }
    return collectSweep(absolutePath(*a.collectDir), a.expect, a.expectCurves, a.within, a.quiet);
  }
  return sweepCreate(a);
}

}  // namespace flotsam::cli
