// FluidQuery (fluid_query.h) on fluid that has settled in a tank: the water
// surface it reports against the level the fluid's volume gives.
#include "fluid_test_util.h"

#include <flotsam/fluid_query.h>
#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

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

}  // namespace
}  // namespace flotsam
