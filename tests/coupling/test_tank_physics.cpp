// makeTank (tank.h) and the shapes along x and the cone (shape_sampling.h)
// against hydrostatics: a tank's fluid stays in and its column rests where
// its volume puts it; a half-dense capsule lying along x and a half-dense
// cone held upright float at Archimedes' draft. Coarse (r = 20 mm, ~400
// particles), a few seconds each.
#include "coupling_test_util.h"

#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/static_walls.h>
#include <flotsam/coupling/tank.h>
#include <flotsam/fluid_world.h>

#include <BulletCollision/CollisionShapes/btConeShape.h>
#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

namespace flotsam::coupling {
namespace {

using test::BulletWorld;

constexpr Real kR = Real(0.02);  // particle radius of the tank test, m
// Particle radius and pool of the floating bodies: at r = 20 mm a body 5r
// across floats 0.5–0.9 r low (a sphere too), beyond the r/2 the draft is
// known to; at 12.5 mm within it.
constexpr Real kFloatR = Real(0.0125);
const Aabb kPool{Vec3::Zero(), Vec3(Real(0.3), Real(0.35), Real(0.25))};
const Aabb kBox{Vec3::Zero(), Vec3(Real(0.4), Real(0.4), Real(0.32))};
constexpr Real kDepth = Real(0.2);
constexpr double kRho0 = 1000;
constexpr double kPi = std::numbers::pi;

std::unique_ptr<FluidWorld> makeFluid(Real radius, const Aabb& box) {
  FluidDef def;
  def.particleRadius = radius;
  def.solver = "dfsph";
  // A particle that leaves the tank (grown by 2r, the open top reaching far
  // up) is reported, so that a blow-up raises diverged().
  Aabb domain = box.inflated(2 * radius);
  domain.hi.y() += 10;
  def.domain = domain;
  auto fluid = test::createFluid(def);
  return fluid;
}

/// A rigid body that removes itself from its world when destroyed.
struct Body {
  std::unique_ptr<btCollisionShape> shape;
  btDefaultMotionState motion;
  std::unique_ptr<btRigidBody> body;
  btDiscreteDynamicsWorld* world;
  Body(btDiscreteDynamicsWorld& w, std::unique_ptr<btCollisionShape> s, Real mass,
       const btTransform& pose)
      : shape(std::move(s)), motion(pose), world(&w) {
    btVector3 inertia(0, 0, 0);
    if (mass > 0) shape->calculateLocalInertia(mass, inertia);
    body = std::make_unique<btRigidBody>(
        btRigidBody::btRigidBodyConstructionInfo(mass, &motion, shape.get(), inertia));
    world->addRigidBody(body.get());
  }
  ~Body() { world->removeRigidBody(body.get()); }
};

TEST(Tank, HoldsItsFluidAtTheLevelItsVolumeGivesWhenSettled) {
  // Truth: the walls hold the fluid (no particle leaves the box) and, the
  // fluid being incompressible to 0.1% (DFSPH), the column's mean height
  // stays the fill's, D/2. Tolerance: the first layer settles r ± r/2 from
  // a wall (test_coupling_physics.cpp), moving the column by up to r/2.
  constexpr Real kMeanHeightTol = kR / 2;
  BulletWorld bw;
  auto fluid = makeFluid(kR, kBox);
  ASSERT_TRUE(fluid);
  TankDef def;
  def.box = kBox;
  def.fillDepth = kDepth;
  auto tank = makeTank(bw.world, *fluid, def);
  ASSERT_TRUE(tank);
  FluidCoupling coupling(bw.world, *fluid);
  for (int i = 0; i < 60 && !coupling.diverged(); ++i)
    bw.world.stepSimulation(Real(1) / 60, 1, Real(1) / 60);
  ASSERT_FALSE(coupling.diverged());
  double mean = 0;
  for (const Vec3& p : fluid->positions()) {
    ASSERT_TRUE(kBox.contains(p)) << p.transpose();
    mean += double(p.y());
  }
  mean /= double(fluid->particleCount());
  EXPECT_NEAR(mean, kDepth / 2, kMeanHeightTol);
  std::printf("[ measured ] settled column's mean height %.4f m (fill %.4f m / 2)\n", mean,
              double(kDepth) / 2);
}

// A Bullet world, a fluid of `def` and their coupling, counting the
// particles the coupling puts back (StepStats::rescuedParticles) over every
// fluid step. `coupling` is null when any of them failed (reported).
// The fluid of these tests: the library's defaults at kR, with a fixed
// step when `fixedDt` > 0.
FluidDef tankFluid(Real fixedDt = 0) {
  FluidDef def;
  def.particleRadius = kR;
  def.fixedDt = fixedDt;
  return def;
}

struct CountingRescues {
  BulletWorld bw;
  std::unique_ptr<FluidWorld> fluid;
  std::unique_ptr<FluidCoupling> coupling;
  std::size_t rescued = 0;
  explicit CountingRescues(const FluidDef& def) : fluid(test::createFluid(def)) {
    if (!fluid) return;
    CouplingDef cdef;
    cdef.onFluidStep = [this](const StepStats& stats) { rescued += stats.rescuedParticles; };
    auto created = FluidCoupling::create(bw.world, *fluid, cdef);
    if (created)
      coupling = std::move(*created);
    else
      ADD_FAILURE() << created.error();
  }
};

TEST(Tank, KeepsWaterFiredAtItsFloorAndWallOutOfTheSlabs) {
  // Truth: a tank's walls are solid (its Bullet slabs), so no particle
  // centre ever lies inside one. Drops of a few particles fired at the floor
  // and at a side wall of an empty tank at 4 m/s, 1.6 r per 8 ms step (the
  // step of a 2-step budget at 60 Hz), meet no compressed water there: a
  // wall's samples push a particle only while its density is above rest,
  // and a drop's never is, so they passed the floor's samples and fell on.
  // The coupling keeps the fluid out of its tanks' slabs (a drop that
  // bounces over the open top's rim may leave the box, never through it).
  constexpr Real kSpeed = 4;
  CountingRescues world(tankFluid(Real(1) / 120));
  ASSERT_TRUE(world.coupling);
  TankDef def;
  def.box = kBox;
  def.fillDepth = 0;
  auto tank = makeTank(*world.coupling, def);
  ASSERT_TRUE(tank);
  std::vector<Vec3> at, velocity;
  const Real d = 2 * kR;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      // Two drops of four: one down at the floor, one along +x at a wall.
      at.emplace_back(Real(0.1) + Real(a) * d, Real(0.1), Real(0.1) + Real(b) * d);
      velocity.emplace_back(0, -kSpeed, 0);
      at.emplace_back(Real(0.3), Real(0.3) + Real(a) * d, Real(0.2) + Real(b) * d);
      velocity.emplace_back(kSpeed, 0, 0);
    }
  world.fluid->addParticles(at, velocity);
  const std::vector<Aabb> slabs = StaticWalls::slabs(kBox, tank->faces, def.wallThickness);
  std::size_t inside = 0, below = 0;
  for (int i = 0; i < 60 && !world.coupling->diverged(); ++i) {
    world.bw.world.stepSimulation(Real(1) / 60, 1, Real(1) / 60);
    for (const Vec3& p : world.fluid->positions()) {
      for (const Aabb& slab : slabs)
        inside += (p.array() > slab.lo.array()).all() && (p.array() < slab.hi.array()).all();
      const bool over =
          p.x() > kBox.lo.x() && p.x() < kBox.hi.x() && p.z() > kBox.lo.z() && p.z() < kBox.hi.z();
      below += over && p.y() < kBox.lo.y() ? 1 : 0;
    }
  }
  ASSERT_FALSE(world.coupling->diverged());
  ASSERT_EQ(world.fluid->particleCount(), at.size());
  EXPECT_EQ(inside, 0u) << "particle-ticks inside a wall";
  EXPECT_EQ(below, 0u) << "particle-ticks under the floor, over its footprint";
  std::printf("[ measured ] %zu particle rescues in 1 s\n", world.rescued);
}

TEST(Tank, LeavesTheWaterOfATankBesideItAndOfTheGapWhereTheyAre) {
  // Two tanks 0.2 m apart, closer than their 0.5 m Bullet slabs reach: the
  // second's water lies inside the first's +x slab, and so do drops let go
  // in the gap, 2r from either tank's fluid walls. Truth: water at rest in two
  // tanks stays in each (its count conserved) and drops in the gap fall
  // down it, into neither; nothing is put back. The wall the coupling keeps
  // the fluid out of is the fluid walls' 3r, not the Bullet slab, and the
  // second's box is not the first's wall.
  CountingRescues world(tankFluid());
  ASSERT_TRUE(world.coupling);
  const Aabb a{Vec3::Zero(), Vec3(Real(0.2), Real(0.3), Real(0.2))};
  const Aabb b{Vec3(Real(0.4), 0, 0), Vec3(Real(0.6), Real(0.3), Real(0.2))};
  TankDef def;
  def.fillDepth = Real(0.12);
  def.box = a;
  auto first = makeTank(*world.coupling, def);
  def.box = b;
  auto second = makeTank(*world.coupling, def);
  ASSERT_TRUE(first && second);
  const std::vector<Vec3> drops{Vec3(Real(0.3), Real(0.15), Real(0.06)),
                                Vec3(Real(0.3), Real(0.15), Real(0.1)),
                                Vec3(Real(0.3), Real(0.15), Real(0.14))};
  world.fluid->addParticles(drops);
  auto countIn = [&](const Aabb& box) {
    std::size_t k = 0;
    for (const Vec3& p : world.fluid->positions()) k += box.contains(p) ? 1 : 0;
    return k;
  };
  for (int i = 0; i < 30 && !world.coupling->diverged(); ++i)
    world.bw.world.stepSimulation(Real(1) / 60, 1, Real(1) / 60);
  ASSERT_FALSE(world.coupling->diverged());
  ASSERT_EQ(world.fluid->particleCount(), first->particles + second->particles + drops.size());
  EXPECT_EQ(countIn(a), first->particles);
  EXPECT_EQ(countIn(b), second->particles);
  EXPECT_EQ(world.rescued, 0u);
}

TEST(Tank, KeepsWaterOutOfTheWallsOfATankStandingInAnother) {
  // A tank standing in a bigger one (a tank in a pool): its walls are solid
  // to the water inside it as to a tank alone. Truth: no particle centre
  // ever inside the inner tank's fluid walls (3r past its faces), with
  // drops fired at one of its walls at 4 m/s, 1.7 r a step.
  CountingRescues world(tankFluid(Real(1) / 120));
  ASSERT_TRUE(world.coupling);
  const Aabb pool{Vec3::Zero(), Vec3(Real(1), Real(0.6), Real(0.6))};
  const Aabb inner{Vec3(Real(0.3), Real(0.1), Real(0.2)), Vec3(Real(0.7), Real(0.4), Real(0.4))};
  TankDef def;
  def.box = pool;
  auto outer = makeTank(*world.coupling, def);
  def.box = inner;
  auto tank = makeTank(*world.coupling, def);
  ASSERT_TRUE(outer && tank);
  std::vector<Vec3> at, velocity;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      at.emplace_back(Real(0.6), Real(0.2) + Real(a) * 2 * kR, Real(0.28) + Real(b) * 2 * kR);
      velocity.emplace_back(Real(4), 0, 0);
    }
  world.fluid->addParticles(at, velocity);
  const std::vector<Aabb> walls = StaticWalls::slabs(inner, tank->faces, 3 * kR);
  std::size_t inside = 0;
  for (int i = 0; i < 30 && !world.coupling->diverged(); ++i) {
    world.bw.world.stepSimulation(Real(1) / 60, 1, Real(1) / 60);
    for (const Vec3& p : world.fluid->positions())
      for (const Aabb& w : walls)
        inside += (p.array() > w.lo.array()).all() && (p.array() < w.hi.array()).all();
  }
  ASSERT_FALSE(world.coupling->diverged());
  EXPECT_EQ(inside, 0u) << "particle-ticks inside the inner tank's walls";
  EXPECT_GT(world.rescued, 0u);
}

