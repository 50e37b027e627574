// Macro benchmark: the dam break scene (assets/scenes/dam_break.json, built
// here in code so the benchmark needs no scene reader) run to a simulated
// duration, `repeats` times, each from a freshly built world. Prints one CSV
// row (with header) of the minimum and median wall time over the repeats and
// the state hash, which must agree between repeats: a benchmark whose runs do
// different work measures nothing. See bench/README.md.
#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace {

using flotsam::Aabb;
using flotsam::Real;
using flotsam::Vec3;

constexpr const char* kSceneName = "dam_break";
constexpr const char* kCsvHeader =
    "scene,radius,particles,boundary_particles,threads,steps,simulated_s,wall_min_s,"
    "wall_median_s,particle_steps_per_s_median,sim_s_per_wall_s_median,avg_density_error,"
    "state_hash";

struct Options {
  double radius = 0.02;   ///< particle radius, m
  double duration = 0.5;  ///< simulated time per repeat, s
  int threads = 2;
  int repeats = 3;
  std::string csv;  ///< file to append the row to; empty: stdout only
};

void printUsage(std::FILE* to) {
  std::fprintf(to,
               "usage: bench_dam_break [--radius R] [--duration T] [--threads N] [--repeats K]"
               " [--csv FILE]\n"
               "  --radius R    particle radius, m, > 0 (default 0.02)\n"
               "  --duration T  simulated time per repeat, s, > 0 (default 0.5)\n"
               "  --threads N   threads, >= 1 (default 2)\n"
               "  --repeats K   runs from a fresh world, >= 1 (default 3)\n"
               "  --csv FILE    also append the row to FILE (header written if it is new)\n");
}

template <class T>
bool parseNumber(std::string_view text, T& out) {
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return ec == std::errc() && ptr == end;
}

// Parses every flag and reports every problem, not only the first.
bool parseOptions(int argc, char** argv, Options& o, bool& help, std::vector<std::string>& errors) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      help = true;
      continue;
    }
    constexpr std::string_view kFlags[] = {"--radius", "--duration", "--threads", "--repeats",
                                           "--csv"};
    if (std::find(std::begin(kFlags), std::end(kFlags), flag) == std::end(kFlags)) {
      errors.push_back("unknown flag " + std::string(flag));
      continue;
    }
    if (i + 1 >= argc) {
      errors.push_back(std::string(flag) + ": missing value");
      break;
    }
    const std::string_view value = argv[++i];
    const auto bad = [&](const char* rule) {
      errors.push_back(std::string(flag) + " = " + std::string(value) + ": " + rule);
    };
    if (flag == "--radius") {
      if (!parseNumber(value, o.radius) || !(o.radius > 0)) bad("must be a number > 0 m");
    } else if (flag == "--duration") {
      if (!parseNumber(value, o.duration) || !(o.duration > 0)) bad("must be a number > 0 s");
    } else if (flag == "--threads") {
      if (!parseNumber(value, o.threads) || o.threads < 1) bad("must be an integer >= 1");
    } else if (flag == "--repeats") {
      if (!parseNumber(value, o.repeats) || o.repeats < 1) bad("must be an integer >= 1");
    } else {
      o.csv = std::string(value);
    }
  }
  return errors.empty();
}

// Margin of the escape-check domain around the container, in particle radii:
// the value the flotsam program uses (cli/include/flotsam/cli/world_builder.h kDomainMarginInRadii).
constexpr Real kDomainMarginInRadii = 2;

// The dam break of assets/scenes/dam_break.json: a 0.4 m cube of water in the
// corner of a 1.6 × 0.8 × 0.4 m open-topped tank. Confinement and domain are
// set as the flotsam program sets them for a container (cli/world/world_builder.cpp),
// so that this benchmark does the same work as `flotsam run` of the scene.
flotsam::Result<std::unique_ptr<flotsam::FluidWorld>> buildDamBreak(Real radius) {
  const Aabb container{Vec3::Zero(), Vec3(Real(1.6), Real(0.8), Real(0.4))};
  flotsam::FluidDef def;
  def.particleRadius = radius;
  def.solver = "wcsph";
  def.viscosity = Real(0.01);
  def.cfl = Real(0.4);
  def.dtMax = Real(0.005);
  // Gravity is −y, so the open side is +y.
  Aabb confinement = container;
  confinement.hi.y() = std::numeric_limits<Real>::infinity();
  def.confinement = confinement;
  Aabb domain = container.inflated(kDomainMarginInRadii * radius);
  domain.hi.y() += container.hi.y() - container.lo.y();
  def.domain = domain;
  auto made = flotsam::FluidWorld::create(def);
  if (!made) return made;
  std::unique_ptr<flotsam::FluidWorld> world = std::move(*made);
  world->addBlock(Vec3::Zero(), Vec3(Real(0.4), Real(0.4), Real(0.4)));
  flotsam::BoundaryDef walls;
  walls.localPoints = flotsam::sampleContainerWalls(
      container, radius, flotsam::kAllFaces & ~flotsam::topFace(def.gravity));
  walls.reportLoad = false;  // nobody reads the walls' load
  world->addBoundary(walls);
  return world;
}

