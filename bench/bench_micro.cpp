// Micro benchmarks of the fluid core's two hot paths:
//   BM_NeighborSearch — UniformGrid::build + buildNeighborLists, fluid–fluid,
//                       on a lattice block (r = 0.01 m, support 4r);
//   BM_WcsphStep      — one FluidWorld::step of such a block in a walled,
//                       open-topped container, after a short warm-up.
// Both run at ~10k and ~100k particles and 1 and 2 threads. Times are wall
// clock (UseRealTime): the pool workers' time is not in the main thread's
// CPU time. See bench/README.md for how to run and where results go.
#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include "neighbors/neighbor_search.h"  // the core's own, from src/

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace {

using flotsam::Aabb;
using flotsam::Real;
using flotsam::Vec3;

constexpr Real kRadius = Real(0.01);    // particle radius, m (lattice spacing 2r)
constexpr Real kSupport = 4 * kRadius;  // kernel support, as FluidWorld uses
// Steps taken before timing: the lattice's first steps (static volumes, the
// first neighbour lists at their initial size) are not what a running scene
// costs.
constexpr int kWarmupSteps = 10;
// Timed steps per repetition: FluidWorld reorders its particles every 8
// steps, so 32 timed steps contain four reorderings, as a long run does.
constexpr int kTimedSteps = 32;
// Five repetitions, reported as aggregates: on a shared 2-vCPU machine one
// repetition in a few is stalled (a 2-thread barrier waits on a descheduled
// vCPU), and the median of five shrugs that off where the mean does not.
constexpr int kRepetitions = 5;

// Lattice dimensions of a block of about `target` particles, a little taller
// than wide, like a dam-break column.
struct BlockDims {
  int nx, ny, nz;
};
BlockDims blockFor(std::int64_t target) {
  if (target >= 100000) return {40, 50, 50};  // 100 000
  return {20, 25, 20};                        // 10 000
}
Vec3 blockHi(const BlockDims& d) { return 2 * kRadius * Vec3(Real(d.nx), Real(d.ny), Real(d.nz)); }

Aabb boundsOf(const std::vector<Vec3>& points) {
  Aabb b{Vec3::Constant(std::numeric_limits<Real>::max()),
         Vec3::Constant(std::numeric_limits<Real>::lowest())};
  for (const Vec3& p : points) {
    b.lo = b.lo.cwiseMin(p);
    b.hi = b.hi.cwiseMax(p);
  }
  return b;
}

// Both families report the same counters: Google Benchmark's CSV reporter
// takes its columns from the first benchmark and aborts on a counter it has
// no column for. particles_per_s is particles processed per wall second:
// searched (BM_NeighborSearch) or advanced one step, i.e. particle-steps per
// second (BM_WcsphStep).
void setCounters(benchmark::State& state, std::size_t particles, std::size_t boundaryParticles,
                 std::size_t fluidPairs) {
  const double n = double(particles);
  state.counters["particles"] = n;
  state.counters["boundary_particles"] = double(boundaryParticles);
  state.counters["neighbors_per_particle"] = n > 0 ? double(fluidPairs) / n : 0;
  state.counters["particles_per_s"] =
      benchmark::Counter(n, benchmark::Counter::kIsIterationInvariantRate);
}

// Args: particles (target), threads, zorder (0: lattice order, x fastest;
// 1: Z-curve order, as FluidWorld keeps its particles).
void BM_NeighborSearch(benchmark::State& state) {
  const BlockDims dims = blockFor(state.range(0));
  const int threads = int(state.range(1));
  std::vector<Vec3> points = flotsam::latticeInBox(Vec3::Zero(), blockHi(dims), kRadius);
  if (state.range(2) != 0) {
    flotsam::UniformGrid order;
    order.build(points, kSupport, boundsOf(points), false);
    const std::vector<std::uint32_t> perm = order.zOrder();
    std::vector<Vec3> sorted(points.size());
    for (std::size_t k = 0; k < perm.size(); ++k) sorted[k] = points[perm[k]];
    points.swap(sorted);
  }
  const Aabb region = boundsOf(points);
  // Grid and lists live across iterations, as in FluidWorld: after the first
  // build their storage is reused, so allocation is not what is timed.
  flotsam::UniformGrid grid;
  flotsam::NeighborLists lists;
  flotsam::ThreadPool pool(threads);
  const flotsam::Parallel par(&pool.taskSystem());
  for (auto _ : state) {
    grid.build(points, kSupport, region, false, std::size_t(1) << 24, par);
    flotsam::buildNeighborLists(grid, points, points, kSupport, true, lists, par);
    benchmark::DoNotOptimize(lists.indices.data());
    benchmark::ClobberMemory();
  }
  setCounters(state, points.size(), 0, lists.indices.size());
}

// Args: particles (target), threads.
void BM_WcsphStep(benchmark::State& state) {
  const BlockDims dims = blockFor(state.range(0));
  const int threads = int(state.range(1));
  const Vec3 hi = blockHi(dims);
  // Twice the block's width so the column has somewhere to fall; open top.
  const Aabb container{Vec3::Zero(), Vec3(2 * hi.x(), Real(1.2) * hi.y(), hi.z())};
  flotsam::FluidDef def;
  def.particleRadius = kRadius;  // WCSPH, ν = 0.01, cfl 0.4, dt_max 0.005, default gravity
  // Confined to the container, open at the top, as the flotsam program sets
  // up every container scene (cli/world/world_builder.cpp).
  Aabb confinement = container;
  confinement.hi.y() = std::numeric_limits<Real>::infinity();
  def.confinement = confinement;
  auto made = flotsam::FluidWorld::create(def);
  if (!made) {
    state.SkipWithError(made.error().c_str());
    return;
  }
  const std::unique_ptr<flotsam::FluidWorld> world = std::move(*made);
  world->addBlock(Vec3::Zero(), hi);
  flotsam::BoundaryDef walls;
  walls.localPoints =
      flotsam::sampleContainerWalls(container, kRadius, flotsam::kAllFaces & ~flotsam::kFaceYMax);
  walls.reportLoad = false;
  world->addBoundary(walls);

  const flotsam::StepContext ctx{.threads = threads};
  std::uint32_t flags = 0;
  for (int k = 0; k < kWarmupSteps; ++k) flags |= world->step(ctx).flags;
  for (auto _ : state) {
    const flotsam::StepStats stats = world->step(ctx);
    flags |= stats.flags;
    benchmark::DoNotOptimize(stats);
  }
  if (flags & (flotsam::kStepNonFinite | flotsam::kStepDtCollapsed)) {
    state.SkipWithError("the fluid blew up during the benchmark");
    return;
  }
  // The world's own lists are private; rebuild them once, untimed, to report
  // how many neighbours the settled fluid has.
  const std::span<const Vec3> x = world->positions();
  const std::vector<Vec3> points(x.begin(), x.end());
  flotsam::UniformGrid grid;
  flotsam::NeighborLists lists;
  grid.build(points, world->supportRadius(), boundsOf(points), false);
  flotsam::buildNeighborLists(grid, points, points, world->supportRadius(), true, lists,
                              flotsam::Parallel());
  setCounters(state, points.size(), world->boundaryParticleCount(), lists.indices.size());
}

void neighborArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"particles", "threads", "zorder"});
  for (std::int64_t n : {10000, 100000})
    for (std::int64_t zorder : {0, 1})
      for (std::int64_t threads : {1, 2}) b->Args({n, threads, zorder});
}

void stepArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"particles", "threads"});
  for (std::int64_t n : {10000, 100000})
    for (std::int64_t threads : {1, 2}) b->Args({n, threads});
}

}  // namespace

BENCHMARK(BM_NeighborSearch)
    ->Apply(neighborArgs)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(kRepetitions)
    ->ReportAggregatesOnly(true);

BENCHMARK(BM_WcsphStep)
    ->Apply(stepArgs)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(kTimedSteps)
    ->Repetitions(kRepetitions)
    ->ReportAggregatesOnly(true);

BENCHMARK_MAIN();
