// Particle sleeping (FluidDef::sleep): a settled tank falls asleep and keeps
// the hydrostatic pressure under its frozen water; the result is the same
// bits on 1 and 2 threads; a velocity written to a sleeper and a body
// arriving wake the water within the step; water next to a body held at
// rest sleeps as along a wall, and wakes when the body moves.
#include "fluid_test_util.h"

#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace flotsam {
namespace {

constexpr double kRho0 = 1000;
constexpr double kG = 9.81;
constexpr Real kR = Real(0.01);
constexpr Real kDepth = Real(0.2);
const Aabb kInner{Vec3::Zero(), Vec3(Real(0.2), Real(0.4), Real(0.2))};
// The tank (1000 particles, 10 layers) is left this long: DFSPH's settled
// water jiggles at 0.5–3% of √(2 g 2r) for seconds, and the sleepers grow
// from 0 at 0.5 s to about three quarters of the tank at 8 s.
constexpr double kSettleTime = 8;  // s
// The fit of the pressure is averaged over the last half second, as in
// test_dfsph.cpp's tank (its iterate stops at an average tolerance).
constexpr double kAverageWindow = 0.5;  // s

std::unique_ptr<FluidWorld> makeTank(bool sleep) {
  FluidDef def;
  def.particleRadius = kR;
  def.solver = "dfsph";
  def.sleep = sleep;
  def.domain = kInner.inflated(2 * kR);
  auto world = test::createWorld(def);
  if (!world) return world;
  world->addBlock(kInner.lo, Vec3(kInner.hi.x(), kDepth, kInner.hi.z()));
  test::addContainer(*world, kInner, kAllFaces & ~kFaceYMax);
  return world;
}

// Pressure against depth as in test_dfsph.cpp's DfsphTank: a least-squares
// line through the particles more than 3r from the floor, the surface and
// the side walls; slope and mid-depth value over ρ0 g and ρ0 g d_mid. The
// surface is where the fluid's volume puts it.
struct HydrostaticFit {
  double slope = 0, midRatio = 0;
};
HydrostaticFit fitHydrostatic(const FluidWorld& world) {
  const double r = kR;
  const double area = double(kInner.hi.x() - kInner.lo.x()) * double(kInner.hi.z() - kInner.lo.z());
  const double depth = double(world.particleCount()) * std::pow(2 * r, 3) / area;
  std::vector<double> ds, ps;
  test::bulkPressureByDepth(world, kInner, double(kInner.lo.y()) + depth, depth, 3 * r, ds, ps);
  HydrostaticFit fit;
  if (ds.size() < 2) return fit;
  const test::Line line = test::fitLine(ds, ps);
  fit.slope = line.b / (kRho0 * kG);
  fit.midRatio = line.at(depth / 2) / (kRho0 * kG * depth / 2);
  return fit;
}

// The tank settled once with sleeping on, on 2 threads; what the tests read
// of it is recorded before any test changes it.
class SleepingTank : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    world = makeTank(true).release();
    if (!world) return;
    double slope = 0, mid = 0;
    int averaged = 0;
    while (world->time() < kSettleTime) {
      const StepStats stats = world->step({.threads = 2});
      awake.push_back(stats.awakeParticles);
      if (world->time() > kSettleTime - kAverageWindow) {
        const HydrostaticFit fit = fitHydrostatic(*world);
        slope += fit.slope;
        mid += fit.midRatio;
        ++averaged;
      }
    }
    fit.slope = slope / averaged;
    fit.midRatio = mid / averaged;
    hash = world->stateHash();
  }
  static void TearDownTestSuite() {
    delete world;
    world = nullptr;
  }
  static FluidWorld* world;
  static std::vector<std::size_t> awake;  // per step
  static HydrostaticFit fit;
  static std::uint64_t hash;
};
FluidWorld* SleepingTank::world = nullptr;
std::vector<std::size_t> SleepingTank::awake;
HydrostaticFit SleepingTank::fit;
std::uint64_t SleepingTank::hash = 0;

TEST_F(SleepingTank, FallsAsleepAndKeepsTheHydrostaticPressureUnderItsFrozenWater) {
  ASSERT_TRUE(world);
  const std::size_t n = world->particleCount();
  // Asleep: fewer than half the particles solved at the end (the tank's
  // interior and floor; the surface and the particles at the walls jiggle
  // longest).
  constexpr double kAwakeFraction = 0.5;
  EXPECT_LT(double(awake.back()), kAwakeFraction * double(n));
  EXPECT_EQ(awake.back(), world->awakeParticleCount());
  // Nothing sleeps before the window has passed (0.5 s, 125 steps of 4 ms).
  EXPECT_EQ(awake.front(), n);
  // Truth: hydrostatics, p(d) = ρ0 g d, within test_dfsph.cpp's 3% (the SPH
  // pressure gradient's discretisation error on the settled arrangement),
  // with most of the fit's particles frozen.
  constexpr double kPressureTol = 0.03;
  EXPECT_NEAR(fit.slope, 1.0, kPressureTol);
  EXPECT_NEAR(fit.midRatio, 1.0, kPressureTol);
  // A sleeper is frozen: no velocity, and it carries a pressure.
  const auto asleep = world->asleep();
  const auto v = world->velocities();
  std::size_t sleepers = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (asleep[i]) {
      ++sleepers;
      EXPECT_EQ(v[i], Vec3::Zero());
    }
  EXPECT_EQ(sleepers, n - world->awakeParticleCount());
  std::printf("[ measured ] awake %zu of %zu after %.0f s; pressure slope %.4f, mid-depth %.4f\n",
              awake.back(), n, kSettleTime, fit.slope, fit.midRatio);
}

