// bench_performance --reference: the dam break against SPlisHSPlasH's
// published figures (performance.csv). See bench/README.md, part 1.
#include "perf_harness.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace flotsam::bench {

namespace {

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
    {"dfsph-0.025",
     "dfsph",
     0.025,
     3.0,
     0,
     6859,
     {8.9, 9.6},
     {714e3, 774e3},
     {0.42, 0.45},
     {3.7, 1.5},
     {kNaN, kNaN},
     kNaN},
    {"dfsph-0.0125",
     "dfsph",
     0.0125,
     3.0,
     0,
     59319,
     {94, 106},
     {560e3, 628e3},
     {0.020, 0.022},
     {4.5, 1.4},
     {0.0004, 0.0005},
     73e6},
    {"wcsph-0.025",
     "wcsph",
     0.025,
     2.0,
     0.0005,
     6859,
     {6.2, 6.6},
     {1.03e6, 1.12e6},
     {0.075, 0.081},
     {kNaN, kNaN},
     {kNaN, kNaN},
     kNaN},
    {"wcsph-0.0125",
     "wcsph",
     0.0125,
     1.0,
     0.00025,
     59319,
     {66, 66},
     {903e3, 903e3},
     {0.0038, 0.0038},
     {kNaN, kNaN},
     {kNaN, kNaN},
     kNaN},
};

// ---------------------------------------------------------------------------
// Goals

constexpr double kGoalSpeedRatio =
    1.5;  // ours / the reference's best, particle-steps/s and sim s/wall s
constexpr double kGoalDensityError =
    0.0005;  // DFSPH mean compression, as the reference's tolerance

constexpr const char* kPerformanceHeader =
    "run,solver,radius,duration_s,fixed_dt,stiffness,threads,status,particles,boundary_particles,"
    "steps,"
    "simulated_s,loop_s,wall_s,ms_per_step,particle_steps_per_s,sim_s_per_wall_s,avg_iterations,"
    "avg_divergence_iterations,avg_density_error,max_density_error,search_fraction,pressure_"
    "fraction,peak_rss_bytes,state_hash,"
    "ref_particles,ref_ms_per_step_min,ref_ms_per_step_max,ref_particle_steps_per_s_min,"
    "ref_particle_steps_per_s_max,ref_sim_s_per_wall_s_min,ref_sim_s_per_wall_s_max,ref_avg_"
    "iterations,"
    "ref_avg_density_error_min,ref_avg_density_error_max,ref_peak_rss_bytes,particle_steps_ratio,"
    "sim_rate_ratio";

}  // namespace

bool isReferenceRun(std::string_view name) {
  return std::any_of(std::begin(kReference), std::end(kReference),
                     [&](const ReferenceRun& r) { return name == r.name; });
}

