// bench_performance --coupling: the coupling's and Bullet's share of the
// loop with 20 floating bricks (coupling.csv). See bench/README.md, part 3.
#include "perf_harness.h"

#include <flotsam/cli/runner.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

namespace flotsam::bench {

namespace {

constexpr double kGoalCouplingShare = 0.15;  // (coupling + Bullet) / loop

// A brick counts as afloat when its centre ends within this of the pool's
// surface (the bricks are 0.1–0.12 m tall: sunk is ~0.45 m below, thrown
// out is above).
constexpr double kAfloatBand = 0.1;  // m

constexpr const char* kCouplingHeader =
    "scene,solver,threads,repeats,status,bodies,bodies_afloat,fluid_particles,boundary_particles,"
    "steps,"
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
    if (row.size() > 4 && row[0] == last && std::abs(std::stod(row[3]) - surface) < kAfloatBand)
      ++afloat;
  return afloat;
}

}  // namespace

int partCoupling(const Options& o, const fs::path& work) {
  const fs::path scenePath = o.assets / "scenes" / "bench_bricks.json";
  const auto scene = flotsam::cli::loadScene(scenePath);
  if (!scene.ok()) {
    for (const std::string& e : scene.errors) std::fprintf(stderr, "%s\n", e.c_str());
    return 1;
  }
  const Scene& s = *scene.scene;
  const double surface = s.fluid.blocks.empty() ? kNaN : s.fluid.blocks.front().max.y();
  std::fprintf(stderr, "coupling: %s, %zu bodies, %d repeats\n", scenePath.c_str(), s.bodies.size(),
               o.repeats);
  const std::vector<std::string> overrides = {"simulation.duration=" +
                                              g(s.simulation.duration * o.durationScale, "%.9g")};
  const fs::path caseDir = work / "coupling";
  const Repeated r =
      repeatCase("bench_bricks", scenePath, caseDir, o.threads, overrides, 0, o.repeats);
  const Measured& m = r.median;
  // The median repeat's own folder is not known after the sort; every repeat
  // ends in the same state (hashesAgree), so the first one's frames serve.
  const int afloat = m.ok() ? countAfloat(caseDir / "repeat_0" / "bodies.csv", surface) : -1;
  const double loop = m.loop;
  const double fluidShare = m.fluid / loop, couplingShare = m.coupling / loop,
               bulletShare = m.bullet / loop;
  const double msPerStep = 1e3 * loop / m.steps;

  std::printf(
      "\nCoupling overhead: bench_bricks.json, %zu dynamic bricks, %d threads, %g s simulated, "
      "median of %d\n",
      s.bodies.size(), o.threads, s.simulation.duration * o.durationScale, r.repeats);
  const std::vector<int> widths = {6, 6, 8, 5, 7, 6, 8, 6, 6, 6, 7};
  printCells({"status", "fluid", "boundary", "steps", "ms/step", "fluid", "coupling", "Bullet",
              "sum", "afloat", "peak MB"},
             widths);
  printCells({m.status, human(m.fluidParticles), human(m.boundaryParticles), g(m.steps),
              g(msPerStep, "%.1f"), percent(fluidShare), percent(couplingShare),
              percent(bulletShare), percent(couplingShare + bulletShare),
              afloat < 0 ? "-" : std::to_string(afloat) + "/" + std::to_string(s.bodies.size()),
              mb(m.rssPeak)},
             widths);
  if (!m.ok()) std::printf("  %s\n", m.message.c_str());
  std::printf(
      "\nGoal: coupling + Bullet %.2f%% of the loop (goal < %.0f%%): %s\n",
      100 * (couplingShare + bulletShare), 100 * kGoalCouplingShare,
      m.ok() ? verdict(couplingShare + bulletShare < kGoalCouplingShare) : m.message.c_str());
  std::ofstream csv;
  if (!openCsv(o.out / "coupling.csv", csv, kCouplingHeader)) return 1;
  csv << "bench_bricks," << s.simulation.solver << ',' << o.threads << ',' << r.repeats << ','
      << m.status << ',' << s.bodies.size() << ','
      << (afloat < 0 ? std::string() : std::to_string(afloat)) << ',' << g(m.fluidParticles) << ','
      << g(m.boundaryParticles) << ',' << g(m.steps) << ',' << g(m.simulated) << ',' << g(loop)
      << ',' << g(m.wall) << ',' << g(msPerStep) << ',' << g(fluidShare) << ',' << g(couplingShare)
      << ',' << g(bulletShare) << ',' << g(couplingShare + bulletShare) << ',' << g(m.iterations)
      << ',' << g(m.avgDensityError) << ',' << g(m.rssPeak, "%.0f") << ',' << hex(m.hash) << '\n';
  return 0;
}

}  // namespace flotsam::bench
