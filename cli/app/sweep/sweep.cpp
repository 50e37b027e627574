// `flotsam sweep`: the command line, the check of every configuration before
// any runs, the manifest, and the three ways to run it (locally, N at a time;
// a job file for GNU parallel; a Slurm array script). All three run the same
// `flotsam sweep --run-one DIR K` step or its body, so their outputs agree.

#include "app/sweep/sweep.h"

#include "app/exit_codes.h"
#include "app/options.h"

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
// Longest name of a configuration's folder, bytes.
constexpr std::size_t kMaxFolderName = 120;
// Version of sweep.json's layout.
constexpr int kManifestVersion = 1;

// A folder-name fragment: letters, digits, '.', '-' and '+' kept, the rest '_'.
std::string safeName(std::string_view text) {
  constexpr std::size_t kMaxPart = 40;
  std::string out;
  for (char c : text.substr(0, kMaxPart)) {
    const bool keep = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '.' || c == '-' || c == '+';
    out += keep ? c : '_';
  }
  return out;
}

std::string lastSegment(std::string_view key) {
  const std::size_t dot = key.rfind('.');
  return std::string(dot == std::string_view::npos ? key : key.substr(dot + 1));
}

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

std::filesystem::path absolute(const std::filesystem::path& p) {
  std::error_code ec;
  std::filesystem::path a = std::filesystem::absolute(p, ec);
  return ec ? p : a.lexically_normal();
}

struct SweepArgs {
  std::optional<std::string> scene;
  std::vector<SweepVariation> variations;
  std::vector<std::string> overrides;  // --set, the same for every run
  std::optional<std::string> outDir;
  int jobs = 1;
  bool jobsGiven = false;
  int threads = 0;  // 0: not given
  std::optional<double> within;
  std::vector<std::string> expect;
  std::vector<std::string> expectCurves;
  std::optional<std::string> emitJobs;
  std::optional<std::string> emitSlurm;
  std::optional<std::string> collectDir;
  std::optional<std::string> runOneDir;
  std::size_t runOneIndex = 0;
  bool quiet = false;
};

const char* sweepUsage() {
  return "usage:\n"
         "  flotsam sweep SCENE.json --vary KEY=V1,V2,... [--vary ...] [--set KEY=VALUE]...\n"
         "        --out DIR [--jobs N]\n"
         "        [--threads N] [--expect NAME.COLUMN[@T0:T1]=VALUE]...\n"
         "        [--expect-curve NAME.COLUMN=FILE]... [--within TOL] [--quiet]\n"
         "        [--emit-jobs FILE] [--emit-slurm FILE]\n"
         "  flotsam sweep --collect DIR [--expect ...]... [--expect-curve ...]... [--within TOL]\n";
}