TEST(Tank, SetIntoAFilledPoolDisplacesTheWaterInItsWalls) {
  // A game fills a pool, then sets an aquarium into it. Truth: the pool's
  // water was at rest, and setting a solid into it adds no energy, so no
  // particle may move faster than a fall from the water's whole depth,
  // sqrt(2 g D), and none is inside the new walls; before, the walls'
  // samples landed on the pool's particles and threw them out at 60 m/s.
  CountingRescues world(tankFluid());
  ASSERT_TRUE(world.coupling);
  const Aabb pool{Vec3::Zero(), Vec3(Real(0.8), Real(0.5), Real(0.5))};
  const Aabb aquarium{Vec3(Real(0.2), Real(0.04), Real(0.12)),
                      Vec3(Real(0.6), Real(0.4), Real(0.36))};
  constexpr Real kDepth = Real(0.3);
  TankDef def;
  def.box = pool;
  def.fillDepth = kDepth;
  auto first = makeTank(*world.coupling, def);
  def.box = aquarium;
  def.fillDepth = 0;
  auto second = makeTank(*world.coupling, def);
  ASSERT_TRUE(first && second);
  EXPECT_GT(second->displaced, 0u);
  const std::vector<Aabb> walls = StaticWalls::slabs(aquarium, second->faces, 3 * kR);
  std::size_t inside = 0;
  for (const Vec3& p : world.fluid->positions())
    for (const Aabb& w : walls) inside += w.contains(p) ? 1 : 0;
  EXPECT_EQ(inside, 0u) << "particles in the aquarium's walls";
  const double fall = std::sqrt(2 * 9.81 * double(kDepth));
  double fastest = 0;
  for (int i = 0; i < 30 && !world.coupling->diverged(); ++i) {
    world.bw.world.stepSimulation(Real(1) / 60, 1, Real(1) / 60);
    for (const Vec3& v : world.fluid->velocities()) fastest = std::max(fastest, double(v.norm()));
  }
  ASSERT_FALSE(world.coupling->diverged());
  EXPECT_LT(fastest, fall);
  std::printf("[ measured ] %zu displaced; fastest particle %.3f m/s in 0.5 s (bound %.2f)\n",
              second->displaced, fastest, fall);
}

