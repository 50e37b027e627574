// The FluidWorld API: settings are checked at the edge, boundary handles are
// generation-checked, particles keep their ids through reordering.
#include "fluid_test_util.h"

#include <flotsam/boundary.h>
#include <flotsam/fluid_world.h>
#include <flotsam/kernels.h>
#include <flotsam/sampling.h>

#include "boundary/akinci2012.h"  // the core's own, from src/
#include "kernels/sph_kernels.h"

#include <gtest/gtest.h>
#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <ranges>
#include <string>
#include <vector>

namespace flotsam {
namespace {

using test::createWorld;

constexpr Real kRadius = Real(0.01);

FluidDef validDef() {
  FluidDef def;
  def.particleRadius = kRadius;
  return def;
}

// Creates a world from `def`, expects a refusal and returns the message.
std::string refusal(const FluidDef& def) {
  const auto world = FluidWorld::create(def);
  EXPECT_FALSE(world) << "accepted a bad setting";
  if (world) return {};
  EXPECT_FALSE(world.error().empty());
  return world.error();
}

TEST(FluidDefCheck, AcceptsTheDefaultsWhenOnlyTheRadiusIsSet) {
  const auto world = FluidWorld::create(validDef());
  ASSERT_TRUE(world) << world.error();
  EXPECT_NE(*world, nullptr);
}

TEST(FluidDefCheck, RefusesRadiusAndNamesTheFieldWhenNotPositive) {
  for (Real r : {Real(0), Real(-0.01), std::numeric_limits<Real>::quiet_NaN(),
                 std::numeric_limits<Real>::infinity()}) {
    FluidDef def = validDef();
    def.particleRadius = r;
    EXPECT_NE(refusal(def).find("particle_radius"), std::string::npos) << "r = " << r;
  }
  FluidDef def;  // the default radius is 0: a world needs a radius
  EXPECT_NE(refusal(def).find("particle_radius"), std::string::npos);
}

TEST(FluidDefCheck, RefusesViscosityAndNamesTheFieldWhenNegative) {
  FluidDef def = validDef();
  def.viscosity = Real(-1e-3);
  EXPECT_NE(refusal(def).find("viscosity"), std::string::npos);
  def.viscosity = std::numeric_limits<Real>::quiet_NaN();
  EXPECT_NE(refusal(def).find("viscosity"), std::string::npos);
}

TEST(FluidDefCheck, RefusesSolverAndNamesTheFieldAndTheChoicesWhenNameIsUnknown) {
  for (const char* name : {"", "WCSPH", "DFSPH", "iisph"}) {
    FluidDef def = validDef();
    def.solver = name;
    const std::string error = refusal(def);
    EXPECT_NE(error.find("solver"), std::string::npos) << error;
    EXPECT_NE(error.find(std::string("\"") + name + "\""), std::string::npos) << error;
    EXPECT_NE(error.find("wcsph"), std::string::npos) << "should list the known solvers: " << error;
    EXPECT_NE(error.find("dfsph"), std::string::npos) << "should list the known solvers: " << error;
  }
}

TEST(FluidDefCheck, RefusesOtherOutOfRangeSettingsAndNamesEachField) {
  struct Case {
    const char* field;
    void (*set)(FluidDef&);
  };
  const Case cases[] = {
      {"rest_density", [](FluidDef& d) { d.restDensity = 0; }},
      {"surface_tension", [](FluidDef& d) { d.surfaceTension = -1; }},
      {"cfl", [](FluidDef& d) { d.cfl = 0; }},
      {"dt_max", [](FluidDef& d) { d.dtMax = -1; }},
      {"max_iterations", [](FluidDef& d) { d.maxIterations = 0; }},
      {"max_divergence_error", [](FluidDef& d) { d.maxDivergenceError = 0; }},
      {"max_divergence_error",
       [](FluidDef& d) { d.maxDivergenceError = std::numeric_limits<Real>::quiet_NaN(); }},
      {"gravity", [](FluidDef& d) { d.gravity.x() = std::numeric_limits<Real>::infinity(); }},
  };
  for (const Case& c : cases) {
    FluidDef def = validDef();
    c.set(def);
    const std::string error = refusal(def);
    EXPECT_NE(error.find(c.field), std::string::npos) << c.field << ": " << error;
  }
}

std::vector<Vec3> someSamples() {
  return sampleBoxSurface(Aabb{Vec3::Zero(), Vec3::Constant(Real(0.1))}, Real(0.02), kAllFaces);
}

TEST(BoundaryHandles, AreNonNullAndDistinctWhenAdded) {
  auto world = createWorld(validDef());
  ASSERT_TRUE(world);
  BoundaryDef def;
  def.localPoints = someSamples();
  const BoundaryId a = world->addBoundary(def);
  const BoundaryId b = world->addBoundary(def);
  EXPECT_FALSE(a.isNull());
  EXPECT_FALSE(b.isNull());
  EXPECT_NE(a, b);
  EXPECT_TRUE(world->load(a).has_value());
  EXPECT_EQ(world->boundaryPositions(a).size(), def.localPoints.size());
  EXPECT_EQ(world->boundaryParticleCount(), 2 * def.localPoints.size());
  EXPECT_TRUE(BoundaryId{}.isNull());
}

TEST(BoundaryHandles, BecomeStaleWhenRemoved) {
  auto world = createWorld(validDef());
  ASSERT_TRUE(world);
  BoundaryDef def;
  def.localPoints = someSamples();
  def.motion = BoundaryMotion::Rigid;
  const BoundaryId id = world->addBoundary(def);
  ASSERT_TRUE(world->setRigidState(id, RigidState{}));
  EXPECT_TRUE(world->removeBoundary(id));
  EXPECT_EQ(world->load(id), std::nullopt);
  EXPECT_FALSE(world->setRigidState(id, RigidState{}));
  EXPECT_TRUE(world->boundaryPositions(id).empty());
  EXPECT_FALSE(world->removeBoundary(id)) << "a second remove must be refused";
  EXPECT_EQ(world->boundaryParticleCount(), 0u);
}

TEST(BoundaryHandles, StayStaleWhenTheirSlotIsReused) {
  auto world = createWorld(validDef());
  ASSERT_TRUE(world);
  BoundaryDef def;
  def.localPoints = someSamples();
  def.motion = BoundaryMotion::Rigid;
  const BoundaryId old = world->addBoundary(def);
  ASSERT_TRUE(world->removeBoundary(old));
  const BoundaryId reused = world->addBoundary(def);
  EXPECT_EQ(reused.index, old.index) << "the test expects the free slot to be reused";
  EXPECT_NE(reused.generation, old.generation);
  EXPECT_NE(reused, old);
  EXPECT_EQ(world->load(old), std::nullopt);
  EXPECT_FALSE(world->setRigidState(old, RigidState{}));
  EXPECT_FALSE(world->removeBoundary(old));
  EXPECT_TRUE(world->load(reused).has_value())
      << "removing through the old handle must not touch the new set";
  EXPECT_TRUE(world->setRigidState(reused, RigidState{}));
}

TEST(BoundaryHandles, AreRefusedWhenNullOrOutOfRange) {
  auto world = createWorld(validDef());
  ASSERT_TRUE(world);
  EXPECT_EQ(world->load(BoundaryId{}), std::nullopt);
  EXPECT_FALSE(world->removeBoundary(BoundaryId{}));
  EXPECT_EQ(world->load(BoundaryId{7, 1}), std::nullopt);
  EXPECT_FALSE(world->setRigidState(BoundaryId{7, 1}, RigidState{}));
}

TEST(BoundaryHandles, RefuseRigidStateWhenTheSetIsStatic) {
  auto world = createWorld(validDef());
  ASSERT_TRUE(world);
  BoundaryDef def;
  def.localPoints = someSamples();
  const BoundaryId id = world->addBoundary(def);
  EXPECT_FALSE(world->setRigidState(id, RigidState{}));
}

// A small tank at rest, a few steps in: enough to cross a reordering.
std::unique_ptr<FluidWorld> smallTank(int reorderInterval) {
  FluidDef def = validDef();
  def.reorderInterval = reorderInterval;
  auto world = createWorld(def);
  if (!world) return world;
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.12), Real(0.2), Real(0.06))};
  world->addBlock(inner.lo, Vec3(inner.hi.x(), Real(0.1), inner.hi.z()));
  test::addContainer(*world, inner, kAllFaces & ~kFaceYMax);
  return world;
}