struct RunResult {
  double wallSeconds = 0;
  std::uint64_t steps = 0;
  double simulated = 0;
  double avgDensityError = 0;  ///< mean over the steps of the step's mean error
  std::uint64_t hash = 0;
  std::uint32_t flags = 0;
  std::uint64_t rescued = 0;  ///< confinement rescues, summed over the steps
  std::size_t particles = 0, boundaryParticles = 0;
};

flotsam::Result<RunResult> runOnce(const Options& o) {
  auto made = buildDamBreak(Real(o.radius));
  if (!made) return flotsam::fail(made.error());
  const std::unique_ptr<flotsam::FluidWorld> world = std::move(*made);
  RunResult out;
  const flotsam::StepContext ctx{.threads = o.threads};
  double errorSum = 0;
  // Only the stepping loop is timed: building the world (lattice fill,
  // wall sampling) is not what a scene costs per simulated second. The first
  // step's Akinci volume pass is inside, as it is in every run.
  const auto start = std::chrono::steady_clock::now();
  while (world->time() < o.duration) {
    const flotsam::StepStats stats = world->step(ctx);
    errorSum += stats.avgDensityError;
    out.flags |= stats.flags;
    out.rescued += stats.rescuedParticles;
  }
  const auto stop = std::chrono::steady_clock::now();
  out.wallSeconds = std::chrono::duration<double>(stop - start).count();
  out.steps = world->steps();
  out.simulated = world->time();
  out.avgDensityError = out.steps ? errorSum / double(out.steps) : 0;
  out.hash = world->stateHash();
  out.particles = world->particleCount();
  out.boundaryParticles = world->boundaryParticleCount();
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  std::vector<std::string> errors;
  bool help = false;
  const bool parsed = parseOptions(argc, argv, o, help, errors);
  if (help) {
    printUsage(stdout);
    return 0;
  }
  if (!parsed) {
    for (const std::string& e : errors) std::fprintf(stderr, "bench_dam_break: %s\n", e.c_str());
    printUsage(stderr);
    return 2;
  }

  std::vector<RunResult> runs;
  for (int k = 0; k < o.repeats; ++k) {
    const flotsam::Result<RunResult> ran = runOnce(o);
    if (!ran) {
      std::fprintf(stderr, "bench_dam_break: %s\n", ran.error().c_str());
      return 1;
    }
    const RunResult& run = *ran;
    std::fprintf(stderr, "repeat %d/%d: %llu steps in %.3f s wall, %llu confinement rescues\n",
                 k + 1, o.repeats, static_cast<unsigned long long>(run.steps), run.wallSeconds,
                 static_cast<unsigned long long>(run.rescued));
    if (run.flags != flotsam::kStepOk)
      std::fprintf(stderr, "bench_dam_break: warning: step flags 0x%x in repeat %d\n",
                   unsigned(run.flags), k + 1);
    runs.push_back(run);
  }

  const RunResult& first = runs.front();
  for (std::size_t k = 1; k < runs.size(); ++k)
    if (runs[k].hash != first.hash || runs[k].steps != first.steps)
      std::fprintf(stderr,
                   "bench_dam_break: warning: repeat %zu ended in state 0x%016" PRIx64
                   " after %llu steps, repeat 1 in 0x%016" PRIx64
                   " after %llu: the runs are not deterministic\n",
                   k + 1, runs[k].hash, static_cast<unsigned long long>(runs[k].steps), first.hash,
                   static_cast<unsigned long long>(first.steps));

  std::vector<double> walls;
  for (const RunResult& r : runs) walls.push_back(r.wallSeconds);
  const double wallMin = *std::min_element(walls.begin(), walls.end());
  const double wallMedian = median(walls);

  char row[512];
  std::snprintf(row, sizeof row,
                "%s,%g,%zu,%zu,%d,%llu,%.6f,%.6f,%.6f,%.6g,%.6g,%.6g,0x%016" PRIx64, kSceneName,
                o.radius, first.particles, first.boundaryParticles, o.threads,
                static_cast<unsigned long long>(first.steps), first.simulated, wallMin, wallMedian,
                double(first.particles) * double(first.steps) / wallMedian,
                first.simulated / wallMedian, first.avgDensityError, first.hash);
  std::printf("%s\n%s\n", kCsvHeader, row);

  if (!o.csv.empty()) {
    std::error_code ec;
    const bool fresh =
        !std::filesystem::exists(o.csv, ec) || std::filesystem::file_size(o.csv, ec) == 0;
    std::ofstream file(o.csv, std::ios::app);
    if (!file) {
      std::fprintf(stderr, "bench_dam_break: --csv = %s: cannot open for appending\n",
                   o.csv.c_str());
      return 1;
    }
    if (fresh) file << kCsvHeader << '\n';
    file << row << '\n';
  }
  return 0;
}
