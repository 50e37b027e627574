// FluidQuery (fluid_query.h) on fluid that has settled in a tank: the water
// surface it reports against the level the fluid's volume gives.
#include "fluid_test_util.h"

#include <flotsam/fluid_query.h>
#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

namespace flotsam {
namespace {

TEST(FluidQuery, FindsTheSurfaceOfSettledWaterAtTheLevelItsVolumeGives) {
  // Truth: volume. The fluid, incompressible to 0.1% (DFSPH), fills the
  // floor A to L = N (2r)³ / A, whatever SPH does at the surface. Read away
  // from the walls (4r: walls add no fluid fraction). Tolerance: the
  // surface layer settles r ± r/2 as a wall's first layer does
  // (test_coupling_physics.cpp).
  constexpr Real kR = Real(0.02);
  constexpr Real kSettledSurfaceTol = kR / 2;
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.4), Real(0.4), Real(0.32))};
  FluidDef def;
  def.particleRadius = kR;
  def.solver = "dfsph";
  auto world = test::createWorld(def);
  ASSERT_TRUE(world);
  test::addContainer(*world, inner, kAllFaces & ~std::uint32_t(kFaceYMax));
  world->addBlock(inner.lo, Vec3(inner.hi.x(), Real(0.2), inner.hi.z()));
  StepContext ctx;
  ctx.threads = 1;
  while (world->time() < 1.5) {
    const StepStats stats = world->step(ctx);
    ASSERT_EQ(stats.flags & (kStepNonFinite | kStepEscaped | kStepDtCollapsed), 0u);
  }
  const Real area = inner.hi.x() * inner.hi.z();
  const Real level = Real(world->particleCount()) * 8 * kR * kR * kR / area;
  const FluidQuery query(*world);
  Real worst = 0, mean = 0;
  for (const Real x : {Real(0.1), Real(0.2), Real(0.3)})
    for (const Real z : {Real(0.1), Real(0.16), Real(0.22)}) {
      const auto h = query.surfaceHeight(Vec3(x, 0, z));
      ASSERT_TRUE(h) << x << ", " << z;
      EXPECT_NEAR(*h, level, kSettledSurfaceTol) << x << ", " << z;
      worst = std::max(worst, std::abs(*h - level));
      mean += (*h - level) / 9;
    }
  // Outside the tank (beyond the walls' 4r) there is no water.
  EXPECT_FALSE(query.surfaceHeight(Vec3(inner.hi.x() + 5 * kR, 0, Real(0.16))));
  EXPECT_FALSE(query.surfaceHeight(Vec3(Real(0.2), 0, -5 * kR)));
  // In the water there is a velocity (printed: what is left of settling).
  const auto v = query.velocity(Vec3(Real(0.2), Real(0.1), Real(0.16)));
  ASSERT_TRUE(v);
  std::printf(
      "[ measured ] settled: surface within %.3f r of the level %.4f m (mean %+.3f r); |v| %.4f "
      "m/s\n",
      double(worst / kR), double(level), double(mean / kR), double(v->norm()));
}

// Pressure probes (FluidQuery::pressure) in a settled tank against the
// hydrostatic ρ0 g d, d below the level the fluid's volume gives. The tank
// of DfsphTank (test_dfsph.cpp) at r = 12.5 mm, all particles awake (a
// sleeping particle keeps the pressure it fell asleep with, and the
// pressure settles more slowly than the motion), stepped to 2.5 s.
// `read(query, at)` is called after every step from 2 s on, `at(offset)`
// giving the point at x and z of the offset and its y below the level.
constexpr double kSettledFrom = 2.0, kSettledTo = 2.5;
template <class Read>
void runSettledTank(Read&& read) {
  constexpr Real kR = Real(0.0125);
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.2), Real(0.4), Real(0.2))};
  FluidDef def;
  def.particleRadius = kR;
  def.sleep = false;
  auto world = test::createWorld(def);
  test::addContainer(*world, inner, kAllFaces & ~std::uint32_t(kFaceYMax));
  world->addBlock(inner.lo, Vec3(inner.hi.x(), Real(0.3), inner.hi.z()));
  const Real area = inner.hi.x() * inner.hi.z();
  const Real level = Real(world->particleCount()) * 8 * kR * kR * kR / area;
  auto at = [&](const Vec3& o) { return Vec3(o.x(), level - o.y(), o.z()); };
  StepContext ctx;
  ctx.threads = 2;
  while (world->time() < kSettledTo) {
    (void)world->step(ctx);
    if (world->time() >= kSettledFrom) read(FluidQuery(*world), world->time(), at);
  }
}

