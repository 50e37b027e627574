// How fast Flotsam is: against a reference SPH code on the same dam break,
// across problem sizes and thread counts, and what coupling rigid bodies
// costs. Three parts, each a table on stdout and a CSV under --out;
// bench/performance.sh runs them all and plots scaling.csv. See bench/README.md.
//
//   --reference  assets/scenes/bench_dam_break.json (a 1 m cube of water in a
//                4 × 3 × 1.5 m open tank) at r = 0.025 and 0.0125, DFSPH and
//                WCSPH, through runScene as `flotsam run` runs it, beside the
//                figures SPlisHSPlasH 2.16 gave for its DamBreakModel scene on
//                a 2-core x86_64 VM (performance.csv)
//   --scaling    a 0.5 m deep layer of water from 10k to 1M particles, both
//                solvers, a fixed number of fixed steps: cost per
//                particle-step and resident memory per particle; 1 against N
//                threads at 100k (scaling.csv)
//   --coupling   assets/scenes/bench_bricks.json, 20 floating bricks: the
//                share of the loop spent in the coupling and in Bullet
//                (coupling.csv)
//
// Every case runs in a child process of this program (`--one`, the binary
// re-executed through /proc/self/exe), so that its peak resident memory
// (VmHWM) is its own and not the largest of the cases before it.
#include <flotsam/cli/runner.h>
#include <flotsam/cli/scene.h>
#include <flotsam/cli/world_builder.h>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

extern char** environ;

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using flotsam::cli::Scene;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------
// The reference

// Source of every kReference figure below: SPlisHSPlasH 2.16, its stock
// DamBreakModel scene (volume-map boundaries), run on a 2-core x86_64 VM with
// OpenMP 2 threads, single precision, AVX2; repeat runs varied 5–21%.
// Its particle counts (19³ and 39³) are below ours (20³ and 40³, the
// scene's 1 m cube on our lattice rule). Per particle-step figures compare
// directly; simulated seconds per wall second favour the reference by the
// difference (17% more particles for us at r = 0.025, 8% at 0.0125).
constexpr const char* kReferenceSource =
    "SPlisHSPlasH 2.16, stock DamBreakModel scene (volume-map boundaries), 2-core x86_64 VM, "
    "OpenMP 2 threads, single precision, AVX2; repeat runs varied 5-21%";

// The reference's WCSPH used Tait's equation with κ = 50000 Pa, γ = 7, whose
// speed of sound is c² = κγ/ρ0 = 350 m²/s². Our equation of state is linear,
// p = k (ρ − ρ0), with c² = k: the same k gives the same sound speed, so the
// same CFL-bound step and a like compressibility.
constexpr double kReferenceStiffness = 350;  // m²/s²

// The reference's neighbour search took this share of each step.
constexpr double kReferenceSearchShare[2] = {0.39, 0.54};

struct ReferenceRun {
  const char* name;
  const char* solver;
  double radius;    ///< m
  double duration;  ///< simulated s, before --duration-scale
  double fixedDt;   ///< s; 0: the scene's adaptive step
  // The reference's figures, each [low, high] over its repeats.
  double particles;
  double msPerStep[2];
  double particleStepsPerS[2];
  double simSPerWallS[2];
  double iterations[2];    ///< density solve, divergence solve per step; NaN: not iterative
  double densityError[2];  ///< mean compression, fraction; NaN: not reported
  double rssBytes;         ///< NaN: not reported
};

constexpr ReferenceRun kReference[] = {
    {"dfsph-0.025", "dfsph", 0.025, 3.0, 0, 6859, {8.9, 9.6}, {714e3, 774e3}, {0.42, 0.45}, {3.7, 1.5},
     {kNaN, kNaN}, kNaN},
    {"dfsph-0.0125", "dfsph", 0.0125, 3.0, 0, 59319, {94, 106}, {560e3, 628e3}, {0.020, 0.022}, {4.5, 1.4},
     {0.0004, 0.0005}, 73e6},
    {"wcsph-0.025", "wcsph", 0.025, 2.0, 0.0005, 6859, {6.2, 6.6}, {1.03e6, 1.12e6}, {0.075, 0.081},
     {kNaN, kNaN}, {kNaN, kNaN}, kNaN},
    {"wcsph-0.0125", "wcsph", 0.0125, 1.0, 0.00025, 59319, {66, 66}, {903e3, 903e3}, {0.0038, 0.0038},
     {kNaN, kNaN}, {kNaN, kNaN}, kNaN},
};

// ---------------------------------------------------------------------------
// Goals

constexpr double kGoalSpeedRatio = 1.5;         // ours / the reference's best, particle-steps/s and sim s/wall s
constexpr double kGoalDensityError = 0.0005;    // DFSPH mean compression, as the reference's tolerance
constexpr double kGoalLinearity = 0.25;         // |cost per particle-step / the 100k row's − 1|, 10k to 1M
constexpr double kGoalBytesPerParticle = 600;   // peak RSS / fluid particles at 1M
constexpr double kGoalThreadSpeedup = 1.8;      // 1 thread / 2 threads at 100k
constexpr double kGoalCouplingShare = 0.15;     // (coupling + Bullet) / loop

// ---------------------------------------------------------------------------
// Scaling