TEST(Reordering, KeepsEveryIdOnceWhenParticlesAreReordered) {
  auto world = smallTank(32);
  ASSERT_TRUE(world);
  const std::size_t n = world->particleCount();
  std::vector<std::uint32_t> identity(n);
  std::iota(identity.begin(), identity.end(), 0u);
  EXPECT_TRUE(std::ranges::equal(world->ids(), identity)) << "ids are creation indices";
  for (int k = 0; k < 40; ++k) world->step({.threads = 1});
  std::vector<std::uint32_t> ids(world->ids().begin(), world->ids().end());
  EXPECT_NE(ids, identity) << "40 steps cross two reorderings (steps 0 and 32); the lattice's "
                              "x-fastest order is not a Z-curve, so the order must change";
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, identity);
}

TEST(Reordering, LeavesTrajectoriesByIdUnchangedWhenOnOrOff) {
  // Reordering changes only the order in which neighbour sums are added, so
  // each particle (found by id) follows the same path up to float rounding:
  // ~1e-7 relative per step, far below 1e-4 r after 40 quiet steps.
  constexpr Real kPathTol = Real(1e-4) * kRadius;  // rounding of reordered sums, not physics
  auto reordered = smallTank(32);
  auto fixed = smallTank(0);
  ASSERT_TRUE(reordered && fixed);
  for (int k = 0; k < 40; ++k) {
    reordered->step({.threads = 1});
    fixed->step({.threads = 1});
  }
  // A vector, not views::iota: clang 14 cannot use libstdc++ 12's iota_view.
  std::vector<std::uint32_t> identity(fixed->particleCount());
  std::iota(identity.begin(), identity.end(), 0u);
  ASSERT_TRUE(std::ranges::equal(fixed->ids(), identity));
  Real worst = 0;
  for (std::size_t i = 0; i < reordered->particleCount(); ++i) {
    const std::uint32_t id = reordered->ids()[i];
    worst = std::max(worst, (reordered->positions()[i] - fixed->positions()[id]).norm());
  }
  EXPECT_LT(worst, kPathTol) << "largest difference of a particle's position, m";
  EXPECT_EQ(reordered->time(), fixed->time());
}

