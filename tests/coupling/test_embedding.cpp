// The embedding contract (fluid_coupling.h): one coupling per world and per
// fluid, a replaced tick callback noticed, the frame budget, per-tick loads.
#include "coupling_test_util.h"

#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/shape_sampling.h>
#include <flotsam/coupling/tank.h>

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace flotsam::coupling {
namespace {

using test::Tank;
using TestTank = test::TankDef;

constexpr double kTick = 1.0 / 60;
// The tick as Bullet hands it to the callbacks (btScalar): the fluid's time
// is a sum of these.
const double kBulletTick = double(btScalar(kTick));

TestTank smallTank() {
  TestTank d;
  d.particleRadius = Real(0.02);
  d.size = Vec3(Real(0.32), Real(0.4), Real(0.24));
  d.depth = Real(0.2);
  d.bodyCentre = Vec3(Real(0.16), Real(0.2), Real(0.12));
  d.solver = "dfsph";
  return d;
}

void tick(btDiscreteDynamicsWorld& w, int ticks = 1) {
  for (int k = 0; k < ticks; ++k) w.stepSimulation(btScalar(kTick), 1, btScalar(kTick));
}

TEST(Embedding, RefusesASecondCouplingOnOneWorldOrOneFluid) {
  Tank tank(smallTank());
  ASSERT_TRUE(tank.coupling);
  const auto sameWorld = FluidCoupling::create(tank.bw.world, *tank.fluid);
  ASSERT_FALSE(sameWorld);
  EXPECT_NE(sameWorld.error().find("already has a FluidCoupling"), std::string::npos)
      << sameWorld.error();
  EXPECT_THROW(FluidCoupling(tank.bw.world, *tank.fluid), std::logic_error);
  // The same fluid in another world.
  test::BulletWorld other;
  const auto sameFluid = FluidCoupling::create(other.world, *tank.fluid);
  ASSERT_FALSE(sameFluid);
  EXPECT_NE(sameFluid.error().find("already coupled"), std::string::npos) << sameFluid.error();
  // A fresh fluid in the other world is fine, and the first coupling still runs.
  FluidDef def;
  def.particleRadius = Real(0.02);
  auto fluid2 = test::createFluid(def);
  ASSERT_TRUE(fluid2);
  EXPECT_TRUE(test::succeeded(FluidCoupling::create(other.world, *fluid2)));
  tick(tank.bw.world);
  EXPECT_GT(tank.fluid->steps(), 0u);
  // Settings out of range are refused with the field named.
  test::BulletWorld third;
  auto fluid3 = test::createFluid(def);
  ASSERT_TRUE(fluid3);
  CouplingDef bad;
  bad.maxStepsPerTick = -1;
  const auto refused = FluidCoupling::create(third.world, *fluid3, bad);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().find("maxStepsPerTick"), std::string::npos) << refused.error();
}

void userPreTick(btDynamicsWorld*, btScalar) {}

int userPreTicks = 0;
void countingPreTick(btDynamicsWorld*, btScalar) { ++userPreTicks; }

TEST(Embedding, NoticesAPreTickCallbackInstalledAfterTheCouplingAndChainsIt) {
  TestTank d = smallTank();
  Tank tank(d);
  ASSERT_TRUE(tank.coupling);
  tick(tank.bw.world, 2);
  EXPECT_EQ(tank.coupling->lastTick().missedTicks, 0u);
  EXPECT_FALSE(tank.coupling->callbacksReplaced());
  const double fluidTime = tank.fluid->time();
  EXPECT_NEAR(fluidTime, 2 * kBulletTick, 1e-9);
  // abortOnMisuse is the default in debug builds; this test reads the report.
  tank.coupling.reset();
  CouplingDef quiet;
  quiet.abortOnMisuse = false;
  std::vector<MessageKind> kinds;
  quiet.onMessage = [&](MessageKind k, std::string_view) { kinds.push_back(k); };
  tank.coupling = std::make_unique<FluidCoupling>(tank.bw.world, *tank.fluid, quiet);
  tank.handle = tank.coupling->addBody(*tank.box->body).valueOr(BodyHandle{});
  userPreTicks = 0;
  tank.bw.world.setInternalTickCallback(countingPreTick, nullptr, true);
  tick(tank.bw.world);
  // The tick it replaced the coupling's is lost, and reported at that tick.
  EXPECT_EQ(tank.coupling->lastTick().missedTicks, 1u);
  EXPECT_EQ(tank.fluid->time(), fluidTime) << "the fluid advanced without its callback";
  ASSERT_EQ(kinds.size(), 1u);
  EXPECT_EQ(kinds[0], MessageKind::MissedTick);
  // From then on the coupling's runs again, the user's chained after it.
  EXPECT_FALSE(tank.coupling->callbacksReplaced());
  tick(tank.bw.world, 2);
  EXPECT_EQ(userPreTicks, 3);
  EXPECT_EQ(tank.coupling->takeReport().missedTicks, 1u);
  EXPECT_NEAR(tank.fluid->time(), fluidTime + 2 * kBulletTick, 1e-9);
}

TEST(EmbeddingDeathTest, AbortsOnAReplacedCallbackWhenAskedTo) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(
      {
        Tank tank(smallTank());
        tank.coupling.reset();
        CouplingDef loud;
        loud.abortOnMisuse = true;
        tank.coupling = std::make_unique<FluidCoupling>(tank.bw.world, *tank.fluid, loud);
        tank.bw.world.setInternalTickCallback(userPreTick, nullptr, true);
        tick(tank.bw.world);
      },
      "without the coupling's pre-tick callback");
  EXPECT_DEATH(
      {
        Tank tank(smallTank());
        tank.coupling.reset();
        CouplingDef loud;
        loud.abortOnMisuse = true;
        tank.coupling = std::make_unique<FluidCoupling>(tank.bw.world, *tank.fluid, loud);
        // Both replaced: no hook of ours runs; the report says so.
        tank.bw.world.setInternalTickCallback(userPreTick, nullptr, true);
        tank.bw.world.setInternalTickCallback(userPreTick, nullptr, false);
        tick(tank.bw.world);
        (void)tank.coupling->takeReport();
      },
      "no longer the coupling's");
}

