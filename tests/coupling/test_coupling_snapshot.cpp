// FluidCoupling::save / restore with saveBulletState / restoreBulletState:
// run N ticks, save, run M; restore into another world that has run a
// history of its own, run M: every bit of the fluid, the bodies and the
// coupling's loads agrees, on one thread or two.
#include "coupling_test_util.h"

#include <flotsam/coupling/bullet_state.h>

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

namespace flotsam::coupling::test {
namespace {

constexpr int kBefore = 7;
constexpr int kAfter = 8;
constexpr double kTick = 1.0 / 60;

template <class T>
void appendBits(std::vector<unsigned char>& out, const T* values, std::size_t count) {
  const auto* p = reinterpret_cast<const unsigned char*>(values);
  out.insert(out.end(), p, p + count * sizeof(T));
}

// One tick, then every bit a user can read of it.
void tickAndRecord(Tank& tank, std::vector<unsigned char>& out) {
  tank.bw.world.stepSimulation(btScalar(kTick), 1, btScalar(kTick));
  const btRigidBody& body = *tank.box->body;
  const btTransform& pose = body.getCenterOfMassTransform();
  for (int row = 0; row < 3; ++row) appendBits(out, &pose.getBasis()[row][0], 3);
  appendBits(out, &pose.getOrigin()[0], 3);
  appendBits(out, &body.getLinearVelocity()[0], 3);
  appendBits(out, &body.getAngularVelocity()[0], 3);
  const FluidWorld& f = *tank.fluid;
  appendBits(out, f.positions().data(), f.positions().size());
  appendBits(out, f.velocities().data(), f.velocities().size());
  appendBits(out, f.pressures().data(), f.pressures().size());
  for (const AverageLoad& load :
       {*tank.coupling->tickLoad(tank.handle), *tank.coupling->averageLoad(tank.handle)}) {
    appendBits(out, &load.force, 1);
    appendBits(out, &load.torque, 1);
  }
  const double t = f.time();
  appendBits(out, &t, 1);
}

TankDef tankDef(Real density, Real y, int threads) {
  TankDef d = smallTank(density, y);
  d.solver = "dfsph";
  d.threads = threads;
  return d;
}

// Whether the run restored from the save after kBefore ticks continues as
// the one that never stopped; `contacts` says whether Bullet's contact
// cache is saved too.
void expectSameContinuation(Real density, Real y, bool contacts) {
  Tank original(tankDef(density, y, 1));
  ASSERT_NE(original.coupling, nullptr);
  original.run(kBefore * kTick);
  const SnapshotBytes fluid = original.coupling->save(5);
  const SnapshotBytes bodies = saveBulletState(original.bw.world, contacts, 5);
  std::vector<unsigned char> expected;
  for (int k = 0; k < kAfter; ++k) tickAndRecord(original, expected);
  const SnapshotBytes end = original.coupling->save(5);

  for (const int threads : {1, 2}) {
    Tank restored(tankDef(density, y, threads));
    ASSERT_NE(restored.coupling, nullptr);
    restored.run((2 + threads) * kTick);  // a history of its own
    const Result<void> coupled = restored.coupling->restore(fluid, 5);
    ASSERT_TRUE(coupled) << coupled.error();
    const Result<void> bullet = restoreBulletState(restored.bw.world, bodies, 5);
    ASSERT_TRUE(bullet) << bullet.error();
    std::vector<unsigned char> got;
    for (int k = 0; k < kAfter; ++k) tickAndRecord(restored, got);
    EXPECT_TRUE(got == expected) << threads << " threads: the restored run differs";
    // The wall time spent differs from run to run; the rest of the state agrees.
    EXPECT_EQ(restored.fluid->save(5), original.fluid->save(5)) << threads << " threads";
    (void)end;
  }
}

TEST(CouplingSnapshot, FloatingBodyContinuesBitIdenticallyOnAnyThreadCount) {
  expectSameContinuation(500, kSmallDepth, true);
}

TEST(CouplingSnapshot, BodyRestingOnTheFloorContinuesBitIdenticallyWithItsContactCache) {
  expectSameContinuation(3000, Real(0.06), true);
}

TEST(CouplingSnapshot, RefusesAnotherBodyLayoutOrSettingsAndChangesNothing) {
  Tank a(tankDef(500, kSmallDepth, 1));
  ASSERT_NE(a.coupling, nullptr);
  a.run(2 * kTick);
  const SnapshotBytes saved = a.coupling->save();
  // Refused, with the message containing `why`.
  const auto expectRefused = [](const Result<void>& restored, const std::string& why) {
    ASSERT_FALSE(restored);
    EXPECT_NE(restored.error().find(why), std::string::npos) << restored.error();
  };

  // The body removed: another layout.
  Tank b(tankDef(500, kSmallDepth, 1));
  ASSERT_TRUE(b.coupling->removeBody(b.handle));
  const SnapshotBytes before = b.fluid->save();
  expectRefused(b.coupling->restore(saved), "bodies differ");
  EXPECT_EQ(b.fluid->save(), before) << "a refused restore changed the fluid";

  // Another setting of the coupling.
  TankDef weak = tankDef(500, kSmallDepth, 1);
  weak.strongCoupling = false;
  Tank c(weak);
  expectRefused(c.coupling->restore(saved), "strongCoupling");

  // A bigger body: the fluid's boundary set differs.
  TankDef big = tankDef(500, kSmallDepth, 1);
  big.halfExtents = Vec3::Constant(Real(0.079));
  Tank d(big);
  expectRefused(d.coupling->restore(saved), "samples");

  // A fluid state is not a coupling state.
  expectRefused(a.coupling->restore(a.fluid->save()), "expected \"CPLG\"");

  // Bullet: a world with another body count.
  const SnapshotBytes world = saveBulletState(a.bw.world);
  BulletWorld empty;
  expectRefused(restoreBulletState(empty.world, world), "collision objects");
}

}  // namespace
}  // namespace flotsam::coupling::test
