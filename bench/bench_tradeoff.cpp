// The speed–accuracy trade: three scenes with known answers, each run over
// solver × particle radius × tolerance × CFL × kernel, recording what a run
// costs and how far it lands from the answer. One CSV row per run; rows on
// their scene's Pareto front (no other run both cheaper and more accurate)
// are marked. bench/tradeoff.sh runs it and plots the CSV. See bench/README.md.
//
// The scenes, each through the scene reader and runScene as `flotsam run`:
//   hydrostatic  a tank at rest: the bulk's pressure line extrapolated to the
//                floor against ρ0 g H (H from the fluid's volume), density
//                error at rest
//   dam_break    Martin & Moyce 1952: a column a wide, 2a high, collapsing in a
//                quasi-2-D slab with free-slip walls; surge front Z = x/a
//                against T = t √(2g/a), mean relative error over T = 0.8–3
//   brick        a 0.6 ρ0 box let go at the surface: submerged fraction over
//                the last 0.5 s against Archimedes' 0.6
// Every run also records the particle count at start and end (mass) and the
// drift of the fluid's energy, kinetic plus gravitational, over the run,
// as a fraction of M g H (viscosity only takes energy away: a positive drift
// is energy the scheme made).
//
// The sweep varies one setting at a time around each solver's baseline
// (cubic kernel, CFL 0.4, DFSPH tolerance 0.1%) at the scene's middle
// radius, and runs the baseline at all three radii.
#include <flotsam/cli/archimedes.h>
#include <flotsam/cli/runner.h>
#include <flotsam/cli/scene.h>
#include <flotsam/cli/world_builder.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace {

namespace fs = std::filesystem;
using flotsam::Real;
using flotsam::cli::BodyPose;
using flotsam::cli::Scene;

constexpr double kG = 9.81;

// ---------------------------------------------------------------------------
// Scenes

// Tank 0.1 × 0.1 × 0.05 m of water at rest in an open box.
constexpr const char* kHydrostatic = R"({
  "simulation": { "particle_radius": 0.005, "duration": 0.5, "output_fps": 100 },
  "fluid": { "rest_density": 1000, "viscosity": 0.01,
             "blocks": [ { "min": [0, 0, 0], "max": [0.1, 0.1, 0.05] } ] },
  "container": { "min": [0, 0, 0], "max": [0.1, 0.15, 0.05], "open_top": true }
})";
constexpr double kHydrostaticRadii[] = {0.005, 0.0025, 0.00167};
// s at the end over which the floor pressure is averaged: DFSPH's pressure
// is an iterate stopped at a density tolerance, and frame to frame it swings
// by tens of percent about the hydrostatic one (WCSPH's by its sound waves).
constexpr double kHydrostaticWindow = 0.25;

// Martin & Moyce's column, a = 0.1 m, in a 0.02 m slab with free-slip walls
// (a slab with wall friction is a Hele-Shaw cell that no 2-D experiment is).
constexpr double kDamA = 0.1;
constexpr const char* kDamBreak = R"({
  "simulation": { "particle_radius": 0.0025, "duration": 0.22, "output_fps": 200 },
  "fluid": { "rest_density": 1000, "viscosity": 0.01, "boundary_viscosity": 0,
             "blocks": [ { "min": [0, 0, 0], "max": [0.1, 0.2, 0.02] } ] },
  "container": { "min": [0, 0, 0], "max": [0.5, 0.3, 0.02], "open_top": true }
})";
constexpr double kDamBreakRadii[] = {0.005, 0.0025, 0.00167};

// A 0.6 ρ0 brick 0.1 × 0.06 × 0.1 m let go with its bottom on the surface
// of a 0.3 × 0.12 × 0.2 m pool.
constexpr double kBrickRatio = 0.6;
constexpr const char* kBrick = R"({
  "simulation": { "particle_radius": 0.0075, "duration": 1.5, "output_fps": 20 },
  "fluid": { "rest_density": 1000, "viscosity": 0.01,
             "blocks": [ { "min": [0, 0, 0], "max": [0.3, 0.12, 0.2] } ] },
  "container": { "min": [0, 0, 0], "max": [0.3, 0.3, 0.2], "open_top": true },
  "bodies": [ { "name": "brick", "shape": { "type": "box", "half_extents": [0.05, 0.03, 0.05] },
                "density": 600, "position": [0.15, 0.15, 0.1] } ]
})";
constexpr double kBrickRadii[] = {0.01, 0.0075, 0.005};
constexpr double kBrickWindow = 0.5;  // s at the end over which the draft is averaged