// A layer of fixed depth, growing in x and z only: every particle then
// carries the same pressure head, so DFSPH needs the same iterations at
// every size. A cube would deepen with its count, and Jacobi iterations grow
// with the depth they must carry the pressure through: the series would
// measure the solver's convergence instead of the code's scaling.
constexpr double kScalingRadius = 0.0125;  // m, the reference's fine radius
constexpr int kScalingLayers = 20;         // 0.5 m deep
constexpr double kScalingSizes[] = {1e4, 3e4, 1e5, 3e5, 1e6};
constexpr double kScalingBase = 1e5;       // the row the others' cost is compared with
constexpr double kRunOnceFrom = 1e6;       // sizes from here run once: the longest cases by far
// Fixed steps, so that every size does the same work per particle: WCSPH at
// the reference's fine step (acoustic CFL c·dt/2r ≈ 0.19 with c² = 350),
// DFSPH at about the reference's mean step on the dam break at this radius
// (0.021 simulated s per wall s at ~100 ms per step: 2.1 ms).
constexpr double kScalingWcsphDt = 0.00025;  // s
constexpr double kScalingDfsphDt = 0.002;    // s
// Untimed steps first: the first step computes the Akinci boundary volumes
// and sizes every buffer, and the warm-up holds the reordering of step 0.
// The timed window (steps 8 to 39 by default) then holds the core's
// reorderings (every 8 steps, FluidDef::reorderInterval) as a long run does.
constexpr int kWarmupSteps = 8;
constexpr int kDefaultTimedSteps = 32;

// ---------------------------------------------------------------------------
// Coupling

// A brick counts as afloat when its centre ends within this of the pool's
// surface (the bricks are 0.1–0.12 m tall: sunk is ~0.45 m below, thrown
// out is above).
constexpr double kAfloatBand = 0.1;  // m

// ---------------------------------------------------------------------------
// One case, measured (in a child process)

struct Measured {
  std::string status = "failed";  ///< ok, diverged, failed
  std::string message;
  double fluidParticles = 0, boundaryParticles = 0;
  double steps = 0, simulated = 0;  ///< of the timed loop
  double wall = 0;                  ///< s, the whole case with set-up and output
  double loop = 0;                  ///< s, stepping only: fluid + coupling + Bullet
  double fluid = 0, coupling = 0, bullet = 0;
  double search = 0, pressure = 0;  ///< s of `fluid` in these phases
  double iterations = 0;            ///< mean pressure-solver iterations per step
  double divergenceIterations = 0;  ///< of `iterations`, DFSPH's divergence solve's
  double avgDensityError = 0, maxDensityError = 0;
  double rssStart = kNaN, rssPeak = kNaN;  ///< bytes: before reading the scene, and the peak
  std::uint64_t hash = 0;                  ///< FluidWorld::stateHash at the end

  [[nodiscard]] bool ok() const { return status == "ok"; }
  [[nodiscard]] double nsPerParticleStep() const { return 1e9 * loop / (fluidParticles * steps); }
  [[nodiscard]] double particleStepsPerS() const { return fluidParticles * steps / loop; }
};

struct Field {
  const char* key;
  double Measured::*member;
};
constexpr Field kFields[] = {
    {"fluid_particles", &Measured::fluidParticles}, {"boundary_particles", &Measured::boundaryParticles},
    {"steps", &Measured::steps},                     {"simulated_s", &Measured::simulated},
    {"wall_s", &Measured::wall},                     {"loop_s", &Measured::loop},
    {"fluid_s", &Measured::fluid},                   {"coupling_s", &Measured::coupling},
    {"bullet_s", &Measured::bullet},                 {"search_s", &Measured::search},
    {"pressure_s", &Measured::pressure},             {"avg_iterations", &Measured::iterations},
    {"avg_divergence_iterations", &Measured::divergenceIterations},
    {"avg_density_error", &Measured::avgDensityError}, {"max_density_error", &Measured::maxDensityError},
    {"rss_start_bytes", &Measured::rssStart},        {"peak_rss_bytes", &Measured::rssPeak},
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
    if (line.size() > key.size() && line.compare(0, key.size(), key) == 0 && line[key.size()] == ':')
      return 1024 * std::strtod(line.c_str() + key.size() + 1, nullptr);
  return kNaN;
}

constexpr std::uint32_t kDivergenceFlags = flotsam::kStepNonFinite | flotsam::kStepEscaped | flotsam::kStepDtCollapsed;

// The scaling's way: the world from the scene, `warmup` untimed steps, then
// `steps` timed ones, the fluid alone. Exactly the steps asked for, none of
// runScene's shortening to land on frames, and set-up outside the clock.
void stepDirectly(const Scene& scene, int threads, int warmup, int steps, Measured& m) {
  if (!scene.bodies.empty()) {
    m.message = "--steps runs the fluid alone, and the scene has bodies";
    return;
  }
  auto built = flotsam::cli::buildSceneWorld(scene, threads);
  if (!built.ok()) {
    m.message = built.error;
    return;
  }
  flotsam::FluidWorld& world = *built.value->world;
  m.fluidParticles = double(world.particleCount());
  m.boundaryParticles = double(world.boundaryParticleCount());
  const flotsam::StepContext context{0, threads};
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
  m.iterations = s.avgSolverIterations;
  m.divergenceIterations = s.avgDivergenceIterations;
  m.avgDensityError = s.avgDensityError;
  m.maxDensityError = s.maxDensityError;
}

struct ChildOptions {
  fs::path scene;
  fs::path result;
  fs::path work;
  std::vector<std::string> overrides;
  int threads = 2;
  int warmup = kWarmupSteps;
  int steps = 0;  ///< > 0: step directly; 0: runScene
};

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
      stepDirectly(*parsed.scene, c.threads, c.warmup, c.steps, m);
    else
      runThroughRunner(*parsed.scene, c.threads, c.work, m);
    code = m.ok() ? 0 : m.status == "diverged" ? 3 : 1;
    if (!m.ok()) std::fprintf(stderr, "bench_performance: %s: %s\n", c.scene.c_str(), m.message.c_str());
  }
  m.wall = std::chrono::duration<double>(Clock::now() - start).count();
  m.rssPeak = procStatusBytes("VmHWM");
  if (!writeMeasured(c.result, m)) {
    std::fprintf(stderr, "bench_performance: %s: cannot write the result\n", c.result.c_str());
    return 1;
  }
  return code;
}

// ---------------------------------------------------------------------------
// The parent: cases in children

