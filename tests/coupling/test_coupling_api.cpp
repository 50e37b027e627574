// The embedding contract of FluidCoupling (fluid_coupling.h), each clause
// against plain Bullet or against the fluid's own bookkeeping: a body no
// fluid touches is Bullet's alone, bit for bit; the user's tick callbacks and
// user info survive; a removed body's handle is stale and its samples are
// gone; a body the fluid touches is awake; a static body reports its load.
#include "coupling_test_util.h"

#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/static_walls.h>
#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace flotsam::coupling {
namespace {

using test::BoxBody;
using test::BulletWorld;
using test::kSmallDepth;
using test::smallTank;
using test::Tank;
using test::TankDef;

constexpr btScalar kTick = btScalar(1.0 / 60);
constexpr Real kG = Real(9.81);

void tick(btDiscreteDynamicsWorld& world, int n = 1) {
  for (int i = 0; i < n; ++i) world.stepSimulation(kTick, 1, kTick);
}

bool sameBits(const btVector3& a, const btVector3& b) {
  return std::memcmp(&a, &b, 3 * sizeof(btScalar)) == 0;
}

// A box dropped onto a floor with a force and a torque of the user's each
// frame: contacts, friction and rotation all take part.
struct DropScene {
  BulletWorld bw;
  StaticWalls floor{bw.world, Aabb{Vec3(-2, 0, -2), Vec3(2, 2, 2)}, kFaceYMin, Real(0.1)};
  BoxBody box{&bw.world, Vec3(Real(0.1), Real(0.05), Real(0.08)), Real(2), Vec3(0, Real(0.5), 0),
              Quat(Eigen::AngleAxis<Real>(Real(0.4), Vec3(1, 0, 1).normalized()))};
  DropScene() { box.body->setAngularVelocity(btVector3(0, 2, 1)); }
  void frame() {
    box.body->applyCentralForce(btVector3(3, 0, 1));
    box.body->applyTorque(btVector3(0, Real(0.05), 0));
    tick(bw.world);
  }
};

TEST(EmbeddingContract, LeavesABodyBitIdenticalToPlainBulletWhenNoFluidTouchesIt) {
  // Truth: the same scene in a world without Flotsam. "A registered body
  // that no fluid touched during a tick is left exactly as Bullet has it."
  DropScene plain, coupled;
  FluidDef def;
  def.particleRadius = Real(0.02);
  def.gravity = Vec3::Zero();
  auto fluid = test::createFluid(def);
  ASSERT_TRUE(fluid);
  fluid->addBlock(Vec3(5, 0, 0), Vec3(Real(5.2), Real(0.2), Real(0.2)));  // 5 m away
  FluidCoupling coupling(coupled.bw.world, *fluid);
  const Result<BodyHandle> added = coupling.addBody(*coupled.box.body);
  ASSERT_TRUE(test::succeeded(added));
  const BodyHandle h = added.valueOr(BodyHandle{});

  constexpr int kFrames = 90;  // 1.5 s: falls, lands (t ≈ 0.3 s), slides and turns
  for (int f = 0; f < kFrames; ++f) {
    plain.frame();
    coupled.frame();
    const btTransform& a = plain.box.body->getCenterOfMassTransform();
    const btTransform& b = coupled.box.body->getCenterOfMassTransform();
    ASSERT_TRUE(
        sameBits(a.getOrigin(), b.getOrigin()) && sameBits(a.getBasis()[0], b.getBasis()[0]) &&
        sameBits(a.getBasis()[1], b.getBasis()[1]) && sameBits(a.getBasis()[2], b.getBasis()[2]))
        << "frame " << f << ": poses differ";
    ASSERT_TRUE(
        sameBits(plain.box.body->getLinearVelocity(), coupled.box.body->getLinearVelocity()) &&
        sameBits(plain.box.body->getAngularVelocity(), coupled.box.body->getAngularVelocity()))
        << "frame " << f << ": velocities differ";
  }
  // The coupling did run its fluid all along, and the body felt none of it.
  EXPECT_GE(coupling.takeReport().fluidSteps, std::uint64_t(kFrames));
  EXPECT_EQ(coupling.averageLoad(h)->force, Vec3::Zero());
  // The scene did what it says: the box landed and moved.
  EXPECT_LT(plain.box.centre().y(), Real(0.12));
  EXPECT_GT(plain.box.centre().x(), Real(0.1));
}

// What the user's own tick callbacks saw.
struct TickLog {
  int pre = 0, post = 0;
  const FluidWorld* fluid = nullptr;
  std::vector<double> fluidTimeAtPre;
  btScalar lastDt = 0;
};

void logPreTick(btDynamicsWorld* world, btScalar dt) {
  auto* log = static_cast<TickLog*>(world->getWorldUserInfo());
  ++log->pre;
  log->lastDt = dt;
  if (log->fluid) log->fluidTimeAtPre.push_back(log->fluid->time());
}

void logPostTick(btDynamicsWorld* world, btScalar) {
  ++static_cast<TickLog*>(world->getWorldUserInfo())->post;
}

TEST(EmbeddingContract, ChainsTheUsersTickCallbacksWhenInstalledBeforeTheCoupling) {
  // Truth: the header's contract: callbacks installed before the coupling
  // keep running, after the coupling's (so the user's pre-tick sees the
  // fluid already advanced by the tick), the user info pointer stays the
  // user's, and the destructor gives the callbacks back.
  Tank tank(smallTank(500, kSmallDepth));
  ASSERT_TRUE(tank.fluid);
  TickLog log;
  log.fluid = tank.fluid.get();
  // Start again with the user's callbacks first: the tank's coupling goes.
  tank.coupling.reset();
  btDiscreteDynamicsWorld& world = tank.bw.world;
  world.setInternalTickCallback(logPostTick, &log, false);
  world.setInternalTickCallback(logPreTick, &log, true);
  auto coupling = std::make_unique<FluidCoupling>(world, *tank.fluid);
  ASSERT_TRUE(test::succeeded(coupling->addBody(*tank.box->body)));
  EXPECT_EQ(world.getWorldUserInfo(), &log);

  constexpr int kTicks = 3;
  tick(world, kTicks);
  EXPECT_EQ(log.pre, kTicks);
  EXPECT_EQ(log.post, kTicks);
  EXPECT_EQ(log.lastDt, kTick);
  ASSERT_EQ(log.fluidTimeAtPre.size(), std::size_t(kTicks));
  // The fluid's steps add up to the tick in double; 1e-9 of a tick is far
  // above their rounding and far below one fluid step (~1/20 of a tick).
  constexpr double kTimeTol = 1e-9;
  for (int k = 0; k < kTicks; ++k)
    EXPECT_NEAR(log.fluidTimeAtPre[std::size_t(k)], (k + 1) * double(kTick), kTimeTol * (k + 1))
        << "the user's pre-tick callback ran before the coupling's at tick " << k;
  EXPECT_EQ(world.getWorldUserInfo(), &log);

  coupling.reset();
  const double fluidTime = tank.fluid->time();
  tick(world, 2);
  EXPECT_EQ(log.pre, kTicks + 2);
  EXPECT_EQ(log.post, kTicks + 2);
  EXPECT_EQ(tank.fluid->time(), fluidTime) << "the fluid still advances without its coupling";
  EXPECT_EQ(world.getWorldUserInfo(), &log);
  world.setInternalTickCallback(nullptr, nullptr, true);
  world.setInternalTickCallback(nullptr, nullptr, false);
}

TEST(EmbeddingContract, MakesTheHandleStaleAndTakesTheSamplesOutWhenBodyIsRemoved) {
  Tank tank(smallTank(500, kSmallDepth));
  ASSERT_TRUE(tank.fluid);
  FluidCoupling& coupling = *tank.coupling;
  FluidWorld& fluid = *tank.fluid;
  tick(tank.bw.world, 3);
  const BodyHandle h = tank.handle;
  const std::size_t samples = coupling.sampleCount(h);
  const BoundaryId set = coupling.boundaryOf(h);
  const std::size_t before = fluid.boundaryParticleCount();
  ASSERT_GT(samples, 0u);
  ASSERT_FALSE(set.isNull());
  ASSERT_GT(fluid.load(set)->contacts, 0u) << "the body should be in the water";

  EXPECT_TRUE(coupling.removeBody(h));
  EXPECT_EQ(fluid.boundaryParticleCount(), before - samples);
  EXPECT_FALSE(fluid.load(set));
  EXPECT_TRUE(fluid.boundaryPositions(set).empty());
  EXPECT_FALSE(coupling.averageLoad(h));
  EXPECT_EQ(coupling.sampleCount(h), 0u);
  EXPECT_TRUE(coupling.boundaryOf(h).isNull());
  EXPECT_FALSE(coupling.removeBody(h)) << "a stale handle was accepted twice";
  EXPECT_FALSE(coupling.averageLoad(BodyHandle{}));
  EXPECT_FALSE(coupling.removeBody(BodyHandle{}));

  // The body, still in Bullet's world and in the water, now falls freely:
  // Bullet alone adds g·Δt per tick (float: a few ulps of ~1 m/s).
  constexpr Real kFreeFallTol = Real(1e-5);  // m/s
  constexpr int kTicks = 6;
  const Real v0 = tank.box->body->getLinearVelocity().y();
  tick(tank.bw.world, kTicks);
  EXPECT_NEAR(tank.box->body->getLinearVelocity().y() - v0, -kG * kTicks * kTick, kFreeFallTol);

  // Registered again, it gets a new handle; the old one stays stale.
  const BodyHandle again = coupling.addBody(*tank.box->body).valueOr(BodyHandle{});
  ASSERT_FALSE(again.isNull());
  EXPECT_NE(again, h);
  EXPECT_EQ(coupling.sampleCount(again), samples);
  EXPECT_EQ(fluid.boundaryParticleCount(), before);
  EXPECT_EQ(coupling.sampleCount(h), 0u);
  EXPECT_FALSE(coupling.removeBody(h));
}

TEST(EmbeddingContract, SetsABodysAdhesionAndRefusesANegativeOneOrAStaleHandle) {
  Tank tank(smallTank(500, kSmallDepth));
  ASSERT_TRUE(tank.fluid);
  FluidCoupling& coupling = *tank.coupling;
  tick(tank.bw.world, 2);
  const BodyHandle h = tank.handle;
  Result<void> set = coupling.setAdhesion(h, -1);
  ASSERT_FALSE(set);
  EXPECT_NE(set.error().find("adhesion = -1"), std::string::npos) << set.error();
  EXPECT_NE(set.error().find("must be >= 0"), std::string::npos) << set.error();
  set = coupling.setAdhesion(h, 5);
  EXPECT_TRUE(set) << set.error();
  EXPECT_FALSE(tank.fluid->setAdhesion(coupling.boundaryOf(h), -1)) << "the core refuses it too";
  tick(tank.bw.world, 2);
  EXPECT_TRUE(coupling.removeBody(h));
  set = coupling.setAdhesion(h, 1);
  ASSERT_FALSE(set);
  EXPECT_NE(set.error().find("stale"), std::string::npos) << set.error();
}

TEST(EmbeddingContract, WakesASleepingBodyWhenFluidTouchesIt) {
  // Truth: Bullet leaves a sleeping body asleep; the coupling must wake one
  // that the fluid touches (sleeping bodies ignore forces).
  {
    BulletWorld bw;
    BoxBody alone(&bw.world, Vec3::Constant(Real(0.05)), Real(0.5), Vec3(0, 1, 0));
    alone.body->setActivationState(ISLAND_SLEEPING);
    tick(bw.world);
    ASSERT_FALSE(alone.body->isActive()) << "control: Bullet woke the body by itself";
  }
  Tank tank(smallTank(500, kSmallDepth));
  ASSERT_TRUE(tank.fluid);
  tick(tank.bw.world, 3);
  tank.box->body->setActivationState(ISLAND_SLEEPING);
  tick(tank.bw.world);
  EXPECT_TRUE(tank.box->body->isActive());
  std::printf("[ measured ] vertical velocity of the floater in the tick it was woken: %.3f m/s\n",
              double(tank.box->body->getLinearVelocity().y()));
}

TEST(EmbeddingContract, LeavesASunkBodyAtRestWhenItLiesOnTheFloor) {
  // Truth: Bullet's own resting contact (test_static_walls.cpp): a box on
  // the floor has |v| < 1e-2 m/s, and sunk in water it must too.
  constexpr Real kRestSpeed = Real(1e-2);       // m/s, as test_static_walls.cpp
  constexpr Real kRestTolerance = Real(0.005);  // m, Bullet's margin
  Tank tank(smallTank(20000, Real(0.059)));
  ASSERT_TRUE(tank.fluid);
  tick(tank.bw.world, 30);
  EXPECT_NEAR(tank.box->centre().y(), Real(0.059), kRestTolerance);
  EXPECT_LT(tank.box->body->getLinearVelocity().length(), kRestSpeed)
      << "v = " << fromBullet(tank.box->body->getLinearVelocity()).transpose();
}

TEST(StaticBody, ReportsAnUpwardLoadWhenSubmerged) {
  // A mass-0 body is moved by nobody but it still reports the fluid's load:
  // under water, buoyancy pushes it up.
  Tank tank(smallTank(0, Real(0.1)));
  ASSERT_TRUE(tank.fluid);
  ASSERT_TRUE(tank.box->body->isStaticObject());
  tick(tank.bw.world, 10);
  const auto load = tank.coupling->averageLoad(tank.handle);
  ASSERT_TRUE(load);
  EXPECT_GT(load->force.y(), 0);
  EXPECT_EQ(tank.box->centre(), Vec3(Real(0.14), Real(0.1), Real(0.14)));
  std::printf(
      "[ measured ] static body's load over the first 10 ticks: %.3f N up (ρ0 g V = %.3f N)\n",
      double(load->force.y()), 1000 * 9.81 * 8 * 0.059 * 0.059 * 0.059);
}

}  // namespace
TEST(Determinism, GivesBitIdenticalFluidAndBodiesWhenThreadCountChanges) {
  // A floating cube bobbing in a small tank for 20 ticks: the fluid's state
  // hash and the body's transform and velocity must not depend on the
  // thread count (fixed-order loads, per-particle results), with either
  // solver (DFSPH coupling the body strongly).
  for (const char* solver : {"wcsph", "dfsph"}) {
    SCOPED_TRACE(solver);
    constexpr int kTicks = 20;
    TankDef one = smallTank(500, Real(0.26));
    one.solver = solver;
    one.threads = 1;
    TankDef two = one;
    two.threads = 2;
    Tank a(one), b(two);
    for (int i = 0; i < kTicks; ++i) {
      a.bw.world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60));
      b.bw.world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60));
    }
    EXPECT_EQ(a.fluid->stateHash(), b.fluid->stateHash());
    const btTransform& ta = a.box->body->getCenterOfMassTransform();
    const btTransform& tb = b.box->body->getCenterOfMassTransform();
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(ta.getOrigin()[k], tb.getOrigin()[k]);
      EXPECT_EQ(a.box->body->getLinearVelocity()[k], b.box->body->getLinearVelocity()[k]);
      EXPECT_EQ(a.box->body->getAngularVelocity()[k], b.box->body->getAngularVelocity()[k]);
    }
    EXPECT_EQ(ta.getRotation().w(), tb.getRotation().w());
    EXPECT_GT(a.fluid->steps(), std::uint64_t(kTicks));  // the fluid did sub-step
  }
}

}  // namespace flotsam::coupling