TEST(ComputeDensities, MatchesBruteForceSumsWhenCalledAfterParticlesMoved) {
  // fluid_world.h: computeDensities recomputes densities for the current
  // positions. Truth, written out (Akinci et al. 2012, eq. 6):
  //   ρ_i = m Σ_j W_ij (j over all fluid particles, i included)
  //       + Σ_b ρ0 V_b W_ib, V_b = 1/Σ_k W_bk over the wall samples.
  // After steps the particles have moved off the lattice, and the densities
  // the last step stored belong to the positions before its integration.
  constexpr double kSumRelTol = 1e-5;  // float sums of ~60 positive terms: n ε ≈ 7e-6
  auto world = smallTank(32);
  ASSERT_TRUE(world);
  for (int k = 0; k < 20; ++k) world->step({.threads = 1});
  world->computeDensities(2);
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.12), Real(0.2), Real(0.06))};
  const std::vector<Vec3> samples = sampleContainerWalls(inner, kRadius, kAllFaces & ~kFaceYMax);
  const std::vector<Real> volume =
      akinciVolumes(samples, world->def().kernel, world->supportRadius(), Parallel());
  const CubicSplineKernel K(world->supportRadius());
  const auto x = world->positions();
  const double m = world->particleMass(), rho0 = world->def().restDensity;
  std::size_t wrong = 0;
  double worst = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    double rho = 0;
    for (const Vec3& xj : x) rho += m * double(K.W((x[i] - xj).norm()));
    for (std::size_t b = 0; b < samples.size(); ++b)
      rho += rho0 * double(volume[b]) * double(K.W((x[i] - samples[b]).norm()));
    const double diff = std::abs(double(world->densities()[i]) - rho);
    worst = std::max(worst, diff / rho);
    if (diff > kSumRelTol * rho) ++wrong;
  }
  EXPECT_EQ(wrong, 0u) << wrong << " of " << x.size() << " densities differ; worst by " << worst
                       << " relative";
}