struct Options {
  bool reference = false, scaling = false, coupling = false;
  fs::path out = "bench/results/2core-x86_64";
  fs::path assets = FLOTSAM_ASSETS_DIR;
  fs::path work;  ///< empty: a temporary folder, removed at the end
  int threads = 2;
  double durationScale = 1;
  std::vector<std::string> runs;  ///< empty: all reference runs
  double maxParticles = 1e6;
  int repeats = 3;
  int steps = kDefaultTimedSteps;
};

// Runs `bench_performance --one …` and reads its figures back.
Measured runChild(const fs::path& scene, const fs::path& work, int threads,
                  const std::vector<std::string>& overrides, int steps) {
  std::error_code ec;
  fs::create_directories(work, ec);
  const fs::path result = work / "result.txt";
  fs::remove(result, ec);
  std::vector<std::string> args = {"bench_performance", "--one",     scene.string(), "--result",
                                   result.string(),     "--threads", std::to_string(threads)};
  if (steps > 0) {
    args.insert(args.end(), {"--steps", std::to_string(steps), "--warmup", std::to_string(kWarmupSteps)});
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
  if (const int e = posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, argv.data(), environ); e != 0) {
    m.message = std::string("cannot start /proc/self/exe: ") + std::strerror(e);
    return m;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!readMeasured(result, m)) {
    m = Measured{};
    m.message = WIFSIGNALED(status) ? "the case was killed by signal " + std::to_string(WTERMSIG(status))
                                    : "the case exited with " + std::to_string(WEXITSTATUS(status)) +
                                          " and no result";
  }
  return m;
}

// Repeats of one case: the median by loop time (the upper middle one for an
// even count, so it is always a real run), and the fastest.
struct Repeated {
  Measured median;
  double loopMin = kNaN;
  int repeats = 0;
  bool hashesAgree = true;
};

Repeated repeatCase(const std::string& label, const fs::path& scene, const fs::path& work,
                    int threads, const std::vector<std::string>& overrides, int steps, int repeats) {
  std::vector<Measured> all;
  for (int k = 0; k < repeats; ++k) {
    std::fprintf(stderr, "  %s, repeat %d/%d ... ", label.c_str(), k + 1, repeats);
    const auto start = Clock::now();
    all.push_back(runChild(scene, work / ("repeat_" + std::to_string(k)), threads, overrides, steps));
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
    std::fprintf(stderr, "bench_performance: %s: repeats ended in different states: their work differs\n",
                 label.c_str());
  std::sort(all.begin(), all.end(), [](const Measured& a, const Measured& b) { return a.loop < b.loop; });
  r.median = all[all.size() / 2];
  r.loopMin = all.front().loop;
  return r;
}

// ---------------------------------------------------------------------------
// Formatting

std::string g(double v, const char* format = "%.6g") {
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
  return r[0] == r[1] ? errorPercent(r[0]) : g(100 * r[0], "%.2f") + "-" + g(100 * r[1], "%.2f") + "%";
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
    if (k + 1 < cells.size()) line.append(std::max<std::size_t>(2, widths[k] + 2 - cells[k].size()), ' ');
  }
  std::printf("%s\n", line.c_str());
}

const char* verdict(bool good) { return good ? "meets goal" : "MISSES goal"; }

// ---------------------------------------------------------------------------
// Part 1: the reference comparison

constexpr const char* kPerformanceHeader =
    "run,solver,radius,duration_s,fixed_dt,stiffness,threads,status,particles,boundary_particles,steps,"
    "simulated_s,loop_s,wall_s,ms_per_step,particle_steps_per_s,sim_s_per_wall_s,avg_iterations,"
    "avg_divergence_iterations,avg_density_error,max_density_error,search_fraction,pressure_fraction,peak_rss_bytes,state_hash,"
    "ref_particles,ref_ms_per_step_min,ref_ms_per_step_max,ref_particle_steps_per_s_min,"
    "ref_particle_steps_per_s_max,ref_sim_s_per_wall_s_min,ref_sim_s_per_wall_s_max,ref_avg_iterations,"
    "ref_avg_density_error_min,ref_avg_density_error_max,ref_peak_rss_bytes,particle_steps_ratio,sim_rate_ratio";