// Martin & Moyce 1952, Phil. Trans. R. Soc. A 244, 312–324, n² = 2: (T, Z).
constexpr double kMartinMoyce[][2] = {{0, 1.00},    {0.41, 1.11}, {0.84, 1.23}, {1.19, 1.44},
                                      {1.43, 1.67}, {1.63, 1.89}, {1.82, 2.11}, {1.97, 2.33},
                                      {2.20, 2.56}, {2.32, 2.78}, {2.50, 3.00}, {2.64, 3.22},
                                      {2.82, 3.44}, {2.96, 3.67}};
constexpr double kFrontFrom = 0.8, kFrontTo = 3.0;  // T window of the front error

// ---------------------------------------------------------------------------
// Runs

struct Setting {
  std::string scene, solver, kernel = "cubic";
  double radius = 0, tolerance = 0.001, cfl = 0.4;
};

struct Outcome {
  bool ok = false;
  std::string status;
  flotsam::cli::RunSummary summary;
  std::size_t particlesStart = 0, particlesEnd = 0;
  double energyDrift = std::numeric_limits<double>::quiet_NaN();
  // Accuracy figures; NaN where the scene has no such figure.
  double restAvgError = NAN, restMaxError = NAN, floorPressureError = NAN;
  double frontError = NAN, frontErrorShifted = NAN, frontShift = NAN;
  double archimedesError = NAN;
  double headline = NAN;  ///< the scene's figure for the Pareto front (absolute)
  bool pareto = false;
};

// Fluid energy, kinetic plus gravitational (y up), J.
double fluidEnergy(const flotsam::FluidWorld& w) {
  const double m = w.particleMass();
  double e = 0;
  const auto x = w.positions();
  const auto v = w.velocities();
  for (std::size_t i = 0; i < x.size(); ++i)
    e += 0.5 * m * double(v[i].squaredNorm()) + m * kG * double(x[i].y());
  return e;
}

// Front Z at time T, linear between frames.
double frontAt(const std::vector<double>& T, const std::vector<double>& Z, double t) {
  if (t <= T.front()) return Z.front();
  for (std::size_t k = 1; k < T.size(); ++k)
    if (t <= T[k]) return Z[k - 1] + (Z[k] - Z[k - 1]) * (t - T[k - 1]) / (T[k] - T[k - 1]);
  return Z.back();
}

// Mean |Z_sim(T − shift) − Z_MM| / Z_MM over the experiment's points in the window.
double frontError(const std::vector<double>& T, const std::vector<double>& Z, double shift) {
  double sum = 0;
  int count = 0;
  for (const auto& p : kMartinMoyce) {
    if (p[0] < kFrontFrom || p[0] > kFrontTo) continue;
    sum += std::abs(frontAt(T, Z, p[0] - shift) - p[1]) / p[1];
    ++count;
  }
  return sum / count;
}

void measureDamBreak(const fs::path& out, const Scene& scene, Outcome& o) {
  const double r = scene.simulation.particleRadius;
  const double timeScale = std::sqrt(2 * kG / kDamA);
  std::vector<double> T, Z;
  for (const auto& row : flotsam::cli::readCsvRows(out / "fluid.csv")) {
    if (row.size() < 14) continue;
    T.push_back(std::stod(row[0]) * timeScale);
    Z.push_back((std::stod(row[13]) + r) / kDamA);  // front: the outermost particle's edge
  }
  if (T.size() < 2) return;
  o.frontError = frontError(T, Z, 0);
  // The gate of the experiment took time to lift: the best delay of the
  // simulation, 0 to 0.5 in T.
  o.frontErrorShifted = o.frontError;
  o.frontShift = 0;
  for (int k = 1; k <= 50; ++k) {
    const double e = frontError(T, Z, 0.01 * k);
    if (e < o.frontErrorShifted) {
      o.frontErrorShifted = e;
      o.frontShift = 0.01 * k;
    }
  }
  o.headline = o.frontError;
}

void measureBrick(const fs::path& out, const Scene& scene, Outcome& o) {
  const double duration = scene.simulation.duration;
  double sum = 0;
  int count = 0;
  for (const auto& row : flotsam::cli::readCsvRows(out / "bodies.csv")) {
    if (row.size() < 9 || std::stod(row[0]) < duration - kBrickWindow - 1e-9) continue;
    BodyPose pose;
    pose.position =
        flotsam::Vec3(Real(std::stod(row[2])), Real(std::stod(row[3])), Real(std::stod(row[4])));
    pose.rotation = flotsam::Quat(Real(std::stod(row[8])), Real(std::stod(row[5])),
                                  Real(std::stod(row[6])), Real(std::stod(row[7])));
    const BodyPose poses[] = {pose};
    const double level = flotsam::cli::waterLevel(scene, o.particlesEnd, poses);
    sum += flotsam::cli::submergedFraction(scene.bodies[0], pose.position, pose.rotation, level);
    ++count;
  }
  if (count == 0) return;
  o.archimedesError = sum / count - kBrickRatio;
  o.headline = std::abs(o.archimedesError);
}

