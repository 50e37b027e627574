// Loads on bodies that meet other boundaries, against hydrostatics: where a
// body's samples meet a container's (a box closing one end of a tank over
// its full width, flush with the floor and both side walls), the container's
// samples behind and under the body must not take the load that belongs to
// the body's wetted face.
//
// Cost: one coarse tank (r = 20 mm, ~300 particles) per case, 2.5 s of
// simulated time, a few seconds each on two cores (Release).
#include "coupling_test_util.h"

#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/static_walls.h>
#include <flotsam/fluid_world.h>

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>

namespace flotsam::coupling {
namespace {

using test::BoxBody;
using test::BulletWorld;
using test::Tank;
using test::TankDef;

constexpr double kRho0 = 1000;
constexpr double kG = 9.81;

struct EndBoxLoad {
  double force = 0;        // along +x, N
  double sideForce = 0;    // |F_z|, N
  double centreY = 0;      // height of the centre of pressure, m
  double level = 0;        // the water's level from its volume, m
  double hydrostatic = 0;  // ½ ρ0 g L² W, N
  bool diverged = false;
};

// A static box fills the end x ≥ x0 = 14r of an open tank [0, 20r]² ×
// [0, W = 10r] over its full width and from the floor up past the water:
// its bottom lies on the floor, its sides on the side walls, its back on the
// end wall. The water, 10r deep in x < x0, pushes its face x = x0.
EndBoxLoad endBoxLoad(const std::string& solver, Real r = Real(0.02)) {
  const Real x0 = 14 * r, width = 10 * r;
  const Aabb inner{Vec3::Zero(), Vec3(20 * r, 20 * r, width)};
  BulletWorld bw;
  std::unique_ptr<StaticWalls> walls;
  auto fluid = test::makeTankFluid(bw, inner, r, true, walls, solver);
  EndBoxLoad out;
  if (!fluid) return out;
  const Vec3 half((inner.hi.x() - x0) / 2, Real(7.5) * r, width / 2);
  const Vec3 centre(x0 + half.x(), half.y(), half.z());
  BoxBody box(&bw.world, half, 0, centre);
  fluid->addBlock(Vec3::Zero(), Vec3(x0 - r / 2, 10 * r, width), Vec3::Zero());
  CouplingDef cdef;
  cdef.threads = 2;
  FluidCoupling coupling(bw.world, *fluid, cdef);
  const Result<BodyHandle> added = coupling.addBody(*box.body);
  EXPECT_TRUE(test::succeeded(added));
  const BodyHandle handle = added.valueOr(BodyHandle{});
  const auto run = [&](double seconds) {
    for (int i = 0; i < int(std::lround(seconds * 60)) && !coupling.diverged(); ++i)
      bw.world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60));
  };
  run(2.0);
  coupling.resetAverages();
  run(0.5);
  out.diverged = coupling.diverged();
  const AverageLoad load = *coupling.averageLoad(handle);
  // The level at which x < x0 holds the fluid at rest density.
  out.level = double(fluid->particleCount()) * 8 * double(r * r * r) / double(x0 * width);
  out.hydrostatic = 0.5 * kRho0 * kG * out.level * out.level * double(width);
  out.force = double(load.force.x());
  out.sideForce = std::abs(double(load.force.z()));
  // The centre of pressure's height: the moment about the face's foot
  // P = (x0, 0), τ_P = τ_c + (c − P) × F, over the horizontal force. The
  // moment counts any vertical force at the lever it has.
  const double moment =
      -(double(load.torque.z()) + double(centre.x() - x0) * double(load.force.y()) -
        double(centre.y()) * double(load.force.x()));
  out.centreY = moment / out.force;
  std::printf(
      "[ measured ] %s: end box F = (%.3f, %.3f, %.3f) N, 1/2 rho g L^2 W = %.3f N (ratio %.4f), "
      "centre of pressure %.4f m, L/3 = %.4f m (ratio %.4f)\n",
      solver.c_str(), out.force, double(load.force.y()), double(load.force.z()), out.hydrostatic,
      out.force / out.hydrostatic, out.centreY, out.level / 3, out.centreY / (out.level / 3));
  return out;
}

class EndBox : public ::testing::TestWithParam<const char*> {};

// Truth: a wall of width W holding water of level L feels ½ ρ0 g L² W,
// acting at L/3 above the floor (hydrostatics), and no force across.
// Tolerances: 2% on the force and on the centre of pressure for DFSPH (the
// default solver), the load of the wetted face alone; WCSPH's pressure is
// held to the core's hydrostatic standard, 5% of ρ0 g d at depth d
// (tests/fluid/test_wcsph_physics.cpp), and so are its force and centre of
// pressure here. With the container's samples behind and under the box
// taking their share, the force was 0.867 (DFSPH) and 0.860 (WCSPH) of
// hydrostatics, the centre of pressure 5% high.
TEST_P(EndBox, FeelsTheHydrostaticLoadWhereItClosesATankOverItsFullWidth) {
  const std::string solver = GetParam();
  const EndBoxLoad m = endBoxLoad(solver);
  ASSERT_FALSE(m.diverged);
  const double tolerance = solver == "wcsph" ? 0.05 : 0.02;
  EXPECT_NEAR(m.force / m.hydrostatic, 1.0, tolerance);
  EXPECT_NEAR(m.centreY / (m.level / 3), 1.0, tolerance);
  EXPECT_LT(m.sideForce, 0.02 * m.hydrostatic);
}

