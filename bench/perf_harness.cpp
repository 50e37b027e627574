// The harness of bench_performance (perf_harness.h): a case in a child
// process, its figures handed back in a file, repeats, formatting.
#include "perf_harness.h"

#include <flotsam/cli/runner.h>
#include <flotsam/cli/world_builder.h>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>

extern char** environ;

namespace flotsam::bench {

namespace {

using Clock = std::chrono::steady_clock;

struct Field {
  const char* key;
  double Measured::*member;
};
constexpr Field kFields[] = {
    {"fluid_particles", &Measured::fluidParticles},
    {"boundary_particles", &Measured::boundaryParticles},
    {"steps", &Measured::steps},
    {"simulated_s", &Measured::simulated},
    {"wall_s", &Measured::wall},
    {"loop_s", &Measured::loop},
    {"fluid_s", &Measured::fluid},
    {"coupling_s", &Measured::coupling},
    {"bullet_s", &Measured::bullet},
    {"search_s", &Measured::search},
    {"pressure_s", &Measured::pressure},
    {"density_s", &Measured::density},
    {"non_pressure_s", &Measured::nonPressure},
    {"integrate_s", &Measured::integrate},
    {"avg_iterations", &Measured::iterations},
    {"avg_divergence_iterations", &Measured::divergenceIterations},
    {"avg_density_error", &Measured::avgDensityError},
    {"max_density_error", &Measured::maxDensityError},
    {"rss_start_bytes", &Measured::rssStart},
    {"peak_rss_bytes", &Measured::rssPeak},
};

// The child hands its figures back as `key value` lines: a format both
// sides read without a parser, and a file a person can look at.
bool writeMeasured(const fs::path& path, const Measured& m) {
  std::ofstream out(path);
  char line[128];
  out << "status " << m.status << '\n';
  for (const Field& f : kFields) {
    std::snprintf(line, sizeof line, "%s %.17g\n", f.key, m.*f.member);
    out << line;
  }
  std::snprintf(line, sizeof line, "state_hash %016" PRIx64 "\n", m.hash);
  out << line;
  out << "message " << m.message << '\n';
  return bool(out);
}

bool readMeasured(const fs::path& path, Measured& m) {
  std::ifstream in(path);
  if (!in) return false;
  std::map<std::string, std::string> values;
  std::string line;
  while (std::getline(in, line)) {
    const auto space = line.find(' ');
    if (space != std::string::npos) values[line.substr(0, space)] = line.substr(space + 1);
  }
  if (!values.count("status")) return false;
  m.status = values["status"];
  m.message = values["message"];
  for (const Field& f : kFields)
    if (values.count(f.key)) m.*f.member = std::strtod(values[f.key].c_str(), nullptr);
  m.hash = std::strtoull(values["state_hash"].c_str(), nullptr, 16);
  return true;
}

// A /proc/self/status entry given in kB ("VmHWM", "VmRSS"), in bytes.
double procStatusBytes(std::string_view key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.size() > key.size() && line.compare(0, key.size(), key) == 0 &&
        line[key.size()] == ':')
      return 1024 * std::strtod(line.c_str() + key.size() + 1, nullptr);
  return kNaN;
}

constexpr std::uint32_t kDivergenceFlags =
    flotsam::kStepNonFinite | flotsam::kStepEscaped | flotsam::kStepDtCollapsed;

// The scaling's way: the world from the scene, `warmup` untimed steps, then
// `steps` timed ones, the fluid alone. Exactly the steps asked for, none of
// runScene's shortening to land on frames, and set-up outside the clock.
// The fluid's arrays after the timed steps (FluidWorld::memory), one row
// each: what the memory model and the scaling's memory table read.
void writeMemory(const fs::path& path, const flotsam::FluidWorld& world) {
  static constexpr const char* kScales[] = {"particle", "fluid_pair", "boundary_pair",
                                            "sample",   "cell",       "other"};
  std::ofstream out(path);
  out << "array,scale,bytes,bytes_per_fluid_particle\n";
  const double n = std::max<double>(1, double(world.particleCount()));
  for (const flotsam::MemoryItem& item : world.memory()) {
    char line[256];
    std::snprintf(line, sizeof line, "\"%s\",%s,%zu,%.1f\n", item.name,
                  kScales[std::size_t(item.scale)], item.bytes, double(item.bytes) / n);
    out << line;
  }
}

void stepDirectly(const Scene& scene, int threads, int warmup, int steps, Measured& m,
                  const fs::path& memoryCsv) {
  if (!scene.bodies.empty()) {
    m.message = "--steps runs the fluid alone, and the scene has bodies";
    return;
  }
  auto built = flotsam::cli::buildSceneWorld(scene, threads);
  if (!built.ok()) {
    m.message = built.error();
    return;
  }
  flotsam::FluidWorld& world = *built->world;
  m.fluidParticles = double(world.particleCount());
  m.boundaryParticles = double(world.boundaryParticleCount());
  const flotsam::StepContext context{.threads = threads};
  for (int k = 0; k < warmup; ++k)
    if (world.step(context).flags & kDivergenceFlags) {
      m.status = "diverged";
      m.message = "diverged in warm-up step " + std::to_string(k + 1);
      return;
    }
  const double timeStart = world.time();
  double errorTimesDt = 0;
  const auto start = Clock::now();
  for (int k = 0; k < steps; ++k) {
    const flotsam::StepStats s = world.step(context);
    m.search += s.times.search;
    m.pressure += s.times.pressure;
    m.density += s.times.density;
    m.nonPressure += s.times.nonPressure;
    m.integrate += s.times.integrate;
    m.iterations += s.solverIterations;
    m.divergenceIterations += s.divergenceIterations;
    errorTimesDt += s.avgDensityError * s.dt;
    m.maxDensityError = std::max(m.maxDensityError, s.maxDensityError);
    m.steps = k + 1;
    if (s.flags & kDivergenceFlags) {
      m.status = "diverged";
      m.message = "diverged in timed step " + std::to_string(k + 1);
      break;
    }
  }
  m.loop = m.fluid = std::chrono::duration<double>(Clock::now() - start).count();
  m.simulated = world.time() - timeStart;
  m.iterations /= m.steps;
  m.divergenceIterations /= m.steps;
  m.avgDensityError = m.simulated > 0 ? errorTimesDt / m.simulated : 0;
  m.hash = world.stateHash();
  writeMemory(memoryCsv, world);
  if (m.status != "diverged") m.status = "ok";
}

// The reference and coupling parts' way: runScene into `work`, as `flotsam
// run` runs the scene. The loop is the stepping (fluid, coupling, Bullet)
// without set-up and without writing outputs.
void runThroughRunner(const Scene& scene, int threads, const fs::path& work, Measured& m) {
  flotsam::cli::RunOptions options;
  options.outDir = work;
  options.threads = threads;
  options.onFinish = [&](const flotsam::cli::SceneWorld& sw) { m.hash = sw.world->stateHash(); };
  const flotsam::cli::RunResult result = flotsam::cli::runScene(scene, options);
  const flotsam::cli::RunSummary& s = result.summary;
  m.status = result.status == flotsam::cli::RunStatus::Ok         ? "ok"
             : result.status == flotsam::cli::RunStatus::Diverged ? "diverged"
                                                                  : "failed";
  m.message = result.message;
  m.fluidParticles = double(s.fluidParticles);
  m.boundaryParticles = double(s.boundaryParticles);
  m.steps = double(s.steps);
  m.simulated = s.simulatedSeconds;
  m.fluid = s.fluidSeconds;
  m.coupling = s.couplingSeconds;
  m.bullet = s.bulletSeconds;
  m.loop = s.fluidSeconds + s.couplingSeconds + s.bulletSeconds;
  m.search = s.fluidPhases.search;
  m.pressure = s.fluidPhases.pressure;
  m.density = s.fluidPhases.density;
  m.nonPressure = s.fluidPhases.nonPressure;
  m.integrate = s.fluidPhases.integrate;
  m.iterations = s.avgSolverIterations;
  m.divergenceIterations = s.avgDivergenceIterations;
  m.avgDensityError = s.avgDensityError;
  m.maxDensityError = s.maxDensityError;
}

// Runs `bench_performance --one …` and reads its figures back.
Measured runChild(const fs::path& scene, const fs::path& work, int threads,
                  const std::vector<std::string>& overrides, int steps) {
  std::error_code ec;
  fs::create_directories(work, ec);
  const fs::path result = work / "result.txt";
  fs::remove(result, ec);
  std::vector<std::string> args = {
      "bench_performance", "--one",     scene.string(),         "--result",
      result.string(),     "--threads", std::to_string(threads)};
  if (steps > 0) {
    args.insert(args.end(),
                {"--steps", std::to_string(steps), "--warmup", std::to_string(kWarmupSteps)});
  } else {
    args.insert(args.end(), {"--work", work.string()});
  }
  for (const std::string& s : overrides) args.insert(args.end(), {"--set", s});
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(nullptr);  // the child shares our stdout and stderr
  pid_t pid = 0;
  Measured m;
  if (const int e = posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, argv.data(), environ);
      e != 0) {
    m.message = std::string("cannot start /proc/self/exe: ") + std::strerror(e);
    return m;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!readMeasured(result, m)) {
    m = Measured{};
    m.message =
        WIFSIGNALED(status)
            ? "the case was killed by signal " + std::to_string(WTERMSIG(status))
            : "the case exited with " + std::to_string(WEXITSTATUS(status)) + " and no result";
  }
  return m;
}

}  // namespace

