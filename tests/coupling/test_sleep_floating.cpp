// Particle sleeping (FluidDef::sleep) does not move a floating body: a
// half-dense crate in a settled pool floats at the height of the run with
// every particle awake, while part of the pool sleeps.
#include "coupling_test_util.h"

#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/tank.h>
#include <flotsam/fluid_world.h>

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

namespace flotsam::coupling {
namespace {

using test::BoxBody;
using test::BulletWorld;

constexpr Real kR = Real(0.0125);
const Aabb kPool{Vec3::Zero(), Vec3(Real(0.3), Real(0.3), Real(0.3))};
constexpr Real kDepth = Real(0.15);
constexpr Real kHalf = Real(0.04);  // crate half extent, m
// Long enough for part of the pool to fall asleep (the settled water
// jiggles for seconds; the window is 0.5 s).
constexpr double kSettle = 8;  // s
constexpr int kWindow = 30;    // ticks averaged at the end (0.5 s)

struct Floated {
  double height = NAN;  ///< crate's mean height over the window, m
  double awake = 1;     ///< least awake fraction over the window
};

Floated floatCrate(bool sleep) {
  BulletWorld bw;
  FluidDef def;
  def.particleRadius = kR;
  def.sleep = sleep;
  Aabb domain = kPool.inflated(2 * kR);
  domain.hi.y() += 10;
  def.domain = domain;
  auto fluid = test::createFluid(def);
  Floated out;
  if (!fluid) return out;
  // Half dense, set at its draft: its centre on the level.
  const Real mass = Real(500 * 8) * kHalf * kHalf * kHalf;
  BoxBody crate(&bw.world, Vec3::Constant(kHalf), mass, Vec3(Real(0.15), kDepth, Real(0.15)));
  TankDef tank;
  tank.box = kPool;
  tank.fillDepth = kDepth;
  tank.excludeBodies = {crate.body.get()};
  const auto made = makeTank(bw.world, *fluid, tank);
  EXPECT_TRUE(test::succeeded(made));
  if (!made) return out;
  FluidCoupling coupling(bw.world, *fluid);
  EXPECT_TRUE(test::succeeded(coupling.addBody(*crate.body)));
  const auto tick = [&] { bw.world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60)); };
  for (int i = 0; i < int(kSettle * 60) && !coupling.diverged(); ++i) tick();
  double sum = 0;
  for (int i = 0; i < kWindow && !coupling.diverged(); ++i) {
    tick();
    sum += double(crate.centre().y());
    out.awake = std::min(
        out.awake, double(coupling.lastTick().awakeParticles) / double(fluid->particleCount()));
  }
  if (!coupling.diverged()) out.height = sum / kWindow;
  return out;
}

TEST(SleepingPool, FloatsACrateAtTheHeightOfTheAllAwakeRun) {
  // Truth: the run with every particle solved. Tolerance r/4: sleeping
  // freezes water away from the crate only (its neighbourhood is never
  // asleep), so it may move the crate by no more than the level moves when
  // part of the pool freezes mid-jiggle, well under the r/2 to which SPH
  // knows a floating body's height (test_tank_physics.cpp).
  const Floated awake = floatCrate(false);
  const Floated sleeping = floatCrate(true);
  ASSERT_FALSE(std::isnan(awake.height));
  ASSERT_FALSE(std::isnan(sleeping.height));
  EXPECT_EQ(awake.awake, 1.0);
  // Part of the pool sleeps, or the comparison would say nothing.
  EXPECT_LT(sleeping.awake, 0.9);
  EXPECT_NEAR(sleeping.height, awake.height, double(kR) / 4);
  std::printf("[ measured ] crate at %.5f m awake, %.5f m sleeping (%.3f r); awake fraction %.3f\n",
              awake.height, sleeping.height, (sleeping.height - awake.height) / double(kR),
              sleeping.awake);
}

}  // namespace
}  // namespace flotsam::coupling
