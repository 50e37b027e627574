// bench_performance --scaling: cost and memory per particle from 10k to 1M
// particles, and 1 against N threads (scaling.csv). See bench/README.md,
// part 2.
#include "perf_harness.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

namespace flotsam::bench {

namespace {

// ---------------------------------------------------------------------------
// Goals

constexpr double kGoalLinearity = 0.25;  // |cost per particle-step / the 100k row's − 1|, 10k to 1M
constexpr double kGoalBytesPerParticle = 600;  // peak RSS / fluid particles at 1M
constexpr double kGoalThreadSpeedup = 1.8;     // 1 thread / 2 threads at 100k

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
constexpr double kScalingBase = 1e5;  // the row the others' cost is compared with
constexpr double kRunOnceFrom = 1e6;  // sizes from here run once: the longest cases by far
// Fixed steps, so that every size does the same work per particle: WCSPH at
// the reference's fine step (acoustic CFL c·dt/2r ≈ 0.19 with c² = 350),
// DFSPH at about the reference's mean step on the dam break at this radius
// (0.021 simulated s per wall s at ~100 ms per step: 2.1 ms).
constexpr double kScalingWcsphDt = 0.00025;  // s
constexpr double kScalingDfsphDt = 0.002;    // s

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
                name.c_str(), n, kScalingLayers, n, kScalingRadius,
                bench.simulation.maxDensityError, bench.simulation.maxDivergenceError,
                bench.simulation.maxIterations, bench.simulation.cfl, bench.simulation.dtMax,
                kScalingDfsphDt, (kWarmupSteps + steps) * kScalingDfsphDt,
                1 / ((kWarmupSteps + steps) * kScalingDfsphDt), bench.fluid.restDensity,
                bench.fluid.viscosity, width, depth, width, 1.25 * width, 2 * depth, width);
  const fs::path path = dir / (name + ".json");
  std::error_code ec;
  fs::create_directories(dir, ec);
  std::ofstream(path) << text;
  return path;
}

struct ScalingRow {
  std::string solver,
      series;  ///< series: "size" (the sweep) or "threads" (the 1-thread comparison)
  int threads = 0;
  double nominal = 0;
  Repeated r;
  double ratio = kNaN, speedup = kNaN;
};

constexpr const char* kScalingHeader =
    "series,solver,threads,nominal_particles,status,particles,boundary_particles,steps,dt,repeats,"
    "loop_s_median,"
    "loop_s_min,ns_per_particle_step,ns_per_particle_step_min,cost_ratio_to_base,thread_speedup,"
    "avg_iterations,"
    "avg_density_error,search_fraction,pressure_fraction,rss_start_bytes,peak_rss_bytes,bytes_per_"
    "particle,"
    "marginal_bytes_per_particle,state_hash";

}  // namespace