// What the budget runs: the fluid's own steps would be 4 a tick (dt_max
// 5 ms in a 16.7 ms tick); a cap of 2 stretches them to tick/2.
struct BudgetRun {
  std::uint64_t hash = 0;
  int maxSteps = 0;
  int maxWanted = 0;
  bool bound = true;
  double worstCfl = 0;  // max over steps of dt · v_max / 2r
  double fluidTime = 0;
};

BudgetRun runWithBudget(int cap, int ticks) {
  TestTank d = smallTank();
  d.bodyDensity = 600;
  Tank tank(d);
  BudgetRun run;
  if (!tank.coupling) return run;
  tank.coupling.reset();
  CouplingDef def;
  def.threads = 2;
  def.maxStepsPerTick = cap;
  const Real r = d.particleRadius;
  double speedBefore = 0;
  def.onFluidStep = [&](const StepStats& s) {
    run.worstCfl = std::max(run.worstCfl, s.dt * std::max(speedBefore, s.maxSpeed) / (2 * r));
    speedBefore = s.maxSpeed;
  };
  tank.coupling = std::make_unique<FluidCoupling>(tank.bw.world, *tank.fluid, def);
  tank.handle = tank.coupling->addBody(*tank.box->body).valueOr(BodyHandle{});
  for (int k = 0; k < ticks; ++k) {
    tick(tank.bw.world);
    const TickStats& t = tank.coupling->lastTick();
    run.maxSteps = std::max(run.maxSteps, t.fluidSteps);
    run.maxWanted = std::max(run.maxWanted, t.stepsWanted);
    run.bound = run.bound && t.budgetBound && !t.overBudget;
    EXPECT_GE(t.wallSeconds, 0);
    EXPECT_GT(t.solverIterations, 0);
  }
  run.hash = tank.fluid->stateHash();
  run.fluidTime = tank.fluid->time();
  return run;
}

TEST(Embedding, MeetsAStepBudgetByStretchingStepsWithinTheCfl) {
  constexpr int kTicks = 30;
  const BudgetRun a = runWithBudget(2, kTicks);
  EXPECT_EQ(a.maxWanted, 4) << "the scene no longer needs 4 steps a tick: the test proves nothing";
  EXPECT_EQ(a.maxSteps, 2);
  EXPECT_TRUE(a.bound);
  // The fluid keeps Bullet's time: nothing dropped.
  EXPECT_NEAR(a.fluidTime, kTicks * kBulletTick, 1e-9);
  // Stretched steps stay within the budget's CFL number (0.8).
  EXPECT_LE(a.worstCfl, CouplingDef{}.budgetCfl + 1e-6);
  // Deterministic: the same bits again.
  EXPECT_EQ(runWithBudget(2, kTicks).hash, a.hash);
}

TEST(Embedding, ReportsTheLoadOfEachTickAndItsAverage) {
  Tank tank(smallTank());
  ASSERT_TRUE(tank.coupling);
  tick(tank.bw.world, 10);
  tank.coupling->resetAverages();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  constexpr int kTicks = 6;
  for (int k = 0; k < kTicks; ++k) {
    tick(tank.bw.world);
    const auto load = tank.coupling->tickLoad(tank.handle);
    ASSERT_TRUE(load.has_value());
    EXPECT_GT(load->force.y(), 0) << "the water holds the box up at tick " << k;
    sum += load->force.cast<double>();
  }
  // Ticks of equal length: the window's average is the mean of the ticks'.
  const Eigen::Vector3d average = tank.coupling->averageLoad(tank.handle)->force.cast<double>();
  EXPECT_LT((average - sum / kTicks).norm(), 1e-4 * (1 + average.norm()));
  EXPECT_FALSE(tank.coupling->tickLoad(BodyHandle{}).has_value());
}

// The tank made through the coupling keeps its fluid out of every body
// registered with it: no particle within r of the box (its exact distance).
TEST(Embedding, MakesATankWhoseFluidAvoidsTheRegisteredBodies) {
  test::BulletWorld bw;
  FluidDef def;
  def.particleRadius = Real(0.02);
  auto fluid = test::createFluid(def);
  ASSERT_TRUE(fluid);
  const Vec3 centre(Real(0.2), Real(0.1), Real(0.12));
  test::BoxBody box(&bw.world, Vec3::Constant(Real(0.06)), Real(0.5), centre);
  FluidCoupling coupling(bw.world, *fluid);
  ASSERT_TRUE(test::succeeded(coupling.addBody(*box.body)));
  flotsam::coupling::TankDef tank;
  tank.box = Aabb{Vec3::Zero(), Vec3(Real(0.4), Real(0.4), Real(0.24))};
  tank.fillDepth = Real(0.2);
  const auto made = makeTank(coupling, tank);
  ASSERT_TRUE(test::succeeded(made));
  EXPECT_GT(made->excluded, 0u);
  EXPECT_EQ(made->particles + made->excluded,
            std::size_t(10 * 5 * 6));  // the lattice 0.4 x 0.2 x 0.24 at 2r
  for (const Vec3& p : fluid->positions())
    ASSERT_GT(signedDistance(box.shape, p - centre), def.particleRadius * Real(0.999))
        << p.transpose();
  EXPECT_EQ(fluid->particleCount(), made->particles);
}

}  // namespace
}  // namespace flotsam::coupling
