// A frame that never runs away (fluid_coupling.h, "Slow motion"): under a
// step cap or a wall budget a tick takes no more than the budget allows,
// the fluid falls behind Bullet's time by what its steps leave and says so,
// and it is back at real time once calm.
#include "coupling_test_util.h"

#include <flotsam/coupling/bullet_state.h>
#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/static_walls.h>
#include <flotsam/coupling/tank.h>

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace flotsam::coupling {
namespace {

constexpr btScalar kTick = btScalar(1.0 / 60);

// A closed box of water (0.28 x 0.36 x 0.28 m, 0.24 m deep, r = 2 cm, the
// default solver) and a kinematic crate held above the water, which jump()
// sets deep into it in one tick, as a game teleports one. Closed, so that
// the spray the jump throws comes back down and the water calms. With
// `withFloater`, the box is 0.48 m long and a dynamic 6 cm crate of
// 500 kg/m³ floats at the far end.
struct Teleport {
  test::BulletWorld bw;
  std::unique_ptr<FluidWorld> fluid;
  std::unique_ptr<StaticWalls> walls;
  std::unique_ptr<test::BoxBody> crate;
  std::unique_ptr<test::BoxBody> floater;
  std::unique_ptr<FluidCoupling> coupling;
  std::vector<MessageKind> messages;

  explicit Teleport(CouplingDef def, bool withFloater = false,
                    std::string viscositySolver = "explicit") {
    const Real r = Real(0.02);
    inner = Aabb{Vec3::Zero(), withFloater ? Vec3(Real(0.48), Real(0.6), Real(0.28))
                                           : Vec3(Real(0.28), Real(0.36), Real(0.28))};
    FluidDef fdef;
    fdef.particleRadius = r;
    fdef.viscositySolver = std::move(viscositySolver);
    fluid = test::createFluid(fdef);
    BoundaryDef wallDef;
    wallDef.localPoints = sampleContainerWalls(inner, r, kAllFaces);
    wallDef.reportLoad = false;
    fluid->addBoundary(wallDef);
    walls = std::make_unique<StaticWalls>(bw.world, inner, kAllFaces, Real(0.1));
    const Vec3 above(Real(0.14), Real(0.3), Real(0.14));
    crate = std::make_unique<test::BoxBody>(&bw.world, Vec3::Constant(Real(0.059)), Real(0), above);
    btRigidBody& body = *crate->body;
    body.setCollisionFlags(body.getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
    body.setActivationState(DISABLE_DEACTIVATION);
    const Vec3 farEnd(Real(0.36), Real(0.24), Real(0.14));
    const Vec3 small = Vec3::Constant(Real(0.03));
    if (withFloater)
      floater = std::make_unique<test::BoxBody>(&bw.world, small, 500 * 8 * small.prod(), farEnd);
    fluid->addBlock(
        Vec3::Zero(), Vec3(inner.hi.x(), Real(0.24), Real(0.28)), Vec3::Zero(),
        [&](const Vec3& p) { return !floater || signedDistance(floater->shape, p - farEnd) > r; });
    def.threads = 1;
    def.abortOnMisuse = false;
    def.onMessage = [this](MessageKind k, std::string_view) { messages.push_back(k); };
    coupling = std::make_unique<FluidCoupling>(bw.world, *fluid, def);
    EXPECT_TRUE(test::succeeded(coupling->addBody(body)));
    if (floater) {
      const Result<BodyHandle> added = coupling->addBody(*floater->body);
      EXPECT_TRUE(test::succeeded(added));
      floaterHandle = added.valueOr(BodyHandle{});
    }
  }
  ~Teleport() {
    coupling.reset();
    floater.reset();
    crate.reset();
  }
  BodyHandle floaterHandle;
  Aabb inner;
  // True when nothing solid (the walls, the lid, the crate) is within
  // `reach` of the floater's bounding sphere: neither Bullet's contacts nor
  // the coupling's hold-off from static ones can touch it.
  [[nodiscard]] bool floaterClear(double reach) const {
    const Vec3 c = fromBullet(floater->body->getCenterOfMassPosition());
    const double radius = 0.03 * std::sqrt(3.0) + reach;
    for (int a = 0; a < 3; ++a)
      if (double(c[a] - inner.lo[a]) < radius || double(inner.hi[a] - c[a]) < radius) return false;
    const Vec3 k = fromBullet(crate->body->getCenterOfMassPosition());
    return double((c - k).norm()) > radius + 0.059 * std::sqrt(3.0);
  }
  void tick(int n = 1) {
    for (int k = 0; k < n; ++k) bw.world.stepSimulation(kTick, 1, kTick);
  }
  void jump() {
    const btTransform into(btQuaternion::getIdentity(), btVector3(0.14, 0.07, 0.14));
    crate->motion.setWorldTransform(into);
    crate->body->setWorldTransform(into);
  }
  // The water within 0.2 m of where the crate lands thrown up at `speed`,
  // as a game's explosion does. A teleport alone no longer stirs the water
  // to more steps than water at rest takes (the water it lands on goes up
  // its column to the surface, BodyGuard::pushOut); this does.
  void explode(Real speed) {
    const Vec3 centre(Real(0.14), Real(0.07), Real(0.14));
    const std::span<const Vec3> x = fluid->positions();
    const std::span<Vec3> v = fluid->correctableVelocities();
    for (std::size_t i = 0; i < x.size(); ++i)
      if ((x[i] - centre).norm() < Real(0.2)) v[i].y() += speed;
  }
  [[nodiscard]] int count(MessageKind k) const {
    return int(std::count(messages.begin(), messages.end(), k));
  }
  [[nodiscard]] bool finite() const {
    for (const Vec3& x : fluid->positions())
      if (!x.allFinite()) return false;
    for (const Vec3& v : fluid->velocities())
      if (!v.allFinite()) return false;
    return true;
  }
};

// m/s: the fastest fluid particle.
double fastest(const FluidWorld& fluid) {
  double v = 0;
  for (const Vec3& u : fluid.velocities()) v = std::max(v, double(u.norm()));
  return v;
}

// The tick as Bullet hands it to the callbacks (btScalar).
const double kBulletTick = double(kTick);

// What a run of a teleport does, tick by tick after the jump.
struct TeleportRun {
  std::vector<TickStats> ticks;
  std::vector<double> advanced;  // s: the fluid's own clock, per tick
  double worstCfl = 0;           // max over steps of dt · v_max / 2r
  int episodes = 0;              // runs of slow-motion ticks
  int behindMessages = 0;
  bool finite = true, diverged = false;
  double fluidTime = 0;
  std::uint64_t hash = 0;
};

TeleportRun teleport(CouplingDef def, int after) {
  TeleportRun run;
  // The CFL number of each step: its dt times the fastest particle it
  // started from (after the leak guard of the step before), over 2r. Not
  // for the first step after the jump: the tick pushes the water out of
  // the crate's new volume before it (BodyJumped), so the velocities it
  // starts from are not those the test set (8.03304 m/s set, 8.03288 at
  // the step's start in one run).
  const FluidWorld* fluid = nullptr;
  double speedBefore = 0;
  bool measured = false;
  def.onFluidStep = [&](const StepStats& s) {
    if (measured) run.worstCfl = std::max(run.worstCfl, s.dt * speedBefore / 0.04);
    measured = true;
    speedBefore = fastest(*fluid);
  };
  Teleport t(def);
  fluid = t.fluid.get();
  for (int k = 0; k < 20; ++k) t.tick();
  EXPECT_FALSE(t.coupling->lastTick().slowMotion) << "the water at rest already falls behind";
  EXPECT_EQ(t.coupling->lastTick().fluidBehind, 0);
  t.jump();
  t.explode(Real(8));
  measured = false;
  bool slow = false;
  for (int k = 0; k < after; ++k) {
    const double before = t.fluid->time();
    speedBefore = fastest(*t.fluid);
    t.tick();
    run.ticks.push_back(t.coupling->lastTick());
    run.advanced.push_back(t.fluid->time() - before);
    const TickStats& s = run.ticks.back();
    run.episodes += s.slowMotion && !slow;
    slow = s.slowMotion;
  }
  run.behindMessages = t.count(MessageKind::FluidBehind);
  run.finite = t.finite();
  run.diverged = t.coupling->diverged();
  run.fluidTime = t.fluid->time();
  run.hash = t.fluid->stateHash();
  return run;
}

TEST(FrameCap, ATeleportIntoTheWaterTakesNoMoreStepsThanTheCapAndTheFluidFallsBehind) {
  constexpr int kCap = 4;  // the water at rest takes 4 steps a tick (dt_max)
  constexpr int kAfter = 90;
  // Without a cap the ticks of the jump and the explosion take several
  // times the steps.
  CouplingDef none;
  const TeleportRun free = teleport(none, 5);
  int most = 0;
  for (const TickStats& s : free.ticks) most = std::max(most, s.fluidSteps);
  ASSERT_GT(most, 2 * kCap)
      << "the jump and the explosion no longer need more than the cap: the test proves nothing";
  EXPECT_EQ(free.behindMessages, 0);

  CouplingDef capped;
  capped.maxStepsPerTick = kCap;
  const TeleportRun run = teleport(capped, kAfter);
  ASSERT_EQ(run.ticks.size(), std::size_t(kAfter));
  EXPECT_TRUE(run.finite);
  EXPECT_FALSE(run.diverged);
  // Steps never longer than the fluid survives: the budget's CFL number.
  EXPECT_LE(run.worstCfl, capped.budgetCfl + 1e-6);
  double behind = 0;
  int slowTicks = 0;
  for (int k = 0; k < kAfter; ++k) {
    const TickStats& s = run.ticks[std::size_t(k)];
    EXPECT_LE(s.fluidSteps, kCap) << "tick " << k;
    // What the tick says is what the fluid's own clock did.
    EXPECT_NEAR(s.fluidAdvanced, run.advanced[std::size_t(k)], 1e-12) << "tick " << k;
    EXPECT_NEAR(s.shortfall, kBulletTick - run.advanced[std::size_t(k)], 1e-9) << "tick " << k;
    EXPECT_EQ(s.slowMotion, s.shortfall > 0) << "tick " << k;
    EXPECT_EQ(s.overBudget, s.slowMotion) << "tick " << k;
    EXPECT_FALSE(s.wallBound);
    behind += s.shortfall;
    EXPECT_NEAR(s.fluidBehind, behind, 1e-9) << "tick " << k;
    slowTicks += s.slowMotion;
  }
  EXPECT_TRUE(run.ticks.front().slowMotion) << "the jump's tick is the one over the cap";
  EXPECT_GT(slowTicks, 0);
  // Reported once per run of slow ticks; Bullet's time less the fluid's.
  EXPECT_EQ(run.behindMessages, run.episodes);
  EXPECT_NEAR(run.fluidTime, (20 + kAfter) * kBulletTick - behind, 1e-9);
  // Calm again: back at real time, the lost time not made up.
  for (int k = kAfter - 30; k < kAfter; ++k) {
    EXPECT_FALSE(run.ticks[std::size_t(k)].slowMotion) << "tick " << k;
    EXPECT_NEAR(run.advanced[std::size_t(k)], kBulletTick, 1e-9) << "tick " << k;
  }
  // Deterministic: the same bits again.
  EXPECT_EQ(teleport(capped, kAfter).hash, run.hash);
}

TEST(FrameCap, AWallBudgetStopsTheStepsOfATickBeforeItRunsPastOneAndAHalfTimesIt) {
  // The budget's clock is the test's: each fluid step costs 0.2 ms and
  // 0.3 ms per solver iteration, so the bound is exact and no timing flakes.
  double clock = 0;
  CouplingDef def;
  def.tickBudgetSeconds = 0.004;  // the water at rest: 4 steps of about 0.8 ms
  def.clock = [&clock] { return clock; };
  const FluidWorld* fluid = nullptr;
  double speedBefore = 0, worstCfl = 0;
  int steps = 0;
  TeleportRun run;
  {
    CouplingDef d = def;
    d.onFluidStep = [&](const StepStats& s) {
      clock += 0.2e-3 + 0.3e-3 * s.solverIterations;
      worstCfl = std::max(worstCfl, s.dt * speedBefore / 0.04);
      speedBefore = fastest(*fluid);
      ++steps;
    };
    Teleport t(d);
    fluid = t.fluid.get();
    for (int k = 0; k < 20; ++k) t.tick();
    EXPECT_FALSE(t.coupling->lastTick().slowMotion);
    EXPECT_FALSE(t.coupling->lastTick().budgetBound) << "at rest the budget holds without a bound";
    // The teleport alone stirs the water to a bound or not by a few
    // iterations (BodyGuard::pushOut); the explosion always does.
    t.jump();
    t.explode(Real(2));
    for (int k = 0; k < 90; ++k) {
      const double before = t.fluid->time();
      const double start = clock;
      speedBefore = fastest(*t.fluid);
      t.tick();
      run.ticks.push_back(t.coupling->lastTick());
      run.advanced.push_back(t.fluid->time() - before);
      EXPECT_NEAR(run.ticks.back().wallSeconds, clock - start, 1e-12) << "the game's clock";
    }
    run.behindMessages = t.count(MessageKind::FluidBehind);
    run.finite = t.finite();
    run.diverged = t.coupling->diverged();
  }
  EXPECT_TRUE(run.finite);
  EXPECT_FALSE(run.diverged);
  EXPECT_LE(worstCfl, def.budgetCfl + 1e-6);
  int wallBound = 0;
  for (std::size_t k = 0; k < run.ticks.size(); ++k) {
    const TickStats& s = run.ticks[k];
    EXPECT_LE(s.wallSeconds, kTickBudgetSlack * def.tickBudgetSeconds + 1e-12) << "tick " << k;
    EXPECT_NEAR(s.shortfall, kBulletTick - run.advanced[k], 1e-9) << "tick " << k;
    wallBound += s.wallBound;
    if (s.wallBound) {
      EXPECT_TRUE(s.slowMotion);
    }
  }
  EXPECT_GT(wallBound, 0) << "the wall budget never stopped a tick: the test proves nothing";
  EXPECT_GE(run.behindMessages, 1);
  for (std::size_t k = run.ticks.size() - 30; k < run.ticks.size(); ++k)
    EXPECT_FALSE(run.ticks[k].slowMotion) << "tick " << k << ": calm water keeps real time";
}

// What crates in a tank under a wall budget end as: the fastest crate, m/s,
// and the mean compression of the water over the last ticks.
struct BudgetRun {
  bool diverged = false, finite = true;
  double fastestCrate = 0, lateCompression = 0;
  int wallBound = 0, ticks = 0;
  double worstWall = 0;  // s, the longest tick on the budget's clock
};

// Three 12 cm crates (200, 900 and 2,000 kg/m³) dropped onto 0.3 m of water
// (r = 12.5 mm, about 2,500 particles, the implicit viscosity: no viscous
// step bound) in a 60 Hz loop under a 2 ms wall budget, on the test's
// clock: 0.2 ms a step and 0.3 ms an iteration of any solve, so the budget
// affords each solve its least, kMinBudgetIterations, on steps the budget
// stretches to the whole tick.
BudgetRun cratesUnderABudget(double budgetSeconds) {
  test::BulletWorld bw;
  FluidDef fdef;
  fdef.particleRadius = Real(0.0125);
  fdef.viscositySolver = "implicit";
  auto fluid = test::createFluid(fdef);
  double clock = 0;
  CouplingDef def;
  def.threads = 2;
  def.tickBudgetSeconds = budgetSeconds;
  def.clock = [&clock] { return clock; };
  std::vector<double> compression;
  def.onFluidStep = [&](const StepStats& s) {
    clock += 0.2e-3 + 0.3e-3 * (s.solverIterations + s.viscosityIterations);
    compression.push_back(s.avgDensityError);
  };
  FluidCoupling coupling(bw.world, *fluid, def);
  const Vec3 half = Vec3::Constant(Real(0.06));
  std::vector<std::unique_ptr<test::BoxBody>> crates;
  const double densities[] = {200, 900, 2000};
  for (int i = 0; i < 3; ++i) {
    const Vec3 at(Real(0.1 + 0.13 * i), Real(0.36), Real(0.18 + 0.04 * (i % 2)));
    crates.push_back(
        std::make_unique<test::BoxBody>(&bw.world, half, Real(densities[i] * 8 * half.prod()), at));
    EXPECT_TRUE(test::succeeded(coupling.addBody(*crates.back()->body)));
  }
  TankDef tank;
  tank.box = Aabb{Vec3::Zero(), Vec3(Real(0.46), Real(0.6), Real(0.36))};
  tank.fillDepth = Real(0.3);
  tank.wallThickness = Real(0.2);
  const auto made = makeTank(coupling, tank);
  EXPECT_TRUE(test::succeeded(made));
  BudgetRun run;
  constexpr int kTicks = 90;
  for (; run.ticks < kTicks && !coupling.diverged(); ++run.ticks) {
    bw.world.stepSimulation(kTick, 1, kTick);
    const TickStats& t = coupling.lastTick();
    run.wallBound += t.wallBound;
    run.worstWall = std::max(run.worstWall, t.wallSeconds);
  }
  run.diverged = coupling.diverged();
  for (const auto& c : crates) {
    const btVector3 v = c->body->getLinearVelocity();
    run.finite = run.finite && std::isfinite(double(v.length()));
    run.fastestCrate = std::max(run.fastestCrate, double(v.length()));
  }
  const std::size_t last = std::min<std::size_t>(30, compression.size());
  for (std::size_t k = compression.size() - last; k < compression.size(); ++k)
    run.lateCompression = std::max(run.lateCompression, compression[k]);
  return run;
}

TEST(FrameCap, AWallBudgetThatCutsTheSolvesShortensTheStepsInsteadOfBlowingUp) {
  const double budget = 0.002;
  const BudgetRun run = cratesUnderABudget(budget);
  std::printf(
      "[ measured ] %d ticks, %d bound by the wall; fastest crate %.3f m/s; mean "
      "compression in the last 30 steps up to %.4f; longest tick %.2f ms\n",
      run.ticks, run.wallBound, run.fastestCrate, run.lateCompression, 1e3 * run.worstWall);
  EXPECT_FALSE(run.diverged);
  EXPECT_TRUE(run.finite);
  EXPECT_GT(run.wallBound, 0) << "the budget never bound: the test proves nothing";
  EXPECT_LE(run.worstWall, kTickBudgetSlack * budget + 1e-12);
  // Truth: energy. Crates dropped from 6 cm above the water move no faster
  // than their fall gives, √(2 g 0.06 m) ≈ 1.1 m/s, in water that carries
  // them; a blow-up throws them at tens of m/s.
  EXPECT_LT(run.fastestCrate, std::sqrt(2 * 9.81 * 0.06));
}

TEST(FrameCap, ADynamicBodyInTheFluidSlowsDownWithIt) {
  // A floater in the water while a teleport elsewhere puts the fluid in
  // slow motion: its velocity changes by what the fluid's impulse and
  // gravity give over the time the fluid covered, τ = fluidAdvanced, not
  // over Bullet's tick T (gravity over T would sink it by g (T − τ) a tick;
  // the load averaged over T would lift it by less than the fluid gave).
  CouplingDef def;
  def.maxStepsPerTick = 1;
  Teleport t(def, true);
  btRigidBody& body = *t.floater->body;
  const double mass = 1 / double(body.getInvMass());
  const double g = double(t.bw.world.getGravity().y());
  for (int k = 0; k < 20; ++k) t.tick();
  int checked = 0;
  for (int k = 0; k < 30; ++k) {
    const double before = double(body.getLinearVelocity().y());
    // Clear of everything solid over the tick, at the start and the end.
    const bool clearBefore =
        t.floaterClear(2 * double(body.getLinearVelocity().length()) * kBulletTick + 0.01);
    t.tick();
    const TickStats& s = t.coupling->lastTick();
    const auto load = t.coupling->tickLoad(t.floaterHandle);
    ASSERT_TRUE(load.has_value());
    const bool clear =
        clearBefore &&
        t.floaterClear(2 * double(body.getLinearVelocity().length()) * kBulletTick + 0.01);
    if (!s.slowMotion || load->force.y() == 0 || !clear) continue;
    const double tau = s.fluidAdvanced;
    ASSERT_LT(tau, kBulletTick * (1 - 1e-3));
    const double dv = double(body.getLinearVelocity().y()) - before;
    const double expected = (double(load->force.y()) / mass + g) * tau;
    EXPECT_NEAR(dv, expected, 1e-4 * (std::abs(expected) + 1) + 1e-5)
        << "tick " << k << ": tau " << tau << " of " << kBulletTick;
    ++checked;
  }
  EXPECT_GE(checked, 5) << "few slow ticks with the floater clear in the water: the test proves "
                           "little";
  EXPECT_TRUE(t.finite());
}

TEST(FrameCap, ABlowUpUnderTheCapIsFlaggedDivergedNotSlowMotion) {
  // The fluid has no domain: a particle at 500 m/s, far beyond what its
  // fall can give, is a blow-up; under a cap it stops the fluid, and the
  // tick says diverged, not behind.
  CouplingDef def;
  def.maxStepsPerTick = 4;
  Teleport t(def);
  ASSERT_FALSE(t.fluid->def().domain.has_value());
  for (int k = 0; k < 5; ++k) t.tick();
  t.fluid->correctableVelocities()[0] = Vec3(0, 500, 0);
  t.tick();
  const TickStats& s = t.coupling->lastTick();
  EXPECT_TRUE(s.blewUp);
  EXPECT_TRUE(t.coupling->diverged());
  EXPECT_FALSE(s.slowMotion);
  EXPECT_EQ(s.fluidBehind, 0);
  EXPECT_LE(s.fluidSteps, 4);
  EXPECT_EQ(t.count(MessageKind::FluidBlewUp), 1);
  EXPECT_EQ(t.count(MessageKind::FluidBehind), 0);
  const double stopped = t.fluid->time();
  t.tick();
  EXPECT_EQ(t.fluid->time(), stopped) << "a diverged fluid stops advancing";
  EXPECT_FALSE(t.coupling->lastTick().slowMotion);
}

TEST(FrameCap, ABodyBulletMovesAfterTheFluidDivergedIsNoJump) {
  // Once the fluid has stopped, the coupling no longer moves the bodies in
  // it: Bullet alone does, and where the last fluid tick left a body says
  // nothing about where it is now. A floater falling freely for half a
  // second was reported as jumping at every tick from the sixth on.
  CouplingDef def;
  def.maxStepsPerTick = 4;
  Teleport t(def, /*withFloater=*/true);
  for (int k = 0; k < 5; ++k) t.tick();
  t.fluid->correctableVelocities()[0] = Vec3(0, 500, 0);
  t.tick();
  ASSERT_TRUE(t.coupling->diverged());
  const btVector3 before = t.floater->body->getCenterOfMassPosition();
  t.tick(30);
  const btVector3 after = t.floater->body->getCenterOfMassPosition();
  EXPECT_GT(double((after - before).length()), 0.1) << "Bullet moved the floater";
  EXPECT_EQ(t.count(MessageKind::BodyJumped), 0);
  EXPECT_EQ(t.count(MessageKind::FluidBlewUp), 1);
}

// An open tank of 0.24 m of water (r = 2 cm, the default solver), no
// domain, a cap of 4 steps a tick; pumped up by 2 m/s every tick after
// five (a blow-up's growth, played by the test) until flagged, 60 ticks at
// most. A body made in `bw` before pump() may join it, with the coupling's
// `addedMass`.
struct PumpedTank {
  double addedMass = kDefaultAddedMass;
  test::BulletWorld bw;
  std::unique_ptr<StaticWalls> walls;
  std::unique_ptr<FluidWorld> fluid =
      test::makeTankFluid(bw, Aabb{Vec3::Zero(), Vec3(Real(0.28), Real(0.36), Real(0.28))},
                          Real(0.02), /*domainCheck=*/false, walls, "dfsph");
  std::unique_ptr<FluidCoupling> coupling;
  // Ticks pumped; `each` after every one of them.
  int pump(btRigidBody* body, const std::function<void()>& each = {}) {
    fluid->addBlock(Vec3::Zero(), Vec3(Real(0.28), Real(0.24), Real(0.28)));
    CouplingDef def;
    def.threads = 1;
    def.maxStepsPerTick = 4;
    def.abortOnMisuse = false;
    def.addedMass = addedMass;
    coupling = std::make_unique<FluidCoupling>(bw.world, *fluid, def);
    if (body) {
      EXPECT_TRUE(test::succeeded(coupling->addBody(*body)));
    }
    for (int k = 0; k < 5; ++k) bw.world.stepSimulation(kTick, 1, kTick);
    int ticks = 0;
    for (; ticks < 60 && !coupling->diverged(); ++ticks) {
      for (Vec3& v : fluid->correctableVelocities()) v.y() += 2;
      bw.world.stepSimulation(kTick, 1, kTick);
      if (each) each();
    }
    return ticks;
  }
  ~PumpedTank() { coupling.reset(); }
};

TEST(FrameCap, ABlowUpThatThrowsTheWaterUpIsFlaggedAsItSpeedsUp) {
  // The pumped tank: the water rises as it speeds up. Truth: energy.
  // Nothing in the tank gives more than √(2 g 0.24 m) ≈ 2.2 m/s, so it is
  // flagged before it passes kBlowUpFactor times that (43 m/s). A bound
  // that followed the highest water ever held grew with the speed: flagged
  // after 40 ticks, at 78 m/s.
  PumpedTank t;
  ASSERT_TRUE(t.fluid);
  const int ticks = t.pump(nullptr);
  EXPECT_TRUE(t.coupling->diverged());
  EXPECT_TRUE(t.coupling->lastTick().blewUp);
  EXPECT_LE(fastest(*t.fluid), kBlowUpFactor * std::sqrt(2 * 9.81 * 0.24));
  std::printf("[ measured ] flagged after %d ticks, at up to %.1f m/s\n", ticks, fastest(*t.fluid));
}

TEST(FrameCap, ABodyTheFluidThrowsLicensesNoFasterFluid) {
  // The pumped tank with a 0.001 ρ0 box floating on it: the water throws
  // the box far faster than itself. Truth: energy again. The box's energy
  // came from the fluid, so it licenses nothing, and the blow-up is flagged
  // before the water passes 43 m/s. Counted as a body the game moves, the
  // thrown box licensed kBlowUpFactor times its own speed, and the water
  // ran at 118 m/s unflagged through the 60 ticks. The box's least
  // inertia (CouplingDef::addedMass) is off: with it the water carries the
  // box along instead of throwing it, and the rule must hold for any body
  // the fluid throws.
  PumpedTank t;
  t.addedMass = 0;
  ASSERT_TRUE(t.fluid);
  const Vec3 half = Vec3::Constant(Real(0.04));
  const Vec3 centre(Real(0.14), Real(0.24) + half.y(), Real(0.14));
  test::BoxBody box(&t.bw.world, half, Real(1) * 8 * half.prod(), centre);
  double boxFastest = 0;
  const int ticks = t.pump(box.body.get(), [&] {
    boxFastest = std::max(boxFastest, double(box.body->getLinearVelocity().length()));
  });
  ASSERT_GT(boxFastest, kBlowUpFactor * std::sqrt(2 * 9.81 * 0.24) / 4)
      << "the water did not throw the box fast: the test proves nothing";
  EXPECT_TRUE(t.coupling->diverged());
  EXPECT_TRUE(t.coupling->lastTick().blewUp);
  EXPECT_LE(fastest(*t.fluid), kBlowUpFactor * std::sqrt(2 * 9.81 * 0.24));
  std::printf("[ measured ] flagged after %d ticks, water at up to %.1f m/s, the box at %.1f\n",
              ticks, fastest(*t.fluid), boxFastest);
  t.coupling.reset();  // before the box
}

TEST(FrameCap, ASnapshotInSlowMotionGoesOnAsTheRunDid) {
  // Saved in the middle of a run of slow ticks: the lag, the run's state
  // (no second FluidBehind) and the ticks after it come back bit for bit.
  CouplingDef def;
  def.maxStepsPerTick = 4;
  Teleport t(def);
  for (int k = 0; k < 20; ++k) t.tick();
  t.jump();
  t.explode(Real(8));
  t.tick(2);
  ASSERT_TRUE(t.coupling->lastTick().slowMotion);
  const double behind = t.coupling->lastTick().fluidBehind;
  ASSERT_GT(behind, 0);
  const SnapshotBytes fluidState = t.coupling->save();
  const SnapshotBytes bulletState = saveBulletState(t.bw.world);
  const int messages = t.count(MessageKind::FluidBehind);
  t.tick(10);
  const std::uint64_t hash = t.fluid->stateHash();
  const double behindAfter = t.coupling->lastTick().fluidBehind;
  const Result<void> bullet = restoreBulletState(t.bw.world, bulletState);
  ASSERT_TRUE(bullet) << bullet.error();
  const Result<void> coupled = t.coupling->restore(fluidState);
  ASSERT_TRUE(coupled) << coupled.error();
  EXPECT_EQ(t.coupling->lastTick().fluidBehind, behind);
  EXPECT_TRUE(t.coupling->lastTick().slowMotion);
  const int before = t.count(MessageKind::FluidBehind);
  t.tick();
  EXPECT_EQ(t.count(MessageKind::FluidBehind), before) << "the same run of slow ticks";
  t.tick(9);
  EXPECT_EQ(t.fluid->stateHash(), hash);
  EXPECT_EQ(t.coupling->lastTick().fluidBehind, behindAfter);
  EXPECT_EQ(messages, 1);
}

}  // namespace
}  // namespace flotsam::coupling
