// What a game does to its Bullet world, and what the coupling does about it
// (fluid_coupling.h, "The game's side"): a body removed from the world, or
// removed and deleted, is dropped without being read; a rescaled or
// reshaped body is sampled anew and the fluid put out of its new volume; a
// teleported body lands on no fluid; the fluid falls with the world's
// gravity; a callback installed after the coupling is reported at the tick
// and chained; the abort default is the library's; a FluidWorld destroyed
// first detaches the coupling, and so does a Bullet world destroyed first
// or emptied by the game; a second tank on one box is refused; the
// default thread count leaves the game a core. Each against an independent
// truth: the world's own state, geometry, free fall, the callbacks' calls.
//
// Compiled with the NDEBUG opposite to the library's (CMakeLists.txt), as a
// Debug game links a Release library: the abort default must not follow it.
#include "coupling_test_util.h"

#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/static_walls.h>
#include <flotsam/coupling/tank.h>
#include <flotsam/fluid_query.h>
#include <flotsam/fluid_world.h>
#include <flotsam/task_system.h>

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <new>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace flotsam::coupling {
namespace {

using test::BoxBody;
using test::BulletWorld;
using test::smallTank;

constexpr btScalar kTick = btScalar(1.0 / 60);

void tick(btDiscreteDynamicsWorld& world, int n = 1) {
  for (int i = 0; i < n; ++i) world.stepSimulation(kTick, 1, kTick);
}

// Messages a hook received, by kind.
struct Messages {
  std::vector<std::pair<MessageKind, std::string>> got;
  [[nodiscard]] int count(MessageKind k) const {
    int n = 0;
    for (const auto& m : got) n += m.first == k;
    return n;
  }
  MessageHook hook() {
    return [this](MessageKind k, std::string_view text) { got.emplace_back(k, std::string(text)); };
  }
};

// The library's default solver, as a game gets it.
test::TankDef withDefaultSolver(test::TankDef d) {
  d.solver = FluidDef{}.solver;
  d.domainCheck = false;
  return d;
}

// The small tank of the contract tests with a coupling whose messages go to
// `log` (its body static at y, or of the given density).
struct Scene {
  test::Tank tank;
  Messages log;
  std::function<void(const StepStats&)> onStep;  // every fluid step's figures, when set
  Scene(Real bodyDensity, Real bodyY) : tank(withDefaultSolver(smallTank(bodyDensity, bodyY))) {
    tank.coupling.reset();
    CouplingDef def;
    def.threads = 1;
    // These tests read what is reported; whether misuse aborts is the
    // default's test (AbortDefaultFollowsTheLibrarysBuild...), so a build
    // with assertions on must not abort here.
    def.abortOnMisuse = false;
    def.onMessage = log.hook();
    def.onFluidStep = [this](const StepStats& st) {
      if (onStep) onStep(st);
    };
    tank.coupling = std::make_unique<FluidCoupling>(tank.bw.world, *tank.fluid, def);
    const Result<BodyHandle> added = tank.coupling->addBody(*tank.box->body);
    EXPECT_TRUE(test::succeeded(added));
    tank.handle = added.valueOr(BodyHandle{});
  }
  FluidCoupling& coupling() { return *tank.coupling; }
};

// An empty fluid of the library's defaults at radius r.
std::unique_ptr<FluidWorld> fluidOfRadius(Real r) {
  FluidDef def;
  def.particleRadius = r;
  return test::createFluid(def);
}

// The same at r = 20 mm.
std::unique_ptr<FluidWorld> coarseFluid() { return fluidOfRadius(Real(0.02)); }

// Fluid particles strictly inside the box `e` (half extents) at `pose`.
std::size_t particlesInside(const FluidWorld& fluid, const btTransform& pose, const Vec3& e) {
  const btTransform inverse = pose.inverse();
  std::size_t n = 0;
  for (const Vec3& p : fluid.positions()) {
    const Vec3 local = fromBullet(inverse * toBullet(p)).cwiseAbs();
    n += (local.array() < e.array()).all();
  }
  return n;
}

TEST(GameContract, DropsABodyRemovedFromTheWorld) {
  Scene s(500, Real(0.2));  // a floater
  tick(s.tank.bw.world, 15);
  EXPECT_EQ(s.log.count(MessageKind::BodyJumped), 0) << "a floater never jumps";
  EXPECT_EQ(s.log.count(MessageKind::BodyReshaped), 0);
  const std::size_t samples = s.coupling().sampleCount(s.tank.handle);
  ASSERT_GT(samples, 0u);
  const std::size_t boundary = s.tank.fluid->boundaryParticleCount();
  s.tank.bw.world.removeRigidBody(s.tank.box->body.get());
  tick(s.tank.bw.world);
  EXPECT_EQ(s.coupling().sampleCount(s.tank.handle), 0u);
  EXPECT_TRUE(s.coupling().boundaryOf(s.tank.handle).isNull());
  EXPECT_FALSE(s.coupling().tickLoad(s.tank.handle).has_value()) << "the handle is stale";
  EXPECT_FALSE(s.coupling().removeBody(s.tank.handle));
  EXPECT_EQ(s.tank.fluid->boundaryParticleCount(), boundary - samples);
  EXPECT_TRUE(s.coupling().bodies().empty());
  EXPECT_EQ(s.log.count(MessageKind::BodyLeftWorld), 1);
  tick(s.tank.bw.world, 3);
  EXPECT_EQ(s.log.count(MessageKind::BodyLeftWorld), 1) << "one message, not one a tick";
  EXPECT_EQ(s.coupling().messageCount(MessageKind::BodyLeftWorld), 1u);
}

TEST(GameContract, NeverReadsABodyRemovedAndDeletedWithoutRemoveBody) {
  // The body lives in storage of the test's own, so that "deleted" can be
  // made loud: its bytes are overwritten after the destructor, and any read
  // of it gives garbage pointers and NaN poses.
  Scene s(500, Real(0.2));
  alignas(64) static unsigned char storage[sizeof(btRigidBody)];
  btBoxShape shape(btVector3(Real(0.04), Real(0.04), Real(0.04)));
  btDefaultMotionState motion(btTransform(btQuaternion::getIdentity(), btVector3(0.07, 0.1, 0.07)));
  btVector3 inertia;
  shape.calculateLocalInertia(Real(0.3), inertia);
  auto* body = new (storage)
      btRigidBody(btRigidBody::btRigidBodyConstructionInfo(Real(0.3), &motion, &shape, inertia));
  s.tank.bw.world.addRigidBody(body);
  const Result<BodyHandle> added = s.coupling().addBody(*body);
  ASSERT_TRUE(test::succeeded(added));
  const BodyHandle h = added.valueOr(BodyHandle{});
  tick(s.tank.bw.world, 5);
  s.tank.bw.world.removeRigidBody(body);
  body->~btRigidBody();
  std::memset(storage, 0xff, sizeof storage);
  tick(s.tank.bw.world, 5);
  EXPECT_EQ(s.coupling().sampleCount(h), 0u);
  EXPECT_EQ(s.log.count(MessageKind::BodyLeftWorld), 1);
  EXPECT_FALSE(s.coupling().diverged()) << "the freed body's bytes reached the fluid";
  for (const Vec3& p : s.tank.fluid->positions()) ASSERT_TRUE(p.allFinite());
  EXPECT_EQ(s.coupling().sampleCount(s.tank.handle) > 0, true) << "the other body stays";
}

TEST(GameContract, HoldsBackABodyRegisteredBeforeItIsInTheWorld) {
  Scene s(0, Real(0.14));
  BoxBody late(nullptr, Vec3::Constant(Real(0.03)), Real(0.1), Vec3(Real(0.07), Real(0.3), 0.07));
  const std::size_t boundary = s.tank.fluid->boundaryParticleCount();
  const Result<BodyHandle> added = s.coupling().addBody(*late.body);
  ASSERT_TRUE(test::succeeded(added));
  const BodyHandle h = added.valueOr(BodyHandle{});
  EXPECT_TRUE(s.coupling().boundaryOf(h).isNull()) << "not in the fluid before it is in the world";
  tick(s.tank.bw.world, 2);
  EXPECT_EQ(s.tank.fluid->boundaryParticleCount(), boundary);
  EXPECT_EQ(s.log.count(MessageKind::BodyLeftWorld), 0) << "never in the world is not leaving it";
  s.tank.bw.world.addRigidBody(late.body.get());
  late.world = &s.tank.bw.world;
  tick(s.tank.bw.world);
  EXPECT_FALSE(s.coupling().boundaryOf(h).isNull());
  EXPECT_EQ(s.tank.fluid->boundaryParticleCount(), boundary + s.coupling().sampleCount(h));
  s.tank.bw.world.removeRigidBody(late.body.get());
  late.world = nullptr;
  tick(s.tank.bw.world);
  EXPECT_EQ(s.coupling().sampleCount(h), 0u);
  EXPECT_EQ(s.log.count(MessageKind::BodyLeftWorld), 1);
}

TEST(GameContract, ResamplesABodyWhoseScalingOrShapeChanged) {
  // A static box in the water grown by half on every axis, as a game does
  // it (setLocalScaling, then the AABB): the fluid's samples follow, and no
  // particle is left inside the new volume.
  Scene s(0, Real(0.12));
  tick(s.tank.bw.world, 2);
  btBoxShape& shape = s.tank.box->shape;
  const std::size_t before = s.coupling().sampleCount(s.tank.handle);
  const BoundaryId oldSet = s.coupling().boundaryOf(s.tank.handle);
  shape.setLocalScaling(btVector3(Real(1.5), Real(1.5), Real(1.5)));
  s.tank.bw.world.updateSingleAabb(s.tank.box->body.get());
  const Vec3 grown = fromBullet(shape.getHalfExtentsWithMargin());
  const btTransform pose = s.tank.box->body->getCenterOfMassTransform();
  ASSERT_GT(particlesInside(*s.tank.fluid, pose, grown), 20u) << "the test needs trapped water";
  int steps = 0;
  std::size_t rescuedInFirstStep = 0;
  s.onStep = [&](const StepStats& st) {
    if (steps++ == 0) rescuedInFirstStep = st.rescuedParticles;
  };
  tick(s.tank.bw.world);
  s.onStep = nullptr;
  EXPECT_EQ(s.log.count(MessageKind::BodyReshaped), 1);
  EXPECT_NE(s.coupling().boundaryOf(s.tank.handle), oldSet);
  EXPECT_GT(s.coupling().sampleCount(s.tank.handle), before);
  // The samples span the grown box: their outer layer lies r inside its
  // surface (shape_sampling.h), on every axis.
  Vec3 extent = Vec3::Zero();
  for (const Vec3& p : s.tank.fluid->boundaryPositions(s.coupling().boundaryOf(s.tank.handle)))
    extent = extent.cwiseMax(fromBullet(pose.inverse() * toBullet(p)).cwiseAbs());
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(extent[k] + s.tank.radius, grown[k], Real(1e-4)) << "axis " << k;
  // The fluid was out of the new volume before the first step.
  EXPECT_EQ(rescuedInFirstStep, 0u);
  EXPECT_EQ(particlesInside(*s.tank.fluid, pose, grown), 0u);
  // A new shape pointer is a new shape, too.
  btBoxShape flat(btVector3(Real(0.1), Real(0.03), Real(0.1)));
  s.tank.box->body->setCollisionShape(&flat);
  s.tank.bw.world.updateSingleAabb(s.tank.box->body.get());
  tick(s.tank.bw.world);
  EXPECT_EQ(s.log.count(MessageKind::BodyReshaped), 2);
  EXPECT_EQ(particlesInside(*s.tank.fluid, pose, fromBullet(flat.getHalfExtentsWithMargin())), 0u);
  tick(s.tank.bw.world, 2);
  EXPECT_EQ(s.log.count(MessageKind::BodyReshaped), 2) << "resampled once, not every tick";
  s.tank.box->body->setCollisionShape(&shape);  // before `flat` goes
  tick(s.tank.bw.world);
}

TEST(GameContract, GrowingASunkBodyLiftsTheWaterItDisplacesToTheSurface) {
  // A 1000 ρ0 cube resting on a tank's floor under 10 cm of water (r =
  // 15 mm, the default solver), grown by half on every axis as a game does
  // it: the water in its new volume goes up its column to the surface, not
  // onto the water over the cube. Truth: energy. Nothing in the tank gives
  // more than a fall from the water's top to the floor, √(2 g D) = 2.0 m/s.
  // Put out of the cube where the way up first leaves it, the displaced
  // particles sat a fraction of a spacing from the water above, and the
  // water was thrown at 2.3 m/s.
  BulletWorld bw;
  auto fluid = fluidOfRadius(Real(0.015));
  ASSERT_TRUE(fluid);
  const Vec3 half = Vec3::Constant(Real(0.05));
  BoxBody cube(&bw.world, half, Real(1e6) * 8 * half.prod(),
               Vec3(Real(0.15), half.y(), Real(0.15)));
  Messages log;
  CouplingDef def;
  def.threads = 1;
  def.abortOnMisuse = false;
  def.onMessage = log.hook();
  double fastest = 0;
  def.onFluidStep = [&](const StepStats& st) { fastest = std::max(fastest, st.maxSpeed); };
  FluidCoupling coupling(bw.world, *fluid, def);
  ASSERT_TRUE(test::succeeded(coupling.addBody(*cube.body)));
  coupling::TankDef tank;
  tank.box = Aabb{Vec3::Zero(), Vec3(Real(0.3), Real(0.5), Real(0.3))};
  tank.fillDepth = Real(0.2);
  tank.wallThickness = Real(0.1);
  tank.excludeBodies = {cube.body.get()};
  auto made = makeTank(coupling, tank);
  ASSERT_TRUE(test::succeeded(made));
  const auto run = [&](int ticks) {
    for (int k = 0; k < ticks; ++k) bw.world.stepSimulation(kTick, 4, kTick / 4);
  };
  run(60);
  const std::size_t particles = fluid->particleCount();
  fastest = 0;
  cube.shape.setLocalScaling(btVector3(Real(1.5), Real(1.5), Real(1.5)));
  bw.world.updateSingleAabb(cube.body.get());
  const Vec3 grown = fromBullet(cube.shape.getHalfExtentsWithMargin());
  ASSERT_GT(particlesInside(*fluid, cube.body->getCenterOfMassTransform(), grown), 20u)
      << "the test needs displaced water";
  run(15);
  EXPECT_EQ(log.count(MessageKind::BodyReshaped), 1);
  EXPECT_FALSE(coupling.diverged());
  EXPECT_EQ(fluid->particleCount(), particles) << "the displaced water is kept";
  EXPECT_EQ(particlesInside(*fluid, cube.body->getCenterOfMassTransform(), grown), 0u);
  EXPECT_LE(fastest, std::sqrt(2 * 9.81 * 0.2));
  std::printf("[ measured ] fastest water after the growth %.2f m/s\n", fastest);
}

TEST(GameContract, NeverLiftsTheWaterABodyDisplacesThroughALid) {
  // A closed tank filled to 2 cm under its lid (r = 2 cm), a kinematic crate
  // teleported into the middle of the water. The way up to the surface is
  // shut by the lid's samples: the displaced water stays by the crate
  // (compressed; the solver pushes it out), never above the lid, outside
  // the tank, where it would lie on the lid for ever.
  BulletWorld bw;
  auto fluid = fluidOfRadius(Real(0.02));
  ASSERT_TRUE(fluid);
  const Vec3 away(Real(1), Real(0.2), Real(0.14));
  BoxBody crate(&bw.world, Vec3::Constant(Real(0.059)), 0, away);
  btRigidBody& body = *crate.body;
  body.setCollisionFlags(body.getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
  body.setActivationState(DISABLE_DEACTIVATION);
  CouplingDef def;
  def.threads = 1;
  def.abortOnMisuse = false;
  FluidCoupling coupling(bw.world, *fluid, def);
  ASSERT_TRUE(test::succeeded(coupling.addBody(body)));
  coupling::TankDef tank;
  tank.box = Aabb{Vec3::Zero(), Vec3(Real(0.28), Real(0.36), Real(0.28))};
  tank.openTop = false;
  tank.fillDepth = Real(0.34);
  tank.wallThickness = Real(0.1);
  auto made = makeTank(coupling, tank);
  ASSERT_TRUE(test::succeeded(made));
  tick(bw.world, 2);
  const btTransform into(btQuaternion::getIdentity(), btVector3(0.14, 0.18, 0.14));
  crate.motion.setWorldTransform(into);
  body.setWorldTransform(into);
  const Vec3 half = Vec3::Constant(Real(0.059));
  ASSERT_GT(particlesInside(*fluid, into, half), 20u) << "the test needs displaced water";
  tick(bw.world);
  std::size_t overTheLid = 0;
  for (const Vec3& p : fluid->positions()) overTheLid += p.y() > tank.box.hi.y();
  EXPECT_EQ(overTheLid, 0u);
  EXPECT_EQ(particlesInside(*fluid, into, half), 0u);
}

TEST(GameContract, PutsTheFluidOutOfAKinematicBodyTeleportedIntoIt) {
  // A kinematic crate moved by its motion state from above the tank into
  // the water in one tick, as a game teleports one. Truth: no particle
  // inside it after the tick, and the water, at rest before, is not thrown
  // about: the crate stands still after the jump, so no particle may move
  // faster than free fall from the crate's height over the tick would give,
  // plus what a boundary's push-out of a particle overlapping it by up to
  // r gives in one step at most (r / dt_min with dt ≥ 1 ms here).
  Scene s(0, Real(0.6));
  btRigidBody& crate = *s.tank.box->body;
  crate.setCollisionFlags(crate.getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
  crate.setActivationState(DISABLE_DEACTIVATION);
  tick(s.tank.bw.world, 5);
  EXPECT_EQ(s.log.count(MessageKind::BodyJumped), 0);
  const btTransform into(btQuaternion::getIdentity(), btVector3(0.14, 0.12, 0.14));
  s.tank.box->motion.setWorldTransform(into);
  crate.setWorldTransform(into);
  const Vec3 e = fromBullet(s.tank.box->shape.getHalfExtentsWithMargin());
  const std::size_t landedOn = particlesInside(*s.tank.fluid, into, e);
  ASSERT_GT(landedOn, 20u) << "the crate must land on water";
  int steps = 0;
  std::size_t rescuedInFirstStep = 0;
  s.onStep = [&](const StepStats& st) {
    if (steps++ == 0) rescuedInFirstStep = st.rescuedParticles;
  };
  tick(s.tank.bw.world);
  EXPECT_EQ(s.log.count(MessageKind::BodyJumped), 1);
  // Out before the first step: the leak guard after it found none inside.
  EXPECT_EQ(rescuedInFirstStep, 0u) << "of " << landedOn << " particles the crate landed on";
  EXPECT_EQ(particlesInside(*s.tank.fluid, into, e), 0u);
  s.onStep = nullptr;
  tick(s.tank.bw.world, 30);
  EXPECT_EQ(s.log.count(MessageKind::BodyJumped), 1) << "standing still is no jump";
  EXPECT_FALSE(s.coupling().diverged());
}

TEST(GameContract, PutsBackEveryParticleFoundInsideAnyOfManyBodies) {
  // A floor of 24 kinematic boxes, side by side, with water resting on it,
  // and a particle written into each box, 1 cm under its top face, between
  // ticks, as a game's own code might. Truth: after the tick none is
  // inside any box: the step's pressure pushes most of them out, and the
  // leak guard puts the rest on their box's surface. With this many bodies
  // the guard bins the particles (fluid_coupling_subcycle.cpp): each box
  // tests only those its reach covers.
  BulletWorld bw;
  FluidDef def;
  def.particleRadius = Real(0.02);
  auto fluid = test::createFluid(def);
  ASSERT_TRUE(fluid);
  const Vec3 e(Real(0.06), Real(0.06), Real(0.06));
  std::vector<std::unique_ptr<test::BoxBody>> boxes;
  for (int i = 0; i < 6; ++i)
    for (int k = 0; k < 4; ++k)
      boxes.push_back(std::make_unique<test::BoxBody>(
          &bw.world, e, Real(0), Vec3(Real(0.12) * Real(i), 0, Real(0.12) * Real(k))));
  for (const auto& b : boxes) {
    b->body->setCollisionFlags(b->body->getCollisionFlags() |
                               btCollisionObject::CF_KINEMATIC_OBJECT);
    b->body->setActivationState(DISABLE_DEACTIVATION);
  }
  std::vector<Vec3> water;
  for (Real x = -0.04f; x < 0.65f; x += 0.04f)
    for (Real y = 0.08f; y < 0.2f; y += 0.04f)
      for (Real z = -0.04f; z < 0.41f; z += 0.04f) water.push_back(Vec3(x, y, z));
  fluid->addParticles(water);
  CouplingDef cdef;
  cdef.threads = 1;
  std::size_t rescued = 0;
  cdef.onFluidStep = [&](const StepStats& st) { rescued += st.rescuedParticles; };
  FluidCoupling coupling(bw.world, *fluid, cdef);
  for (const auto& b : boxes) ASSERT_TRUE(test::succeeded(coupling.addBody(*b->body)));
  tick(bw.world, 3);  // the water lands on the floor
  auto insideAny = [&] {
    std::size_t n = 0;
    for (const auto& b : boxes)
      n += particlesInside(*fluid, b->body->getCenterOfMassTransform(), e);
    return n;
  };
  ASSERT_EQ(insideAny(), 0u);
  {
    const std::span<Vec3> x = fluid->correctablePositions();
    const std::span<Vec3> v = fluid->correctableVelocities();
    ASSERT_GE(x.size(), 31 * boxes.size());
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      x[i * 31] = boxes[i]->centre() + Vec3(Real(0.005), e.y() - Real(0.01), 0);
      v[i * 31] = Vec3::Zero();
    }
  }
  ASSERT_EQ(insideAny(), boxes.size());
  rescued = 0;
  tick(bw.world);
  EXPECT_FALSE(coupling.diverged());
  EXPECT_EQ(insideAny(), 0u);
  EXPECT_GT(rescued, 0u);  // the rest the step's pressure pushed out
  // A particle written 10⁷ m away, then one not finite: the guard's bins
  // span the finite positions and grow coarse for the far one, so each
  // tick ends; the far particle falls on, the non-finite one flags the
  // fluid diverged with its message.
  fluid->correctablePositions()[0] = Vec3::Constant(Real(1e7));
  tick(bw.world);
  EXPECT_EQ(insideAny(), 0u);
  fluid->correctablePositions()[1] = Vec3::Constant(std::numeric_limits<Real>::quiet_NaN());
  tick(bw.world);
  EXPECT_TRUE(coupling.diverged());
}

TEST(GameContract, FluidFallsWithTheWorldsGravity) {
  // Truth: free fall. A lone particle far from everything falls at the
  // Bullet world's gravity, set after the coupling was made, not at
  // FluidDef::gravity; symplectic Euler gives v = g t exactly.
  BulletWorld bw;
  auto fluid = coarseFluid();
  ASSERT_TRUE(fluid);
  const Vec3 start(5, 5, 5);
  fluid->addParticles(std::span(&start, 1));
  Messages log;
  CouplingDef cdef;
  cdef.threads = 1;
  cdef.onMessage = log.hook();
  FluidCoupling coupling(bw.world, *fluid, cdef);
  const Vec3 g(Real(1.5), Real(-3.0), 0);
  bw.world.setGravity(toBullet(g));
  constexpr int kTicks = 6;
  tick(bw.world, kTicks);
  const double t = fluid->time();
  EXPECT_NEAR(t, kTicks * double(kTick), 1e-9);
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(double(fluid->velocities()[0][k]), double(g[k]) * t, 1e-4) << "axis " << k;
  EXPECT_EQ(fluid->def().gravity, g);
  // A gravity that is not finite is refused with a message; the fluid keeps
  // the last finite one.
  bw.world.setGravity(btVector3(0, std::numeric_limits<btScalar>::quiet_NaN(), 0));
  tick(bw.world);
  EXPECT_EQ(fluid->def().gravity, g);
  EXPECT_GE(log.count(MessageKind::BadGravity), 1);
  EXPECT_FALSE(fluid->setGravity(Vec3(0, std::numeric_limits<Real>::infinity(), 0)));
}

// The game's contact hook, a post-tick callback installed after the
// coupling, and a pre-tick one: each counts its calls.
int gamePostTicks = 0;
int gamePreTicks = 0;
int messagesBeforeGamePostTick = -1;
Messages* hookLog = nullptr;
void gamePostTick(btDynamicsWorld*, btScalar) {
  if (gamePostTicks++ == 0 && hookLog) messagesBeforeGamePostTick = int(hookLog->got.size());
}
void gamePreTick(btDynamicsWorld*, btScalar) { ++gamePreTicks; }

TEST(GameContract, ChainsAndReportsACallbackInstalledAfterTheCouplingAtThatTick) {
  Scene s(500, Real(0.2));
  tick(s.tank.bw.world, 2);
  hookLog = &s.log;
  gamePostTicks = 0;
  messagesBeforeGamePostTick = -1;
  s.tank.bw.world.setInternalTickCallback(gamePostTick, nullptr, false);
  const double fluidTime = s.tank.fluid->time();
  tick(s.tank.bw.world);
  // Reported inside the tick it happened in, before the game's hook ran.
  EXPECT_EQ(s.log.count(MessageKind::CallbackReplaced), 1);
  EXPECT_EQ(messagesBeforeGamePostTick, 1);
  EXPECT_FALSE(s.coupling().callbacksReplaced()) << "chained again";
  EXPECT_EQ(s.coupling().lastTick().missedTicks, 0u);
  tick(s.tank.bw.world, 3);
  EXPECT_EQ(gamePostTicks, 4) << "the game's hook runs every tick, after the coupling's";
  EXPECT_NEAR(s.tank.fluid->time() - fluidTime, 4 * double(kTick), 1e-9);
  // A pre-tick callback replaces the coupling's for one tick: that tick is
  // missed and reported then; the coupling chains it and goes on.
  gamePreTicks = 0;
  s.tank.bw.world.setInternalTickCallback(gamePreTick, nullptr, true);
  tick(s.tank.bw.world, 3);
  EXPECT_EQ(s.log.count(MessageKind::MissedTick), 1);
  EXPECT_EQ(s.coupling().lastTick().missedTicks, 1u);
  EXPECT_EQ(gamePreTicks, 3);
  EXPECT_NEAR(s.tank.fluid->time() - fluidTime, 6 * double(kTick), 1e-9);
  hookLog = nullptr;
}

TEST(GameContract, AbortDefaultFollowsTheLibrarysBuildNotTheIncludingProgramsNdebug) {
  // This file is compiled with the NDEBUG opposite to the library's (see
  // CMakeLists.txt): the default must still be the library's own.
#ifdef NDEBUG
  constexpr bool kThisFileDebug = false;
#else
  constexpr bool kThisFileDebug = true;
#endif
  ASSERT_NE(kThisFileDebug, bool(FLOTSAM_TEST_LIBRARY_DEBUG)) << "the build does not set this up";
  EXPECT_EQ(isLibraryDebugBuild(), bool(FLOTSAM_TEST_LIBRARY_DEBUG));
  EXPECT_EQ(CouplingDef{}.abortOnMisuse, bool(FLOTSAM_TEST_LIBRARY_DEBUG));
}

TEST(GameContract, DetachesWhenTheFluidWorldIsDestroyedFirst) {
  Scene s(500, Real(0.2));
  gamePreTicks = 0;
  s.tank.coupling.reset();
  s.tank.bw.world.setInternalTickCallback(gamePreTick, nullptr, true);
  CouplingDef def;
  def.threads = 1;
  def.abortOnMisuse = true;  // detaching is not misuse: never aborts
  def.onMessage = s.log.hook();
  s.tank.coupling = std::make_unique<FluidCoupling>(s.tank.bw.world, *s.tank.fluid, def);
  s.tank.handle = s.tank.coupling->addBody(*s.tank.box->body).valueOr(BodyHandle{});
  tick(s.tank.bw.world, 2);
  s.tank.fluid.reset();
  tick(s.tank.bw.world, 3);
  EXPECT_FALSE(s.coupling().attached());
  EXPECT_EQ(s.log.count(MessageKind::FluidDestroyed), 1);
  EXPECT_EQ(gamePreTicks, 5) << "the game's own callback keeps running";
  BoxBody other(&s.tank.bw.world, Vec3::Constant(Real(0.05)), 1, Vec3(1, 1, 1));
  const Result<BodyHandle> refused = s.coupling().addBody(*other.body);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().find("detached"), std::string::npos) << refused.error();
  EXPECT_TRUE(s.coupling().removeBody(s.tank.handle));
  s.tank.coupling.reset();
  tick(s.tank.bw.world);
  EXPECT_EQ(gamePreTicks, 6) << "the game's callback is back in place";
}

// A dynamic box of the game's, owned by the game (deleted by whoever the
// test says), 0.1 m across, 500 kg/m³.
btRigidBody* newFloater(const Vec3& centre) {
  auto* shape = new btBoxShape(btVector3(btScalar(0.05), btScalar(0.05), btScalar(0.05)));
  btVector3 inertia(0, 0, 0);
  shape->calculateLocalInertia(btScalar(0.5), inertia);
  btRigidBody::btRigidBodyConstructionInfo info(btScalar(0.5), nullptr, shape, inertia);
  info.m_startWorldTransform = btTransform(btQuaternion::getIdentity(), toBullet(centre));
  return new btRigidBody(info);
}

// A Bullet world of its own on the heap, a fluid tank made through the
// coupling (walls in both worlds) and one registered floater.
struct HeapScene {
  std::unique_ptr<BulletWorld> bw = std::make_unique<BulletWorld>();
  std::unique_ptr<FluidWorld> fluid;
  std::unique_ptr<FluidCoupling> coupling;
  std::optional<Tank> tank;
  btRigidBody* floater = newFloater(Vec3(Real(0.1), Real(0.15), Real(0.1)));
  Messages log;
  HeapScene() {
    FluidDef def;
    def.particleRadius = Real(0.02);
    fluid = test::createFluid(def);
    CouplingDef cdef;
    cdef.threads = 1;
    cdef.abortOnMisuse = true;  // a world going first is not misuse: never aborts
    cdef.onMessage = log.hook();
    Result<std::unique_ptr<FluidCoupling>> created = FluidCoupling::create(bw->world, *fluid, cdef);
    EXPECT_TRUE(test::succeeded(created));
    coupling = std::move(created).valueOr(nullptr);
    bw->world.addRigidBody(floater);
    EXPECT_TRUE(test::succeeded(coupling->addBody(*floater)));
    TankDef t;
    t.box = Aabb{Vec3::Zero(), Vec3(Real(0.2), Real(0.3), Real(0.2))};
    t.fillDepth = Real(0.12);
    Result<Tank> made = makeTank(*coupling, t);
    EXPECT_TRUE(test::succeeded(made));
    tank = std::move(made).take();
  }
  void deleteFloater() {
    delete floater->getCollisionShape();
    delete floater;
    floater = nullptr;
  }
};

// Bullet calls nobody from a world's destructor; the coupling's watch object
// (world_watch.h) is what tells it. Under ASan (CI's checked build) any
// touch of the freed world fails here.
TEST(GameContract, DetachesWhenTheBulletWorldIsDestroyedFirst) {
  HeapScene s;
  ASSERT_TRUE(s.coupling && s.tank);
  tick(s.bw->world, 3);
  const double t = s.fluid->time();
  EXPECT_GT(t, 0);
  EXPECT_TRUE(s.coupling->attached());
  const std::size_t walls = s.fluid->boundaryParticleCount() - s.coupling->sampleCount({1, 1});
  // The game tears its world down first, its bodies still in it.
  s.bw.reset();
  EXPECT_FALSE(s.coupling->attached());
  btRigidBody* late = newFloater(Vec3::Constant(1));
  const Result<BodyHandle> refused = s.coupling->addBody(*late);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().find("Bullet world"), std::string::npos) << refused.error();
  EXPECT_EQ(s.log.count(MessageKind::WorldDestroyed), 1);
  delete late->getCollisionShape();
  delete late;
  // Destroyed afterwards, in the wrong order too: neither touches the world.
  s.tank.reset();
  s.coupling.reset();
  EXPECT_EQ(s.fluid->boundaryParticleCount(), walls) << "the floater's samples left the fluid";
  EXPECT_EQ(s.fluid->time(), t);
  s.deleteFloater();
}

// Bullet's examples end with a loop that removes and deletes every object of
// the world, those of libraries included: the coupling's watch object and
// the tank's walls are not deleted twice, and the coupling, its watch gone,
// leaves the world alone.
TEST(GameContract, SurvivesAGameThatDeletesEveryObjectOfItsWorld) {
  HeapScene s;
  ASSERT_TRUE(s.coupling && s.tank);
  tick(s.bw->world, 2);
  btDiscreteDynamicsWorld& world = s.bw->world;
  for (int i = world.getNumCollisionObjects() - 1; i >= 0; --i) {
    btCollisionObject* obj = world.getCollisionObjectArray()[i];
    world.removeCollisionObject(obj);
    if (obj == s.floater) {
      s.deleteFloater();
    } else {
      delete obj;
    }
  }
  EXPECT_EQ(world.getNumCollisionObjects(), 0);
  EXPECT_FALSE(s.coupling->attached());
  const double t = s.fluid->time();
  tick(world, 2);  // the game goes on ticking its empty world
  EXPECT_EQ(s.fluid->time(), t) << "a detached coupling does not advance the fluid";
  EXPECT_EQ(s.log.count(MessageKind::WorldDestroyed), 1);
  s.tank.reset();
  s.coupling.reset();
  s.bw.reset();
}

TEST(GameContract, SharedOwnershipKeepsBothWorldsAliveWhateverTheGameDrops) {
  auto bullet = std::make_shared<BulletWorld>();
  std::shared_ptr<btDiscreteDynamicsWorld> world(bullet, &bullet->world);  // aliasing
  FluidDef def;
  def.particleRadius = Real(0.02);
  std::shared_ptr<FluidWorld> fluid = test::createFluid(def);
  ASSERT_TRUE(fluid);
  fluid->addBlock(Vec3::Zero(), Vec3::Constant(Real(0.16)));
  Result<std::unique_ptr<FluidCoupling>> created = FluidCoupling::create(world, fluid);
  ASSERT_TRUE(test::succeeded(created));
  std::unique_ptr<FluidCoupling> coupling = std::move(*created);
  const std::weak_ptr<BulletWorld> bulletAlive = bullet;
  const std::weak_ptr<FluidWorld> fluidAlive = fluid;
  world.reset();
  bullet.reset();
  fluid.reset();
  EXPECT_FALSE(bulletAlive.expired());
  EXPECT_FALSE(fluidAlive.expired());
  coupling->world().stepSimulation(kTick, 1, kTick);
  EXPECT_TRUE(coupling->attached());
  EXPECT_GT(coupling->fluid().time(), 0);
  coupling.reset();
  EXPECT_TRUE(bulletAlive.expired());
  EXPECT_TRUE(fluidAlive.expired());
  const auto refused = FluidCoupling::create(nullptr, nullptr);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().find("null"), std::string::npos);
}