int partReference(const Options& o, const fs::path& work) {
  const fs::path scene = o.assets / "scenes" / "bench_dam_break.json";
  std::vector<const ReferenceRun*> runs;
  for (const ReferenceRun& r : kReference)
    if (o.runs.empty() || std::find(o.runs.begin(), o.runs.end(), r.name) != o.runs.end()) runs.push_back(&r);
  std::fprintf(stderr, "reference comparison: %zu runs of %s\n", runs.size(), scene.c_str());
  std::vector<Measured> results;
  for (const ReferenceRun* r : runs) {
    std::vector<std::string> overrides = {"simulation.solver=" + std::string(r->solver),
                                          "simulation.particle_radius=" + g(r->radius, "%.9g"),
                                          "simulation.duration=" + g(r->duration * o.durationScale, "%.9g")};
    if (r->fixedDt > 0) {
      overrides.push_back("simulation.fixed_dt=" + g(r->fixedDt, "%.9g"));
      overrides.push_back("simulation.stiffness=" + g(kReferenceStiffness, "%.9g"));
    }
    results.push_back(repeatCase(r->name, scene, work / "reference" / r->name, o.threads, overrides, 0, o.repeats).median);
  }

  std::printf("\nReference comparison: bench_dam_break.json, %d threads, %s precision, duration x %g\n", o.threads,
              sizeof(flotsam::Real) == 8 ? "double" : "single", o.durationScale);
  std::printf("Reference: %s\n", kReferenceSource);
  std::printf("Loop = fluid + coupling + Bullet seconds (no set-up, no output). x = ours / reference's best; "
              "goal >= %.1fx.\n\n",
              kGoalSpeedRatio);
  const std::vector<int> widths = {12, 8, 9, 6, 6, 7, 8, 9, 11, 4, 8, 11, 4, 5, 7, 9, 10, 6, 8, 6, 3};
  printCells({"run", "status", "particles", "ref", "steps", "ms/step", "ref", "p-steps/s", "ref", "x", "sim/wall",
              "ref", "x", "iters", "ref", "density", "ref", "search", "pressure", "RSS", "ref"},
             widths);
  printCells({"", "", "", "", "", "", "", "", "", "", "", "", "", "", "", "error", "", "share", "share", "MB", "MB"},
             widths);
  std::ofstream csv;
  if (!openCsv(o.out / "performance.csv", csv, kPerformanceHeader)) return 1;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const ReferenceRun& r = *runs[k];
    const Measured& m = results[k];
    const bool have = m.ok() && m.steps > 0 && m.loop > 0;
    const double msPerStep = have ? 1e3 * m.loop / m.steps : kNaN;
    const double rate = have ? m.particleStepsPerS() : kNaN;
    const double simRate = have ? m.simulated / m.loop : kNaN;
    const double rateRatio = rate / r.particleStepsPerS[1];
    const double simRatio = simRate / r.simSPerWallS[1];
    const double refIterations = r.iterations[0] + r.iterations[1];
    const double searchShare = m.fluid > 0 ? m.search / m.fluid : kNaN;
    const double pressureShare = m.fluid > 0 ? m.pressure / m.fluid : kNaN;
    printCells({r.name, m.status, human(m.fluidParticles), human(r.particles), human(m.steps), plain(msPerStep),
                range(r.msPerStep, plain), human(rate), range(r.particleStepsPerS, human), g(rateRatio, "%.2f"),
                plain(simRate), range(r.simSPerWallS, plain), g(simRatio, "%.2f"),
                std::isfinite(refIterations)
                    ? g(m.iterations - m.divergenceIterations, "%.1f") + "+" + g(m.divergenceIterations, "%.1f")
                    : g(m.iterations, "%.2f"),
                std::isfinite(refIterations) ? g(r.iterations[0], "%.1f") + "+" + g(r.iterations[1], "%.1f") : "1",
                errorPercent(m.avgDensityError), errorRange(r.densityError), percent(searchShare),
                percent(pressureShare), mb(m.rssPeak), mb(r.rssBytes)},
               widths);
    if (!m.ok()) std::printf("  %s\n", m.message.c_str());
    const double stiffness = r.fixedDt > 0 ? kReferenceStiffness : kNaN;
    csv << r.name << ',' << r.solver << ',' << g(r.radius) << ',' << g(r.duration * o.durationScale) << ','
        << (r.fixedDt > 0 ? g(r.fixedDt) : "") << ',' << g(stiffness) << ',' << o.threads << ',' << m.status << ','
        << g(m.fluidParticles) << ',' << g(m.boundaryParticles) << ',' << g(m.steps) << ',' << g(m.simulated)
        << ',' << g(m.loop) << ',' << g(m.wall) << ',' << g(msPerStep) << ',' << g(rate) << ',' << g(simRate)
        << ',' << g(m.iterations) << ',' << g(m.divergenceIterations) << ',' << g(m.avgDensityError) << ','
        << g(m.maxDensityError) << ',' << g(searchShare) << ',' << g(pressureShare) << ',' << g(m.rssPeak, "%.0f") << ',' << hex(m.hash)
        << ',' << g(r.particles) << ',' << g(r.msPerStep[0]) << ',' << g(r.msPerStep[1]) << ','
        << g(r.particleStepsPerS[0]) << ',' << g(r.particleStepsPerS[1]) << ',' << g(r.simSPerWallS[0]) << ','
        << g(r.simSPerWallS[1]) << ',' << g(refIterations) << ',' << g(r.densityError[0]) << ','
        << g(r.densityError[1]) << ',' << g(r.rssBytes, "%.0f") << ',' << g(rateRatio) << ',' << g(simRatio)
        << '\n';
  }
  std::printf("\nThe reference's neighbour search took %.0f-%.0f%% of each step. Its particle counts are 19^3 "
              "and 39^3, ours 20^3 and 40^3:\nper particle-step figures compare directly, sim s/wall s favours the "
              "reference by the difference.\n",
              100 * kReferenceSearchShare[0], 100 * kReferenceSearchShare[1]);
  std::printf("Goals:\n");
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const ReferenceRun& r = *runs[k];
    const Measured& m = results[k];
    if (!m.ok() || !(m.loop > 0)) {
      std::printf("  %-13s %s: %s\n", r.name, m.status.c_str(), m.message.c_str());
      continue;
    }
    const double rateRatio = m.particleStepsPerS() / r.particleStepsPerS[1];
    const double simRatio = m.simulated / m.loop / r.simSPerWallS[1];
    std::printf("  %-13s particle-steps/s %.2fx, sim s/wall s %.2fx the reference's best (goal >= %.1fx): %s",
                r.name, rateRatio, simRatio, kGoalSpeedRatio,
                verdict(rateRatio >= kGoalSpeedRatio && simRatio >= kGoalSpeedRatio));
    if (std::string_view(r.solver) == "dfsph")
      std::printf("; mean density error %.4f%% (goal <= %.2f%%): %s", 100 * m.avgDensityError,
                  100 * kGoalDensityError, verdict(m.avgDensityError <= kGoalDensityError));
    std::printf("\n");
  }
  return 0;
}

// ---------------------------------------------------------------------------
// Part 2: scaling