// The pressure at the floor, averaged over the frames of the last
// kHydrostaticWindow, each from a least-squares line p(d) through the
// bulk (particles more than 3r from the floor, the side walls and the
// surface, where the kernel is not cut), evaluated at the fluid's full
// depth H (from its volume), against ρ0 g H; and the density error at rest,
// from the world as the run ends. The particles next to the floor are not
// read directly: there the cut kernel, not the solver, sets their pressure.
// Called per frame in the window: adds the frame's floor pressure over
// ρ0 g H to floorSum; the density error is the last frame's.
void measureHydrostatic(const flotsam::FluidWorld& w, const Scene& scene, Outcome& o,
                        double& floorSum, int& floorFrames) {
  const double r = scene.simulation.particleRadius;
  const auto& box = *scene.container;
  const double area = (box.max.x() - box.min.x()) * (box.max.z() - box.min.z());
  const double depth = double(w.particleCount()) * 8 * r * r * r / area;
  const double surface = box.min.y() + depth;
  const double rho0 = scene.fluid.restDensity;
  const double margin = 3 * r;
  double errSum = 0, errMax = 0;
  double sd = 0, sp = 0, sdd = 0, sdp = 0;
  int count = 0;
  const auto x = w.positions();
  const auto p = w.pressures();
  const auto rho = w.densities();
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double err = std::max(0.0, (double(rho[i]) - rho0) / rho0);
    errSum += err;
    errMax = std::max(errMax, err);
    const double d = surface - double(x[i].y());
    const bool inside =
        double(x[i].x()) > box.min.x() + margin &&
        double(x[i].x())<box.max.x() - margin&& double(x[i].z())> box.min.z() + margin &&
        double(x[i].z()) < box.max.z() - margin;
    if (!inside || d < margin || d > depth - margin) continue;
    sd += d;
    sp += double(p[i]);
    sdd += d * d;
    sdp += d * double(p[i]);
    ++count;
  }
  o.restAvgError = x.empty() ? NAN : errSum / double(x.size());
  o.restMaxError = errMax;
  if (count < 2) return;
  const double slope = (count * sdp - sd * sp) / (count * sdd - sd * sd);
  const double intercept = (sp - slope * sd) / count;
  floorSum += (intercept + slope * depth) / (rho0 * kG * depth);
  ++floorFrames;
}

Outcome run(const Setting& s, const fs::path& outDir, int threads) {
  const char* text = s.scene == "hydrostatic" ? kHydrostatic
                     : s.scene == "dam_break" ? kDamBreak
                                              : kBrick;
  char buffer[64];
  auto number = [&](double v) {
    std::snprintf(buffer, sizeof buffer, "%.9g", v);
    return std::string(buffer);
  };
  const std::vector<std::string> overrides = {
      "simulation.solver=" + s.solver,
      "simulation.kernel=" + s.kernel,
      "simulation.particle_radius=" + number(s.radius),
      "simulation.cfl=" + number(s.cfl),
      "simulation.max_density_error=" + number(s.tolerance),
      "simulation.max_divergence_error=" + number(s.tolerance)};
  Outcome o;
  const auto parsed = flotsam::cli::parseSceneText(text, s.scene + ".json", overrides);
  if (!parsed.ok()) {
    for (const std::string& e : parsed.errors)
      std::fprintf(stderr, "bench_tradeoff: %s\n", e.c_str());
    o.status = "bad scene";
    return o;
  }
  const Scene& scene = *parsed.scene;
  // The energy at the start, from a world built the same way.
  double energyStart = 0, weightHeight = 0;
  {
    auto built = flotsam::cli::buildSceneWorld(scene, threads);
    if (!built.ok()) {
      std::fprintf(stderr, "bench_tradeoff: %s\n", built.error.c_str());
      o.status = "build failed";
      return o;
    }
    const flotsam::FluidWorld& w = *built.value->world;
    energyStart = fluidEnergy(w);
    o.particlesStart = w.particleCount();
    double top = -INFINITY, bottom = INFINITY;
    for (const auto& x : w.positions()) {
      top = std::max(top, double(x.y()));
      bottom = std::min(bottom, double(x.y()));
    }
    weightHeight = double(w.particleMass()) * double(w.particleCount()) * kG *
                   (top - bottom + 2 * scene.simulation.particleRadius);
  }
  flotsam::cli::RunOptions options;
  options.outDir = outDir;
  options.threads = threads;
  double floorSum = 0;
  int floorFrames = 0;
  options.onFrame = [&](const flotsam::cli::SceneWorld& sw, double time) {
    if (s.scene == "hydrostatic" && time > scene.simulation.duration - kHydrostaticWindow - 1e-9)
      measureHydrostatic(*sw.world, scene, o, floorSum, floorFrames);
  };
  options.onFinish = [&](const flotsam::cli::SceneWorld& sw) {
    const flotsam::FluidWorld& w = *sw.world;
    o.particlesEnd = w.particleCount();
    o.energyDrift = (fluidEnergy(w) - energyStart) / weightHeight;
  };
  const auto result = flotsam::cli::runScene(scene, options);
  o.summary = result.summary;
  o.status = result.status == flotsam::cli::RunStatus::Ok         ? "ok"
             : result.status == flotsam::cli::RunStatus::Diverged ? "diverged"
                                                                  : "failed";
  if (result.status != flotsam::cli::RunStatus::Ok) {
    std::fprintf(stderr, "bench_tradeoff: %s: %s\n", s.scene.c_str(), result.message.c_str());
    return o;
  }
  o.ok = true;
  if (floorFrames > 0) {
    o.floorPressureError = floorSum / floorFrames - 1;
    o.headline = std::abs(o.floorPressureError);
  }
  if (s.scene == "dam_break") measureDamBreak(outDir, scene, o);
  if (s.scene == "brick") measureBrick(outDir, scene, o);
  return o;
}