TEST(GameContract, RefusesSettingsOutOfTheirRangeNamingThem) {
  BulletWorld bw;
  auto fluid = coarseFluid();
  ASSERT_TRUE(fluid);
  const auto refusal = [&](const std::function<void(CouplingDef&)>& set) {
    CouplingDef def;
    set(def);
    const auto created = FluidCoupling::create(bw.world, *fluid, def);
    return created ? std::string() : created.error();
  };
  EXPECT_EQ(refusal([](CouplingDef&) {}), "");
  EXPECT_EQ(refusal([](CouplingDef& d) { d.addedMass = 0; }), "") << "off is allowed";
  for (const double bad : {-0.5, 11.0, std::numeric_limits<double>::quiet_NaN()})
    EXPECT_NE(refusal([&](CouplingDef& d) { d.addedMass = bad; }).find("CouplingDef::addedMass"),
              std::string::npos)
        << bad;
  EXPECT_NE(refusal([](CouplingDef& d) { d.budgetCfl = 0; }).find("CouplingDef::budgetCfl"),
            std::string::npos);
  EXPECT_NE(refusal([](CouplingDef& d) { d.maxStepsPerTick = -1; }).find("maxStepsPerTick"),
            std::string::npos);
}

TEST(GameContract, RefusesASecondTankOnTheSameBox) {
  BulletWorld bw;
  std::string error;
  auto fluid = coarseFluid();
  ASSERT_TRUE(fluid);
  FluidCoupling coupling(bw.world, *fluid);
  coupling::TankDef tank;
  tank.box = Aabb{Vec3::Zero(), Vec3(Real(0.2), Real(0.3), Real(0.2))};
  tank.fillDepth = Real(0.1);
  auto first = makeTank(coupling, tank);
  ASSERT_TRUE(test::succeeded(first));
  const std::size_t particles = fluid->particleCount();
  const std::size_t boundary = fluid->boundaryParticleCount();
  coupling::TankDef same = tank;
  same.box.hi.x() += Real(0.005);  // the same box within r
  error = test::errorOf(makeTank(coupling, same));
  EXPECT_NE(error.find("TankDef.box"), std::string::npos) << error;
  EXPECT_NE(error.find("coincides"), std::string::npos) << error;
  EXPECT_EQ(fluid->particleCount(), particles);
  EXPECT_EQ(fluid->boundaryParticleCount(), boundary) << "no wall added";
  coupling::TankDef beside = tank;
  beside.box.lo.x() += 1;
  beside.box.hi.x() += 1;
  EXPECT_TRUE(test::succeeded(makeTank(coupling, beside)));
}