// The scaling scene for a nominal size, written to `dir` so that the case
// can be rerun with `flotsam run` (its duration is the case's steps): a
// layer of water kScalingLayers deep and n × n wide against one wall of an
// open tank a quarter longer than the layer, DFSPH at the bench scene's
// tolerances (WCSPH by override).
fs::path writeScalingScene(const fs::path& dir, double nominal, const Scene& bench, int steps) {
  const double spacing = 2 * kScalingRadius;
  const int n = int(std::lround(std::sqrt(nominal / kScalingLayers)));
  const double width = n * spacing, depth = kScalingLayers * spacing;
  const std::string name = "bench_layer_" + human(nominal);
  char text[2048];
  std::snprintf(text, sizeof text,
                R"({
  "name": "%s",
  "description": "bench_performance --scaling: a %d x %d x %d layer of water in an open tank",
  "simulation": { "particle_radius": %.9g, "solver": "dfsph", "max_density_error": %.9g,
                  "max_divergence_error": %.9g, "max_iterations": %d, "cfl": %.9g, "dt_max": %.9g,
                  "fixed_dt": %.9g, "duration": %.9g, "output_fps": %.9g },
  "fluid": { "rest_density": %.9g, "viscosity": %.9g,
             "blocks": [ { "min": [0, 0, 0], "max": [%.9g, %.9g, %.9g] } ] },
  "container": { "min": [0, 0, 0], "max": [%.9g, %.9g, %.9g], "open_top": true }
}
)",
                name.c_str(), n, kScalingLayers, n, kScalingRadius, bench.simulation.maxDensityError,
                bench.simulation.maxDivergenceError, bench.simulation.maxIterations, bench.simulation.cfl,
                bench.simulation.dtMax, kScalingDfsphDt, (kWarmupSteps + steps) * kScalingDfsphDt,
                1 / ((kWarmupSteps + steps) * kScalingDfsphDt), bench.fluid.restDensity, bench.fluid.viscosity,
                width, depth, width, 1.25 * width, 2 * depth, width);
  const fs::path path = dir / (name + ".json");
  std::error_code ec;
  fs::create_directories(dir, ec);
  std::ofstream(path) << text;
  return path;
}

struct ScalingRow {
  std::string solver, series;  ///< series: "size" (the sweep) or "threads" (the 1-thread comparison)
  int threads = 0;
  double nominal = 0;
  Repeated r;
  double ratio = kNaN, speedup = kNaN;
};

constexpr const char* kScalingHeader =
    "series,solver,threads,nominal_particles,status,particles,boundary_particles,steps,dt,repeats,loop_s_median,"
    "loop_s_min,ns_per_particle_step,ns_per_particle_step_min,cost_ratio_to_base,thread_speedup,avg_iterations,"
    "avg_density_error,search_fraction,pressure_fraction,rss_start_bytes,peak_rss_bytes,bytes_per_particle,"
    "marginal_bytes_per_particle,state_hash";