// The readings at `offsets` averaged over reads every 0.01 s, as there.
struct ProbeReadings {
  std::vector<double> ratio;  // reading / ρ0 g d
};
ProbeReadings settledTankProbes(const std::vector<Vec3>& offsets) {
  std::vector<double> sum(offsets.size(), 0);
  int samples = 0;
  double next = kSettledFrom;
  runSettledTank([&](const FluidQuery& query, double time, const auto& at) {
    if (time < next) return;
    next += 0.01;
    for (std::size_t k = 0; k < offsets.size(); ++k)
      sum[k] += query.pressure(at(offsets[k])).value_or(0);
    ++samples;
  });
  ProbeReadings out;
  for (std::size_t k = 0; k < offsets.size(); ++k) {
    const double expected = 1000 * 9.81 * double(offsets[k].y());
    out.ratio.push_back(sum[k] / samples / expected);
    std::printf("[ measured ] probe at x %.3f, depth %.3f, z %.3f: %.3f of rho0 g d\n",
                double(offsets[k].x()), double(offsets[k].y()), double(offsets[k].z()),
                out.ratio.back());
  }
  return out;
}

// Truth: still water's pressure does not change with time, so a probe read
// at every step reads the same on the even steps as on the odd ones. DFSPH's
// density pressure alternates in still water (each step ends where its warm
// start lets the iterations stop: 1.025 and 0.934 of its mean in turn here),
// and a probe read every other step, at a frame rate half the step rate,
// read one phase of it, 5% off; the reported pressure is the mean of the
// last two steps' (dfsph.cpp). Tolerance: 1% of the reading, a quarter of
// the swing's half-amplitude (the two means differed by 8% before).
TEST(FluidQuery, ReadsTheSamePressureInSettledWaterOnEvenAndOddSteps) {
  constexpr double kSameTol = 0.01;
  const Vec3 offset(Real(0.1), Real(0.1), Real(0.1));  // 8r deep, mid-tank
  double sum[2] = {0, 0};
  int count[2] = {0, 0}, step = 0;
  runSettledTank([&](const FluidQuery& query, double, const auto& at) {
    const auto p = query.pressure(at(offset));
    ASSERT_TRUE(p);
    sum[step % 2] += double(*p);
    ++count[step % 2];
    ++step;
  });
  ASSERT_GT(count[1], 10);
  const double even = sum[0] / count[0], odd = sum[1] / count[1];
  std::printf("[ measured ] even steps %.1f Pa, odd steps %.1f Pa (%+.2f%%)\n", even, odd,
              100 * (odd - even) / even);
  EXPECT_NEAR(odd / even, 1, kSameTol);
}

// The probe's target (2% of ρ0 g d at depth ≥ 4r, in the water and on the
// walls) is not met by the solver's settled pressure field: measured 0.952
// and 0.987 in the water 8r and 16r deep, 0.939 on a side wall 12r deep,
// 0.943 on the floor (README, "Known defects": the pressure next to walls,
// and DFSPH's settled field; the water's top lies 0.5 r under the level its
// volume gives, and the side walls carry 3% of its weight). The probe reads
// that field faithfully (test_fluid_query.cpp checks it against a
// brute-force sum).
TEST(FluidQuery, ReadsHydrostaticPressureWithinTwoPercentInTheWaterAndOnTheWalls) {
  constexpr double kTargetTol = 0.02;
  const ProbeReadings r = settledTankProbes(
      {Vec3(Real(0.1), Real(0.1), Real(0.1)), Vec3(Real(0.1), Real(0.2), Real(0.1)),
       Vec3(0, Real(0.15), Real(0.1)), Vec3(Real(0.1), Real(0.3), Real(0.1))});
  for (const double ratio : r.ratio) EXPECT_NEAR(ratio, 1, kTargetTol);
}

}  // namespace
}  // namespace flotsam
