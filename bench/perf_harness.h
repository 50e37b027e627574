#pragma once
// The harness of bench_performance: one case measured in a child process of
// its own (so that its peak resident memory is its own), repeats and their
// median, and the formatting the parts' tables and CSVs share. The parts
// (perf_reference.cpp, perf_scaling.cpp, perf_coupling.cpp) build on it;
// bench_performance.cpp reads the flags.
#include <flotsam/cli/scene.h>

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace flotsam::bench {

namespace fs = std::filesystem;
using flotsam::cli::Scene;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The reference's WCSPH used Tait's equation with κ = 50000 Pa, γ = 7, whose
// speed of sound is c² = κγ/ρ0 = 350 m²/s². Our equation of state is linear,
// p = k (ρ − ρ0), with c² = k: the same k gives the same sound speed, so the
// same CFL-bound step and a like compressibility.
constexpr double kReferenceStiffness = 350;  // m²/s²

// Untimed steps first: the first step computes the Akinci boundary volumes
// and sizes every buffer, and the warm-up holds the reordering of step 0.
// The timed window (steps 8 to 39 by default) then holds the core's
// reorderings (every 8 steps, FluidDef::reorderInterval) as a long run does.
constexpr int kWarmupSteps = 8;
constexpr int kDefaultTimedSteps = 32;

// ---------------------------------------------------------------------------
// One case, measured (in a child process)

/// One case's figures, as the child measured them.
struct Measured {
  std::string status = "failed";  ///< ok, diverged, failed
  std::string message;
  double fluidParticles = 0, boundaryParticles = 0;
  double steps = 0, simulated = 0;  ///< of the timed loop
  double wall = 0;                  ///< s, the whole case with set-up and output
  double loop = 0;                  ///< s, stepping only: fluid + coupling + Bullet
  double fluid = 0, coupling = 0, bullet = 0;
  double search = 0, pressure = 0;                     ///< s of `fluid` in these phases
  double density = 0, nonPressure = 0, integrate = 0;  ///< s of `fluid` in these phases
  double iterations = 0;                               ///< mean pressure-solver iterations per step
  double divergenceIterations = 0;  ///< of `iterations`, DFSPH's divergence solve's
  double avgDensityError = 0, maxDensityError = 0;
  double rssStart = kNaN, rssPeak = kNaN;  ///< bytes: before reading the scene, and the peak
  std::uint64_t hash = 0;                  ///< FluidWorld::stateHash at the end

  [[nodiscard]] bool ok() const { return status == "ok"; }
  [[nodiscard]] double nsPerParticleStep() const { return 1e9 * loop / (fluidParticles * steps); }
  [[nodiscard]] double particleStepsPerS() const { return fluidParticles * steps / loop; }
};

/// What `--one` runs: one case, in this process.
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
int runOne(const ChildOptions& c);

// ---------------------------------------------------------------------------
// The parent: cases in children

/// The parent's flags (bench_performance --help).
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

// Repeats of one case: the median by loop time (the upper middle one for an
// even count, so it is always a real run), and the fastest.
struct Repeated {
  Measured median;
  double loopMin = kNaN;
  int repeats = 0;
  bool hashesAgree = true;
};

// Runs `repeats` children of one case (`steps` > 0: stepped directly with
// kWarmupSteps untimed first; 0: through runScene into `work`), each in a
// folder of its own under `work`. A failed repeat ends the series.
Repeated repeatCase(const std::string& label, const fs::path& scene, const fs::path& work,
                    int threads, const std::vector<std::string>& overrides, int steps, int repeats);

// ---------------------------------------------------------------------------
// Formatting

// printf-formatted, empty for NaN or infinity (an empty CSV cell).
std::string g(double v, const char* format = "%.6g");
// 880k, 1.12M: the table's counts and rates.
std::string human(double v);
// A reference's [low, high], one figure when they agree.
std::string range(const double (&r)[2], std::string (*f)(double));
std::string plain(double v);
std::string percent(double v);
// Density errors are hundredths of a percent: fixed decimals, not digits.
std::string errorPercent(double v);
std::string errorRange(const double (&r)[2]);
std::string mb(double v);
std::string hex(std::uint64_t v);
// Opens a CSV for writing and writes its header; false, with a message, when it cannot.
bool openCsv(const fs::path& path, std::ofstream& file, const char* header);
// One table row: each cell left-aligned in its width, two spaces apart.
void printCells(const std::vector<std::string>& cells, const std::vector<int>& widths);
const char* verdict(bool good);

// ---------------------------------------------------------------------------
// The parts; each prints its table and writes its CSV under o.out, and
// returns 0, or 1 when it could not run or write.

int partReference(const Options& o, const fs::path& work);  // perf_reference.cpp
int partScaling(const Options& o, const fs::path& work);    // perf_scaling.cpp
int partCoupling(const Options& o, const fs::path& work);   // perf_coupling.cpp

// Whether `name` is one of the reference runs (--runs).
bool isReferenceRun(std::string_view name);
// The smallest scaling size (--max-particles may not go below it).
double smallestScalingSize();

}  // namespace flotsam::bench