// `--one`: one case in this process; its figures into the result file.
// Exit status 0 ok, 3 diverged, 1 failed, 2 bad scene (as `flotsam run`).
int runOne(const ChildOptions& c) {
  Measured m;
  m.rssStart = procStatusBytes("VmRSS");
  const auto start = Clock::now();
  const flotsam::cli::SceneResult parsed = flotsam::cli::loadScene(c.scene, c.overrides);
  int code = 1;
  if (!parsed.ok()) {
    for (const std::string& e : parsed.errors) std::fprintf(stderr, "%s\n", e.c_str());
    m.message = parsed.errors.empty() ? "bad scene" : parsed.errors.front();
    code = 2;
  } else {
    if (c.steps > 0)
      stepDirectly(*parsed.scene, c.threads, c.warmup, c.steps, m,
                   c.result.parent_path() / "memory.csv");
    else
      runThroughRunner(*parsed.scene, c.threads, c.work, m);
    code = m.ok() ? 0 : m.status == "diverged" ? 3 : 1;
    if (!m.ok())
      std::fprintf(stderr, "bench_performance: %s: %s\n", c.scene.c_str(), m.message.c_str());
  }
  m.wall = std::chrono::duration<double>(Clock::now() - start).count();
  m.rssPeak = procStatusBytes("VmHWM");
  if (!writeMeasured(c.result, m)) {
    std::fprintf(stderr, "bench_performance: %s: cannot write the result\n", c.result.c_str());
    return 1;
  }
  return code;
}