// A coupling over a coarse fluid that records its messages, and the tank
// of the tank-watch tests (0.2 × 0.3 × 0.2 m, filled 0.1 m deep), not made.
struct TankWatchWorld {
  BulletWorld bw;
  std::unique_ptr<FluidWorld> fluid = coarseFluid();
  Messages log;
  std::optional<FluidCoupling> coupling;
  coupling::TankDef tank;
  TankWatchWorld() {
    tank.box = Aabb{Vec3::Zero(), Vec3(Real(0.2), Real(0.3), Real(0.2))};
    tank.fillDepth = Real(0.1);
    if (!fluid) return;
    CouplingDef def;
    def.onMessage = log.hook();
    coupling.emplace(bw.world, *fluid, def);
  }
};

// A game that lets the Tank go (here a temporary) takes its Bullet walls
// with it while the fluid keeps its own: the coupling says so once, and a
// tank kept alive is never reported. Truth: the world's objects (the
// walls' bodies gone) and the fluid's boundary set (still there).
TEST(GameContract, SaysOnceWhenATanksBulletWallsLeaveTheWorldWhileTheFluidKeepsThem) {
  TankWatchWorld w;
  ASSERT_TRUE(w.coupling);
  BulletWorld& bw = w.bw;
  FluidWorld* fluid = w.fluid.get();
  Messages& log = w.log;
  FluidCoupling& coupling = *w.coupling;
  const coupling::TankDef kept = w.tank;
  auto keptTank = makeTank(coupling, kept);
  ASSERT_TRUE(test::succeeded(keptTank));
  const int objects = bw.world.getNumCollisionObjects();
  coupling::TankDef lost = kept;
  lost.box.lo.x() += 1;
  lost.box.hi.x() += 1;
  BoundaryId lostWalls;
  {
    auto lostTank = makeTank(coupling, lost);
    ASSERT_TRUE(test::succeeded(lostTank));
    lostWalls = lostTank->boundary;
  }  // the Tank goes, and its walls with it
  EXPECT_EQ(bw.world.getNumCollisionObjects(), objects) << "the lost tank's walls are gone";
  ASSERT_TRUE(fluid->load(lostWalls)) << "its fluid walls stay";
  tick(bw.world, 3);
  ASSERT_EQ(log.count(MessageKind::TankWallsLeftWorld), 1);
  const std::string& text = log.got.back().second;
  EXPECT_NE(text.find("[[1, 0, 0], [1.2, 0.3, 0.2]]"), std::string::npos) << text;
  EXPECT_NE(text.find("Keep the Tank"), std::string::npos) << text;
  // A tank whose Tank goes later, after ticks with its walls in place.
  coupling::TankDef later = kept;
  later.box.lo.z() += 1;
  later.box.hi.z() += 1;
  std::optional<Result<Tank>> laterTank(makeTank(coupling, later));
  ASSERT_TRUE(test::succeeded(*laterTank));
  tick(bw.world, 3);
  EXPECT_EQ(log.count(MessageKind::TankWallsLeftWorld), 1);
  laterTank.reset();
  tick(bw.world);
  EXPECT_EQ(log.count(MessageKind::TankWallsLeftWorld), 2);
  // A Tank that goes while the game adds more objects than its walls before
  // the next tick: the world holds more objects than before, and the walls
  // are still missed at that tick.
  coupling::TankDef busy = kept;
  busy.box.lo.z() += 2;
  busy.box.hi.z() += 2;
  std::optional<Result<Tank>> busyTank(makeTank(coupling, busy));
  ASSERT_TRUE(test::succeeded(*busyTank));
  tick(bw.world);
  const int before = bw.world.getNumCollisionObjects();
  busyTank.reset();
  btSphereShape pebble(Real(0.01));
  std::vector<std::unique_ptr<btCollisionObject>> added;
  for (int k = 0; k < 12; ++k) {
    added.push_back(std::make_unique<btCollisionObject>());
    added.back()->setCollisionShape(&pebble);
    bw.world.addCollisionObject(added.back().get());
  }
  ASSERT_GT(bw.world.getNumCollisionObjects(), before);
  tick(bw.world);
  EXPECT_EQ(log.count(MessageKind::TankWallsLeftWorld), 3) << "at the tick the walls went";
  for (auto& object : added) bw.world.removeCollisionObject(object.get());
  tick(bw.world);
  EXPECT_EQ(log.count(MessageKind::TankWallsLeftWorld), 3);
  // The game takes the fluid walls down too: nothing more to say.
  EXPECT_TRUE(fluid->removeBoundary(lostWalls));
  tick(bw.world, 2);
  EXPECT_EQ(log.count(MessageKind::TankWallsLeftWorld), 3);
  EXPECT_EQ(coupling.messageCount(MessageKind::TankWallsLeftWorld), 3u);
}