// Parses the arguments after `sweep`; an error message (no "error: ") or empty.
std::string parseSweepArgs(std::span<const char* const> argv, SweepArgs& out) {
  std::vector<std::string_view> args(argv.begin(), argv.end());
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string_view a = args[i];
    if (a.empty() || a[0] != '-') {
      if (out.scene) return "sweep: one scene file at a time, got a second: " + echoedText(a);
      out.scene = std::string(a);
      continue;
    }
    const OptionWord option = splitOption(a);
    const std::string_view name = option.name;
    std::string_view value = option.value;
    const bool hasInline = option.hasValue;
    const bool flag = name == "--quiet" || name == "-q";
    if (flag) {
      if (hasInline) return "sweep: option " + echoedText(name) + " takes no value";
      out.quiet = true;
      continue;
    }
    if (!hasInline) {
      if (i + 1 >= args.size()) return "sweep: " + echoedText(name) + " needs a value";
      value = args[++i];
    }
    const std::string v(value);
    if (name == "--vary") {
      const std::size_t eq = v.find('=');
      if (eq == std::string::npos || eq == 0)
        return "--vary " + echoedText(v) + ": expected KEY=V1,V2,... (no '=' or an empty key)";
      SweepVariation variation{v.substr(0, eq), splitSweepValues(v.substr(eq + 1))};
      for (const std::string& item : variation.values)
        if (item.empty())
          return "--vary " + echoedText(v) + ": " + echoedText(variation.key) + ": an empty value";
      for (const SweepVariation& other : out.variations)
        if (other.key == variation.key)
          return "--vary " + echoedText(v) + ": " + echoedText(variation.key) + ": varied twice";
      out.variations.push_back(std::move(variation));
    } else if (name == "--set") {
      out.overrides.push_back(v);
    } else if (name == "--out") {
      if (v.empty()) return "sweep: --out needs a folder";
      out.outDir = v;
    } else if (name == "--jobs") {
      const auto n = parseWholeNumber(v, 1, kMaxThreads);
      if (!n)
        return "sweep: --jobs: expected a whole number from 1 to " + std::to_string(kMaxThreads) +
               ", got " + echoedText(v);
      out.jobs = *n;
      out.jobsGiven = true;
    } else if (name == "--threads") {
      const auto n = parseWholeNumber(v, 1, kMaxThreads);
      if (!n)
        return "sweep: --threads: expected a whole number from 1 to " +
               std::to_string(kMaxThreads) + ", got " + echoedText(v);
      out.threads = *n;
    } else if (name == "--within") {
      const std::optional<double> tol = parseFiniteNumber(v);
      if (!tol || *tol <= 0)
        return "sweep: --within: expected a tolerance > 0 m, got " + echoedText(v);
      out.within = *tol;
    } else if (name == "--expect") {
      out.expect.push_back(v);
    } else if (name == "--expect-curve") {
      // The file as an absolute path: the manifest is read from elsewhere.
      const std::size_t eq = v.find('=');
      out.expectCurves.push_back(eq == std::string::npos || eq + 1 == v.size()
                                     ? v
                                     : v.substr(0, eq + 1) + absolute(v.substr(eq + 1)).string());
    } else if (name == "--emit-jobs") {
      out.emitJobs = v;
    } else if (name == "--emit-slurm") {
      out.emitSlurm = v;
    } else if (name == "--collect") {
      out.collectDir = v;
    } else if (name == "--run-one") {
      out.runOneDir = v;
      if (i + 1 >= args.size()) return "sweep: --run-one needs DIR and K";
      const std::string_view k = args[++i];
      const auto r = std::from_chars(k.data(), k.data() + k.size(), out.runOneIndex);
      if (k.empty() || r.ec != std::errc() || r.ptr != k.data() + k.size())
        return "sweep: --run-one: K must be a configuration's index, got " + echoedText(k);
    } else {
      return "sweep: unknown option " + echoedText(a);
    }
  }
  return {};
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
  std::string problem;
  const std::optional<SweepExpect> e = parseSweepExpect(text, problem);
  return e ? checkSeries(e->name, e->column, scene) : problem;
}

// The problem of an --expect-curve (its file read), or empty.
std::string checkCurve(const std::string& text, const Scene& scene) {
  std::string problem;
  const std::optional<SweepCurve> c = parseSweepCurve(text, problem);
  return c ? checkSeries(c->name, c->column, scene) : problem;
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
  std::string error;
  if (writeFileAtomically(path, text, error)) return true;
  std::fprintf(stderr, "error: %s\n", error.c_str());
  return false;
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
  std::string error;
  const std::filesystem::path dir = absolute(*a.runOneDir);
  const std::optional<SweepManifest> m = readManifest(dir, error);
  if (!m) {
    std::fprintf(stderr, "error: %s\n", error.c_str());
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
  const std::filesystem::path dir = absolute(*a.outDir);
  if (emitted && dir.string().find_first_of("\n\r\"") != std::string::npos) {
    std::fprintf(stderr,
                 "error: sweep: --out %s: a folder whose name holds a line break or '\"' cannot "
                 "be written into a job file or a Slurm script\n",
                 echoedText(dir.string()).c_str());
    return kExitBadInput;
  }
  SweepManifest m;
  m.scene = absolute(*a.scene);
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
    std::string error;
    const std::optional<SweepManifest> old = readManifest(dir, error);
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
                       : error.c_str());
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

std::optional<SweepExpect> parseSweepExpect(const std::string& text, std::string& problem) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos) {
    problem =
        "expected NAME.COLUMN=VALUE or NAME.COLUMN@T0:T1=VALUE (a body's name or fluid, a "
        "CSV column, a window in s, a number)";
    return std::nullopt;
  }
  SweepExpect e;
  e.label = text.substr(0, eq);
  const std::size_t at = e.label.find('@');
  const std::string series = e.label.substr(0, at);
  const std::size_t dot = series.rfind('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == series.size()) {
    problem = "expected NAME.COLUMN before '=' (a body's name or fluid, a CSV column), got \"" +
              echoedText(series) + "\"";
    return std::nullopt;
  }
  e.name = series.substr(0, dot);
  e.column = series.substr(dot + 1);
  if (at != std::string::npos) {
    const std::string window = e.label.substr(at + 1);
    const std::size_t colon = window.find(':');
    const std::optional<double> t0 =
        colon == std::string::npos ? std::nullopt : parseFiniteNumber(window.substr(0, colon));
    const std::optional<double> t1 =
        colon == std::string::npos ? std::nullopt : parseFiniteNumber(window.substr(colon + 1));
    if (!t0 || !t1 || *t0 > *t1) {
      problem = "expected a window T0:T1 in s with T0 <= T1 after '@', got \"" +
                echoedText(window) + "\"";
      return std::nullopt;
    }
    e.window = std::make_pair(*t0, *t1);
  }
  const std::optional<double> value = parseFiniteNumber(std::string_view(text).substr(eq + 1));
  if (!value) {
    problem = "expected a number after '=', got \"" + echoedText(text.substr(eq + 1)) + "\"";
    return std::nullopt;
  }
  e.value = *value;
  return e;
}