// A droplet thrown out of the domain falls on outside it, faster and
// faster; it must not set the step of the water left inside (a tank that
// threw one particle over its rim slowed to 0.36 ms steps within 3 s).
// Truth: the CFL bound of the water inside, cfl 2r / v_max, against the
// same world without the stray.
TEST(Stepping, LeavesAParticleOutsideTheDomainOutOfTheCflStep) {
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.12), Real(0.2), Real(0.06))};
  FluidDef def = validDef();
  def.domain = inner.inflated(2 * def.particleRadius);
  auto tank = [&] {
    auto world = createWorld(def);
    if (!world) return world;
    world->addBlock(inner.lo, Vec3(inner.hi.x(), Real(0.1), inner.hi.z()));
    test::addContainer(*world, inner, kAllFaces & ~kFaceYMax);
    return world;
  };
  auto withStray = tank(), without = tank();
  ASSERT_TRUE(withStray && without);
  const Aabb domain = *def.domain;
  const Vec3 outside(domain.hi.x() + Real(1), domain.lo.y() - Real(1), domain.lo.z());
  const std::vector<Vec3> stray{outside}, fast{Vec3(0, Real(-50), 0)};
  withStray->addParticles(stray, fast);
  for (int k = 0; k < 3; ++k) {
    (void)withStray->step({.threads = 1});
    (void)without->step({.threads = 1});
  }
  EXPECT_EQ(withStray->nextTimeStep(), without->nextTimeStep())
      << "a 50 m/s stray outside the domain would give cfl 2r / 50 = "
      << double(withStray->def().cfl) * 2 * double(withStray->def().particleRadius) / 50 << " s";
  EXPECT_GT(withStray->nextTimeStep(),
            10 * double(withStray->def().cfl) * 2 * double(withStray->def().particleRadius) / 50);
}

// The same without a domain (a game's tank): a drop that has fallen past
// every wall along gravity, and falls on, can meet nothing again and must
// not set the step by its fall; a drop falling towards the water still
// does, and fallen drops moving apart set it by their relative speed. Truth: the
// CFL bound cfl 2r / v of the water inside, against the same world without
// the drop, and of the drop's 50 m/s where it can still land.
TEST(Stepping, LeavesADropThatFellPastEveryWallOutOfTheCflStep) {
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.12), Real(0.2), Real(0.06))};
  const FluidDef def = validDef();
  ASSERT_FALSE(def.domain);
  auto tank = [&](const std::vector<Vec3>& x, const std::vector<Vec3>& v) {
    auto world = createWorld(def);
    if (!world) return world;
    world->addBlock(inner.lo, Vec3(inner.hi.x(), Real(0.1), inner.hi.z()));
    test::addContainer(*world, inner, kAllFaces & ~kFaceYMax);
    if (!x.empty()) world->addParticles(x, v);
    return world;
  };
  const std::vector<Vec3> down{Vec3(0, Real(-50), 0)};
  auto fallen = tank({Vec3(Real(0.06), Real(-1), Real(0.03))}, down);
  auto falling = tank({Vec3(Real(0.06), Real(3), Real(0.03))}, down);
  auto without = tank({}, {});
  ASSERT_TRUE(fallen && falling && without);
  for (int k = 0; k < 3; ++k) {
    (void)fallen->step({.threads = 1});
    (void)falling->step({.threads = 1});
    (void)without->step({.threads = 1});
  }
  EXPECT_EQ(fallen->nextTimeStep(), without->nextTimeStep());
  const double dropCfl = double(def.cfl) * 2 * double(def.particleRadius) / 50;
  EXPECT_LT(falling->nextTimeStep(), 1.01 * dropCfl) << "the drop above the water sets the step";
  // Two fallen drops 10 m/s apart still set the step by that: truth
  // cfl 2r / 5, each 5 m/s from their mean.
  auto pair = tank({Vec3(Real(0.05), Real(-1), Real(0.03)), Vec3(Real(0.07), Real(-1), Real(0.03))},
                   {Vec3(0, Real(-45), 0), Vec3(0, Real(-55), 0)});
  ASSERT_TRUE(pair);
  const double pairCfl = double(def.cfl) * 2 * double(def.particleRadius) / 5;
  EXPECT_NEAR(pair->nextTimeStep(), pairCfl, 1e-3 * pairCfl);
}