// A game that removes one wall of a tank from the Bullet world (its floor)
// while keeping the Tank lets bodies pass through that face while the water
// stays: the coupling says so once, naming the face. Truth: the world's
// objects (one wall gone, four in place).
TEST(GameContract, SaysOnceWhichFaceOfATankLostItsBulletWall) {
  TankWatchWorld w;
  ASSERT_TRUE(w.coupling);
  BulletWorld& bw = w.bw;
  Messages& log = w.log;
  const coupling::TankDef one = w.tank;
  auto tank = makeTank(*w.coupling, one);
  ASSERT_TRUE(test::succeeded(tank));
  ASSERT_EQ(tank->walls->size(), 5u) << "an open top";
  tick(bw.world, 2);
  EXPECT_EQ(log.count(MessageKind::TankWallsLeftWorld), 0) << "a tank kept whole is not reported";
  // The floor: the wall on the -y face (BoxFace bit 2).
  const int at = StaticWalls::indexOfWall(bw.world, one.box, 2);
  ASSERT_GE(at, 0);
  btCollisionObject* floor = bw.world.getCollisionObjectArray()[at];
  const int objects = bw.world.getNumCollisionObjects();
  bw.world.removeCollisionObject(floor);
  ASSERT_EQ(bw.world.getNumCollisionObjects(), objects - 1);
  EXPECT_EQ(StaticWalls::indexOfWall(bw.world, one.box, 2), -1);
  EXPECT_GE(StaticWalls::indexOfWall(bw.world, one.box), 0) << "the other four stay";
  tick(bw.world);
  ASSERT_EQ(log.count(MessageKind::TankWallsLeftWorld), 1) << "at the tick the floor went";
  const std::string& text = log.got.back().second;
  EXPECT_NE(text.find("-y face"), std::string::npos) << text;
  EXPECT_NE(text.find("[[0, 0, 0], [0.2, 0.3, 0.2]]"), std::string::npos) << text;
  tick(bw.world, 3);
  EXPECT_EQ(log.count(MessageKind::TankWallsLeftWorld), 1) << "once per tank";
  bw.world.addRigidBody(btRigidBody::upcast(floor));  // the Tank removes its walls at the end
}