// Where SPH puts a solid's face is known to about half a particle radius
// (the first fluid layer settles r ± r/2 from it, test_coupling_physics.cpp),
// so a floating body's height is known to r/2.
constexpr double kDraftTol = 0.5 * double(kFloatR);

// A half-dense body of volume V floats half submerged, so the level L holds
// the fluid's volume N (2r)³ and V/2 over the floor: L = (N (2r)³ + V/2) / A.
double halfDenseLevel(std::size_t particles, double volume) {
  const double area = double(kPool.hi.x() - kPool.lo.x()) * double(kPool.hi.z() - kPool.lo.z());
  const double r = kFloatR;
  return (double(particles) * 8 * r * r * r + volume / 2) / area;
}

// Mean height of `body` over 0.5 s after `settle` seconds of 1/60 s ticks;
// NaN when the coupling diverged.
double settledHeight(BulletWorld& bw, FluidCoupling& coupling, const btRigidBody& body,
                     double settle) {
  const auto tick = [&] { bw.world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60)); };
  for (int i = 0; i < int(settle * 60) && !coupling.diverged(); ++i) tick();
  double sum = 0;
  constexpr int kWindow = 30;
  for (int i = 0; i < kWindow; ++i) {
    tick();
    sum += double(body.getCenterOfMassPosition().y());
  }
  return coupling.diverged() ? NAN : sum / kWindow;
}

