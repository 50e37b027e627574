// coupling::checkBody against states whose verdict follows from the limits
// alone: a finite body inside the box and under the speed bound is fine; a
// NaN or infinite pose or velocity, a centre outside the box, or a centre or
// rim faster than the bound is each reported as such.
#include <flotsam/coupling/body_watch.h>

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

namespace {

using namespace flotsam;
using coupling::BodyFault;

constexpr Real kHalf = 0.1f;  // m, half side of the test cube
// Bullet's bounding sphere of a box includes its collision margin (0.04 m).
constexpr Real kMarginSlack = 0.05f;

struct Cube {
  btBoxShape shape{btVector3(kHalf, kHalf, kHalf)};
  std::unique_ptr<btRigidBody> body;
  Cube() {
    btVector3 inertia;
    shape.calculateLocalInertia(1, inertia);
    body = std::make_unique<btRigidBody>(
        btRigidBody::btRigidBodyConstructionInfo(1, nullptr, &shape, inertia));
  }
};

coupling::BodyLimits unitLimits() {
  coupling::BodyLimits limits;
  limits.domain = {Vec3::Constant(-1), Vec3::Constant(1)};
  limits.maxSpeed = 10;
  return limits;
}

TEST(BodyWatch, ReachHoldsTheCubesCornersAndBoundsFollowThePose) {
  Cube c;
  const Real reach = coupling::bodyReach(*c.body);
  EXPECT_GE(reach, std::sqrt(Real(3)) * kHalf);
  EXPECT_LE(reach, std::sqrt(Real(3)) * kHalf + 2 * kMarginSlack);
  c.body->setCenterOfMassTransform(btTransform(btQuaternion::getIdentity(), btVector3(2, 0, 0)));
  const Aabb box = coupling::bodyBounds(*c.body);
  EXPECT_LE(box.lo.x(), 2 - kHalf);
  EXPECT_GE(box.hi.x(), 2 + kHalf);
  EXPECT_TRUE(box.contains(Vec3(2, 0, 0)));
}

TEST(BodyWatch, PassesAFiniteBodyInsideTheDomainAndUnderTheBound) {
  Cube c;
  c.body->setLinearVelocity(btVector3(9, 0, 0));
  const coupling::BodyCheck check =
      coupling::checkBody(*c.body, coupling::bodyReach(*c.body), unitLimits());
  EXPECT_EQ(check.fault, BodyFault::None);
  EXPECT_FLOAT_EQ(float(check.speed), 9.0f);
}

TEST(BodyWatch, ReportsANonFinitePositionOrientationOrVelocity) {
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  const Real inf = std::numeric_limits<Real>::infinity();
  for (int what = 0; what < 4; ++what) {
    Cube c;
    if (what == 0)
      c.body->setCenterOfMassTransform(
          btTransform(btQuaternion::getIdentity(), btVector3(nan, 0, 0)));
    if (what == 1)
      c.body->setCenterOfMassTransform(btTransform(btQuaternion(nan, 0, 0, 1), btVector3(0, 0, 0)));
    if (what == 2) c.body->setLinearVelocity(btVector3(0, inf, 0));
    if (what == 3) c.body->setAngularVelocity(btVector3(0, 0, nan));
    EXPECT_EQ(coupling::checkBody(*c.body, coupling::bodyReach(*c.body), unitLimits()).fault,
              BodyFault::NotFinite)
        << "case " << what;
  }
}

TEST(BodyWatch, ReportsACentreOutsideTheDomain) {
  Cube c;
  c.body->setCenterOfMassTransform(btTransform(btQuaternion::getIdentity(), btVector3(0, 1.5, 0)));
  const coupling::BodyCheck check =
      coupling::checkBody(*c.body, coupling::bodyReach(*c.body), unitLimits());
  EXPECT_EQ(check.fault, BodyFault::LeftDomain);
  EXPECT_FLOAT_EQ(float(check.position.y()), 1.5f);
}

TEST(BodyWatch, ReportsACentreOrARimFasterThanTheBound) {
  Cube fast;
  fast.body->setLinearVelocity(btVector3(0, -11, 0));
  EXPECT_EQ(coupling::checkBody(*fast.body, coupling::bodyReach(*fast.body), unitLimits()).fault,
            BodyFault::TooFast);
  // A spin whose rim speed ω·reach is over the bound, the centre at rest.
  Cube spinning;
  const Real reach = coupling::bodyReach(*spinning.body);
  spinning.body->setAngularVelocity(btVector3(0, 0, 11 / reach));
  const coupling::BodyCheck check = coupling::checkBody(*spinning.body, reach, unitLimits());
  EXPECT_EQ(check.fault, BodyFault::TooFast);
  EXPECT_NEAR(check.speed, 11, 1e-4);
  // Just under the bound is fine.
  spinning.body->setAngularVelocity(btVector3(0, 0, 9 / reach));
  EXPECT_EQ(coupling::checkBody(*spinning.body, reach, unitLimits()).fault, BodyFault::None);
}

}  // namespace