INSTANTIATE_TEST_SUITE_P(Solvers, EndBox, ::testing::Values("dfsph", "wcsph"));

// ---------------------------------------------------------------------------
// A body denser than water ends on the floor, with its buoyancy as its load.

struct Landing {
  double lowest = 0;    // the body's lowest point over the floor, m, mean over the last second
  double film = 0;      // s from the gap's first being under 3r to the window's start
  double load = 0;      // the fluid's vertical load, N, mean over the last second
  double buoyancy = 0;  // ρ0 V g, N
  bool diverged = false;
};

constexpr Real kCrateR = Real(0.02);
constexpr double kCrateSeconds = 6;

// A 0.118 m cube of `ratio` ρ0 released at rest in the middle of a 0.24 m
// deep tank, particle radius `r`, under the default solver, for
// kCrateSeconds. `boundaryViscosity`: FluidDef::boundaryViscosity.
Landing releaseCrate(double ratio, Real r = kCrateR,
                     Real boundaryViscosity = FluidDef{}.boundaryViscosity) {
  TankDef def = test::smallTank(Real(ratio * kRho0), Real(0.12));
  def.solver = FluidDef{}.solver;
  def.particleRadius = r;
  def.boundaryViscosity = boundaryViscosity;
  Tank tank(def);
  Landing out;
  if (!tank.fluid) return out;
  const Vec3 e = def.halfExtents;
  const auto lowest = [&] {
    const btTransform& pose = tank.box->body->getCenterOfMassTransform();
    double low = std::numeric_limits<double>::max();
    for (int c = 0; c < 8; ++c) {
      const btVector3 corner((c & 1) ? e.x() : -e.x(), (c & 2) ? e.y() : -e.y(),
                             (c & 4) ? e.z() : -e.z());
      low = std::min(low, double((pose * corner).y()));
    }
    return low;
  };
  constexpr int kTicks = 60;  // the window: the last second
  const int settle = int(std::lround(kCrateSeconds * 60)) - kTicks;
  int touchDown = settle;
  for (int k = 0; k < settle; ++k) {
    tank.run(1.0 / 60);
    if (touchDown == settle && lowest() < 3 * double(r)) touchDown = k;
  }
  out.film = double(settle - touchDown) / 60;
  tank.coupling->resetAverages();
  for (int k = 0; k < kTicks; ++k) {
    tank.run(1.0 / 60);
    out.lowest += lowest() / kTicks;
  }
  out.diverged = tank.coupling->diverged();
  out.load = double(tank.coupling->averageLoad(tank.handle)->force.y());
  out.buoyancy = kRho0 * kG * 8 * double(e.prod());
  std::printf(
      "[ measured ] %.2f rho0 crate, r = %.4f m: lowest point %.4f m over the floor (%.2f r) "
      "%.2f s after the gap was 3r, fluid load %.3f N, rho0 V g %.3f N (ratio %.3f), weight "
      "%.3f N%s\n",
      ratio, double(r), out.lowest, out.lowest / double(r), out.film, out.load, out.buoyancy,
      out.load / out.buoyancy, ratio * out.buoyancy,
      out.diverged
          ? (", DIVERGED at fluid time " + std::to_string(tank.fluid->time()) + " s").c_str()
          : "");
  return out;
}

// The fluid's mean vertical load over 1 s (after 2 s of settling) on the
// crate of releaseCrate held still (static) with its bottom `gap` particle
// radii over the floor of the same tank filled `depth` deep, in ρ0 V g.
double heldCrateLoad(Real r, double gap, Real depth, const std::string& solver) {
  const Real e = Real(0.059);
  TankDef def = test::smallTank(0, Real(e + Real(gap) * r));
  def.solver = solver;
  def.particleRadius = r;
  def.depth = depth;
  Tank tank(def);
  if (!tank.fluid) return 0;
  tank.run(2.0);
  tank.coupling->resetAverages();
  tank.run(1.0);
  EXPECT_FALSE(tank.coupling->diverged());
  const double level = double(tank.waterLevelFromVolume());
  EXPECT_GT(level - double(def.bodyCentre.y() + e), double(4 * r))
      << "the crate's top must be under the surface by more than the support";
  const double ratio = double(tank.coupling->averageLoad(tank.handle)->force.y()) /
                       (kRho0 * kG * 8 * double(e * e * e));
  std::printf(
      "[ measured ] %s, r = %.4f m: crate held %.2f r over the floor in water %.3f m "
      "deep (level %.4f m), fluid load %.3f rho0 V g\n",
      solver.c_str(), double(r), gap, double(depth), level, ratio);
  return ratio;
}