TEST_F(SleepingTank, GivesTheSameBitsOnOneThread) {
  ASSERT_TRUE(world);
  auto single = makeTank(true);
  ASSERT_TRUE(single);
  std::size_t step = 0;
  while (single->time() < kSettleTime) {
    const StepStats stats = single->step({.threads = 1});
    ASSERT_LT(step, awake.size());
    ASSERT_EQ(stats.awakeParticles, awake[step]) << "step " << step;
    ++step;
  }
  EXPECT_EQ(step, awake.size());
  EXPECT_EQ(single->stateHash(), hash);
}

TEST_F(SleepingTank, WakesASleeperGivenAVelocityAndTheWaterABodyReachesWithinTheStep) {
  ASSERT_TRUE(world);
  // A velocity written between steps wakes its particle.
  {
    const auto asleep = world->asleep();
    const auto it = std::find(asleep.begin(), asleep.end(), std::uint8_t(1));
    ASSERT_NE(it, asleep.end());
    const std::uint32_t id = world->ids()[std::size_t(it - asleep.begin())];
    world->correctableVelocities()[std::size_t(it - asleep.begin())] = Vec3(0, Real(0.01), 0);
    world->step({.threads = 2});
    EXPECT_EQ(world->asleep()[test::slotOfId(*world, id)], 0);
  }
  // A 6 cm box lowered into the water at 0.3 m/s: after every step, no
  // sleeper has one of its samples within the support (the samples where
  // that step put them). Truth: the rule, checked by brute force.
  const Aabb cube{Vec3::Constant(-Real(0.03)), Vec3::Constant(Real(0.03))};
  BoundaryDef body;
  body.localPoints = sampleBoxSurface(cube, 2 * kR, kAllFaces);
  body.motion = BoundaryMotion::Rigid;
  body.reportLoad = false;
  const Vec3 start(Real(0.1), kDepth + Real(0.08), Real(0.1));
  body.translation = start;
  const BoundaryId id = world->addBoundary(body);
  constexpr Real kSpeed = Real(0.3);
  const Real support = world->supportRadius();
  std::size_t woken = 0;
  for (int k = 0; k < 50; ++k) {
    RigidState state;
    state.translation = start - Vec3(0, kSpeed * Real(world->time() - kSettleTime), 0);
    state.linearVelocity = Vec3(0, -kSpeed, 0);
    ASSERT_TRUE(world->setRigidState(id, state));
    const std::size_t before = world->awakeParticleCount();
    world->step({.threads = 2});
    woken += world->awakeParticleCount() > before ? world->awakeParticleCount() - before : 0;
    const auto x = world->positions();
    const auto asleep = world->asleep();
    for (const Vec3& b : world->boundaryPositions(id))
      for (std::size_t i = 0; i < x.size(); ++i)
        ASSERT_FALSE(asleep[i] && (x[i] - b).norm() < support)
            << "a sleeper " << (x[i] - b).norm() << " m from the body's sample at step " << k;
  }
  // The body did reach sleeping water.
  EXPECT_GT(woken, 0u);
}