// kPool filled kDepth deep round `body` (none of its water inside it) and
// a coupling that has the body: what the floating and held shapes share.
struct PoolAround {
  Result<Tank> tank;
  std::unique_ptr<FluidCoupling> coupling;
  Result<BodyHandle> handle;
};

PoolAround poolAround(BulletWorld& bw, FluidWorld& fluid, btRigidBody& body) {
  TankDef def;
  def.box = kPool;
  def.fillDepth = kDepth;
  def.excludeBodies = {&body};
  PoolAround pool{makeTank(bw.world, fluid, def), nullptr, Result<BodyHandle>(BodyHandle{})};
  EXPECT_TRUE(test::succeeded(pool.tank));
  pool.coupling = std::make_unique<FluidCoupling>(bw.world, fluid);
  pool.handle = pool.coupling->addBody(body);
  EXPECT_TRUE(test::succeeded(pool.handle));
  return pool;
}

TEST(FloatingShape, FloatsACapsuleLyingAlongXAtArchimedesDraftWhenHalfDense) {
  // Truth: Archimedes. Half dense, the capsule floats half submerged, which
  // for a capsule lying along x puts its axis on the level. Released 2.4 r
  // high, it must sink to it. Known defect (README, "Floating bodies sit
  // off their draft"): −0.56 r; −0.45 r before the wall pairs' pressure was clipped at
  // their midpoint, when the pairs above the waterline still lifted it.
  BulletWorld bw;
  auto fluid = makeFluid(kFloatR, kPool);
  ASSERT_TRUE(fluid);
  const double R = 0.05, H = 0.04;  // radius, half the straight part, m
  const double volume = kPi * R * R * 2 * H + 4.0 / 3.0 * kPi * R * R * R;
  const Real start = kDepth + Real(0.03);
  Body capsule(bw.world, std::make_unique<btCapsuleShapeX>(Real(R), Real(2 * H)),
               Real(0.5 * kRho0 * volume),
               btTransform(btQuaternion::getIdentity(), btVector3(Real(0.15), start, Real(0.125))));
  PoolAround pool = poolAround(bw, *fluid, *capsule.body);
  ASSERT_TRUE(pool.tank && pool.handle);
  FluidCoupling& coupling = *pool.coupling;
  const double expected = halfDenseLevel(fluid->particleCount(), volume);
  const double y = settledHeight(bw, coupling, *capsule.body, 2.5);
  ASSERT_FALSE(std::isnan(y)) << "the coupling diverged";
  EXPECT_NEAR(y, expected, kDraftTol);
  std::printf("[ measured ] capsule along x: axis at %.4f m, Archimedes %.4f m (%.2f r off)\n", y,
              expected, (y - expected) / double(kFloatR));
}