// ---------------------------------------------------------------------------
// The sweep

std::vector<Setting> sweep(const std::vector<std::string>& scenes) {
  std::vector<Setting> all;
  for (const std::string& scene : scenes) {
    const double* radii = scene == "hydrostatic" ? kHydrostaticRadii
                          : scene == "dam_break" ? kDamBreakRadii
                                                 : kBrickRadii;
    for (const char* solver : {"wcsph", "dfsph"}) {
      Setting base{scene, solver};
      base.radius = radii[1];
      for (int k = 0; k < 3; ++k) {
        Setting s = base;
        s.radius = radii[k];
        all.push_back(s);
      }
      for (double cfl : {0.2, 0.8}) {
        Setting s = base;
        s.cfl = cfl;
        all.push_back(s);
      }
      Setting w = base;
      w.kernel = "wendland";
      all.push_back(w);
      if (std::string_view(solver) == "dfsph")
        for (double tol : {0.01, 0.0001}) {
          Setting s = base;
          s.tolerance = tol;
          all.push_back(s);
        }
    }
  }
  return all;
}

// Marks, per scene, the runs no other run of that scene beats in both cost
// (wall s per simulated s) and headline error.
void markPareto(const std::vector<Setting>& settings, std::vector<Outcome>& outcomes) {
  auto cost = [&](std::size_t i) {
    return outcomes[i].summary.wallSeconds / outcomes[i].summary.simulatedSeconds;
  };
  for (std::size_t i = 0; i < outcomes.size(); ++i) {
    if (!outcomes[i].ok || std::isnan(outcomes[i].headline)) continue;
    bool dominated = false;
    for (std::size_t j = 0; j < outcomes.size() && !dominated; ++j)
      dominated = j != i && outcomes[j].ok && settings[j].scene == settings[i].scene &&
                  !std::isnan(outcomes[j].headline) && cost(j) <= cost(i) &&
                  outcomes[j].headline <= outcomes[i].headline &&
                  (cost(j) < cost(i) || outcomes[j].headline < outcomes[i].headline);
    outcomes[i].pareto = !dominated;
  }
}

constexpr const char* kHeader =
    "scene,solver,radius,tolerance,cfl,kernel,precision,threads,status,particles_start,particles_"
    "end,"
    "steps,simulated_s,wall_s,wall_s_per_sim_s,avg_iterations,avg_density_error,max_density_error,"
    "energy_drift,rest_avg_density_error,rest_max_density_error,floor_pressure_error,front_error,"
    "front_error_shifted,front_shift_T,archimedes_error,headline_error,pareto";