// Water that fell far past every wall (through a leak, over an edge) falls
// on for ever; the neighbour grid must not span it, or one stray grows the
// search without bound (and past 2^24 cells the grid widens its cells).
// Truth: the water in the tank can never meet the stray, so how far it
// fell cannot matter: with the stray 1000 km down the water evolves, to the
// bit, as with the stray 10 m down (the grid's cells are fixed in space),
// reordering included; and the stray, which meets nothing, falls freely,
// v = v0 + g t.
TEST(Stepping, LeavesWaterThatFellFarPastEveryWallOutOfTheSearch) {
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.12), Real(0.2), Real(0.06))};
  FluidDef def = validDef();
  def.reorderInterval = 2;
  auto tank = [&](Real strayY) {
    auto world = createWorld(def);
    if (!world) return world;
    world->addBlock(inner.lo, Vec3(inner.hi.x(), Real(0.1), inner.hi.z()));
    test::addContainer(*world, inner, kAllFaces & ~kFaceYMax);
    const std::vector<Vec3> x{Vec3(Real(0.06), strayY, Real(0.03))}, v{Vec3(0, Real(-100), 0)};
    world->addParticles(x, v);
    return world;
  };
  // 1000 km at cells of 4r: 10^8 cells along y alone.
  auto far = tank(Real(-1e6)), near = tank(Real(-10));
  ASSERT_TRUE(far && near);
  const std::size_t n = near->particleCount();
  double t = 0;
  for (int k = 0; k < 12; ++k) {
    t += far->step({.threads = 2}).dt;
    (void)near->step({.threads = 2});
  }
  ASSERT_EQ(far->time(), near->time());
  const std::uint32_t strayId = std::uint32_t(n - 1);  // the last id given
  std::size_t differ = 0, at = n;
  for (std::size_t i = 0; i < n; ++i) {
    if (far->ids()[i] == strayId) at = i;
    if (far->ids()[i] != near->ids()[i])
      ++differ;
    else if (far->ids()[i] != strayId)
      differ += far->positions()[i] != near->positions()[i];
  }
  EXPECT_EQ(differ, 0u) << "of " << n - 1 << " water particles";
  ASSERT_LT(at, n);
  const Vec3 v = far->velocities()[at];
  EXPECT_NEAR(double(v.y()), -100 + double(def.gravity.y()) * t, 1e-5 * 100);
  EXPECT_EQ(double(v.x()), 0);
  EXPECT_EQ(double(v.z()), 0);
}

// FluidWorld::memory lists the arrays the fluid holds; the allocator counts
// what it handed out. Truth: the allocator's own count of the bytes in use
// (glibc's mallinfo2, main arena: one thread, so every allocation is made
// there) grows, from before the world is made to after three steps, by the
// listed arrays and the few objects that hold them: within 5%, never less
// than the list (capacities are what was asked for).
// Whether AddressSanitizer's allocator stands in for glibc's (mallinfo2 then
// counts nothing).
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitizedAllocator = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kSanitizedAllocator = true;
#else
constexpr bool kSanitizedAllocator = false;
#endif
#else
constexpr bool kSanitizedAllocator = false;
#endif

TEST(Memory, ListsWhatTheAllocatorHandedOutForTheFluid) {
  if (kSanitizedAllocator)
    GTEST_SKIP() << "AddressSanitizer's allocator stands in for glibc's: mallinfo2 counts nothing";
  const auto heap = [] {
    const struct mallinfo2 m = mallinfo2();
    return double(m.uordblks + m.hblkhd);
  };
  const double before = heap();
  {
    FluidDef def = validDef();
    def.solver = "dfsph";
    auto world = createWorld(def);
    ASSERT_TRUE(world);
    const Aabb inner{Vec3::Zero(), Vec3(Real(0.4), Real(0.4), Real(0.2))};
    world->addBlock(inner.lo, Vec3(inner.hi.x(), Real(0.2), inner.hi.z()));
    test::addContainer(*world, inner, kAllFaces & ~kFaceYMax);
    for (int k = 0; k < 3; ++k) (void)world->step({.threads = 1});
    const double grown = heap() - before;
    double listed = 0, particles = 0;
    for (const MemoryItem& item : world->memory()) {
      listed += double(item.bytes);
      if (item.scale == MemoryScale::Particle) particles += double(item.bytes);
    }
    std::printf(
        "[ measured ] %zu particles: heap grew %.0f B, listed %.0f B (%.4f), %.0f B a "
        "particle of which %.0f per-particle arrays\n",
        world->particleCount(), grown, listed, listed / grown,
        listed / double(world->particleCount()), particles / double(world->particleCount()));
    ASSERT_GT(world->particleCount(), 1000u);
    EXPECT_LE(listed, grown);
    EXPECT_GE(listed, 0.95 * grown);
  }
}