// The film a viscous fluid leaves under a square plate of side a pressed
// with a net force F after t seconds (Reynolds squeeze film, F = β μ a⁴ ḣ /
// h³ with β = 0.4217 for a square, from h ≫ that: h = √(β μ a⁴ / (2 F t))),
// m. μ = ρ0 ν.
double squeezeFilm(double a, double netForce, double t) {
  const double mu = kRho0 * double(FluidDef{}.viscosity);
  return std::sqrt(0.4217 * mu * a * a * a * a / (2 * netForce * t));
}

class SinkingCrate : public ::testing::TestWithParam<double> {};

// Truth: a body denser than water sinks to the floor and, at rest there,
// feels its buoyancy ρ0 V g from the fluid (the water under a real crate
// is at the floor's pressure), the floor carrying the rest. Its film drains
// as a viscous squeeze film: the lowest point is allowed the film
// squeezeFilm leaves in the time since the gap was first under 3r (from an
// infinite gap, so more than a film that started at 3r), and a quarter
// radius (the target). With the default ν = 0.01 m²/s that film is
// 0.25 r for 1.2 ρ0 after the 5 s here; 1.05 ρ0 would need 20 s to get
// under r/4 and is left out. Known defect (README, "Known defects";
// bench/results/2core-x86_64/sinking_crate.md): 1.2 ρ0 stops 2.15 r up,
// carried entirely by the fluid, because at r = 20 mm the coupling gives
// this cube 1.20–1.27 ρ0 V g held 2.15–4 r over the floor (HeldCrate):
// it is neutrally buoyant, not on a film that cannot drain (free slip and
// sleep off leave it there too). 2 and 10 ρ0 reach the floor, where the
// fluid pushes them down with 1.06–1.08 ρ0 V g (nothing under the bottom
// face: the pressure on the top alone).
TEST_P(SinkingCrate, RestsOnTheFloorWithItsBuoyancyAsItsFluidLoad) {
  const double ratio = GetParam();
  const Landing m = releaseCrate(ratio);
  ASSERT_FALSE(m.diverged);
  ASSERT_GT(m.film, 1.0) << "s on the floor before the window: the crate must have landed";
  const double a = 2 * double(test::smallTank(0, 0).halfExtents.x());
  const double film = squeezeFilm(a, (ratio - 1) * m.buoyancy, m.film);
  EXPECT_LT(m.lowest, film + 0.25 * double(kCrateR))
      << "m over the floor; the film allowed " << film;
  EXPECT_NEAR(m.load / m.buoyancy, 1.0, 0.05);
}

INSTANTIATE_TEST_SUITE_P(Densities, SinkingCrate, ::testing::Values(1.2, 2.0, 10.0),
                         [](const auto& info) {
                           return "rho0_" + std::to_string(int(std::lround(info.param * 100)));
                         });

// Truth: Archimedes. A cube held still in water at rest, its bottom 4r over
// the floor and its top 5.7 r under the surface (the level from the fluid's
// volume, 0.31 m: more than the support from both), feels ρ0 V g up; 5% is the target for the load of a body at
// rest. Known defect: at r = 20 mm (the cube 5.9 r across) it feels
// 1.27 ρ0 V g under DFSPH (1.23 under WCSPH; 1.20 with its bottom 2.15 r over
// the floor), so a 1.2 ρ0 crate there is neutrally buoyant and stops over the
// floor (SinkingCrate); at r = 10 mm (11.8 r across) 1.04 (WCSPH 1.10).
TEST(HeldCrate, FeelsItsBuoyancyWhenHeldUnderTheSurface) {
  const double ratio = heldCrateLoad(kCrateR, 4, Real(0.34), FluidDef{}.solver);
  EXPECT_NEAR(ratio, 1.0, 0.05);
}

// Not a test: prints the table of bench/results/2core-x86_64/sinking_crate.md
// (run with --gtest_also_run_disabled_tests; about 3 minutes on two cores).
TEST(CrateTable, DISABLED_PrintsLandingsAndHeldLoads) {
  for (const Real r : {Real(0.02), Real(0.01)}) {
    for (const double ratio : {1.05, 1.2, 1.5, 2.0, 10.0, 100.0}) (void)releaseCrate(ratio, r);
    for (const double ratio : {1.2, 2.0}) (void)releaseCrate(ratio, r, 0);
    for (const char* solver : {"dfsph", "wcsph"})
      for (const double gap : {0.0, 2.15, 4.0}) (void)heldCrateLoad(r, gap, Real(0.34), solver);
  }
}

}  // namespace
}  // namespace flotsam::coupling
