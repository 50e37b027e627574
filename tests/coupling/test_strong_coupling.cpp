// Strong fluid–body coupling under DFSPH (the default solver), against
// truths that hold whatever the method:
// - Archimedes: a body lighter than water floats with ρ/ρ0 of its volume
//   submerged, from 0.001 ρ0 (a beach ball) to 0.95 ρ0;
// - a body denser than water sinks and rests on the floor, flat, its face on
//   the floor (not propped up on a trapped layer of particles, 2r);
// - fluid is never inside a solid;
// - a floater pressed against a wall by a current keeps its draft.
// (Stacks and a floater against a wall are scenes: tests/cli/test_strong_coupling_scenes.cpp.)
// Every run uses Bullet's usual 1/60 s tick (Tank::run), where one explicit
// impulse per tick overshoots for the light bodies and a heavy one landing
// squeezes the last layer of water out within a step.
//
// Cost: each scene is the small tank of coupling_test_util.h (~1150
// particles at r = 12.5 mm) run for 2.5 s; the file takes about a minute on
// two cores (Release).
#include "coupling_test_util.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace flotsam::coupling {
namespace {

using test::Tank;
using test::TankDef;

constexpr double kRho0 = 1000;   // kg/m³
constexpr double kSettle = 2.0;  // s before the averaging window
constexpr double kWindow = 0.5;  // s of averaging, a row every 1/12 s
constexpr int kTicksPerSecond = 60;
// Where SPH puts a solid's face is known to about half a particle radius,
// so a 0.12 m cube's draft is known to r/2 of its height: 0.052 at
// r = 12.5 mm (as FloatingCube in test_coupling_physics.cpp). The issue's
// bound, 0.05 of the volume, is the same within rounding: take it.
constexpr double kDraftTolerance = 0.05;
// A heavy body lies flat on the floor: its faces within this of horizontal.
constexpr double kMaxTiltDeg = 3;

// Angle between the body's nearest axis and the vertical, degrees.
double tiltDeg(const btRigidBody& body) {
  const Mat3 R = fromBullet(body.getCenterOfMassTransform().getRotation()).toRotationMatrix();
  const double best = R.row(1).cwiseAbs().maxCoeff();  // |cos| of the most vertical body axis
  return std::acos(std::min(1.0, best)) * 180 / 3.14159265358979;
}

// Fluid particle centres inside the box body, and how deep the deepest is (m).
std::size_t fluidInside(const Tank& tank, double* deepest = nullptr) {
  const btTransform& pose = tank.box->body->getCenterOfMassTransform();
  const Vec3 e = fromBullet(tank.box->shape.getHalfExtentsWithMargin());
  std::size_t inside = 0;
  double depth = 0;
  for (const Vec3& p : tank.fluid->positions()) {
    const Vec3 local = fromBullet(pose.invXform(toBullet(p)));
    const double outside = double((local.cwiseAbs() - e).maxCoeff());
    if (outside < 0) {
      ++inside;
      depth = std::max(depth, -outside);
    }
  }
  if (deepest) *deepest = depth;
  return inside;
}

struct SweepResult {
  bool diverged = true;
  double fraction = 0;     // submerged fraction, mean over the window
  double tilt = 0;         // degrees, largest over the window
  double centreY = 0;      // m, at the end
  double maxSpeed = 0;     // m/s over the run
  std::size_t inside = 0;  // fluid centres inside the body at the end
  double iterations = 0;   // pressure iterations per fluid step
  double wall = 0;         // s
};

// A 0.12 m cube of `ratio` ρ0 released at rest with its bottom on the water
// surface of the tank (0.2 m deep), under DFSPH, coupled strongly or weakly.
SweepResult releaseCube(double ratio, bool strong) {
  TankDef def;
  def.solver = "dfsph";
  def.strongCoupling = strong;
  def.bodyDensity = Real(ratio * kRho0);
  def.bodyCentre.y() = def.depth + def.halfExtents.y();
  const auto start = std::chrono::steady_clock::now();
  Tank tank(def);
  SweepResult out;
  if (!tank.fluid) return out;
  std::uint64_t steps = 0;
  double iterations = 0;
  auto tick = [&] {
    tank.bw.world.stepSimulation(btScalar(1.0 / kTicksPerSecond), 1,
                                 btScalar(1.0 / kTicksPerSecond));
    const CouplingReport report = tank.coupling->takeReport();
    steps += report.fluidSteps;
    iterations += double(report.fluidSteps) * report.last.solverIterations;
    out.maxSpeed = std::max(out.maxSpeed, double(tank.box->body->getLinearVelocity().length()));
  };
  for (int k = 0; k < int(kSettle * kTicksPerSecond) && !tank.coupling->diverged(); ++k) tick();
  int samples = 0;
  for (int k = 0; k < int(kWindow * kTicksPerSecond) && !tank.coupling->diverged(); ++k) {
    tick();
    if (k % 5 == 4) {
      out.fraction += tank.submergedFraction(tank.waterLevelFromVolume());
      out.tilt = std::max(out.tilt, tiltDeg(*tank.box->body));
      ++samples;
    }
  }
  out.diverged = tank.coupling->diverged();
  if (samples) out.fraction /= samples;
  out.centreY = tank.box->centre().y();
  out.inside = fluidInside(tank);
  out.iterations = steps ? iterations / double(steps) : 0;
  out.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

class DensitySweep : public ::testing::TestWithParam<double> {};

TEST_P(DensitySweep, FloatsAtArchimedesDraftOrRestsFlatOnTheFloorWhenReleasedAtTheSurface) {
  // Truths: ρ < ρ0 floats with ρ/ρ0 of its volume below the free surface
  // (Archimedes); ρ > ρ0 sinks and lies flat on the floor, its centre at its
  // half extent within r (a film is allowed, a trapped layer of particles,
  // 2r, is not); the run never stops; no fluid inside the body.
  const double ratio = GetParam();
  const SweepResult r = releaseCube(ratio, true);
  const double radius = double(TankDef{}.particleRadius);
  const double half = double(TankDef{}.halfExtents.y());
  std::printf(
      "[ measured ] %g rho0: submerged %.3f (Archimedes %.3f, error %+.3f), tilt %.1f deg, centre "
      "y "
      "%.4f m (%+.2f r over the floor rest), max speed %.2f m/s, fluid inside %zu, %.1f iterations "
      "per step, %.1f s\n",
      ratio, r.fraction, std::min(1.0, ratio), r.fraction - std::min(1.0, ratio), r.tilt, r.centreY,
      (r.centreY - half) / radius, r.maxSpeed, r.inside, r.iterations, r.wall);
  ASSERT_FALSE(r.diverged) << "the run stopped";
  EXPECT_EQ(r.inside, 0u) << "fluid particle centres inside the body";
  if (ratio < 1) {
    EXPECT_NEAR(r.fraction, ratio, kDraftTolerance);
  } else {
    EXPECT_NEAR(r.centreY, half, radius) << "m: centre height on the floor";
    EXPECT_LT(r.tilt, kMaxTiltDeg) << "degrees from flat";
  }
}

INSTANTIATE_TEST_SUITE_P(Densities, DensitySweep,
                         ::testing::Values(0.001, 0.01, 0.05, 0.2, 0.5, 0.8, 0.95, 2.0, 20.0,
                                           100.0),
                         [](const auto& info) {
                           char text[32];
                           std::snprintf(text, sizeof text, "%g", info.param);
                           std::string name = text;
                           for (char& ch : name)
                             if (ch == '.') ch = '_';
                           return "rho0_" + name;
                         });

TEST(HeavyLanding, RestsWithNothingThrownOutWhenATwentyTimesDenseBrickDropsFromThirtyCentimetres) {
  // A 20 ρ0 brick (0.16 × 0.08 × 0.12 m) dropped from 0.3 m above the water
  // hits it at √(2 g 0.3) = 2.4 m/s and the floor faster still. Truths: the
  // run never stops, no fluid particle leaves the tank (its walls and the
  // height the splash could reach, hence a box 10 m tall), the brick lies
  // flat on the floor, its centre at its half height within r, and no fluid
  // is inside it.
  TankDef def;
  def.solver = "dfsph";
  def.halfExtents = Vec3(Real(0.08), Real(0.04), Real(0.06));
  def.bodyDensity = 20000;
  constexpr double kDrop = 0.3;  // m from the water to the brick's bottom
  def.bodyCentre.y() = def.depth + Real(kDrop) + def.halfExtents.y();
  Tank tank(def);
  ASSERT_TRUE(tank.fluid);
  tank.run(2.5);
  ASSERT_FALSE(tank.coupling->diverged());
  std::size_t out = 0;
  const Aabb walls = tank.inner.inflated(Real(1e-6));
  for (const Vec3& p : tank.fluid->positions())
    if (!walls.contains(p)) ++out;
  const double radius = double(def.particleRadius);
  const double y = tank.box->centre().y();
  const double tilt = tiltDeg(*tank.box->body);
  std::printf(
      "[ measured ] 20 rho0 brick from 0.3 m: centre y %.4f m (half height 0.04, %+.2f r), tilt "
      "%.1f deg, "
      "%zu particles outside the tank, %zu inside the brick\n",
      y, (y - 0.04) / radius, tilt, out, fluidInside(tank));
  EXPECT_EQ(out, 0u) << "fluid particles thrown out of the tank";
  EXPECT_NEAR(y, 0.04, radius);
  EXPECT_LT(tilt, kMaxTiltDeg);
  EXPECT_EQ(fluidInside(tank), 0u);
}

TEST(LightBody, StartsToRiseNoFasterThanTheWaterItMustPushAsideAllows) {
  // A 0.001 ρ0 cube of 8 cm held with its top 4r under the surface until
  // the water has settled, then released at rest, under both couplings. Truth: potential flow. A body starting
  // from rest in water accelerates at (ρ0 − ρ) V g / (m + m_a), m_a the
  // water it must move with it: 0.64 ρ0 V for a cube in unbounded water,
  // less near a free surface; a sphere's ½ ρ0 V gives 2 g. So its mean
  // acceleration over its first 50 ms (it then has 1.5 cm left to the
  // surface) lies between 0.5 g (it rises, carried by its buoyancy) and
  // 2.5 g (the room left for the free surface). Without the body's least
  // inertia (CouplingDef::addedMass 0) the strong coupling gives it
  // hundreds of g and the weak one blows the fluid up.
  for (const bool strong : {true, false}) {
    TankDef def;
    def.solver = "dfsph";
    def.strongCoupling = strong;
    def.halfExtents = Vec3::Constant(Real(0.04));
    def.bodyDensity = 1;
    def.bodyCentre.y() = def.depth - def.halfExtents.y() - 4 * def.particleRadius;
    Tank tank(def);
    ASSERT_TRUE(tank.fluid);
    // Held still (Bullet's linear and angular factors 0) while the water
    // settles round it into its hydrostatic pressure, then let go.
    btRigidBody& body = *tank.box->body;
    body.setLinearFactor(btVector3(0, 0, 0));
    body.setAngularFactor(btVector3(0, 0, 0));
    tank.run(1.0);
    ASSERT_FALSE(tank.coupling->diverged()) << (strong ? "strong" : "weak");
    body.setLinearFactor(btVector3(1, 1, 1));
    body.setAngularFactor(btVector3(1, 1, 1));
    body.setLinearVelocity(btVector3(0, 0, 0));
    body.setAngularVelocity(btVector3(0, 0, 0));
    const double y0 = tank.box->centre().y();
    constexpr int kTicks = 3;
    tank.run(kTicks / 60.0);
    ASSERT_FALSE(tank.coupling->diverged()) << (strong ? "strong" : "weak");
    const double t = kTicks / 60.0;
    const double rise = tank.box->centre().y() - y0;
    const double mean = 2 * rise / (t * t);  // m/s², from rest
    const double g = 9.81;
    std::printf("[ measured ] %s: risen %.4f m in %.3f s, mean acceleration %.2f g\n",
                strong ? "strong" : "weak", rise, t, mean / g);
    EXPECT_GT(mean, 0.5 * g) << (strong ? "strong" : "weak");
    EXPECT_LT(mean, 2.5 * g) << (strong ? "strong" : "weak");
    tank.run(2.0);
    EXPECT_FALSE(tank.coupling->diverged()) << "it floats on: " << (strong ? "strong" : "weak");
  }
}

TEST(FloatingLoad, ReadsTheBodysWeightFrameToFrameWithinAFewPercentWhenAfloatAtRest) {
  // A 0.5 ρ0 cube released half submerged floats at rest after 2 s. Truth:
  // at rest the fluid carries the body's weight, so the fluid's force read
  // per frame (averageLoad over 5 ticks, 12 frames a second, as bodies.csv
  // averages it over its output interval) has the weight as its mean and
  // swings about it by little: the "a few percent", 5% for the
  // standard deviation and 2% for the mean (DFSPH's pressure noise averages
  // out over a frame's fluid steps, and the heave has settled).
  constexpr double kMaxSpread = 0.05;  // of the weight, frame to frame (standard deviation)
  constexpr double kMaxMeanError = 0.02;
  TankDef def;
  def.solver = "dfsph";
  def.bodyDensity = 500;
  def.bodyCentre.y() = def.depth;
  Tank tank(def);
  ASSERT_TRUE(tank.fluid);
  tank.run(kSettle);
  const double weight = 500 * 8 * double(def.halfExtents.prod()) * 9.81;
  std::vector<double> loads;
  for (int frame = 0; frame < 12; ++frame) {
    tank.coupling->resetAverages();
    tank.run(5.0 / kTicksPerSecond);
    loads.push_back(double(tank.coupling->averageLoad(tank.handle)->force.y()));
  }
  ASSERT_FALSE(tank.coupling->diverged());
  double mean = 0, var = 0;
  for (double f : loads) mean += f / double(loads.size());
  for (double f : loads) var += (f - mean) * (f - mean) / double(loads.size());
  const double spread = std::sqrt(var);
  std::printf(
      "[ measured ] 0.5 rho0 cube at rest: fluid force %.3f N per frame (weight %.3f N), spread "
      "%.3f N = "
      "%.1f%% of the weight over %zu frames\n",
      mean, weight, spread, 100 * spread / weight, loads.size());
  EXPECT_NEAR(mean, weight, kMaxMeanError * weight);
  EXPECT_LT(spread, kMaxSpread * weight);
}

TEST(WallContact, StaysAfloatAtItsDraftWhenACurrentPressesItAgainstTheWall) {
  // A 0.5 ρ0 cube floats half a particle from the tank's +x wall, and the
  // whole pool starts moving towards that wall at 0.3 m/s: the current
  // presses the cube against the wall while it piles up there and sloshes
  // back, until viscosity stops it. The cube's samples then sit within a
  // kernel of the wall's. Truths: the run never stops, the cube reaches the
  // wall (its face within 2r of it), and at the end it floats at its
  // Archimedes draft 0.5 (the same tolerance as the sweep), with no fluid
  // inside it.
  TankDef def;
  def.solver = "dfsph";
  def.bodyDensity = 500;
  const Real r = def.particleRadius;
  def.bodyCentre = Vec3(def.size.x() - def.halfExtents.x() - 2 * r, def.depth, Real(0.15));
  Tank tank(def);
  ASSERT_TRUE(tank.fluid);
  constexpr Real kCurrent = Real(0.3);  // m/s, along +x
  for (Vec3& v : tank.fluid->correctableVelocities()) v = Vec3(kCurrent, 0, 0);
  double nearest =
      std::numeric_limits<double>::max();  // least gap between the cube's face and the wall, m
  double fraction = 0;
  int samples = 0;
  for (int k = 0; k < int((kSettle + kWindow) * kTicksPerSecond) && !tank.coupling->diverged();
       ++k) {
    tank.run(1.0 / kTicksPerSecond);
    btVector3 lo, hi;
    tank.box->body->getAabb(lo, hi);
    nearest = std::min(nearest, double(def.size.x() - hi.x()));
    if (k >= int(kSettle * kTicksPerSecond) && k % 5 == 4) {
      fraction += tank.submergedFraction(tank.waterLevelFromVolume());
      ++samples;
    }
  }
  ASSERT_FALSE(tank.coupling->diverged());
  ASSERT_GT(samples, 0);
  fraction /= samples;
  std::printf(
      "[ measured ] 0.5 rho0 cube against the wall: nearest gap %.4f m (%.2f r), submerged %.3f at "
      "the end\n",
      nearest, nearest / double(r), fraction);
  EXPECT_LT(nearest, 2 * double(r)) << "the current never brought the cube to the wall";
  EXPECT_NEAR(fraction, 0.5, kDraftTolerance);
  EXPECT_EQ(fluidInside(tank), 0u);
}

// Coulomb's law for a body on the floor of a filled tank: under a steady
// sideways push below μ N it stays put, above μ N it slides. The fluid's
// vertical load on a body resting on the floor is not known exactly (see
// README, "Known defects"), so N is bracketed from below by full buoyancy,
// (m - ρ0 V) g, and from above by no buoyancy and 1.2 ρ0 V g pushing down:
// the push is half μ times the lower bound and twice μ times the upper one.
// μ is Bullet's combined friction of the box and the floor (0.5 each by
// Bullet's default, the box set to 1). Both solvers.
// Sliding, the box follows Newton's law with kinetic friction μ N, N the
// weight less the fluid's measured vertical load, and the fluid's measured
// horizontal load (its drag and added mass at ν = 0.01 m²/s, where a 0.12 m
// box at 0.5 m/s is at a Reynolds number of 6, many times water's drag):
// integrated tick by tick from rest, within 10% (the loads are tick means).
TEST(Friction, HoldsABoxOnTheFloorUnderAPushBelowCoulombsLimitAndLetsItSlideAbove) {
  for (const char* solver : {"dfsph", "wcsph"}) {
    for (const bool above : {false, true}) {
      TankDef def;
      def.solver = solver;
      def.bodyDensity = 3 * kRho0;
      def.bodyCentre = Vec3(Real(0.15), Real(0.06), Real(0.15));
      Tank tank(def);
      ASSERT_TRUE(tank.fluid && tank.box);
      btRigidBody& body = *tank.box->body;
      body.setFriction(1);
      const double mu = double(body.getFriction()) * 0.5;
      const double volume = 8 * double(def.halfExtents.prod());
      const double mass = 1 / double(body.getInvMass());
      const double g = 9.81;
      const double lowN = (mass - kRho0 * volume) * g, highN = (mass + 1.2 * kRho0 * volume) * g;
      const double push = above ? 2 * mu * highN : 0.5 * mu * lowN;
      tank.run(1.0);  // settle
      ASSERT_FALSE(tank.coupling->diverged());
      const double x0 = double(body.getCenterOfMassPosition().x());
      const double seconds = above ? 0.15 : 2.0;
      double coulombV = 0, coulombX = 0;  // Newton's law from rest, with the measured loads
      for (int i = 0; i < int(std::lround(seconds * 60)); ++i) {
        body.activate(true);
        body.applyCentralForce(btVector3(btScalar(push), 0, 0));
        tank.bw.world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60));
        const AverageLoad load = tank.coupling->tickLoad(tank.handle).value();
        const double normal = mass * g - double(load.force.y());
        const double a = (push + double(load.force.x()) - mu * normal) / mass;
        const double v = std::max(0.0, coulombV + a / 60);
        coulombX += (coulombV + v) / 120;
        coulombV = v;
      }
      ASSERT_FALSE(tank.coupling->diverged());
      const double moved = double(body.getCenterOfMassPosition().x()) - x0;
      std::printf(
          "[ measured ] %s, push %.1f N (%s mu N): moved %.4f m in %.2f s (Coulomb with the "
          "measured fluid loads: %.4f m)\n",
          solver, push, above ? "twice the most" : "half the least", moved, seconds, coulombX);
      if (above) {
        // The wall is 9 cm off.
        EXPECT_GT(coulombX, double(def.particleRadius)) << solver << ": the push must slide it";
        EXPECT_NEAR(moved, coulombX, 0.1 * coulombX) << solver;
      } else {
        EXPECT_LT(std::abs(moved), double(def.particleRadius) / 4) << solver;
      }
    }
  }
}

}  // namespace
}  // namespace flotsam::coupling