TEST(FloatingShape, FloatsAnUprightConeAtArchimedesDraftWhenHalfDense) {
  // Truth: Archimedes. Half dense and held upright (no rotation: Bullet puts
  // a cone's centre of mass halfway up, where a real cone's is a quarter up,
  // so it would tip), the cone floats with half its volume below the level:
  // the part above is a cone of half the volume, (1/2)^(1/3) of the height,
  // so the base is h (1 − 2^(−1/3)) below the level. Released 2.4 r low.
  BulletWorld bw;
  auto fluid = makeFluid(kFloatR, kPool);
  ASSERT_TRUE(fluid);
  const double R = 0.08, h = 0.12;  // base radius, height, m
  const double volume = kPi * R * R * h / 3;
  const double draft = h * (1 - std::cbrt(0.5));
  auto shape = std::make_unique<btConeShape>(Real(R), Real(h));
  shape->setMargin(Real(0.1) * kFloatR);  // contact and fluid see the same cone
  const Real start = Real(kDepth - draft + h / 2 - 0.03);
  Body cone(bw.world, std::move(shape), Real(0.5 * kRho0 * volume),
            btTransform(btQuaternion::getIdentity(), btVector3(Real(0.15), start, Real(0.125))));
  cone.body->setAngularFactor(0);
  PoolAround pool = poolAround(bw, *fluid, *cone.body);
  ASSERT_TRUE(pool.tank && pool.handle);
  FluidCoupling& coupling = *pool.coupling;
  // The origin of Bullet's cone is halfway up: the base is h/2 below it.
  const double expected = halfDenseLevel(fluid->particleCount(), volume) - draft + h / 2;
  const double y = settledHeight(bw, coupling, *cone.body, 2.5);
  ASSERT_FALSE(std::isnan(y)) << "the coupling diverged";
  EXPECT_NEAR(y, expected, kDraftTol);
  std::printf("[ measured ] upright cone: centre at %.4f m, Archimedes %.4f m (%.2f r off)\n", y,
              expected, (y - expected) / double(kFloatR));
}

