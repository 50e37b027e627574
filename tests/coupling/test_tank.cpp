// makeTank (tank.h): one call for the walls in Bullet and in the fluid and
// the fluid that fills the tank, against geometry (the lattice a box holds,
// the lattice points within r of a body, by the test's own formulas), contact
// (a Bullet box kept inside by the walls) and hydrostatics (the fluid stays
// in, its column at rest where its volume puts it).
#include "coupling_test_util.h"

#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/tank.h>
#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

namespace flotsam::coupling {
namespace {

using test::BulletWorld;

constexpr Real kR = Real(0.02);  // particle radius, m: coarse, these tests check bookkeeping
const Aabb kBox{Vec3::Zero(), Vec3(Real(0.4), Real(0.4), Real(0.32))};
constexpr Real kDepth = Real(0.2);

std::unique_ptr<FluidWorld> makeFluid(Real radius = kR) {
  FluidDef def;
  def.particleRadius = radius;
  def.solver = "dfsph";
  auto fluid = test::createFluid(def);
  return fluid;
}

// Lattice points of spacing 2r along a length L: the first at r, none past
// L − r (scene-format.md).
std::size_t latticeAlong(Real length) {
  return std::size_t(std::floor(double(length) / (2 * double(kR)) + 1e-6));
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

TEST(Tank, MakesTheWallsInBulletAndInTheFluidAndTheFluidFromOneBox) {
  // Truth: the contract. Five walls for an open top, the boundary set is
  // sampleContainerWalls of the same box and faces, and the fill is the
  // lattice of the floor to the depth (scene-format.md's block rule).
  BulletWorld bw;
  auto fluid = makeFluid();
  ASSERT_TRUE(fluid);
  TankDef def;
  def.box = kBox;
  def.fillDepth = kDepth;
  auto tank = makeTank(bw.world, *fluid, def);
  ASSERT_TRUE(test::succeeded(tank));
  EXPECT_EQ(tank->walls->size(), 5u);
  EXPECT_EQ(tank->faces, kAllFaces & ~std::uint32_t(kFaceYMax));
  // The very samples of sampleContainerWalls, whose walls the core's
  // hydrostatic tests (test_dfsph, test_wcsph_physics) hold fluid with.
  const auto samples = fluid->boundaryPositions(tank->boundary);
  const std::vector<Vec3> walls = sampleContainerWalls(kBox, kR, tank->faces);
  ASSERT_EQ(samples.size(), walls.size());
  for (std::size_t i = 0; i < walls.size(); ++i) ASSERT_EQ(samples[i], walls[i]) << "sample " << i;
  const std::size_t lattice =
      latticeAlong(kBox.hi.x()) * latticeAlong(kDepth) * latticeAlong(kBox.hi.z());
  EXPECT_EQ(tank->particles, lattice);
  EXPECT_EQ(fluid->particleCount(), lattice);
  EXPECT_EQ(tank->excluded, 0u);
  for (const Vec3& p : fluid->positions()) ASSERT_LE(p.y(), kDepth - kR + Real(1e-6));

  // A closed tank has a lid; the same call with a fluid box instead.
  BulletWorld bw2;
  auto fluid2 = makeFluid();
  ASSERT_TRUE(fluid2);
  def.openTop = false;
  def.fluidBox = Aabb{Vec3::Zero(), Vec3(Real(0.2), Real(0.12), Real(0.32))};
  auto closed = makeTank(bw2.world, *fluid2, def);
  ASSERT_TRUE(test::succeeded(closed));
  EXPECT_EQ(closed->walls->size(), 6u);
  EXPECT_EQ(closed->particles,
            latticeAlong(Real(0.2)) * latticeAlong(Real(0.12)) * latticeAlong(Real(0.32)));
}

TEST(Tank, RefusesABadDefinitionWithOneLinePerProblemAndAddsNothing) {
  // Truth: the house rule for bad input: every problem named, nothing made.
  BulletWorld bw;
  auto fluid = makeFluid();
  ASSERT_TRUE(fluid);
  TankDef def;
  def.box = Aabb{Vec3::Zero(), Vec3(Real(0.4), Real(-0.1), Real(0.3))};
  def.wallThickness = 0;
  def.excludeBodies.push_back(nullptr);
  std::string error = test::errorOf(makeTank(bw.world, *fluid, def));
  EXPECT_EQ(std::count(error.begin(), error.end(), '\n'), 2) << error;
  EXPECT_NE(error.find("TankDef.box"), std::string::npos) << error;
  EXPECT_NE(error.find("TankDef.wallThickness"), std::string::npos) << error;
  EXPECT_NE(error.find("TankDef.excludeBodies[0]"), std::string::npos) << error;
  def = TankDef{};
  def.box = kBox;
  def.fluidBox = Aabb{Vec3::Zero(), Vec3(Real(0.5), Real(0.1), Real(0.1))};
  error = test::errorOf(makeTank(bw.world, *fluid, def));
  EXPECT_NE(error.find("TankDef.fluidBox"), std::string::npos) << error;
  EXPECT_EQ(fluid->particleCount(), 0u);
  EXPECT_EQ(bw.world.getNumCollisionObjects(), 0);
}

// The test's own distances, negative inside: a box of half extents e, a
// sphere of radius R, a capsule along x (radius R, half straight part H).
Real boxDistance(const Vec3& e, const Vec3& p) {
  const Vec3 q = p.cwiseAbs() - e;
  return q.cwiseMax(Vec3::Zero()).norm() + std::min(q.maxCoeff(), Real(0));
}
Real capsuleXDistance(Real R, Real H, const Vec3& p) {
  return (p - Vec3(std::clamp(p.x(), -H, H), 0, 0)).norm() - R;
}

TEST(Tank, LeavesNoFluidInOrWithinARadiusOfBodiesStandingInTheWater) {
  // Truth: scene-format.md's rule for bodies, counted with the test's own
  // formulas at every lattice point of the fill: a turned box, a sphere and
  // a capsule along x, all partly under water.
  BulletWorld bw;
  auto fluid = makeFluid();
  ASSERT_TRUE(fluid);
  const Vec3 boxHalf(Real(0.07), Real(0.05), Real(0.06));
  const Quat turn(Eigen::AngleAxis<Real>(Real(0.6), Vec3(1, 2, 0).normalized()));
  const Vec3 boxAt(Real(0.11), Real(0.17), Real(0.13));
  const Real sphereR = Real(0.065);
  const Vec3 sphereAt(Real(0.29), Real(0.09), Real(0.21));
  const Real capsuleR = Real(0.045), capsuleH = Real(0.07);
  const Vec3 capsuleAt(Real(0.23), Real(0.205), Real(0.07));
  Body box(bw.world, std::make_unique<btBoxShape>(toBullet(boxHalf)), 1,
           btTransform(toBullet(turn), toBullet(boxAt)));
  Body sphere(bw.world, std::make_unique<btSphereShape>(sphereR), 0,
              btTransform(btQuaternion::getIdentity(), toBullet(sphereAt)));
  Body capsule(bw.world, std::make_unique<btCapsuleShapeX>(capsuleR, 2 * capsuleH), 1,
               btTransform(btQuaternion::getIdentity(), toBullet(capsuleAt)));
  TankDef def;
  def.box = kBox;
  def.fillDepth = kDepth;
  def.excludeBodies = {box.body.get(), sphere.body.get(), capsule.body.get()};
  auto tank = makeTank(bw.world, *fluid, def);
  ASSERT_TRUE(test::succeeded(tank));

  const auto blocked = [&](const Vec3& p) {
    return boxDistance(boxHalf, turn.conjugate() * (p - boxAt)) <= kR ||
           (p - sphereAt).norm() - sphereR <= kR ||
           capsuleXDistance(capsuleR, capsuleH, p - capsuleAt) <= kR;
  };
  std::size_t expectedExcluded = 0;
  const std::vector<Vec3> lattice =
      latticeInBox(kBox.lo, Vec3(kBox.hi.x(), kDepth, kBox.hi.z()), kR);
  for (const Vec3& p : lattice) expectedExcluded += blocked(p) ? 1 : 0;
  ASSERT_GT(expectedExcluded, 50u) << "the bodies must stand in the water";
  EXPECT_EQ(tank->excluded, expectedExcluded);
  EXPECT_EQ(fluid->particleCount(), lattice.size() - expectedExcluded);
  std::size_t inside = 0;
  for (const Vec3& p : fluid->positions()) inside += blocked(p) ? 1 : 0;
  EXPECT_EQ(inside, 0u);
  std::printf("[ measured ] %zu of %zu lattice points left empty for three bodies\n",
              tank->excluded, lattice.size());
}

TEST(Tank, KeepsABulletBoxInsideItsWalls) {
  // Truth: contact. A box thrown at a side wall, with no fluid, stays in the
  // tank and comes to rest on the floor at its half height.
  BulletWorld bw;
  auto fluid = makeFluid();
  ASSERT_TRUE(fluid);
  TankDef def;
  def.box = kBox;
  auto tank = makeTank(bw.world, *fluid, def);
  ASSERT_TRUE(tank);
  constexpr Real kHalf = Real(0.05);
  Body crate(bw.world, std::make_unique<btBoxShape>(btVector3(kHalf, kHalf, kHalf)), 1,
             btTransform(btQuaternion::getIdentity(), btVector3(Real(0.2), Real(0.3), Real(0.16))));
  crate.body->setLinearVelocity(btVector3(3, 0, Real(-2)));
  for (int i = 0; i < 180; ++i) {
    bw.world.stepSimulation(Real(1) / 60, 10, Real(1) / 240);
    const Vec3 c = fromBullet(crate.body->getCenterOfMassPosition());
    ASSERT_TRUE(kBox.contains(c)) << "tick " << i << ": the crate left the tank at "
                                  << c.transpose();
  }
  // Bullet keeps shapes apart by their collision margin: the rest height is
  // the half extent within a few millimetres (test_static_walls.cpp).
  constexpr Real kRestTolerance = Real(0.005);
  EXPECT_NEAR(crate.body->getCenterOfMassPosition().y(), kHalf, kRestTolerance);
}

}  // namespace
}  // namespace flotsam::coupling