// Without a coupling, the world's walls say where the tanks are.
TEST(GameContract, RefusesASecondTankOnTheSameBoxWithoutACoupling) {
  BulletWorld bw;
  std::string error;
  auto fluid = coarseFluid();
  ASSERT_TRUE(fluid);
  coupling::TankDef tank;
  tank.box = Aabb{Vec3::Zero(), Vec3(Real(0.2), Real(0.3), Real(0.2))};
  tank.fillDepth = Real(0.1);
  auto first = makeTank(bw.world, *fluid, tank);
  ASSERT_TRUE(test::succeeded(first));
  const int objects = bw.world.getNumCollisionObjects();
  coupling::TankDef same = tank;
  same.box.lo.y() -= Real(0.01);
  error = test::errorOf(makeTank(bw.world, *fluid, same));
  EXPECT_NE(error.find("coincides with a tank this Bullet world already has"), std::string::npos)
      << error;
  EXPECT_EQ(bw.world.getNumCollisionObjects(), objects) << "no wall added";
  // The first tank taken down, walls and samples: the box is free again.
  EXPECT_TRUE(fluid->removeBoundary(first->boundary));
  first->walls.reset();
  EXPECT_TRUE(test::succeeded(makeTank(bw.world, *fluid, same)));
}

TEST(GameContract, DefaultThreadsLeaveTheGameACore) {
  const char* env = std::getenv("OMP_NUM_THREADS");
  const std::string saved = env ? env : "";
  unsetenv("OMP_NUM_THREADS");
  const int hardware = int(std::max(1u, std::thread::hardware_concurrency()));
  EXPECT_EQ(embeddedThreadCount(), std::max(1, hardware - 1));
  BulletWorld bw;
  auto fluid = coarseFluid();
  ASSERT_TRUE(fluid);
  {
    FluidCoupling coupling(bw.world, *fluid);
    EXPECT_EQ(coupling.threads(), std::max(1, hardware - 1));
  }
  {
    CouplingDef three;
    three.threads = 3;
    FluidCoupling coupling(bw.world, *fluid, three);
    EXPECT_EQ(coupling.threads(), 3) << "what the game passes";
  }
  setenv("OMP_NUM_THREADS", "1", 1);
  EXPECT_EQ(embeddedThreadCount(), 1) << "the variable users already set";
  if (env)
    setenv("OMP_NUM_THREADS", saved.c_str(), 1);
  else
    unsetenv("OMP_NUM_THREADS");
}