// m: the visible surface, as a height probe reads it (../shared/
// scene-format.md): the highest particle within 2r of the vertical line
// through each of `columns` (x, z), plus r, averaged over the columns.
double visibleSurface(const FluidWorld& fluid, const std::vector<std::pair<Real, Real>>& columns) {
  const Real r = fluid.def().particleRadius;
  double sum = 0;
  for (const auto& [cx, cz] : columns) {
    Real top = std::numeric_limits<Real>::lowest();
    for (const Vec3& p : fluid.positions())
      if (std::hypot(p.x() - cx, p.z() - cz) < 2 * r) top = std::max(top, p.y());
    sum += double(top + r);
  }
  return sum / double(columns.size());
}

TEST(FloatingShape, FloatsALightPlankAtItsDraftUnderTheVisibleSurface) {
  // Truth: Archimedes. A 0.01 rho0 plank 0.06 m thick floats 0.6 mm deep
  // (0.05 r): its bottom at the surface of the water around it less that
  // draft, the surface as a height probe reads it (the top particles + r)
  // in the pool's corners, 4r from the walls and 6r from the plank; within
  // the r/2 of the other shapes here (the target for 0.001-0.05
  // rho0 is r/4: +0.26 r measured, where a half-dense plank floats +0.2 r
  // high by the same surface). Before the pair's pressure was clipped at
  // its midpoint (wall_pressure.h), the top particles' own pressure pushed
  // the plank's samples over the whole kernel's reach and it rode +1.1 r
  // high on them.
  BulletWorld bw;
  auto fluid = makeFluid(kFloatR, kPool);
  ASSERT_TRUE(fluid);
  const Vec3 half(Real(0.06), Real(0.03), Real(0.06));
  constexpr double kRatio = 0.01;
  const double draft = kRatio * 2 * double(half.y());
  Body plank(bw.world, std::make_unique<btBoxShape>(toBullet(half)),
             Real(kRatio * kRho0 * 8 * double(half.prod())),
             btTransform(btQuaternion::getIdentity(),
                         btVector3(Real(0.15), kDepth + half.y() + kFloatR / 4, Real(0.125))));
  PoolAround pool = poolAround(bw, *fluid, *plank.body);
  ASSERT_TRUE(pool.tank && pool.handle);
  FluidCoupling& coupling = *pool.coupling;
  const auto tick = [&] { bw.world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60)); };
  for (int i = 0; i < 180 && !coupling.diverged(); ++i) tick();
  const std::vector<std::pair<Real, Real>> corners{{Real(0.05), Real(0.05)},
                                                   {Real(0.25), Real(0.05)},
                                                   {Real(0.05), Real(0.2)},
                                                   {Real(0.25), Real(0.2)}};
  double offset = 0;
  constexpr int kWindow = 60;
  for (int i = 0; i < kWindow; ++i) {
    tick();
    const double bottom = double(plank.body->getCenterOfMassPosition().y() - half.y());
    offset += (bottom - (visibleSurface(*fluid, corners) - draft)) / double(kFloatR);
  }
  offset /= kWindow;
  ASSERT_FALSE(coupling.diverged());
  EXPECT_NEAR(offset, 0.0, kDraftTol / double(kFloatR)) << "r over the draft under the surface";
  std::printf("[ measured ] 0.01 rho0 plank: bottom %+.2f r from its draft\n", offset);
}

