// Air drag (FluidDef::airDrag, Gissler et al. 2017): a lone droplet falls at
// the terminal speed its drag law gives, a droplet in a wind takes the
// wind's speed along the path its drag law's ODE gives, never passing it;
// the drag is off unless set.
#include "fluid_test_util.h"

#include <flotsam/fluid_world.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

namespace flotsam {
namespace {

constexpr double kG = 9.81;

// The drag law of a lone droplet, written out here from the paper's
// equations (6–9, 12) in double, for the truth: ½ ρ_a C_D A v², C_D the
// sphere's at Re = 2 ρ_a v L / μ_a raised by 1 + 2.632 y, A = π (L (1 +
// y/2))², y the Taylor analogy's steady deformation.
double dropletDragForce(const AirDragDef& air, double rho, double L, double v) {
  const double td = 2 * rho * L * L / (5 * double(air.liquidViscosity));
  const double omega2 = 8 * double(air.liquidSurfaceTension) / (rho * L * L * L) - 1 / (td * td);
  double peak = 1;
  if (omega2 > 0) {
    const double w = std::sqrt(omega2);
    const double t =
        2 / w * (std::numbers::pi - std::atan(td * w + std::sqrt(1 + td * td * omega2)));
    peak = 1 - std::exp(-t / td) * (std::cos(w * t) + std::sin(w * t) / (w * td));
  }
  const double we = double(air.airDensity) * v * v * L / double(air.liquidSurfaceTension);
  const double y = std::clamp(we * peak / (3 * 8 * 0.5), 0.0, 1.0);
  const double re = std::max(0.2, 2 * double(air.airDensity) * v * L / double(air.airViscosity));
  const double cd =
      (re <= 1000 ? 24 / re * (1 + std::pow(re, 2.0 / 3) / 6) : 0.424) * (1 + 2.632 * y);
  const double a = std::numbers::pi * std::pow(L * (1 + 0.5 * y), 2);
  return 0.5 * double(air.airDensity) * cd * a * v * v;
}

// The speed at which the drag carries the weight m g, by bisection.
double terminalSpeed(const AirDragDef& air, double rho, double L, double mass) {
  double lo = 0, hi = 1000;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (dropletDragForce(air, rho, L, mid) < mass * kG ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

std::unique_ptr<FluidWorld> lone(Real radius, const AirDragDef& air, Vec3 gravity) {
  FluidDef def;
  def.particleRadius = radius;
  def.gravity = gravity;
  def.sleep = false;
  def.airDrag = air;
  auto world = test::createWorld(def);
  if (world) {
    const Vec3 at = Vec3::Zero();
    world->addParticles(std::span<const Vec3>(&at, 1));
  }
  return world;
}

TEST(AirDrag, ALoneDropletFallsAtTheTerminalSpeedOfItsDragLaw) {
  for (const double r : {0.002, 0.005, 0.02}) {
    const AirDragDef air;
    auto world = lone(Real(r), air, Vec3(0, Real(-kG), 0));
    ASSERT_TRUE(world);
    const double mass = double(world->particleMass());
    const double L = std::cbrt(3 * mass / 1000 / (4 * std::numbers::pi));
    const double vt = terminalSpeed(air, 1000, L, mass);
    // Ten times the time the drag takes to stop a fall at vt (vt / g).
    while (world->time() < 10 * vt / kG) (void)world->step({.threads = 1});
    const double v = -double(world->velocities()[0].y());
    std::printf("[ measured ] r = %.3f m: %.4f m/s, terminal %.4f m/s\n", r, v, vt);
    EXPECT_NEAR(v, vt, 0.01 * vt) << "r = " << r;
  }
}

TEST(AirDrag, ADropletInAWindTakesTheWindsVelocityWithoutPassingIt) {
  AirDragDef air;
  air.wind = Vec3(3, 0, 1);
  auto world = lone(Real(0.003), air, Vec3::Zero());
  ASSERT_TRUE(world);
  const double mass = double(world->particleMass());
  const double L = std::cbrt(3 * mass / 1000 / (4 * std::numbers::pi));
  double gap = double(air.wind.norm());
  // Truth: the drag law's own ODE for the gap u = |v_a − v|, du/dt =
  // −F(u)/m, by RK4 at a millisecond.
  double u = gap;
  const double h = 1e-3;
  auto rate = [&](double x) { return -dropletDragForce(air, 1000, L, x) / mass; };
  constexpr double kTime = 5;
  for (double t = 0; t < kTime - h / 2; t += h) {
    const double k1 = rate(u), k2 = rate(u + h / 2 * k1), k3 = rate(u + h / 2 * k2);
    const double k4 = rate(u + h * k3);
    u += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  while (world->time() < kTime) {
    (void)world->step({.dtLimit = kTime - world->time(), .threads = 1});
    const double now = double((air.wind - world->velocities()[0]).norm());
    EXPECT_LE(now, gap * (1 + 1e-6)) << "at " << world->time() << " s";
    EXPECT_LE(double(world->velocities()[0].norm()), double(air.wind.norm()) * (1 + 1e-6));
    gap = now;
  }
  std::printf("[ measured ] after %.1f s the gap to the wind is %.4f m/s (the law's ODE: %.4f)\n",
              kTime, gap, u);
  EXPECT_NEAR(gap, u, 0.01 * u);
  // Its direction is the wind's: the droplet is carried along it.
  const Vec3 v = world->velocities()[0];
  EXPECT_NEAR(double(v.normalized().dot(air.wind.normalized())), 1, 1e-5);
}

TEST(AirDrag, IsOffByDefaultAndSlowsASplashWhenOn) {
  // A small dam break with and without the drag: the spray it throws feels
  // the air, so the runs part.
  auto run = [](bool withDrag) {
    FluidDef def;
    def.particleRadius = Real(0.02);
    if (withDrag) def.airDrag = AirDragDef{};
    auto world = test::createWorld(def);
    world->addBlock(Vec3::Zero(), Vec3(Real(0.2), Real(0.2), Real(0.2)));
    test::addContainer(*world, Aabb{Vec3::Zero(), Vec3(Real(0.6), Real(0.4), Real(0.2))},
                       kAllFaces & ~kFaceYMax);
    for (int k = 0; k < 40; ++k) (void)world->step({.threads = 2});
    return world->stateHash();
  };
  FluidDef plain;
  EXPECT_FALSE(plain.airDrag.has_value()) << "air drag is off by default";
  EXPECT_NE(run(true), run(false)) << "the drag changes a splash";
}

TEST(AirDrag, RefusesAirItCannotUse) {
  FluidDef def;
  def.particleRadius = Real(0.01);
  AirDragDef air;
  air.airDensity = 0;
  def.airDrag = air;
  const auto thin = FluidWorld::create(def);
  ASSERT_FALSE(thin);
  EXPECT_NE(thin.error().find("air_drag.air_density"), std::string::npos) << thin.error();
  air = AirDragDef{};
  air.wind = Vec3(std::nan(""), 0, 0);
  def.airDrag = air;
  const auto windy = FluidWorld::create(def);
  ASSERT_FALSE(windy);
  EXPECT_NE(windy.error().find("air_drag.wind"), std::string::npos) << windy.error();
}

}  // namespace
}  // namespace flotsam