double smallestScalingSize() { return kScalingSizes[0]; }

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
  const double base = std::find(sizes.begin(), sizes.end(), kScalingBase) != sizes.end()
                          ? kScalingBase
                          : sizes.back();
  std::fprintf(stderr,
               "scaling: %zu sizes x 2 solvers, %d timed steps after %d warm-up, %d repeats\n",
               sizes.size(), o.steps, kWarmupSteps, o.repeats);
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
      const std::string label =
          std::string(solver) + " " + human(size) + " " + std::to_string(o.threads) + "t";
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
                         work / "scaling" / (human(base) + "_" + solver + "_1t"), 1,
                         overridesFor(solver), o.steps, base >= kRunOnceFrom ? 1 : o.repeats);
      rows.push_back(row);
    }
  }
  const auto find = [&](const std::string& solver, const char* series,
                        double size) -> const ScalingRow* {
    for (const ScalingRow& r : rows)
      if (r.solver == solver && r.series == series && r.nominal == size && r.r.median.ok())
        return &r;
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

  std::printf(
      "\nScaling: a %d-layer (%.2f m) deep layer of water, r = %g m, %d timed steps after %d "
      "warm-up, "
      "median of %d repeats (sizes >= %s once)\n",
      kScalingLayers, kScalingLayers * 2 * kScalingRadius, kScalingRadius, o.steps, kWarmupSteps,
      o.repeats, human(kRunOnceFrom).c_str());
  std::printf(
      "DFSPH fixed dt %g s at the bench scene's tolerances; WCSPH fixed dt %g s, stiffness %g "
      "m^2/s^2. "
      "Cost ratio against the %s row.\n\n",
      kScalingDfsphDt, kScalingWcsphDt, kReferenceStiffness, human(base).c_str());
  const std::vector<int> widths = {6, 7, 9, 8, 5, 9, 9, 7, 7, 5, 6, 8, 7, 5, 8};
  printCells({"solver", "threads", "particles", "boundary", "steps", "ns/p-step", "(fastest)",
              "vs base", "speedup", "iters", "search", "pressure", "peak MB", "B/p", "marg B/p"},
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
    printCells({row.solver, std::to_string(row.threads), human(m.fluidParticles),
                human(m.boundaryParticles), g(m.steps), g(ns, "%.1f"), g(nsMin, "%.1f"),
                g(row.ratio, "%.3f"), g(row.speedup, "%.2f"), g(m.iterations, "%.2f"),
                percent(searchShare), percent(pressureShare), mb(m.rssPeak), g(bytesPer, "%.0f"),
                g(marginal, "%.0f")},
               widths);
    if (!m.ok()) std::printf("  %s: %s\n", m.status.c_str(), m.message.c_str());
    csv << row.series << ',' << row.solver << ',' << row.threads << ',' << g(row.nominal) << ','
        << m.status << ',' << g(m.fluidParticles) << ',' << g(m.boundaryParticles) << ','
        << g(m.steps) << ',' << g(dt) << ',' << row.r.repeats << ',' << g(m.loop) << ','
        << g(row.r.loopMin) << ',' << g(ns) << ',' << g(nsMin) << ',' << g(row.ratio) << ','
        << g(row.speedup) << ',' << g(m.iterations) << ',' << g(m.avgDensityError) << ','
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
      std::printf(
          "  %s linearity: cost per particle-step within %.0f%% of the %s row from %s to %s "
          "(goal +-%.0f%%): %s\n",
          solver, 100 * worst, human(base).c_str(), human(sizes.front()).c_str(),
          human(sizes.back()).c_str(), 100 * kGoalLinearity, verdict(worst <= kGoalLinearity));
    if (const ScalingRow* top = find(solver, "size", sizes.back()))
      std::printf("  %s memory at %s: %.0f B per fluid particle (goal <= %.0f B at 1M)%s%s\n",
                  solver, human(top->r.median.fluidParticles).c_str(),
                  top->r.median.rssPeak / top->r.median.fluidParticles, kGoalBytesPerParticle,
                  sizes.back() >= 1e6 ? ": " : "",
                  sizes.back() >= 1e6
                      ? verdict(top->r.median.rssPeak / top->r.median.fluidParticles <=
                                kGoalBytesPerParticle)
                      : "");
    if (const ScalingRow* b = find(solver, "size", base); b && std::isfinite(b->speedup))
      std::printf("  %s speed-up at %s, %d threads over 1: %.2fx (goal >= %.1fx): %s\n", solver,
                  human(base).c_str(), o.threads, b->speedup, kGoalThreadSpeedup,
                  verdict(b->speedup >= kGoalThreadSpeedup));
  }
  for (const char* solver : {"dfsph", "wcsph"}) {
    const ScalingRow* a = find(solver, "size", base);
    const ScalingRow* b = find(solver, "threads", base);
    if (a && b && a->r.median.hash != b->r.median.hash)
      std::printf("  warning: %s at 1 and %d threads ended in different states\n", solver,
                  o.threads);
  }
  return 0;
}

}  // namespace flotsam::bench