std::optional<SweepCurve> parseSweepCurve(const std::string& text, std::string& problem) {
  const std::size_t eq = text.find('=');
  const std::string series = text.substr(0, eq);
  const std::size_t dot = series.rfind('.');
  if (eq == std::string::npos || eq + 1 == text.size() || dot == std::string::npos || dot == 0 ||
      dot + 1 == series.size()) {
    problem =
        "expected NAME.COLUMN=FILE (a body's name or fluid, a CSV column, a CSV file of "
        "time,value rows)";
    return std::nullopt;
  }
  SweepCurve c;
  c.name = series.substr(0, dot);
  c.column = series.substr(dot + 1);
  c.label = series;
  c.file = text.substr(eq + 1);
  std::ifstream in(c.file);
  if (!in) {
    problem = c.file.string() + ": cannot read it";
    return std::nullopt;
  }
  // A curve longer than this is not a measured reference but a mistake.
  constexpr std::size_t kMaxCurvePoints = 1000000;
  std::string line;
  std::getline(in, line);  // the header
  for (std::size_t number = 2; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::size_t comma = line.find(',');
    const std::optional<double> t =
        comma == std::string::npos ? std::nullopt : parseFiniteNumber(line.substr(0, comma));
    const std::optional<double> v =
        comma == std::string::npos ? std::nullopt : parseFiniteNumber(line.substr(comma + 1));
    const auto where = [&] { return c.file.string() + ": line " + std::to_string(number) + ": "; };
    if (!t || !v) {
      problem = where() + "expected time,value (two numbers), got \"" + echoedText(line) + "\"";
      return std::nullopt;
    }
    if (!c.time.empty() && *t <= c.time.back()) {
      problem =
          where() + "times must increase, got " + line.substr(0, comma) + " after a later one";
      return std::nullopt;
    }
    if (c.time.size() >= kMaxCurvePoints) {
      problem = where() + "more than " + std::to_string(kMaxCurvePoints) + " points";
      return std::nullopt;
    }
    c.time.push_back(*t);
    c.value.push_back(*v);
  }
  if (c.time.empty()) {
    problem = c.file.string() + ": no time,value rows after the header";
    return std::nullopt;
  }
  return c;
}

std::vector<std::string> splitSweepValues(const std::string& text) {
  std::vector<std::string> out;
  std::string current;
  int depth = 0;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '\\' && i + 1 < text.size()) {
        current += c;
        current += text[++i];
        continue;
      }
      if (c == '"') quoted = false;
    } else if (c == '"') {
      quoted = true;
    } else if (c == '[' || c == '{') {
      ++depth;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    } else if (c == ',' && depth == 0) {
      out.push_back(current);
      current.clear();
      continue;
    }
    current += c;
  }
  out.push_back(current);
  return out;
}

std::vector<SweepConfiguration> sweepProduct(std::span<const SweepVariation> variations) {
  std::size_t count = 1;
  for (const SweepVariation& v : variations) count *= v.values.size();
  std::vector<SweepConfiguration> out(variations.empty() ? 0 : count);
  const int width = count > 1000 ? 5 : 3;
  for (std::size_t k = 0; k < out.size(); ++k) {
    SweepConfiguration& c = out[k];
    std::string index = std::to_string(k);
    c.dir.assign(std::size_t(std::max(0, width - int(index.size()))), '0').append(index);
    // Mixed radix, the last variation the fastest digit.
    std::vector<std::size_t> digit(variations.size());
    std::size_t rest = k;
    for (std::size_t i = variations.size(); i-- > 0;) {
      digit[i] = rest % variations[i].values.size();
      rest /= variations[i].values.size();
    }
    for (std::size_t i = 0; i < variations.size(); ++i) {
      const std::string& value = variations[i].values[digit[i]];
      c.values.push_back(value);
      c.overrides.push_back(variations[i].key + "=" + value);
      c.dir.append(1, '_').append(safeName(lastSegment(variations[i].key)));
      c.dir.append(1, '-').append(safeName(value));
    }
    // The index alone keeps names unique: the rest is cut to a length every
    // file system takes (NAME_MAX is 255 bytes; 15 keys made 264).
    if (c.dir.size() > kMaxFolderName) c.dir.resize(kMaxFolderName);
  }
  return out;
}