TEST(GameContract, FlagsAFluidWithoutADomainAsDivergedWhenItBlowsUp) {
  // No domain to escape from (a game's pond without one): a particle thrown
  // at 500 m/s, far beyond what the water's fall of a few centimetres and
  // its resting body can give, stops the fluid, reported once.
  Scene s(500, Real(0.2));
  ASSERT_FALSE(s.tank.fluid->def().domain.has_value());
  tick(s.tank.bw.world, 3);
  EXPECT_FALSE(s.coupling().diverged()) << "settling water is no blow-up";
  EXPECT_FALSE(s.coupling().lastTick().blewUp);
  s.tank.fluid->correctableVelocities()[0] = Vec3(0, 500, 0);
  tick(s.tank.bw.world);
  EXPECT_TRUE(s.coupling().lastTick().blewUp);
  EXPECT_TRUE(s.coupling().diverged());
  EXPECT_EQ(s.log.count(MessageKind::FluidBlewUp), 1);
  const double stopped = s.tank.fluid->time();
  tick(s.tank.bw.world, 2);
  EXPECT_EQ(s.tank.fluid->time(), stopped) << "a diverged fluid stops advancing";
}

// A task system that, at its first loop, says it is inside a step and waits
// to be let go: a step held open, so that another thread's query meets it.
struct HeldStep {
  std::atomic<int> phase{0};  // 0 before, 1 inside the step, 2 let go
  TaskSystem tasks;
  HeldStep() {
    tasks.workerCount = 2;
    tasks.userContext = this;
    tasks.enqueueTask = [](TaskCallback* task, std::size_t items, std::size_t, void* ctx,
                           void* user) -> void* {
      auto* self = static_cast<HeldStep*>(user);
      int expected = 0;
      if (self->phase.compare_exchange_strong(expected, 1))
        while (self->phase.load() != 2) std::this_thread::yield();
      task(0, items, 0, ctx);
      return nullptr;
    };
    tasks.finishTask = [](void*, void*) {};
  }
};