Repeated repeatCase(const std::string& label, const fs::path& scene, const fs::path& work,
                    int threads, const std::vector<std::string>& overrides, int steps,
                    int repeats) {
  std::vector<Measured> all;
  for (int k = 0; k < repeats; ++k) {
    std::fprintf(stderr, "  %s, repeat %d/%d ... ", label.c_str(), k + 1, repeats);
    const auto start = Clock::now();
    all.push_back(
        runChild(scene, work / ("repeat_" + std::to_string(k)), threads, overrides, steps));
    std::fprintf(stderr, "%s, %.1f s\n", all.back().status.c_str(),
                 std::chrono::duration<double>(Clock::now() - start).count());
    if (!all.back().ok()) break;  // a failure repeats itself: report it
  }
  Repeated r;
  r.repeats = int(all.size());
  if (!all.back().ok()) {
    r.median = all.back();
    return r;
  }
  for (const Measured& m : all)
    if (m.hash != all.front().hash || m.steps != all.front().steps) r.hashesAgree = false;
  if (!r.hashesAgree)
    std::fprintf(stderr,
                 "bench_performance: %s: repeats ended in different states: their work differs\n",
                 label.c_str());
  std::sort(all.begin(), all.end(),
            [](const Measured& a, const Measured& b) { return a.loop < b.loop; });
  r.median = all[all.size() / 2];
  r.loopMin = all.front().loop;
  return r;
}

// ---------------------------------------------------------------------------
// Formatting

std::string g(double v, const char* format) {
  if (!std::isfinite(v)) return std::string();
  char b[48];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

// 880k, 1.12M: the table's counts and rates.
std::string human(double v) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  if (std::abs(v) >= 1e6)
    std::snprintf(b, sizeof b, "%.3gM", v / 1e6);
  else if (std::abs(v) >= 1e3)
    std::snprintf(b, sizeof b, "%.3gk", v / 1e3);
  else
    std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

std::string range(const double (&r)[2], std::string (*f)(double)) {
  return r[0] == r[1] ? f(r[0]) : f(r[0]) + "-" + f(r[1]);
}
std::string plain(double v) { return g(v, "%.3g"); }
std::string percent(double v) { return std::isfinite(v) ? g(100 * v, "%.3g") + "%" : "-"; }
// Density errors are hundredths of a percent: fixed decimals, not digits.
std::string errorPercent(double v) { return std::isfinite(v) ? g(100 * v, "%.4f") + "%" : "-"; }
std::string errorRange(const double (&r)[2]) {
  if (!std::isfinite(r[0])) return "-";
  return r[0] == r[1] ? errorPercent(r[0])
                      : g(100 * r[0], "%.2f") + "-" + g(100 * r[1], "%.2f") + "%";
}
std::string mb(double v) { return std::isfinite(v) ? g(v / 1e6, "%.0f") : "-"; }
std::string hex(std::uint64_t v) {
  char b[24];
  std::snprintf(b, sizeof b, "%016" PRIx64, v);
  return b;
}

bool openCsv(const fs::path& path, std::ofstream& file, const char* header) {
  file.open(path);
  if (!file) {
    std::fprintf(stderr, "bench_performance: %s: cannot open for writing\n", path.c_str());
    return false;
  }
  file << header << '\n';
  return true;
}

// One table row: each cell left-aligned in its width, two spaces apart.
void printCells(const std::vector<std::string>& cells, const std::vector<int>& widths) {
  std::string line;
  for (std::size_t k = 0; k < cells.size(); ++k) {
    line += cells[k];
    if (k + 1 < cells.size())
      line.append(std::max<std::size_t>(2, widths[k] + 2 - cells[k].size()), ' ');
  }
  std::printf("%s\n", line.c_str());
}

const char* verdict(bool good) { return good ? "meets goal" : "MISSES goal"; }

}  // namespace flotsam::bench