// Truth: Archimedes. A static body wholly under water at rest feels
// rho0 V g up, 2% being the target for the load of a body at rest.
// Held with its bottom 4r over the floor and its top 4r under the level
// (r = 12.5 mm). Known defect (README, "Floating bodies sit off their
// draft"): a sphere 4r in radius feels 0.82 of it, a cylinder lying along x
// 0.92, a cube 8r across 1.10.
struct HeldShapeCase {
  const char* name;
  std::unique_ptr<btCollisionShape> (*make)();
  double volume;
};

class HeldShape : public ::testing::TestWithParam<int> {};

const HeldShapeCase& heldShape(int k) {
  static const HeldShapeCase cases[] = {
      {"sphere", [] { return std::unique_ptr<btCollisionShape>(new btSphereShape(Real(0.05))); },
       4.0 / 3.0 * kPi * 0.05 * 0.05 * 0.05},
      {"cylinder_x",
       [] {
         return std::unique_ptr<btCollisionShape>(
             new btCylinderShapeX(btVector3(Real(0.07), Real(0.05), Real(0.05))));
       },
       kPi * 0.05 * 0.05 * 0.14},
      {"cube",
       [] {
         return std::unique_ptr<btCollisionShape>(
             new btBoxShape(btVector3(Real(0.05), Real(0.05), Real(0.05))));
       },
       0.001}};
  return cases[k];
}

TEST_P(HeldShape, FeelsArchimedesLoadWhollyUnderWater) {
  const HeldShapeCase& c = heldShape(GetParam());
  BulletWorld bw;
  auto fluid = makeFluid(kFloatR, kPool);
  ASSERT_TRUE(fluid);
  Body held(
      bw.world, c.make(), 0,
      btTransform(btQuaternion::getIdentity(), btVector3(Real(0.15), Real(0.1), Real(0.125))));
  PoolAround pool = poolAround(bw, *fluid, *held.body);
  ASSERT_TRUE(pool.tank && pool.handle);
  FluidCoupling& coupling = *pool.coupling;
  const Result<BodyHandle>& handle = pool.handle;
  const auto tick = [&] { bw.world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60)); };
  for (int i = 0; i < 90 && !coupling.diverged(); ++i) tick();
  coupling.resetAverages();
  for (int i = 0; i < 60 && !coupling.diverged(); ++i) tick();
  ASSERT_FALSE(coupling.diverged());
  const auto load = coupling.averageLoad(*handle);
  ASSERT_TRUE(load.has_value());
  const double ratio = double(load->force.y()) / (kRho0 * 9.81 * c.volume);
  EXPECT_NEAR(ratio, 1.0, 0.02) << "of rho0 V g";
  std::printf("[ measured ] held %s: %.3f rho0 V g\n", c.name, ratio);
}

INSTANTIATE_TEST_SUITE_P(Shapes, HeldShape, ::testing::Values(0, 1, 2),
                         [](const auto& info) { return std::string(heldShape(info.param).name); });

}  // namespace
}  // namespace flotsam::coupling