TEST(GameContract, QueriesFromAnotherThreadAreAnsweredFromASnapshotOrRefusedDuringAStep) {
  auto fluid = coarseFluid();
  ASSERT_TRUE(fluid);
  fluid->addBlock(Vec3::Zero(), Vec3(Real(0.4), Real(0.2), Real(0.4)), Vec3(Real(0.3), 0, 0));
  StepContext ctx;
  ctx.threads = 1;
  for (int i = 0; i < 3; ++i) (void)fluid->step(ctx);
  const FluidQuery before(*fluid);
  ASSERT_FALSE(before.refused());
  const Vec3 at(Real(0.2), Real(0.1), Real(0.2));
  const std::optional<Real> height = before.surfaceHeight(at);
  const std::optional<Vec3> velocity = before.velocity(at);
  ASSERT_TRUE(height && velocity);
  HeldStep held;
  StepContext heldCtx;
  heldCtx.tasks = &held.tasks;
  std::thread stepper([&] { (void)fluid->step(heldCtx); });
  while (held.phase.load() != 1) std::this_thread::yield();
  // A step is running on the other thread.
  const FluidQuery during(*fluid);
  EXPECT_TRUE(during.refused());
  EXPECT_FALSE(during.surfaceHeight(at).has_value());
  EXPECT_FALSE(during.velocity(at).has_value());
  EXPECT_EQ(during.fluidFraction(at), 0);
  // The query made before answers as before: it owns its particles.
  EXPECT_EQ(before.surfaceHeight(at), height);
  EXPECT_EQ(before.velocity(at), velocity);
  held.phase.store(2);
  stepper.join();
  const FluidQuery after(*fluid);
  EXPECT_FALSE(after.refused());
  EXPECT_TRUE(after.surfaceHeight(at).has_value());
  EXPECT_NE(after.velocity(at), velocity) << "the step moved the fluid";
  EXPECT_EQ(before.velocity(at), velocity);
}