int partScaling(const Options& o, const fs::path& work) {
  const auto bench = flotsam::cli::loadScene(o.assets / "scenes" / "bench_dam_break.json");
  if (!bench.ok()) {
    for (const std::string& e : bench.errors) std::fprintf(stderr, "%s\n", e.c_str());
    return 1;
  }
  std::vector<double> sizes;
  for (double s : kScalingSizes)
    if (s <= o.maxParticles) sizes.push_back(s);
  // The base row: 100k, or the largest size when the series stops below it.
  const double base = std::find(sizes.begin(), sizes.end(), kScalingBase) != sizes.end() ? kScalingBase : sizes.back();
  std::fprintf(stderr, "scaling: %zu sizes x 2 solvers, %d timed steps after %d warm-up, %d repeats\n", sizes.size(),
               o.steps, kWarmupSteps, o.repeats);
  std::vector<ScalingRow> rows;
  const auto overridesFor = [&](const std::string& solver) {
    std::vector<std::string> v;
    if (solver == "wcsph")
      v = {"simulation.solver=wcsph", "simulation.fixed_dt=" + g(kScalingWcsphDt, "%.9g"),
           "simulation.stiffness=" + g(kReferenceStiffness, "%.9g"),
           "simulation.duration=" + g((kWarmupSteps + o.steps) * kScalingWcsphDt, "%.9g")};
    return v;
  };
  for (double size : sizes) {
    const fs::path scene = writeScalingScene(work / "scaling", size, *bench.scene, o.steps);
    for (const char* solver : {"dfsph", "wcsph"}) {
      ScalingRow row{solver, "size", o.threads, size, {}, kNaN, kNaN};
      const std::string label = std::string(solver) + " " + human(size) + " " + std::to_string(o.threads) + "t";
      row.r = repeatCase(label, scene, work / "scaling" / (human(size) + "_" + solver), o.threads,
                         overridesFor(solver), o.steps, size >= kRunOnceFrom ? 1 : o.repeats);
      rows.push_back(row);
    }
  }
  if (o.threads != 1) {
    const fs::path scene = writeScalingScene(work / "scaling", base, *bench.scene, o.steps);
    for (const char* solver : {"dfsph", "wcsph"}) {
      ScalingRow row{solver, "threads", 1, base, {}, kNaN, kNaN};
      row.r = repeatCase(std::string(solver) + " " + human(base) + " 1t", scene,
                         work / "scaling" / (human(base) + "_" + solver + "_1t"), 1, overridesFor(solver), o.steps,
                         base >= kRunOnceFrom ? 1 : o.repeats);
      rows.push_back(row);
    }
  }
  const auto find = [&](const std::string& solver, const char* series, double size) -> const ScalingRow* {
    for (const ScalingRow& r : rows)
      if (r.solver == solver && r.series == series && r.nominal == size && r.r.median.ok()) return &r;
    return nullptr;
  };
  for (ScalingRow& row : rows) {
    if (!row.r.median.ok()) continue;
    if (row.series == "size")
      if (const ScalingRow* b = find(row.solver, "size", base))
        row.ratio = row.r.median.nsPerParticleStep() / b->r.median.nsPerParticleStep();
    if (row.series == "size" && row.nominal == base)
      if (const ScalingRow* one = find(row.solver, "threads", base))
        row.speedup = one->r.median.loop / row.r.median.loop;
  }

  std::printf("\nScaling: a %d-layer (%.2f m) deep layer of water, r = %g m, %d timed steps after %d warm-up, "
              "median of %d repeats (sizes >= %s once)\n",
              kScalingLayers, kScalingLayers * 2 * kScalingRadius, kScalingRadius, o.steps, kWarmupSteps, o.repeats,
              human(kRunOnceFrom).c_str());
  std::printf("DFSPH fixed dt %g s at the bench scene's tolerances; WCSPH fixed dt %g s, stiffness %g m^2/s^2. "
              "Cost ratio against the %s row.\n\n",
              kScalingDfsphDt, kScalingWcsphDt, kReferenceStiffness, human(base).c_str());
  const std::vector<int> widths = {6, 7, 9, 8, 5, 9, 9, 7, 7, 5, 6, 8, 7, 5, 8};
  printCells({"solver", "threads", "particles", "boundary", "steps", "ns/p-step", "(fastest)", "vs base", "speedup",
              "iters", "search", "pressure", "peak MB", "B/p", "marg B/p"},
             widths);
  std::ofstream csv;
  if (!openCsv(o.out / "scaling.csv", csv, kScalingHeader)) return 1;
  for (const ScalingRow& row : rows) {
    const Measured& m = row.r.median;
    const bool have = m.ok() && m.loop > 0;
    const double ns = have ? m.nsPerParticleStep() : kNaN;
    const double nsMin = have ? 1e9 * row.r.loopMin / (m.fluidParticles * m.steps) : kNaN;
    const double bytesPer = m.rssPeak / m.fluidParticles;
    const double marginal = (m.rssPeak - m.rssStart) / m.fluidParticles;
    const double searchShare = m.fluid > 0 ? m.search / m.fluid : kNaN;
    const double pressureShare = m.fluid > 0 ? m.pressure / m.fluid : kNaN;
    const double dt = row.solver == "wcsph" ? kScalingWcsphDt : kScalingDfsphDt;
    printCells({row.solver, std::to_string(row.threads), human(m.fluidParticles), human(m.boundaryParticles),
                g(m.steps), g(ns, "%.1f"), g(nsMin, "%.1f"), g(row.ratio, "%.3f"), g(row.speedup, "%.2f"),
                g(m.iterations, "%.2f"), percent(searchShare), percent(pressureShare), mb(m.rssPeak),
                g(bytesPer, "%.0f"), g(marginal, "%.0f")},
               widths);
    if (!m.ok()) std::printf("  %s: %s\n", m.status.c_str(), m.message.c_str());
    csv << row.series << ',' << row.solver << ',' << row.threads << ',' << g(row.nominal) << ',' << m.status << ','
        << g(m.fluidParticles) << ',' << g(m.boundaryParticles) << ',' << g(m.steps) << ',' << g(dt) << ','
        << row.r.repeats << ',' << g(m.loop) << ',' << g(row.r.loopMin) << ',' << g(ns) << ',' << g(nsMin) << ','
        << g(row.ratio) << ',' << g(row.speedup) << ',' << g(m.iterations) << ',' << g(m.avgDensityError) << ','
        << g(searchShare) << ',' << g(pressureShare) << ',' << g(m.rssStart, "%.0f") << ','
        << g(m.rssPeak, "%.0f") << ',' << g(bytesPer, "%.1f") << ',' << g(marginal, "%.1f") << ','
        << hex(m.hash) << '\n';
  }
  std::printf("\nGoals:\n");
  for (const char* solver : {"dfsph", "wcsph"}) {
    double worst = 0;
    int count = 0;
    for (const ScalingRow& row : rows)
      if (row.solver == solver && row.series == "size" && std::isfinite(row.ratio)) {
        worst = std::max(worst, std::abs(row.ratio - 1));
        ++count;
      }
    if (count > 1)
      std::printf("  %s linearity: cost per particle-step within %.0f%% of the %s row from %s to %s "
                  "(goal +-%.0f%%): %s\n",
                  solver, 100 * worst, human(base).c_str(), human(sizes.front()).c_str(), human(sizes.back()).c_str(),
                  100 * kGoalLinearity, verdict(worst <= kGoalLinearity));
    if (const ScalingRow* top = find(solver, "size", sizes.back()))
      std::printf("  %s memory at %s: %.0f B per fluid particle (goal <= %.0f B at 1M)%s%s\n", solver,
                  human(top->r.median.fluidParticles).c_str(), top->r.median.rssPeak / top->r.median.fluidParticles,
                  kGoalBytesPerParticle, sizes.back() >= 1e6 ? ": " : "",
                  sizes.back() >= 1e6
                      ? verdict(top->r.median.rssPeak / top->r.median.fluidParticles <= kGoalBytesPerParticle)
                      : "");
    if (const ScalingRow* b = find(solver, "size", base); b && std::isfinite(b->speedup))
      std::printf("  %s speed-up at %s, %d threads over 1: %.2fx (goal >= %.1fx): %s\n", solver, human(base).c_str(),
                  o.threads, b->speedup, kGoalThreadSpeedup, verdict(b->speedup >= kGoalThreadSpeedup));
  }
  for (const char* solver : {"dfsph", "wcsph"}) {
    const ScalingRow* a = find(solver, "size", base);
    const ScalingRow* b = find(solver, "threads", base);
    if (a && b && a->r.median.hash != b->r.median.hash)
      std::printf("  warning: %s at 1 and %d threads ended in different states\n", solver, o.threads);
  }
  return 0;
}

// ---------------------------------------------------------------------------
// Part 3: coupling overhead

constexpr const char* kCouplingHeader =
    "scene,solver,threads,repeats,status,bodies,bodies_afloat,fluid_particles,boundary_particles,steps,"
    "simulated_s,loop_s,wall_s,ms_per_step,fluid_fraction,coupling_fraction,bullet_fraction,"
    "coupling_bullet_fraction,avg_iterations,avg_density_error,peak_rss_bytes,state_hash";

