// Emitters and drains (flotsam/sources.h): the emitted count and spacing
// against the lattice's arithmetic, the drain against a count of the
// particles inside, ids, blocking, validation and determinism.
#include "fluid_test_util.h"

#include <flotsam/sources.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>

namespace flotsam {
namespace {

constexpr Real kRadius = Real(0.01);
constexpr Real kSpacing = 2 * kRadius;

// Free flight: no gravity, no viscosity, so that nothing but the emitter
// moves a particle and a stream keeps the spacing it was given.
FluidDef freeFlight() {
  FluidDef def;
  def.particleRadius = kRadius;
  def.gravity = Vec3::Zero();
  def.viscosity = 0;
  return def;
}

// A 0.2 × 0.1 m rectangle, 10 × 5 points, blowing along +x at 0.5 m/s.
EmitterDef rectangle() {
  EmitterDef e;
  e.shape = EmitterShape::Rectangle;
  e.width = Real(0.2);
  e.height = Real(0.1);
  e.speed = Real(0.5);
  return e;
}

TEST(Emitter, LayerHoldsTheLatticePointsOfItsOpening) {
  const EmitterDef rect = rectangle();
  const std::vector<Vec3> layer = emitterLayer(rect, kRadius);
  ASSERT_EQ(layer.size(), 50u);  // (0.2 / 0.02) × (0.1 / 0.02)
  EXPECT_EQ(emitterLayerSize(rect, double(kRadius)), 50u);
  // Across the normal (x): all in the plane x = 0, 2r apart, centred.
  std::set<Real> ys, zs;
  for (const Vec3& p : layer) {
    EXPECT_EQ(p.x(), 0);
    ys.insert(std::round(p.y() / kRadius));
    zs.insert(std::round(p.z() / kRadius));
  }
  EXPECT_EQ(ys.size(), 5u);  // height along +y
  EXPECT_EQ(zs.size(), 10u);
  EXPECT_EQ(*ys.begin(), -4);
  EXPECT_EQ(*zs.rbegin(), 9);
  // A disc holds the lattice points within R: πR²/(2r)² to within its rim.
  EmitterDef disc;
  disc.radius = Real(0.1);
  const double n = double(emitterLayer(disc, kRadius).size());
  const double area = std::numbers::pi * 0.01 / (4 * 1e-4);
  EXPECT_EQ(std::size_t(n), emitterLayerSize(disc, double(kRadius)));
  EXPECT_NEAR(n, area, 2 * std::numbers::pi * 0.1 / 0.02);  // one ring of rim points
}

// The count at time t is the layers due by then, k = ⌊t speed/2r⌋ + 1, times
// the layer: speed·area·t/(2r)³ within one layer, whatever the steps.
TEST(Emitter, EmitsSpeedTimesAreaOverCellVolumeWithinOneLayerWhateverTheSteps) {
  const EmitterDef e = rectangle();
  const double layer = 50;
  const double rate = double(e.speed) * 0.2 * 0.1 / std::pow(double(kSpacing), 3);  // 1250/s
  for (const double dtMax : {0.001, 0.0027, 0.013}) {
    FluidDef def = freeFlight();
    def.dtMax = Real(dtMax);
    def.emitters = {e};
    auto world = test::createWorld(def);
    ASSERT_TRUE(world);
    while (world->time() < 0.2) {
      const StepStats stats = world->step({.threads = 1});
      const double t = world->time();
      const double expected = rate * t;
      EXPECT_LE(std::abs(double(world->particleCount()) - expected), layer)
          << "dt_max " << dtMax << " at t = " << t;
      EXPECT_EQ(world->particleCount(), world->emittedParticles());
      EXPECT_EQ(stats.drainedParticles, 0u);
    }
    // Exactly the layers due: start + k·2r/speed ≤ t.
    const double due = std::floor(world->time() * double(e.speed) / double(kSpacing)) + 1;
    EXPECT_EQ(double(world->particleCount()), due * layer) << "dt_max " << dtMax;
  }
}

// The particles of one lattice line, sorted along the normal, lie 2r apart:
// each layer is placed where the one before would have been 2r/speed later.
TEST(Emitter, SpacesTheStreamTwoRadiiApartWhateverTheSteps) {
  for (const double dtMax : {0.0013, 0.007}) {
    FluidDef def = freeFlight();
    def.dtMax = Real(dtMax);
    def.emitters = {rectangle()};
    auto world = test::createWorld(def);
    ASSERT_TRUE(world);
    while (world->time() < 0.15) (void)world->step({.threads = 1});
    std::map<std::pair<long, long>, std::vector<Real>> lines;
    for (const Vec3& p : world->positions())
      lines[{std::lround(p.y() / kRadius), std::lround(p.z() / kRadius)}].push_back(p.x());
    ASSERT_EQ(lines.size(), 50u);
    for (auto& [at, xs] : lines) {
      std::sort(xs.begin(), xs.end());
      ASSERT_GE(xs.size(), 3u);
      for (std::size_t k = 1; k < xs.size(); ++k)
        ASSERT_NEAR(xs[k] - xs[k - 1], kSpacing, 1e-4 * kSpacing)
            << "dt_max " << dtMax << ", line " << at.first << "," << at.second << ", gap " << k;
      // The newest layer lies within one spacing of the opening.
      EXPECT_GE(xs.front(), 0);
      EXPECT_LT(xs.front(), kSpacing);
    }
  }
}

// Under gravity across the normal, a fresh particle keeps the emitter's
// velocity until it is kEmitterHoldDepth·r out, then falls.
TEST(Emitter, HoldsFreshParticlesAtItsVelocityThroughTheHoldDepth) {
  FluidDef def = freeFlight();
  def.gravity = Vec3(0, Real(-9.81), 0);
  def.dtMax = Real(0.002);
  def.emitters = {rectangle()};
  auto world = test::createWorld(def);
  ASSERT_TRUE(world);
  while (world->time() < 0.1) (void)world->step({.threads = 1});
  const Vec3 velocity(Real(0.5), 0, 0);
  std::size_t held = 0, released = 0;
  for (std::size_t i = 0; i < world->particleCount(); ++i) {
    const Real x = world->positions()[i].x();
    // The integration of the step that ends the hold adds one step of gravity.
    if (x < kEmitterHoldDepth * kRadius - Real(0.5) * Real(0.002)) {
      EXPECT_EQ(world->velocities()[i], velocity) << "at x = " << x;
      ++held;
    } else if (x > (kEmitterHoldDepth + 1) * kRadius) {
      EXPECT_LT(world->velocities()[i].y(), 0) << "at x = " << x;
      ++released;
    }
  }
  EXPECT_GE(held, 100u);
  EXPECT_GT(released, 0u);
}

TEST(Emitter, StopsAtItsStopTimeAndStartsAtItsStart) {
  FluidDef def = freeFlight();
  EmitterDef e = rectangle();
  e.start = 0.05;
  e.stop = 0.1;
  def.emitters = {e};
  auto world = test::createWorld(def);
  ASSERT_TRUE(world);
  while (world->time() < 0.2) {
    (void)world->step({.threads = 1});
    if (world->time() < 0.05) {
      EXPECT_EQ(world->particleCount(), 0u);
    }
  }
  // Layers due at 0.05 + k·0.04 s ≤ 0.1: k = 0, 1 (0.09 s), … as the arithmetic gives.
  const double layers = std::floor((0.1 - 0.05) * 0.5 / double(kSpacing) + 1e-9) + 1;
  EXPECT_EQ(double(world->particleCount()), layers * 50);
}

// Water standing in front of the opening blocks the points it covers.
TEST(Emitter, DoesNotEmitWhereFluidStandsInFrontOfIt) {
  FluidDef def = freeFlight();
  EmitterDef e = rectangle();
  e.center = Vec3(Real(0.05), Real(0.05), Real(0.1));
  def.emitters = {e};
  auto world = test::createWorld(def);
  ASSERT_TRUE(world);
  // A block over the upper half of the opening and 2r downstream of it.
  const std::size_t standing =
      world->addBlock(Vec3(Real(0.04), Real(0.05), 0), Vec3(Real(0.08), Real(0.2), Real(0.2)));
  ASSERT_GT(standing, 0u);
  const StepStats stats = world->step({.dtLimit = 0.001, .threads = 1});
  // Of the 5 rows (y = 0.01 … 0.09), the block's lattice (y = 0.06 … ) lies
  // within 1.5r of the rows at y ≥ 0.05; these 3 rows stay shut.
  EXPECT_EQ(stats.emittedParticles, 20u);
}

TEST(Drain, RemovesExactlyTheParticlesWhoseCentreIsInsideAndKeepsTheOthersIds) {
  FluidDef def = freeFlight();  // a block at rest without gravity does not move
  // The corner holding the last lattice point, the particle with the largest id.
  const Aabb drain{Vec3(Real(0.031), Real(0.069), Real(-1)), Vec3(Real(1), Real(1), Real(1))};
  def.drains = {{drain}};
  auto world = test::createWorld(def);
  ASSERT_TRUE(world);
  world->addBlock(Vec3::Zero(), Vec3::Constant(Real(0.1)));
  std::set<std::uint32_t> outside;
  std::map<std::uint32_t, Vec3> where;
  for (std::size_t i = 0; i < world->particleCount(); ++i) {
    if (!drain.contains(world->positions()[i])) outside.insert(world->ids()[i]);
    where[world->ids()[i]] = world->positions()[i];
  }
  const std::size_t before = world->particleCount();
  const StepStats stats = world->step({.threads = 1});
  // x in {0.05, 0.07, 0.09}, y in {0.07, 0.09}, every z: 3 × 2 × 5.
  EXPECT_EQ(before - outside.size(), 30u);
  EXPECT_EQ(stats.drainedParticles, 30u);
  EXPECT_EQ(world->drainedParticles(), 30u);
  ASSERT_EQ(world->particleCount(), outside.size());
  for (std::size_t i = 0; i < world->particleCount(); ++i) {
    const std::uint32_t id = world->ids()[i];
    EXPECT_TRUE(outside.count(id)) << "id " << id;
    EXPECT_LT((world->positions()[i] - where[id]).norm(), 1e-3 * kRadius) << "id " << id;
  }
  // New particles never take a drained one's id.
  const std::uint32_t newest = *std::max_element(world->ids().begin(), world->ids().end());
  const std::size_t slot = world->addParticles(std::vector<Vec3>{Vec3::Constant(Real(0.5))});
  EXPECT_EQ(world->ids()[slot], std::uint32_t(before));
  EXPECT_LT(newest, std::uint32_t(before));
}

TEST(Sources, AreRefusedWithTheFieldNamedWhenInvalid) {
  FluidDef def = freeFlight();
  EmitterDef bad;
  bad.radius = -1;
  bad.normal = Vec3::Zero();
  bad.speed = 0;
  bad.start = 2;
  bad.stop = 1;
  def.emitters = {rectangle(), bad};
  def.drains = {{Aabb{Vec3::Constant(1), Vec3::Zero()}}};
  const auto refused = FluidWorld::create(def);
  ASSERT_FALSE(refused);
  const std::string& error = refused.error();
  for (const char* part :
       {"emitters[1].radius: must be > 0 m, got -1",
        "emitters[1].normal: must be finite and non-zero",
        "emitters[1].speed: must be > 0 m/s, got 0", "emitters[1].stop: must be >= start, got 1",
        "drains[0].max: must be >= min on every axis"})
    EXPECT_NE(error.find(part), std::string::npos) << part << " not in: " << error;
  EXPECT_EQ(error.find("emitters[0]"), std::string::npos) << error;
  EXPECT_FALSE(validateEmitter(rectangle(), "e").size());
}

// A tap over a tank with a drain in its floor corner: emitting, holding
// and draining in one scene, on 1 and 2 threads.
TEST(Sources, GiveBitIdenticalStatesOnOneAndTwoThreads) {
  auto run = [](int threads) {
    FluidDef def;
    def.particleRadius = kRadius;
    const Aabb inner{Vec3::Zero(), Vec3(Real(0.3), Real(0.3), Real(0.1))};
    EmitterDef tap;
    tap.center = Vec3(Real(0.15), Real(0.25), Real(0.05));
    tap.normal = Vec3(0, -1, 0);
    tap.radius = Real(0.03);
    tap.speed = Real(1);
    def.emitters = {tap};
    def.drains = {{Aabb{Vec3(0, 0, 0), Vec3(Real(0.05), Real(0.05), Real(0.1))}}};
    auto world = test::createWorld(def);
    world->addBlock(inner.lo, Vec3(Real(0.3), Real(0.1), Real(0.1)));
    test::addContainer(*world, inner, kAllFaces & ~kFaceYMax);
    std::size_t emitted = 0, drained = 0;
    for (int k = 0; k < 40; ++k) {
      const StepStats s = world->step({.threads = threads});
      emitted += s.emittedParticles;
      drained += s.drainedParticles;
    }
    EXPECT_GT(emitted, 0u);
    EXPECT_GT(drained, 0u);
    // More particles than a loop's least range (parallel.h), so that 2 threads split the loops.
    EXPECT_GT(world->particleCount(), 256u);
    return std::make_pair(world->stateHash(),
                          std::vector<std::uint32_t>(world->ids().begin(), world->ids().end()));
  };
  const auto one = run(1), two = run(2);
  EXPECT_EQ(one.first, two.first) << std::hex << one.first << " vs " << two.first;
  EXPECT_EQ(one.second, two.second);
}

// A tap turned on while the world runs: its start (0) is long past, so it
// opens at the world's time with one layer, never the burst of the layers
// that would have been due since 0; removed, it adds nothing more.
TEST(Emitter, AddedWhileRunningOpensNowWithoutABurstAndStopsWhenRemoved) {
  FluidDef def = freeFlight();
  def.dtMax = Real(0.004);
  auto world = test::createWorld(def);
  ASSERT_TRUE(world);
  while (world->time() < 0.1) (void)world->step({.threads = 1});
  const double opened = world->time();
  const Result<EmitterId> added = world->addEmitter(rectangle());
  ASSERT_TRUE(added) << added.error();
  const EmitterId tap = *added;
  ASSERT_FALSE(tap.isNull());
  ASSERT_EQ(world->emitters().size(), 1u);
  EXPECT_EQ(world->emitters()[0], tap);
  const StepStats first = world->step({.threads = 1});
  EXPECT_EQ(first.emittedParticles, 50u);  // one layer, due at the opening
  while (world->time() < opened + 0.1) (void)world->step({.threads = 1});
  // Layers due at opened + k·2r/speed ≤ t, as for an emitter of the FluidDef.
  const double layers = std::floor((world->time() - opened) * 0.5 / double(kSpacing) + 1e-9) + 1;
  EXPECT_EQ(double(world->particleCount()), layers * 50);
  EXPECT_TRUE(world->removeEmitter(tap));
  EXPECT_FALSE(world->removeEmitter(tap));  // stale
  EXPECT_TRUE(world->emitters().empty());
  const std::size_t count = world->particleCount();
  for (int k = 0; k < 20; ++k) EXPECT_EQ(world->step({.threads = 1}).emittedParticles, 0u);
  EXPECT_EQ(world->particleCount(), count);
}

// A half-space drain takes exactly the particles past its plane: fluid that
// leaves through a face. Added and removed while the world runs.
TEST(Drain, PastAPlaneTakesExactlyTheParticlesBeyondItAndStopsWhenRemoved) {
  FluidDef def = freeFlight();
  auto world = test::createWorld(def);
  ASSERT_TRUE(world);
  world->addBlock(Vec3::Zero(), Vec3::Constant(Real(0.1)));
  DrainDef face;
  face.shape = DrainShape::HalfSpace;
  face.point = Vec3(Real(0.06), 0, 0);
  face.normal = Vec3(3, 0, 0);  // any length
  std::size_t beyond = 0;
  for (const Vec3& p : world->positions()) beyond += p.x() > Real(0.06) ? 1 : 0;
  ASSERT_EQ(beyond, 50u);  // x in {0.07, 0.09}, 5 × 5 each
  const Result<DrainId> added = world->addDrain(face);
  ASSERT_TRUE(added) << added.error();
  const DrainId drain = *added;
  ASSERT_FALSE(drain.isNull());
  EXPECT_EQ(world->step({.threads = 1}).drainedParticles, beyond);
  for (const Vec3& p : world->positions()) EXPECT_LE(p.x(), Real(0.06));
  EXPECT_TRUE(world->removeDrain(drain));
  EXPECT_FALSE(world->removeDrain(drain));
  world->addParticles(std::vector<Vec3>{Vec3(Real(0.5), 0, 0)});
  EXPECT_EQ(world->step({.threads = 1}).drainedParticles, 0u);
}

TEST(Sources, AddedWhileRunningAreRefusedWithTheFieldNamedWhenInvalid) {
  auto world = test::createWorld(freeFlight());
  ASSERT_TRUE(world);
  EmitterDef bad = rectangle();
  bad.speed = -1;
  const Result<EmitterId> slow = world->addEmitter(bad);
  ASSERT_FALSE(slow);
  EXPECT_NE(slow.error().find("emitter.speed: must be > 0 m/s, got -1"), std::string::npos)
      << slow.error();
  // A layer of 10^12 points is refused before anything is allocated.
  EmitterDef huge;
  huge.radius = Real(1e4);
  const Result<EmitterId> wide = world->addEmitter(huge);
  ASSERT_FALSE(wide);
  EXPECT_NE(wide.error().find("more than"), std::string::npos) << wide.error();
  DrainDef plane;
  plane.shape = DrainShape::HalfSpace;
  plane.normal = Vec3::Zero();
  const Result<DrainId> flat = world->addDrain(plane);
  ASSERT_FALSE(flat);
  EXPECT_NE(flat.error().find("drain.normal: must be finite and non-zero"), std::string::npos)
      << flat.error();
  EXPECT_TRUE(world->emitters().empty());
  EXPECT_TRUE(world->drains().empty());
  // A stale or null handle is refused.
  EXPECT_FALSE(world->removeEmitter(EmitterId{}));
  EXPECT_FALSE(world->removeDrain(DrainId{7, 1}));
}

// A snapshot finds the emitters it was saved with, or names them.
TEST(Sources, AddedWhileRunningMustBeBackBeforeASnapshotIsRestored) {
  auto world = test::createWorld(freeFlight());
  ASSERT_TRUE(world);
  const Result<EmitterId> tap = world->addEmitter(rectangle());
  ASSERT_TRUE(tap) << tap.error();
  for (int k = 0; k < 5; ++k) (void)world->step({.threads = 1});
  const SnapshotBytes saved = world->save();
  ASSERT_TRUE(world->removeEmitter(*tap));
  const Result<void> restored = world->restore(saved);
  ASSERT_FALSE(restored);
  EXPECT_NE(restored.error().find("emitters"), std::string::npos) << restored.error();
}

}  // namespace
}  // namespace flotsam