// A body held at rest in the water (a rigid set with zero velocities, as a
// mass-0 body of the coupling is) whose load nobody reads is a wall to the
// sleep rule: the water next to it falls asleep as the water along the
// tank's walls does, and wakes within the step in which the body is given a
// velocity or a new pose. Whose load is reported, the water next to it
// stays solved (a frozen pressure would leave its noise in the load). An
// 8 cm cube in the middle of the tank, its faces r from the fill lattice as
// the walls are and its samples r inside them, 2r from the nearest fluid,
// as the walls' and the coupling's are (samples on the faces, r from the
// fluid, started the tank 8% compressed: a violent first step that threw
// water over the rim at shorter steps); the lattice points inside it left
// out.
// The tank of the tests below with an 8 cm cube held at rest in its middle
// (its load reported or not), settled for 6 s; null if it could not be made.
struct TankWithHeldCube {
  std::unique_ptr<FluidWorld> world;
  BoundaryId id{};
  RigidState held;
};
TankWithHeldCube settledTankWithHeldCube(bool reportLoad) {
  FluidDef def;
  def.particleRadius = kR;
  def.solver = "dfsph";
  def.sleep = true;
  def.domain = kInner.inflated(2 * kR);
  TankWithHeldCube t;
  t.world = test::createWorld(def);
  if (!t.world) return t;
  const Vec3 centre = Vec3::Constant(Real(0.1));
  const Aabb cube{Vec3::Constant(-Real(0.04)), Vec3::Constant(Real(0.04))};
  const auto outside = [&](const Vec3& p) {
    return ((p - centre).cwiseAbs().array() > Real(0.04)).any();
  };
  if (t.world->addBlock(kInner.lo, Vec3(kInner.hi.x(), kDepth, kInner.hi.z()), Vec3::Zero(),
                        outside) == 0) {
    t.world.reset();
    return t;
  }
  test::addContainer(*t.world, kInner, kAllFaces & ~kFaceYMax);
  BoundaryDef body;
  const Aabb inset{cube.lo + Vec3::Constant(kR), cube.hi - Vec3::Constant(kR)};
  body.localPoints = sampleBoxSurface(inset, 2 * kR, kAllFaces);
  body.motion = BoundaryMotion::Rigid;
  body.translation = centre;
  body.reportLoad = reportLoad;
  t.id = t.world->addBoundary(body);
  t.held.translation = centre;
  if (!t.world->setRigidState(t.id, t.held)) {
    t.world.reset();
    return t;
  }
  constexpr double kSettle = 6;  // s
  while (t.world->time() < kSettle) t.world->step({.threads = 2});
  return t;
}

TEST(SleepNextToABodyAtRest, FallsAsleepAndWakesWhenTheBodyMoves) {
  TankWithHeldCube t = settledTankWithHeldCube(false);
  ASSERT_TRUE(t.world);
  FluidWorld* world = t.world.get();
  const BoundaryId id = t.id;
  const RigidState held = t.held;

  const Real support = world->supportRadius();
  // The particles with one of the body's samples within the support, and
  // how many of them sleep.
  auto nearBody = [&] {
    std::size_t near = 0, asleep = 0;
    const auto x = world->positions();
    const auto sleeping = world->asleep();
    const auto samples = world->boundaryPositions(id);
    for (std::size_t i = 0; i < x.size(); ++i)
      if (std::any_of(samples.begin(), samples.end(),
                      [&](const Vec3& b) { return (x[i] - b).norm() < support; })) {
        ++near;
        asleep += sleeping[i];
      }
    return std::pair{near, asleep};
  };
  const auto [near, asleep] = nearBody();
  ASSERT_GT(near, 0u);
  EXPECT_GT(asleep, 0u) << "of " << near << " particles within the support of the body at rest";
  std::printf("[ measured ] next to the body at rest: %zu of %zu asleep; %zu of %zu in the tank\n",
              asleep, near, world->particleCount() - world->awakeParticleCount(),
              world->particleCount());

  // Given a velocity (the pose the same) or a new pose (the velocity zero),
  // the body wakes every particle within its support in the step. Truth:
  // the rule, checked by brute force.
  const SnapshotBytes rest = world->save();
  RigidState moving = held;
  moving.linearVelocity = Vec3(Real(0.05), 0, 0);
  RigidState moved = held;
  moved.translation += Vec3(kR / 4, 0, 0);
  for (const RigidState& state : {moving, moved}) {
    const Result<void> restored = world->restore(rest);
    ASSERT_TRUE(restored) << restored.error();
    ASSERT_TRUE(world->setRigidState(id, state));
    world->step({.threads = 2});
    EXPECT_EQ(nearBody().second, 0u)
        << "sleepers within the support of a body given a velocity or a pose";
  }
}

// The same cube held at rest with its load reported (BoundaryDef::
// reportLoad, as the coupling's bodies are): no particle within its
// support sleeps, while the tank away from it does. Truth: the rule,
// checked by brute force over the particles.
TEST(SleepNextToABodyAtRest, StaysAwakeWhereTheBodysLoadIsReported) {
  TankWithHeldCube t = settledTankWithHeldCube(true);
  ASSERT_TRUE(t.world);
  FluidWorld* world = t.world.get();
  const BoundaryId id = t.id;
  const Real support = world->supportRadius();
  const auto x = world->positions();
  const auto sleeping = world->asleep();
  const auto samples = world->boundaryPositions(id);
  std::size_t near = 0, nearAsleep = 0, asleep = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    asleep += sleeping[i];
    if (std::any_of(samples.begin(), samples.end(),
                    [&](const Vec3& b) { return (x[i] - b).norm() < support; })) {
      ++near;
      nearAsleep += sleeping[i];
    }
  }
  ASSERT_GT(near, 0u);
  EXPECT_EQ(nearAsleep, 0u) << "of " << near << " particles within the support";
  EXPECT_GT(asleep, 0u) << "the tank away from the body sleeps";
  std::printf("[ measured ] load reported: %zu of %zu asleep next to the body, %zu in the tank\n",
              nearAsleep, near, asleep);
}

}  // namespace
}  // namespace flotsam
