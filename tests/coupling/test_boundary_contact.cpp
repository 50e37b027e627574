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

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

namespace flotsam::coupling {
namespace {

using test::BoxBody;
using test::BulletWorld;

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
  std::string error;
  const BodyHandle handle = coupling.addBody(*box.body, &error);
  EXPECT_FALSE(handle.isNull()) << error;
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

}  // namespace
}  // namespace flotsam::coupling