TEST(Particles, RemovesExactlyThoseInABoxAndKeepsTheOthersOrderAndIds) {
  // Truth: counted by hand over the same positions.
  auto world = createWorld(validDef());
  ASSERT_TRUE(world);
  world->addBlock(Vec3::Zero(), Vec3(Real(0.2), Real(0.2), Real(0.2)));
  const Aabb box{Vec3(Real(0.05), 0, 0), Vec3(Real(0.1), Real(0.2), Real(0.2))};
  std::vector<std::uint32_t> keptIds;
  std::vector<Vec3> keptAt;
  for (std::size_t i = 0; i < world->particleCount(); ++i)
    if (!box.contains(world->positions()[i])) {
      keptIds.push_back(world->ids()[i]);
      keptAt.push_back(world->positions()[i]);
    }
  const std::size_t before = world->particleCount();
  const std::size_t removed = world->removeParticlesIn(box);
  ASSERT_GT(removed, 0u);
  EXPECT_EQ(removed, before - keptIds.size());
  ASSERT_EQ(world->particleCount(), keptIds.size());
  EXPECT_TRUE(std::equal(keptIds.begin(), keptIds.end(), world->ids().begin()));
  EXPECT_TRUE(std::equal(keptAt.begin(), keptAt.end(), world->positions().begin()));
  EXPECT_EQ(world->removeParticlesIn(box), 0u);
  const StepStats stats = world->step({.threads = 1});
  EXPECT_FALSE(stats.flags & kStepNonFinite);
}

TEST(Stepping, AdvancesTimeByTheReportedStepWhenAdaptive) {
  auto world = smallTank(32);
  ASSERT_TRUE(world);
  double t = 0;
  for (int k = 0; k < 10; ++k) {
    const double next = world->nextTimeStep();
    const StepStats stats = world->step({.threads = 1});
    EXPECT_EQ(stats.flags, kStepOk);
    EXPECT_GT(stats.dt, 0);
    if (k > 0) {
      EXPECT_EQ(stats.dt, next) << "step " << k << " took another dt than announced";
    }
    t += stats.dt;
  }
  EXPECT_DOUBLE_EQ(world->time(), t);
  EXPECT_EQ(world->steps(), 10u);
}

TEST(Stepping, TakesNoLongerStepThanDtLimitWhenGiven) {
  auto world = smallTank(32);
  ASSERT_TRUE(world);
  world->step({.threads = 1});
  const double limit = world->nextTimeStep() / 3;
  const StepStats stats = world->step({.dtLimit = limit, .threads = 1});
  EXPECT_EQ(stats.dt, limit);
}

}  // namespace
}  // namespace flotsam