std::string row(const Setting& s, const Outcome& o, int threads) {
  auto g = [](double v) {
    if (std::isnan(v)) return std::string();
    char b[32];
    std::snprintf(b, sizeof b, "%.6g", v);
    return std::string(b);
  };
  const auto& m = o.summary;
  const double perSim = m.simulatedSeconds > 0 ? m.wallSeconds / m.simulatedSeconds : NAN;
  std::string out = s.scene + "," + s.solver + "," + g(s.radius) + "," +
                    (s.solver == "dfsph" ? g(s.tolerance) : std::string()) + "," + g(s.cfl) + "," +
                    s.kernel + "," + (sizeof(Real) == 8 ? "double" : "float") + "," +
                    std::to_string(threads) + "," + o.status + "," +
                    std::to_string(o.particlesStart) + "," + std::to_string(o.particlesEnd) + "," +
                    std::to_string(m.steps) + "," + g(m.simulatedSeconds) + "," + g(m.wallSeconds) +
                    "," + g(perSim) + "," + g(m.avgSolverIterations) + "," + g(m.avgDensityError) +
                    "," + g(m.maxDensityError) + "," + g(o.energyDrift) + "," + g(o.restAvgError) +
                    "," + g(o.restMaxError) + "," + g(o.floorPressureError) + "," +
                    g(o.frontError) + "," + g(o.frontErrorShifted) + "," + g(o.frontShift) + "," +
                    g(o.archimedesError) + "," + g(o.headline) + "," + (o.pareto ? "1" : "0");
  return out;
}

void printUsage(std::FILE* to) {
  std::fprintf(to,
               "usage: bench_tradeoff [--scenes LIST] [--threads N] [--csv FILE] [--work DIR]\n"
               "  --scenes LIST  comma-separated, of hydrostatic, dam_break, brick (default all)\n"
               "  --threads N    OpenMP threads per run, >= 1 (default 2)\n"
               "  --csv FILE     write the rows to FILE as well as to stdout\n"
               "  --work DIR     folder for the runs' outputs (default bench_tradeoff_runs)\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> scenes = {"hydrostatic", "dam_break", "brick"};
  int threads = 2;
  std::string csv;
  fs::path work = "bench_tradeoff_runs";
  for (int i = 1; i < argc; ++i) {
    const std::string_view flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      printUsage(stdout);
      return 0;
    }
    if (i + 1 >= argc ||
        (flag != "--scenes" && flag != "--threads" && flag != "--csv" && flag != "--work")) {
      std::fprintf(stderr, "bench_tradeoff: %s: unknown flag or missing value\n", argv[i]);
      printUsage(stderr);
      return 2;
    }
    const std::string value = argv[++i];
    if (flag == "--scenes") {
      scenes.clear();
      std::stringstream ss(value);
      std::string name;
      while (std::getline(ss, name, ',')) {
        if (name != "hydrostatic" && name != "dam_break" && name != "brick") {
          std::fprintf(stderr, "bench_tradeoff: --scenes: unknown scene \"%s\"\n", name.c_str());
          return 2;
        }
        scenes.push_back(name);
      }
    } else if (flag == "--threads") {
      const auto [ptr, ec] = std::from_chars(value.data(), value.data() + value.size(), threads);
      if (ec != std::errc() || ptr != value.data() + value.size() || threads < 1) {
        std::fprintf(stderr, "bench_tradeoff: --threads = %s: must be an integer >= 1\n",
                     value.c_str());
        return 2;
      }
    } else if (flag == "--csv") {
      csv = value;
    } else {
      work = value;
    }
  }

  const std::vector<Setting> settings = sweep(scenes);
  std::vector<Outcome> outcomes;
  for (std::size_t k = 0; k < settings.size(); ++k) {
    const Setting& s = settings[k];
    std::fprintf(stderr, "[%zu/%zu] %s %s r=%g tol=%g cfl=%g %s ... ", k + 1, settings.size(),
                 s.scene.c_str(), s.solver.c_str(), s.radius, s.tolerance, s.cfl, s.kernel.c_str());
    outcomes.push_back(run(s, work / ("run_" + std::to_string(k)), threads));
    std::fprintf(stderr, "%s, %.1f s wall\n", outcomes.back().status.c_str(),
                 outcomes.back().summary.wallSeconds);
  }
  markPareto(settings, outcomes);

  std::ofstream file;
  if (!csv.empty()) {
    file.open(csv);
    if (!file) {
      std::fprintf(stderr, "bench_tradeoff: --csv = %s: cannot open for writing\n", csv.c_str());
      return 1;
    }
    file << kHeader << '\n';
  }
  std::printf("%s\n", kHeader);
  for (std::size_t k = 0; k < settings.size(); ++k) {
    const std::string line = row(settings[k], outcomes[k], threads);
    std::printf("%s\n", line.c_str());
    if (file) file << line << '\n';
  }
  return 0;
}