// Bodies whose centre ends within kAfloatBand of the pool's surface (the top
// of the first fluid block), from the last frame of bodies.csv.
int countAfloat(const fs::path& bodiesCsv, double surface) {
  const auto rows = flotsam::cli::readCsvRows(bodiesCsv);
  if (rows.empty()) return -1;
  const std::string last = rows.back()[0];
  int afloat = 0;
  for (const auto& row : rows)
    if (row.size() > 4 && row[0] == last && std::abs(std::stod(row[3]) - surface) < kAfloatBand) ++afloat;
  return afloat;
}

int partCoupling(const Options& o, const fs::path& work) {
  const fs::path scenePath = o.assets / "scenes" / "bench_bricks.json";
  const auto scene = flotsam::cli::loadScene(scenePath);
  if (!scene.ok()) {
    for (const std::string& e : scene.errors) std::fprintf(stderr, "%s\n", e.c_str());
    return 1;
  }
  const Scene& s = *scene.scene;
  const double surface = s.fluid.blocks.empty() ? kNaN : s.fluid.blocks.front().max.y();
  std::fprintf(stderr, "coupling: %s, %zu bodies, %d repeats\n", scenePath.c_str(), s.bodies.size(), o.repeats);
  const std::vector<std::string> overrides = {"simulation.duration=" +
                                              g(s.simulation.duration * o.durationScale, "%.9g")};
  const fs::path caseDir = work / "coupling";
  const Repeated r = repeatCase("bench_bricks", scenePath, caseDir, o.threads, overrides, 0, o.repeats);
  const Measured& m = r.median;
  // The median repeat's own folder is not known after the sort; every repeat
  // ends in the same state (hashesAgree), so the first one's frames serve.
  const int afloat = m.ok() ? countAfloat(caseDir / "repeat_0" / "bodies.csv", surface) : -1;
  const double loop = m.loop;
  const double fluidShare = m.fluid / loop, couplingShare = m.coupling / loop, bulletShare = m.bullet / loop;
  const double msPerStep = 1e3 * loop / m.steps;

  std::printf("\nCoupling overhead: bench_bricks.json, %zu dynamic bricks, %d threads, %g s simulated, median of %d\n",
              s.bodies.size(), o.threads, s.simulation.duration * o.durationScale, r.repeats);
  const std::vector<int> widths = {6, 6, 8, 5, 7, 6, 8, 6, 6, 6, 7};
  printCells({"status", "fluid", "boundary", "steps", "ms/step", "fluid", "coupling", "Bullet", "sum", "afloat",
              "peak MB"},
             widths);
  printCells({m.status, human(m.fluidParticles), human(m.boundaryParticles), g(m.steps), g(msPerStep, "%.1f"),
              percent(fluidShare), percent(couplingShare), percent(bulletShare), percent(couplingShare + bulletShare),
              afloat < 0 ? "-" : std::to_string(afloat) + "/" + std::to_string(s.bodies.size()), mb(m.rssPeak)},
             widths);
  if (!m.ok()) std::printf("  %s\n", m.message.c_str());
  std::printf("\nGoal: coupling + Bullet %.2f%% of the loop (goal < %.0f%%): %s\n",
              100 * (couplingShare + bulletShare), 100 * kGoalCouplingShare,
              m.ok() ? verdict(couplingShare + bulletShare < kGoalCouplingShare) : m.message.c_str());
  std::ofstream csv;
  if (!openCsv(o.out / "coupling.csv", csv, kCouplingHeader)) return 1;
  csv << "bench_bricks," << s.simulation.solver << ',' << o.threads << ',' << r.repeats << ',' << m.status << ','
      << s.bodies.size() << ',' << (afloat < 0 ? std::string() : std::to_string(afloat)) << ','
      << g(m.fluidParticles) << ',' << g(m.boundaryParticles) << ',' << g(m.steps) << ',' << g(m.simulated) << ','
      << g(loop) << ',' << g(m.wall) << ',' << g(msPerStep) << ',' << g(fluidShare) << ',' << g(couplingShare)
      << ',' << g(bulletShare) << ',' << g(couplingShare + bulletShare) << ',' << g(m.iterations) << ','
      << g(m.avgDensityError) << ',' << g(m.rssPeak, "%.0f") << ',' << hex(m.hash) << '\n';
  return 0;
}

// ---------------------------------------------------------------------------
// Flags

void printUsage(std::FILE* to) {
  std::fprintf(
      to,
      "usage: bench_performance [--reference] [--scaling] [--coupling] [--out DIR] [--threads N]\n"
      "                         [--duration-scale F] [--runs LIST] [--max-particles N] [--repeats K]\n"
      "                         [--steps N] [--assets DIR] [--work DIR]\n"
      "  --reference         the dam break against SPlisHSPlasH's figures (performance.csv)\n"
      "  --scaling           10k to 1M particles, and 1 against N threads (scaling.csv)\n"
      "  --coupling          20 floating bricks: coupling and Bullet share (coupling.csv)\n"
      "                      (none of the three: all of them)\n"
      "  --out DIR           folder of the CSVs (default bench/results/2core-x86_64)\n"
      "  --threads N         OpenMP threads, >= 1 (default 2)\n"
      "  --duration-scale F  multiplies every simulated duration, > 0 (default 1; 0.02 for a quick check)\n"
      "  --runs LIST         reference runs, comma-separated, of dfsph-0.025, dfsph-0.0125,\n"
      "                      wcsph-0.025, wcsph-0.0125 (default all)\n"
      "  --max-particles N   largest scaling size, of 10k 30k 100k 300k 1M (default 1000000)\n"
      "  --repeats K         repeats of every case, the median by loop time reported, >= 1\n"
      "                      (default 3; sizes of 1M run once)\n"
      "  --steps N           timed steps of each scaling case, after %d warm-up, >= 1 (default %d)\n"
      "  --assets DIR        the assets folder (default %s)\n"
      "  --work DIR          keep the runs' outputs here (default a temporary folder, removed)\n"
      "internal: bench_performance --one SCENE --result FILE [--threads N] [--work DIR]\n"
      "                            [--steps N [--warmup W]] [--set KEY=VALUE]...\n"
      "  runs one case in this process and writes its figures to FILE\n",
      kWarmupSteps, kDefaultTimedSteps, FLOTSAM_ASSETS_DIR);
}