std::string manifestText(const SweepManifest& m) {
  OrderedJson j;
  j["flotsam_sweep"] = kManifestVersion;
  j["scene"] = m.scene.string();
  j["threads"] = m.threads;
  j["set"] = m.overrides;
  OrderedJson variations = OrderedJson::array();
  for (const SweepVariation& v : m.variations)
    variations.push_back(OrderedJson{{"key", v.key}, {"values", v.values}});
  j["variations"] = std::move(variations);
  j["dynamic_bodies"] = m.dynamicBodies;
  j["expect"] = m.expect;
  j["expect_curves"] = m.expectCurves;
  j["within"] = m.within ? OrderedJson(*m.within) : OrderedJson(nullptr);
  OrderedJson configurations = OrderedJson::array();
  for (const SweepConfiguration& c : m.configurations)
    configurations.push_back(OrderedJson{{"dir", c.dir},
                                         {"values", c.values},
                                         {"set", c.overrides},
                                         {"family", c.family},
                                         {"coarseness", c.coarseness}});
  j["configurations"] = std::move(configurations);
  return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

std::optional<SweepManifest> readManifest(const std::filesystem::path& dir, std::string& error) {
  const std::filesystem::path path = dir / "sweep.json";
  std::ifstream in(path);
  if (!in) {
    error = path.string() + ": cannot read it (not a sweep's folder?)";
    return std::nullopt;
  }
  const OrderedJson j = OrderedJson::parse(in, nullptr, /*allow_exceptions=*/false);
  try {
    if (j.is_discarded() || !j.is_object() || j.value("flotsam_sweep", 0) != kManifestVersion)
      throw std::runtime_error("not a sweep manifest of this version");
    SweepManifest m;
    m.scene = j.at("scene").get<std::string>();
    m.threads = j.at("threads").get<int>();
    if (m.threads < 1) throw std::runtime_error("threads must be >= 1");
    for (const OrderedJson& v : j.at("variations"))
      m.variations.push_back(
          {v.at("key").get<std::string>(), v.at("values").get<std::vector<std::string>>()});
    m.dynamicBodies = j.at("dynamic_bodies").get<std::vector<std::string>>();
    m.expect = j.at("expect").get<std::vector<std::string>>();
    // Optional: manifests written before sweep took --set have none.
    if (j.contains("set")) m.overrides = j.at("set").get<std::vector<std::string>>();
    // Optional: manifests written before known curves have none.
    if (j.contains("expect_curves"))
      m.expectCurves = j.at("expect_curves").get<std::vector<std::string>>();
    if (const OrderedJson& w = j.at("within"); w.is_number()) m.within = w.get<double>();
    for (const OrderedJson& c : j.at("configurations")) {
      SweepConfiguration cfg;
      cfg.dir = c.at("dir").get<std::string>();
      if (cfg.dir.empty() || cfg.dir.find('/') != std::string::npos || cfg.dir[0] == '.')
        throw std::runtime_error("a configuration's dir must be a plain folder name");
      cfg.values = c.at("values").get<std::vector<std::string>>();
      cfg.overrides = c.at("set").get<std::vector<std::string>>();
      cfg.family = c.at("family").get<std::string>();
      cfg.coarseness = c.at("coarseness").get<std::vector<double>>();
      if (cfg.values.size() != m.variations.size())
        throw std::runtime_error("a configuration's values do not match the variations");
      m.configurations.push_back(std::move(cfg));
    }
    if (m.configurations.empty()) throw std::runtime_error("no configurations");
    return m;
  } catch (const std::exception& e) {
    error = path.string() + ": " + e.what();
    return std::nullopt;
  }
}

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
    return collectSweep(absolute(*a.collectDir), a.expect, a.expectCurves, a.within, a.quiet);
  }
  return sweepCreate(a);
}

}  // namespace flotsam::cli
