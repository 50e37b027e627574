// Water left at rest in a tank gains no energy: its kinetic energy can only
// come from the potential energy it releases as it settles from the fill
// lattice, so E = Σ ½ m v² + m g y never rises above its start (a
// conservation law: walls at rest do no work, viscosity and the pressure
// solve only dissipate). Run at the scene default ν = 0.01 m²/s and at
// water's 10⁻⁶ m²/s, under both solvers.
//
// Known defect (README, "Known defects"): at water's viscosity the settled
// tank boils and then blows up under both solvers. At r = 18 mm with no
// viscosity the lattice's collapse leaves particles at 0.1–0.3 m/s after
// 0.1 s, which grows to metres per second within 2–3 s (the program's
// hydrostatic scene at ν = 10⁻⁶ diverges at 3.3 s, fluid leaving the
// container); tighter pressure tolerances, no warm start and the plain wall
// mirror all blow up the same. What is missing is the stabilisation DFSPH
// and WCSPH need near water's viscosity (an artificial viscosity scaled
// with h, or an XSPH-like filter), named as such.
#include "fluid_test_util.h"

#include <flotsam/fluid_world.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <tuple>

namespace flotsam {
namespace {

constexpr double kG = 9.81;
constexpr Real kR = Real(0.018);
constexpr Real kDepth = Real(0.288);  // 8 layers
const Aabb kInner{Vec3::Zero(), Vec3(Real(0.432), Real(0.6), Real(0.432))};
constexpr double kRunTime = 2.5;  // s

double energy(const FluidWorld& world) {
  const double m = double(world.particleMass());
  const auto x = world.positions();
  const auto v = world.velocities();
  double e = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    e += m * (0.5 * double(v[i].squaredNorm()) + kG * double(x[i].y()));
  return e;
}

// Solver, ν in m²/s, FluidDef::artificialViscosity α.
using Case = std::tuple<std::string, double, double>;

class WaterAtRest : public ::testing::TestWithParam<Case> {};

TEST_P(WaterAtRest, GainsNoEnergy) {
  const auto [solver, viscosity, alpha] = GetParam();
  FluidDef def;
  def.particleRadius = kR;
  def.solver = solver;
  def.viscosity = Real(viscosity);
  def.artificialViscosity = Real(alpha);
  def.sleep = false;  // the water's own motion, not the sleep rule's
  def.domain = kInner.inflated(2 * kR);
  auto world = test::createWorld(def);
  ASSERT_TRUE(world);
  ASSERT_GT(world->addBlock(kInner.lo, Vec3(kInner.hi.x(), kDepth, kInner.hi.z())), 1000u);
  test::addContainer(*world, kInner, kAllFaces & ~kFaceYMax);
  const double start = energy(*world);
  // The scale of the energy a blow-up would show: the potential energy of
  // the water over the floor, M g H/2.
  const double scale =
      double(world->particleCount()) * double(world->particleMass()) * kG * double(kDepth) / 2;
  // The particle positions and velocities are floats: the sum's rounding
  // is far under 0.1% of M g H/2.
  constexpr double kRounding = 1e-3;
  double highest = start;
  std::uint32_t flags = 0;
  while (world->time() < kRunTime && highest - start < kRounding * scale) {
    flags |= world->step({.threads = 2}).flags;
    highest = std::max(highest, energy(*world));
  }
  std::printf("[ measured ] %s, nu %g, alpha %g: energy over the start %.3g of M g H/2 by %.2f s\n",
              solver.c_str(), viscosity, alpha, (highest - start) / scale, world->time());
  EXPECT_EQ(flags & kStepDtCollapsed, 0u);
  EXPECT_LT(highest - start, kRounding * scale) << "energy gained, J";
}

// A step cut short (to land on a frame, a sample time or a Bullet tick)
// between full ones leaves water at rest at rest: a settled tank, one step
// of 10 µs in place of a 4–5 ms one, then 0.1 s of full steps; no energy is
// gained and nothing moves faster than the settled jiggle allows (5% of the
// speed of a fall through the tank's depth, the hydrostatic tests' rest
// bound). Before the cut step's rule in src/solvers/dfsph.cpp (at most
// twice a full step's pressure, and a warm start that keeps little of a
// cut step's impulse) the water was thrown off at 23 m/s.
TEST(WaterAtRestCut, AStepCutShortBetweenFullStepsLeavesItAtRest) {
  FluidDef def;
  def.particleRadius = kR;
  def.sleep = false;
  def.domain = kInner.inflated(2 * kR);
  auto world = test::createWorld(def);
  ASSERT_TRUE(world);
  ASSERT_GT(world->addBlock(kInner.lo, Vec3(kInner.hi.x(), kDepth, kInner.hi.z())), 1000u);
  test::addContainer(*world, kInner, kAllFaces & ~kFaceYMax);
  constexpr double kSettle = 1.5;  // s
  while (world->time() < kSettle) (void)world->step({.threads = 2});
  const double before = energy(*world);
  const double scale =
      double(world->particleCount()) * double(world->particleMass()) * kG * double(kDepth) / 2;
  constexpr double kCut = 1e-5;  // s
  const StepStats cut = world->step({.dtLimit = kCut, .threads = 2});
  EXPECT_EQ(cut.dt, kCut);
  double fastest = 0, highest = energy(*world);
  const double end = world->time() + 0.1;
  while (world->time() < end) {
    fastest = std::max(fastest, double(world->step({.threads = 2}).maxSpeed));
    highest = std::max(highest, energy(*world));
  }
  std::printf(
      "[ measured ] after the cut step: fastest %.3f m/s, energy over before %.3g of "
      "M g H/2\n",
      fastest, (highest - before) / scale);
  constexpr double kRestSpeedFraction = 0.05;
  EXPECT_LT(fastest, kRestSpeedFraction * std::sqrt(2 * kG * double(kDepth))) << "m/s";
  constexpr double kRounding = 1e-3;
  EXPECT_LT(highest - before, kRounding * scale) << "energy gained, J";
}

// Water at its own viscosity with the stabilisation still flows as water:
// the column of test_wcsph_physics.cpp's dam break (a = 0.1 m wide, 2a high,
// r = 5 mm, free-slip walls) under DFSPH at ν = 10⁻⁶ m²/s and α = 0.3. Truth:
// Martin & Moyce 1952's surge front (fig. 3, n² = 2) within the ±25% band of
// the other dam-break tests (measured 1.15–1.17, 1.11–1.12 and 1.09–1.10 of
// it at T = 1.22, 2.00, 2.55; at the scene default ν = 0.01 m²/s 0.99, 0.95,
// 0.92; unstabilised 1.27, 1.23, 1.20), and the energy of the closed box
// never above its start.
TEST(WaterStabilised, FollowsMartinMoyceAndGainsNoEnergyWhenAColumnCollapses) {
  const Real r = Real(0.005);
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.4), Real(0.3), Real(0.05))};
  FluidDef def;
  def.particleRadius = r;
  def.viscosity = Real(1e-6);
  def.artificialViscosity = Real(0.3);
  def.boundaryViscosity = 0;
  def.domain = inner.inflated(2 * r);
  auto world = test::createWorld(def);
  ASSERT_TRUE(world);
  const std::size_t n = world->addBlock(inner.lo, Vec3(Real(0.1), Real(0.2), inner.hi.z()));
  ASSERT_EQ(n, 1000u);  // 10 × 20 × 5
  test::addContainer(*world, inner, kAllFaces);
  const double start = energy(*world);
  const double scale = double(n) * double(world->particleMass()) * kG * 0.2 / 2;
  constexpr double kFrontBand = 0.25;
  constexpr double kRounding = 1e-3;
  const double a = 0.1, toTime = 1 / std::sqrt(2 * kG / a);  // t = T · toTime
  double highest = start;
  for (const auto& [T, Z] :
       {std::pair{1.219, 1.474}, std::pair{1.997, 2.292}, std::pair{2.547, 2.995}}) {
    while (world->time() < T * toTime) {
      const StepStats stats = world->step({.threads = 2});
      ASSERT_EQ(stats.flags & (kStepNonFinite | kStepEscaped | kStepDtCollapsed), 0u);
      highest = std::max(highest, energy(*world));
    }
    Real xmax = inner.lo.x();
    for (const Vec3& x : world->positions()) xmax = std::max(xmax, x.x());
    const double z = (double(xmax) + double(r)) / a;
    std::printf("[ measured ] T = %.2f (t = %.4f s): Z = %.3f, %.3f of Martin & Moyce's\n", T,
                world->time(), z, z / Z);
    EXPECT_NEAR(z / Z, 1.0, kFrontBand) << "T = " << T;
  }
  EXPECT_LT(highest - start, kRounding * scale) << "energy gained, J";
}

// The scene default, water's viscosity, and, under DFSPH, water's with the
// stabilisation (FluidDef::artificialViscosity at 0.3). WCSPH's would be
// scaled by its sound speed, not by √(g h) (at α = 0.3 it still gains
// energy at 0.06 s): not provided.
INSTANTIATE_TEST_SUITE_P(Solvers, WaterAtRest,
                         ::testing::Values(Case{"dfsph", 0.01, 0}, Case{"dfsph", 1e-6, 0},
                                           Case{"dfsph", 1e-6, 0.3}, Case{"wcsph", 0.01, 0},
                                           Case{"wcsph", 1e-6, 0}),
                         [](const auto& info) {
                           const std::string& solver = std::get<0>(info.param);
                           const double viscosity = std::get<1>(info.param);
                           const double alpha = std::get<2>(info.param);
                           return solver + (viscosity > 1e-3 ? "_scene_default"
                                            : alpha > 0      ? "_water_stabilised"
                                                             : "_water");
                         });

}  // namespace
}  // namespace flotsam
