// The container's walls as Bullet bodies: a box dropped into the container
// must come to rest on the floor, at its half height above it.
#include <flotsam/coupling/bullet_math.h>
#include <flotsam/coupling/static_walls.h>
#include <flotsam/sampling.h>

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <memory>

#include "coupling_test_util.h"

namespace {

using flotsam::Aabb;
using flotsam::Real;
using flotsam::Vec3;

using flotsam::coupling::test::BulletWorld;

TEST(BulletMath, RoundTripsVectorsAndQuaternions) {
  const Vec3 v(Real(1.5), Real(-2), Real(0.25));
  EXPECT_EQ(flotsam::coupling::fromBullet(flotsam::coupling::toBullet(v)), v);
  const flotsam::Quat q(Eigen::AngleAxis<Real>(Real(0.7), Vec3(1, 2, 3).normalized()));
  const flotsam::Quat back = flotsam::coupling::fromBullet(flotsam::coupling::toBullet(q));
  EXPECT_EQ(back.coeffs(), q.coeffs());
}

TEST(StaticWalls, BoxComesToRestOnTheFloorWhenDropped) {
  BulletWorld bw;
  const Aabb box{Vec3(0, 0, 0), Vec3(1, 1, 1)};
  const flotsam::coupling::StaticWalls walls(
      bw.world, box, flotsam::kAllFaces & ~flotsam::topFace(Vec3(0, -1, 0)), Real(0.1));
  EXPECT_EQ(walls.size(), 5u);

  constexpr Real kHalf = Real(0.1);
  btBoxShape shape(btVector3(kHalf, kHalf, kHalf));
  btVector3 inertia;
  shape.calculateLocalInertia(1, inertia);
  btTransform start;
  start.setIdentity();
  start.setOrigin(btVector3(Real(0.5), Real(0.8), Real(0.5)));
  btDefaultMotionState motion(start);
  btRigidBody body(btRigidBody::btRigidBodyConstructionInfo(1, &motion, &shape, inertia));
  bw.world.addRigidBody(&body);
  for (int i = 0; i < 240; ++i) bw.world.stepSimulation(Real(1) / 60, 10, Real(1) / 240);
  // Bullet keeps shapes apart by their collision margin (0.04 m by default
  // for boxes, counted inside the box): rest height is the half extent to
  // within a few millimetres.
  constexpr Real kRestTolerance = Real(0.005);
  EXPECT_NEAR(body.getCenterOfMassPosition().y(), kHalf, kRestTolerance);
  EXPECT_NEAR(body.getLinearVelocity().length(), 0, Real(1e-2));
  bw.world.removeRigidBody(&body);
}

}  // namespace