namespace flotsam {
namespace {

TEST(Confinement, PutsAnEscapedCentreBackOnTheFaceAndStopsItsOutwardMotion) {
  // One free particle (no neighbours, no gravity) flying out through x = 0
  // and up through an open top: the x face puts it back and removes only the
  // outward velocity; the open side (+inf) lets it go.
  FluidDef def;
  def.particleRadius = Real(0.01);
  def.gravity = Vec3::Zero();
  def.viscosity = 0;
  def.fixedDt = Real(0.01);
  def.confinement = Aabb{Vec3(0, 0, 0), Vec3(1, std::numeric_limits<Real>::infinity(), 1)};
  auto world = test::createWorld(def);
  const Vec3 x0(Real(0.005), Real(0.5), Real(0.5));
  const Vec3 v0(Real(-1), Real(2), Real(0.25));
  world->addParticles(std::span(&x0, 1), std::span(&v0, 1));
  const StepStats stats = world->step({});
  EXPECT_EQ(stats.rescuedParticles, 1u);
  const Vec3 x = world->positions()[0];
  const Vec3 v = world->velocities()[0];
  EXPECT_EQ(x.x(), 0);                             // back on the face
  EXPECT_EQ(v.x(), 0);                             // no motion into the wall
  EXPECT_FLOAT_EQ(x.y(), Real(0.5) + Real(0.02));  // tangential motion kept
  EXPECT_EQ(v.y(), v0.y());
  EXPECT_EQ(v.z(), v0.z());
  EXPECT_EQ(world->step({}).rescuedParticles, 0u);  // moving along the face: inside
}

// The pressure averages' truth: Σ p dt and Σ dt of each particle id over
// `steps` steps, taken from pressures() after each one.
struct PressureSums {
  std::vector<double> sum, time;
  void step(FluidWorld& world, int steps) {
    for (int k = 0; k < steps; ++k) {
      const StepStats stats = world.step({});
      const auto p = world.pressures();
      const auto ids = world.ids();
      for (std::size_t i = 0; i < ids.size(); ++i) {
        if (ids[i] >= sum.size()) {
          sum.resize(ids[i] + 1, 0);
          time.resize(ids[i] + 1, 0);
        }
        sum[ids[i]] += stats.dt * double(p[i]);
        time[ids[i]] += stats.dt;
      }
    }
  }
  // The largest difference of averagedPressures() from these means, and the
  // largest mean (at least 1 Pa).
  std::pair<double, double> worstAndLargest(const FluidWorld& world) const {
    const std::vector<Real> mean = world.averagedPressures();
    const auto ids = world.ids();
    EXPECT_EQ(mean.size(), ids.size());
    double worst = 0, largest = 1;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const double expected = sum[ids[i]] / time[ids[i]];
      worst = std::max(worst, std::abs(double(mean[i]) - expected));
      largest = std::max(largest, std::abs(expected));
    }
    return {worst, largest};
  }
};

// FluidWorld::startPressureAverage: each particle's averaged pressure is
// Σ p dt / Σ dt over the steps since the start, the particle followed
// through the reordering the steps do; a start again forgets what came
// before. Truth: the same sums taken here from pressures() after every step,
// by particle id. A block collapsing in a tank, so that the pressures change.
TEST(PressureAverage, IsEachParticlesPressureOverItsStepsSinceTheStart) {
  FluidDef def;
  def.particleRadius = Real(0.02);
  auto world = createWorld(def);
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.6), Real(0.4), Real(0.2))};
  test::addContainer(*world, inner, kAllFaces);
  world->addBlock(Vec3::Zero(), Vec3(Real(0.2), Real(0.3), Real(0.2)));
  // Before the first start the averages are the last step's pressures.
  for (int k = 0; k < 10; ++k) (void)world->step({});
  const std::vector<Real> before = world->averagedPressures();
  EXPECT_TRUE(std::ranges::equal(before, world->pressures()));
  world->startPressureAverage();
  PressureSums sums;
  sums.step(*world, 25);
  const auto [worst, scale] = sums.worstAndLargest(*world);
  ASSERT_GT(scale, 100);  // pressures of a 0.3 m column, Pa
  // float sums of 25 terms: a few ulps of the largest.
  EXPECT_LT(worst, 1e-5 * scale) << "largest mean " << scale << " Pa";
  // Started again: one step's average is that step's pressure.
  world->startPressureAverage();
  (void)world->step({});
  const std::vector<Real> one = world->averagedPressures();
  const auto p = world->pressures();
  for (std::size_t i = 0; i < p.size(); ++i) ASSERT_NEAR(one[i], p[i], 1e-6 * scale) << i;
  // A restore starts it anew: no step since, so the restored pressures.
  const auto saved = world->save();
  for (int k = 0; k < 3; ++k) (void)world->step({});
  ASSERT_TRUE(world->restore(saved));
  EXPECT_TRUE(std::ranges::equal(world->averagedPressures(), world->pressures()));
}

// The same through an emitter and a drain: a particle emitted after the
// start averages over its own steps, a drained one leaves with its sums.
// Truth: the sums here by id.
TEST(PressureAverage, FollowsEmittedAndDrainedParticles) {
  auto world = test::jetAndDrainWorld(test::withJetAndDrain(FluidDef{}));
  ASSERT_TRUE(world);
  for (int k = 0; k < 10; ++k) (void)world->step({});
  world->startPressureAverage();
  PressureSums sums;
  sums.step(*world, 40);
  ASSERT_GT(world->emittedParticles(), 0u);
  ASSERT_GT(world->drainedParticles(), 0u);
  const auto [worst, scale] = sums.worstAndLargest(*world);
  EXPECT_LT(worst, 1e-5 * scale) << "largest mean " << scale << " Pa";
}

}  // namespace
}  // namespace flotsam