int partReference(const Options& o, const fs::path& work) {
  const fs::path scene = o.assets / "scenes" / "bench_dam_break.json";
  std::vector<const ReferenceRun*> runs;
  for (const ReferenceRun& r : kReference)
    if (o.runs.empty() || std::find(o.runs.begin(), o.runs.end(), r.name) != o.runs.end())
      runs.push_back(&r);
  std::fprintf(stderr, "reference comparison: %zu runs of %s\n", runs.size(), scene.c_str());
  std::vector<Measured> results;
  for (const ReferenceRun* r : runs) {
    std::vector<std::string> overrides = {
        "simulation.solver=" + std::string(r->solver),
        "simulation.particle_radius=" + g(r->radius, "%.9g"),
        "simulation.duration=" + g(r->duration * o.durationScale, "%.9g")};
    if (r->fixedDt > 0) {
      overrides.push_back("simulation.fixed_dt=" + g(r->fixedDt, "%.9g"));
      overrides.push_back("simulation.stiffness=" + g(kReferenceStiffness, "%.9g"));
    }
    results.push_back(
        repeatCase(r->name, scene, work / "reference" / r->name, o.threads, overrides, 0, o.repeats)
            .median);
  }

  std::printf(
      "\nReference comparison: bench_dam_break.json, %d threads, %s precision, duration x %g\n",
      o.threads, sizeof(flotsam::Real) == 8 ? "double" : "single", o.durationScale);
  std::printf("Reference: %s\n", kReferenceSource);
  std::printf(
      "Loop = fluid + coupling + Bullet seconds (no set-up, no output). x = ours / reference's "
      "best; "
      "goal >= %.1fx.\n\n",
      kGoalSpeedRatio);
  const std::vector<int> widths = {12, 8, 9, 6, 6, 7,  8, 9, 11, 4, 8,
                                   11, 4, 5, 7, 9, 10, 6, 8, 6,  3};
  printCells({"run",       "status",  "particles", "ref",      "steps",    "ms/step", "ref",
              "p-steps/s", "ref",     "x",         "sim/wall", "ref",      "x",       "iters",
              "ref",       "density", "ref",       "search",   "pressure", "RSS",     "ref"},
             widths);
  printCells({"", "", "", "", "",      "", "",      "",      "",   "",  "",
              "", "", "", "", "error", "", "share", "share", "MB", "MB"},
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
    printCells({r.name,
                m.status,
                human(m.fluidParticles),
                human(r.particles),
                human(m.steps),
                plain(msPerStep),
                range(r.msPerStep, plain),
                human(rate),
                range(r.particleStepsPerS, human),
                g(rateRatio, "%.2f"),
                plain(simRate),
                range(r.simSPerWallS, plain),
                g(simRatio, "%.2f"),
                std::isfinite(refIterations) ? g(m.iterations - m.divergenceIterations, "%.1f") +
                                                   "+" + g(m.divergenceIterations, "%.1f")
                                             : g(m.iterations, "%.2f"),
                std::isfinite(refIterations)
                    ? g(r.iterations[0], "%.1f") + "+" + g(r.iterations[1], "%.1f")
                    : "1",
                errorPercent(m.avgDensityError),
                errorRange(r.densityError),
                percent(searchShare),
                percent(pressureShare),
                mb(m.rssPeak),
                mb(r.rssBytes)},
               widths);
    if (!m.ok()) std::printf("  %s\n", m.message.c_str());
    const double stiffness = r.fixedDt > 0 ? kReferenceStiffness : kNaN;
    csv << r.name << ',' << r.solver << ',' << g(r.radius) << ',' << g(r.duration * o.durationScale)
        << ',' << (r.fixedDt > 0 ? g(r.fixedDt) : "") << ',' << g(stiffness) << ',' << o.threads
        << ',' << m.status << ',' << g(m.fluidParticles) << ',' << g(m.boundaryParticles) << ','
        << g(m.steps) << ',' << g(m.simulated) << ',' << g(m.loop) << ',' << g(m.wall) << ','
        << g(msPerStep) << ',' << g(rate) << ',' << g(simRate) << ',' << g(m.iterations) << ','
        << g(m.divergenceIterations) << ',' << g(m.avgDensityError) << ',' << g(m.maxDensityError)
        << ',' << g(searchShare) << ',' << g(pressureShare) << ',' << g(m.rssPeak, "%.0f") << ','
        << hex(m.hash) << ',' << g(r.particles) << ',' << g(r.msPerStep[0]) << ','
        << g(r.msPerStep[1]) << ',' << g(r.particleStepsPerS[0]) << ',' << g(r.particleStepsPerS[1])
        << ',' << g(r.simSPerWallS[0]) << ',' << g(r.simSPerWallS[1]) << ',' << g(refIterations)
        << ',' << g(r.densityError[0]) << ',' << g(r.densityError[1]) << ','
        << g(r.rssBytes, "%.0f") << ',' << g(rateRatio) << ',' << g(simRatio) << '\n';
  }
  std::printf(
      "\nThe reference's neighbour search took %.0f-%.0f%% of each step. Its particle counts are "
      "19^3 "
      "and 39^3, ours 20^3 and 40^3:\nper particle-step figures compare directly, sim s/wall s "
      "favours the "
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
    std::printf(
        "  %-13s particle-steps/s %.2fx, sim s/wall s %.2fx the reference's best (goal >= %.1fx): "
        "%s",
        r.name, rateRatio, simRatio, kGoalSpeedRatio,
        verdict(rateRatio >= kGoalSpeedRatio && simRatio >= kGoalSpeedRatio));
    if (std::string_view(r.solver) == "dfsph")
      std::printf("; mean density error %.4f%% (goal <= %.2f%%): %s", 100 * m.avgDensityError,
                  100 * kGoalDensityError, verdict(m.avgDensityError <= kGoalDensityError));
    std::printf("\n");
  }
  return 0;
}

}  // namespace flotsam::bench