// Between the fluid steps of a Bullet tick (onFluidStep runs there, on the
// stepping thread) the coupling may be moving particles (its watch, the
// leak guard): a query from another thread is refused for the whole tick,
// while the ticking thread's own query answers.
TEST(GameContract, QueriesFromAnotherThreadAreRefusedThroughAWholeTick) {
  Scene s(500, Real(0.2));
  int steps = 0, refusedElsewhere = 0, answeredHere = 0;
  const Vec3 at(Real(0.1), Real(0.05), Real(0.1));
  s.onStep = [&](const StepStats&) {
    ++steps;
    std::thread other([&] { refusedElsewhere += FluidQuery(*s.tank.fluid).refused() ? 1 : 0; });
    other.join();
    answeredHere += FluidQuery(*s.tank.fluid).refused() ? 0 : 1;
  };
  tick(s.tank.bw.world, 2);
  ASSERT_GT(steps, 0);
  EXPECT_EQ(refusedElsewhere, steps);
  EXPECT_EQ(answeredHere, steps);
  s.onStep = nullptr;
  EXPECT_FALSE(FluidQuery(*s.tank.fluid).refused()) << "after the tick";
  EXPECT_TRUE(FluidQuery(*s.tank.fluid).surfaceHeight(at).has_value());
}

}  // namespace
}  // namespace flotsam::coupling