int badFlag(const std::string& message) {
  std::fprintf(stderr, "bench_performance: %s\n", message.c_str());
  printUsage(stderr);
  return 2;
}

bool parseInt(const std::string& text, int& value) {
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc() && ptr == text.data() + text.size();
}

bool parseDouble(const std::string& text, double& value) {
  char* end = nullptr;
  value = std::strtod(text.c_str(), &end);
  return !text.empty() && end == text.c_str() + text.size() && std::isfinite(value);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  ChildOptions child;
  bool one = false, stepsGiven = false;
  std::vector<std::string> childOnly;  // flags given that only --one takes
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      printUsage(stdout);
      return 0;
    }
    if (flag == "--reference") {
      o.reference = true;
      continue;
    }
    if (flag == "--scaling") {
      o.scaling = true;
      continue;
    }
    if (flag == "--coupling") {
      o.coupling = true;
      continue;
    }
    static const char* const kValued[] = {"--out",    "--threads", "--duration-scale", "--runs",   "--max-particles",
                                          "--repeats", "--steps",  "--assets",         "--work",   "--one",
                                          "--result",  "--set",    "--warmup"};
    if (std::find(std::begin(kValued), std::end(kValued), flag) == std::end(kValued))
      return badFlag(flag + ": unknown flag");
    if (i + 1 >= argc) return badFlag(flag + ": missing value");
    const std::string value = argv[++i];
    if (flag == "--out") {
      o.out = value;
    } else if (flag == "--threads") {
      if (!parseInt(value, o.threads) || o.threads < 1)
        return badFlag("--threads = " + value + ": must be an integer >= 1");
      child.threads = o.threads;
    } else if (flag == "--duration-scale") {
      if (!parseDouble(value, o.durationScale) || !(o.durationScale > 0))
        return badFlag("--duration-scale = " + value + ": must be a number > 0");
    } else if (flag == "--runs") {
      std::stringstream ss(value);
      std::string name;
      while (std::getline(ss, name, ',')) {
        const bool known = std::any_of(std::begin(kReference), std::end(kReference),
                                       [&](const ReferenceRun& r) { return name == r.name; });
        if (!known)
          return badFlag("--runs: unknown run \"" + name +
                         "\": one of dfsph-0.025, dfsph-0.0125, wcsph-0.025, wcsph-0.0125");
        o.runs.push_back(name);
      }
      if (o.runs.empty()) return badFlag("--runs: empty list");
    } else if (flag == "--max-particles") {
      if (!parseDouble(value, o.maxParticles) || o.maxParticles < kScalingSizes[0])
        return badFlag("--max-particles = " + value + ": must be a number >= " + g(kScalingSizes[0]) +
                       ", the smallest size");
    } else if (flag == "--repeats") {
      if (!parseInt(value, o.repeats) || o.repeats < 1)
        return badFlag("--repeats = " + value + ": must be an integer >= 1");
    } else if (flag == "--steps") {
      if (!parseInt(value, o.steps) || o.steps < 1) return badFlag("--steps = " + value + ": must be an integer >= 1");
      child.steps = o.steps;
      stepsGiven = true;
    } else if (flag == "--assets") {
      o.assets = value;
    } else if (flag == "--work") {
      o.work = value;
      child.work = value;
    } else if (flag == "--one") {
      one = true;
      child.scene = value;
    } else if (flag == "--result") {
      childOnly.push_back(flag);
      child.result = value;
    } else if (flag == "--set") {
      childOnly.push_back(flag);
      child.overrides.push_back(value);
    } else if (flag == "--warmup") {
      childOnly.push_back(flag);
      if (!parseInt(value, child.warmup) || child.warmup < 0)
        return badFlag("--warmup = " + value + ": must be an integer >= 0");
    }
  }

  if (one) {
    if (child.result.empty()) return badFlag("--one needs --result FILE");
    if (!stepsGiven && child.work.empty()) return badFlag("--one without --steps runs the scene and needs --work DIR");
    return runOne(child);
  }
  if (!childOnly.empty()) return badFlag(childOnly.front() + ": only with --one");
  if (!o.reference && !o.scaling && !o.coupling) o.reference = o.scaling = o.coupling = true;

  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) {
    std::fprintf(stderr, "bench_performance: --out %s: %s\n", o.out.c_str(), ec.message().c_str());
    return 1;
  }
  fs::path work = o.work;
  const bool temporary = work.empty();
  if (temporary) {
    std::string pattern = (fs::temp_directory_path() / "bench_performance.XXXXXX").string();
    if (!mkdtemp(pattern.data())) {
      std::fprintf(stderr, "bench_performance: cannot make a temporary folder: %s\n", std::strerror(errno));
      return 1;
    }
    work = pattern;
  }
  int status = 0;
  // Each part's table is flushed before the next part's progress lines go to stderr.
  if (o.reference) status = std::max(status, partReference(o, work));
  std::fflush(stdout);
  if (o.scaling) status = std::max(status, partScaling(o, work));
  std::fflush(stdout);
  if (o.coupling) status = std::max(status, partCoupling(o, work));
  std::fflush(stdout);
  if (temporary) fs::remove_all(work, ec);
  std::printf("\nwrote %s\n", o.out.c_str());
  return status;
}
