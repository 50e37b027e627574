// Coupled fluid and rigid bodies against physics that holds whatever the
// method: Archimedes (a floating body displaces its own weight; a submerged
// one feels the weight of the water it displaces), stability of the
// sub-cycled coupling at Bullet's usual 1/60 s tick for very light and very
// heavy bodies, and Newton's third law between fluid and body.
//
// Cost: every scene here is a small tank (~1000–1300 particles at r = 12.5 mm,
// a 0.3 × 0.3 m floor, 0.2–0.275 m of water) run for 2.5 s at most; the
// whole file takes 60–90 s on two cores (Release).
#include "coupling_test_util.h"

#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/shape_sampling.h>
#include <flotsam/coupling/static_walls.h>
#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <tuple>

namespace flotsam::coupling {
namespace {

using test::BoxBody;
using test::BulletWorld;
using test::kSmallDepth;
using test::smallTank;
using test::Tank;
using test::TankDef;

constexpr double kRho0 = 1000;
constexpr double kG = 9.81;
constexpr int kTicksPerSecond = 60;

// ---------------------------------------------------------------------------
// Archimedes: a floating cube displaces its own weight, with either solver.

// (density kg/m³, solver)
class FloatingCube : public ::testing::TestWithParam<std::tuple<int, const char*>> {};

// Submerged fraction of a cube of `density` released half submerged in the
// tank under `solver`, averaged over 0.5 s after 2 s (see FloatingCube);
// also the fraction read from the top particles, for comparison. NaN when
// the coupling diverged.
struct Draft {
  double fraction = NAN, fromTopParticles = NAN;
};
Draft measureDraft(double density, const char* solver) {
  TankDef def;
  def.solver = solver;
  def.bodyDensity = Real(density);
  def.bodyCentre.y() = def.depth;  // half submerged: bottom at depth − he
  Tank tank(def);
  if (!tank.fluid) return {};
  constexpr double kSettle = 2.0;   // s: heave settles in ~1 s (ν = 0.01 m²/s damps it)
  constexpr int kWindowTicks = 30;  // then 0.5 s of averaging
  tank.run(kSettle);
  Draft d{0, 0};
  int samples = 0;
  for (int k = 0; k < kWindowTicks; ++k) {
    tank.run(1.0 / kTicksPerSecond);
    if (k % 5 == 4) {
      d.fraction += tank.submergedFraction(tank.waterLevelFromVolume());
      d.fromTopParticles += tank.submergedFraction(tank.waterLevel());
      ++samples;
    }
  }
  if (tank.coupling->diverged()) return {};
  d.fraction /= samples;
  d.fromTopParticles /= samples;
  return d;
}

// Where SPH puts a solid's face is known to about half a particle radius
// (the first fluid layer settles r ± r/2 from it), so the draft is known to
// r/2 of the cube's height.
double draftTolerance() {
  const TankDef def;
  return 0.5 * double(def.particleRadius) / (2 * double(def.halfExtents.y()));
}

TEST_P(FloatingCube, FloatsAtArchimedesDraftWhenReleasedHalfSubmerged) {
  // Truth: at rest the submerged fraction of a body of density ρ is ρ/ρ0.
  // Every density starts half submerged, so each must move to its own draft:
  // the light one rises 3 cm, the heavy one sinks as far.
  //
  // The level: the fluid's own volume, N (2r)³, with the body's submerged
  // volume, spread over the tank's floor (Tank::waterLevelFromVolume). The
  // WCSPH fluid is compressed by ρ0 g H/(2κ) ≈ 0.25% on average (κ = (10
  // v_max)²), 0.5 mm of level. Why not the top particles: the 98th
  // percentile of their y (plus r) wanders by ±3 mm (±0.25 r) as the surface
  // layer loses its lattice order, and reads 3–5 mm low beside the walls,
  // which is where it must be read with a body in the middle (measured in
  // a tank without a body: 0.1970–0.2028 m for a fill of 0.200 m); it is
  // printed for comparison.
  const double density = std::get<0>(GetParam());
  const char* solver = std::get<1>(GetParam());
  const double expected = density / kRho0;
  const Draft d = measureDraft(density, solver);
  ASSERT_FALSE(std::isnan(d.fraction)) << "the coupling diverged";
  EXPECT_NEAR(d.fraction, expected, draftTolerance())
      << solver << ", density " << density << " kg/m³: submerged fraction " << d.fraction;
  std::printf(
      "[ measured ] %s, density %.0f: submerged fraction %.3f (Archimedes %.3f; from the top "
      "particles' 98th percentile: %.3f)\n",
      solver, density, d.fraction, expected, d.fromTopParticles);
}

INSTANTIATE_TEST_SUITE_P(Densities, FloatingCube,
                         ::testing::Combine(::testing::Values(250, 500, 750),
                                            ::testing::Values("wcsph", "dfsph")),
                         [](const auto& info) {
                           return std::string(std::get<1>(info.param)) + "Density" +
                                  std::to_string(std::get<0>(info.param));
                         });

TEST(SolverParity, WcsphAndDfsphFloatACubeAtTheSameDraft) {
  // Truth: each solver floats the cube at Archimedes' draft to within its
  // tolerance (FloatingCube), so the two drafts agree to twice it.
  const Draft w = measureDraft(500, "wcsph"), d = measureDraft(500, "dfsph");
  ASSERT_FALSE(std::isnan(w.fraction) || std::isnan(d.fraction)) << "a coupling diverged";
  std::printf("[ measured ] 0.5 rho0 cube: submerged fraction wcsph %.4f, dfsph %.4f\n", w.fraction,
              d.fraction);
  EXPECT_NEAR(w.fraction, d.fraction, 2 * draftTolerance());
}

// ---------------------------------------------------------------------------
// A submerged static body feels the weight of the water it displaces.

TEST(SubmergedBody, FeelsTheWeightOfDisplacedWaterUpwardWhenHeldStill) {
  // Truth: F = ρ0 g V, straight up; no torque about the centre of a cube.
  //
  // Tolerance: the load is the difference of the pressures under and over
  // the body, p_b − p_t = ρ0 g 2he, and WCSPH at rest holds each pressure
  // to the core's own hydrostatic standard, 5% of ρ0 g d at depth d
  // (tests/fluid/test_wcsph_physics.cpp). In the worst case the two errors
  // have opposite signs: |ΔF|/F ≤ 5% · (d_t + d_b) / (2 he). Measured:
  // 0.3–9% over body heights 0.12–0.135 m in this tank; nearer the floor or
  // the surface than the kernel support (4r) a one- or two-particle film
  // carries the load and the error grows (0.85–1.13 measured).
  // The sideways force and the torque come only from the particles'
  // disorder: with ~10³ fluid–sample contacts, an imbalance of order
  // 1/√N ≈ 3% of the load, at a lever of at most he.
  constexpr double kPressureTolerance = 0.05;   // of ρ0 g d, as the core's hydrostatic test
  constexpr double kAsymmetryTolerance = 0.03;  // of F (sideways) and of F·he (torque)
  TankDef def;
  def.bodyDensity = 0;  // static: held still by Bullet
  // Eleven layers of water; the cube's bottom 5.2r over the floor and its
  // top about 5r under the surface: more than the support on both sides.
  def.depth = Real(0.275);
  def.bodyCentre.y() = Real(0.125);
  Tank tank(def);
  ASSERT_TRUE(tank.fluid);
  const double he = def.halfExtents.x();
  const double support = 4 * double(def.particleRadius);
  tank.run(1.5);  // settle: the fluid fills the gaps left around the body
  const double level = tank.waterLevelFromVolume();
  const double dTop = level - (double(def.bodyCentre.y()) + he);
  const double dBottom = level - (double(def.bodyCentre.y()) - he);
  ASSERT_GT(dTop, support) << "the cube must be under the surface by more than the support";
  ASSERT_GT(double(def.bodyCentre.y()) - he, support);
  tank.coupling->resetAverages();
  tank.run(0.5);
  const AverageLoad load = *tank.coupling->averageLoad(tank.handle);
  ASSERT_FALSE(tank.coupling->diverged());
  const double weight = kRho0 * kG * 8 * he * he * he;
  const double fy = load.force.y();
  const double tolerance = kPressureTolerance * (dTop + dBottom) / (2 * he);
  EXPECT_NEAR(fy / weight, 1.0, tolerance) << "F = " << load.force.transpose() << " N";
  EXPECT_LT(std::hypot(double(load.force.x()), double(load.force.z())), kAsymmetryTolerance * fy);
  EXPECT_LT(double(load.torque.norm()), kAsymmetryTolerance * fy * he)
      << "torque " << load.torque.transpose() << " N·m";
  std::printf(
      "[ measured ] submerged cube: F = (%.4f, %.3f, %.4f) N, rho0 g V = %.3f N (ratio %.4f, "
      "tolerance %.3f), |torque| = %.5f N·m (F·he = %.3f N·m), %zu contacts\n",
      double(load.force.x()), fy, double(load.force.z()), weight, fy / weight, tolerance,
      double(load.torque.norm()), fy * he,
      tank.fluid->load(tank.coupling->boundaryOf(tank.handle))->contacts);
}

// ---------------------------------------------------------------------------
// Stability at Bullet's usual tick: the sub-cycling claim of fluid_coupling.h.

struct DropResult {
  bool finite = true;
  bool diverged = false;
  double maxSpeed = 0;  // body, m/s
  Vec3 centre = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();
  double fraction = 0;  // submerged fraction at the end
};

// Drops a cube of `density` from 5 cm above the water into the tank and
// runs `seconds` in ticks of 1/60 s.
DropResult dropCube(double density, double seconds) {
  TankDef def;
  def.bodyDensity = Real(density);
  constexpr Real kDropHeight = Real(0.05);  // m from the water to the cube's bottom
  def.bodyCentre.y() = def.depth + kDropHeight + def.halfExtents.y();
  Tank tank(def);
  DropResult out;
  if (!tank.fluid) return out;
  const int ticks = int(std::lround(seconds * kTicksPerSecond));
  for (int k = 0; k < ticks; ++k) {
    tank.bw.world.stepSimulation(btScalar(1.0 / kTicksPerSecond), 1,
                                 btScalar(1.0 / kTicksPerSecond));
    const btRigidBody& b = *tank.box->body;
    const Vec3 x = fromBullet(b.getCenterOfMassPosition()), v = fromBullet(b.getLinearVelocity());
    if (!x.allFinite() || !v.allFinite() || !fromBullet(b.getAngularVelocity()).allFinite())
      out.finite = false;
    out.maxSpeed = std::max(out.maxSpeed, double(v.norm()));
    if (tank.coupling->diverged()) break;
  }
  for (const Vec3& p : tank.fluid->positions())
    if (!p.allFinite()) out.finite = false;
  out.diverged = tank.coupling->diverged();
  out.centre = tank.box->centre();
  out.velocity = fromBullet(tank.box->body->getLinearVelocity());
  out.fraction = tank.submergedFraction(tank.waterLevelFromVolume());
  return out;
}

// A bound on the body's speed: free fall from its start, 0.31 m up, all the
// way to the floor, √(2 g · 0.31) = 2.47 m/s; twice that is a blow-up.
constexpr double kMaxSpeed = 2 * 2.47;

TEST(SubCycling, FloatsAVeryLightBodyStablyWhenTickIs1Over60) {
  // A 0.05 ρ0 cube feels up to 20 times its weight once under water: one
  // impulse per 1/60 s tick would overshoot and pump energy in. Truth: it
  // comes to float, submerged by about ρ/ρ0 = 0.05; 0.2 is the bound
  // for "floating" (the draft tolerance of FloatingCube would allow 0.1).
  constexpr double kFloatingFractionMax = 0.2;
  const DropResult r = dropCube(50, 2.0);
  EXPECT_TRUE(r.finite);
  EXPECT_FALSE(r.diverged);
  EXPECT_LT(r.maxSpeed, kMaxSpeed);
  EXPECT_LT(r.fraction, kFloatingFractionMax);
  EXPECT_GT(r.fraction, 0) << "the cube is not in the water";
  std::printf(
      "[ measured ] 0.05 rho0 cube after 2 s: submerged fraction %.3f, max speed %.2f m/s\n",
      r.fraction, r.maxSpeed);
}

TEST(SubCycling, SinksAVeryHeavyBodyToTheFloorWhenTickIs1Over60) {
  // A 20 ρ0 cube falls through the water onto the floor. Truth: it rests on
  // the floor, its centre at its half extent; Bullet keeps boxes apart by a
  // few millimetres of margin (test_static_walls.cpp).
  constexpr double kRestTolerance = 0.005;  // m
  const DropResult r = dropCube(20000, 2.0);
  EXPECT_TRUE(r.finite);
  EXPECT_FALSE(r.diverged);
  EXPECT_LT(r.maxSpeed, kMaxSpeed);
  EXPECT_NEAR(r.centre.y(), 0.06, kRestTolerance);
  std::printf(
      "[ measured ] 20 rho0 cube after 2 s: centre y %.4f m (half extent 0.06), max speed "
      "%.2f m/s, velocity at rest %.4f m/s\n",
      double(r.centre.y()), r.maxSpeed, double(r.velocity.y()));
}

// ---------------------------------------------------------------------------
// A floater at rest must not fall asleep (a sleeping body ignores forces).

TEST(Sleeping, KeepsAFloatingBodyAwakeWhenItComesToRest) {
  // Truth: Bullet puts a body to sleep after 2 s slower than its sleeping
  // thresholds (0.8 m/s, 1 rad/s): the control, on a floor without fluid,
  // does. A floater at rest is as slow, but its load keeps changing; the
  // coupling wakes it every tick the fluid touches it.
  constexpr double kSeconds = 2.5;
  {
    BulletWorld bw;
    StaticWalls floor(bw.world, Aabb{Vec3(-1, 0, -1), Vec3(1, 1, 1)}, kFaceYMin, Real(0.1));
    BoxBody resting(&bw.world, Vec3::Constant(Real(0.059)), Real(0.8), Vec3(0, Real(0.059), 0));
    for (int k = 0; k < int(kSeconds * kTicksPerSecond); ++k)
      bw.world.stepSimulation(btScalar(1.0 / kTicksPerSecond), 1, btScalar(1.0 / kTicksPerSecond));
    ASSERT_FALSE(resting.body->isActive()) << "control: Bullet kept a resting body awake";
  }
  Tank tank(smallTank(500, kSmallDepth));
  ASSERT_TRUE(tank.fluid);
  tank.run(kSeconds);
  EXPECT_TRUE(tank.box->body->isActive());
  EXPECT_LT(tank.box->body->getLinearVelocity().length(), Real(0.8))
      << "not at rest: the test proves nothing";
}

// ---------------------------------------------------------------------------
// Newton's third law between the fluid and a body.

// (solver, coupling strong, iteration cap): DFSPH's strong coupling is
// checked with its solves stopped after 1, 2, 3 and 5 iterations, so that
// the balance holds for each iterate of the interlinked solve, not only for
// a converged one.
class NewtonsThirdLaw : public ::testing::TestWithParam<std::tuple<const char*, bool, int>> {};

TEST_P(NewtonsThirdLaw, ConservesMomentumBetweenFluidAndBodyWhenBodyPushesFluid) {
  // No gravity, no walls: fluid and body exchange momentum only with each
  // other. Truth: over a tick, the fluid's change of momentum is minus the
  // impulse the coupling recorded on the body (averageLoad × tick), and
  // minus the body's own change; the same for angular momentum about the
  // origin (the pair forces are central; a cube's inertia is isotropic, so
  // the body's L = m c × v + I ω).
  //
  // Tolerance: float round-off. Each of the S fluid steps rounds every
  // particle's velocity, relative error ≤ ε = 2⁻²³; summed without
  // cancellation that is S ε Σ m |v| for momentum (S ε Σ m |x| |v| for
  // angular momentum): an upper bound, measured 15–1000 times below it.
  constexpr double kEps = std::numeric_limits<float>::epsilon();
  const Real r = Real(0.02);
  BulletWorld bw(Vec3::Zero());
  FluidDef def;
  def.particleRadius = r;
  def.gravity = Vec3::Zero();
  const auto [solver, strong, iterations] = GetParam();
  def.solver = solver;
  def.maxIterations = iterations;
  auto fluid = test::createFluid(def);
  ASSERT_TRUE(fluid);
  const Real he = Real(0.06);
  const double mass = 500 * 8 * double(he * he * he);
  BoxBody box(&bw.world, Vec3::Constant(he), Real(mass), Vec3(Real(0.17), Real(0.2), Real(0.21)),
              Quat(Eigen::AngleAxis<Real>(Real(0.3), Vec3(1, 2, 3).normalized())));
  box.body->setLinearVelocity(btVector3(Real(0.5), Real(0.1), 0));
  box.body->setAngularVelocity(btVector3(0, 1, 2));
  const btTransform pose = box.body->getCenterOfMassTransform();
  // A 0.4 m block of fluid around the body, none within r of it.
  fluid->addBlock(Vec3::Zero(), Vec3::Constant(Real(0.4)), Vec3::Zero(), [&](const Vec3& p) {
    return signedDistance(box.shape, fromBullet(pose.invXform(toBullet(p)))) > r;
  });
  CouplingDef couplingDef;
  couplingDef.strongCoupling = strong;
  FluidCoupling coupling(bw.world, *fluid, couplingDef);
  const Result<BodyHandle> added = coupling.addBody(*box.body);
  ASSERT_TRUE(test::succeeded(added));
  const BodyHandle h = added.valueOr(BodyHandle{});

  struct Momenta {
    Eigen::Vector3d P = Eigen::Vector3d::Zero(), L = Eigen::Vector3d::Zero();
    double grossP = 0, grossL = 0;
  };
  auto fluidMomenta = [&] {
    Momenta m;
    const double pm = fluid->particleMass();
    const auto x = fluid->positions();
    const auto v = fluid->velocities();
    for (std::size_t i = 0; i < x.size(); ++i) {
      const Eigen::Vector3d xi = x[i].cast<double>(), vi = v[i].cast<double>();
      m.P += pm * vi;
      m.L += pm * xi.cross(vi);
      m.grossP += pm * vi.norm();
      m.grossL += pm * xi.norm() * vi.norm();
    }
    return m;
  };
  auto bodyMomenta = [&] {
    Momenta m;
    const Eigen::Vector3d v = fromBullet(box.body->getLinearVelocity()).cast<double>();
    const Eigen::Vector3d w = fromBullet(box.body->getAngularVelocity()).cast<double>();
    const Eigen::Vector3d c = fromBullet(box.body->getCenterOfMassPosition()).cast<double>();
    const double inertia = mass * (2 * double(he)) * (2 * double(he)) / 6;
    m.P = mass * v;
    m.L = mass * c.cross(v) + inertia * w;
    m.grossP = mass * v.norm();
    m.grossL = mass * c.norm() * v.norm() + inertia * w.norm();
    return m;
  };

  constexpr int kTicks = 3;
  for (int t = 0; t < kTicks; ++t) {
    const Momenta f0 = fluidMomenta(), b0 = bodyMomenta();
    coupling.resetAverages();
    (void)coupling.takeReport();
    bw.world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60));
    const CouplingReport report = coupling.takeReport();
    const Momenta f1 = fluidMomenta(), b1 = bodyMomenta();
    ASSERT_FALSE(coupling.diverged());
    ASSERT_GT(fluid->load(coupling.boundaryOf(h))->contacts, 0u) << "the body must touch the fluid";
    const double steps = double(report.fluidSteps);
    const double tolP = steps * kEps * (f1.grossP + b1.grossP);
    const double tolL = steps * kEps * (f1.grossL + b1.grossL);
    const Eigen::Vector3d impulse =
        coupling.averageLoad(h)->force.cast<double>() * double(btScalar(1.0 / 60));
    const Eigen::Vector3d dPf = f1.P - f0.P, dPb = b1.P - b0.P, dLf = f1.L - f0.L,
                          dLb = b1.L - b0.L;
    EXPECT_GT(impulse.norm(), 100 * tolP) << "too small an exchange to test";
    EXPECT_LT((dPf + impulse).norm(), tolP) << "tick " << t << ": fluid " << dPf.transpose()
                                            << " vs recorded impulse " << impulse.transpose();
    EXPECT_LT((dPf + dPb).norm(), tolP)
        << "tick " << t << ": fluid " << dPf.transpose() << " body " << dPb.transpose();
    EXPECT_LT((dLf + dLb).norm(), tolL)
        << "tick " << t << ": fluid " << dLf.transpose() << " body " << dLb.transpose();
    std::printf(
        "[ measured ] tick %d (%g fluid steps): |impulse| %.3e N·s, |dP_fluid + impulse| "
        "%.2e, |dP_fluid + dP_body| %.2e (bound %.2e), |dL_fluid + dL_body| %.2e (bound %.2e)\n",
        t, steps, impulse.norm(), (dPf + impulse).norm(), (dPf + dPb).norm(), tolP,
        (dLf + dLb).norm(), tolL);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Solvers, NewtonsThirdLaw,
    ::testing::Values(std::tuple("wcsph", false, 100), std::tuple("dfsph", false, 100),
                      std::tuple("dfsph", true, 1), std::tuple("dfsph", true, 2),
                      std::tuple("dfsph", true, 3), std::tuple("dfsph", true, 5),
                      std::tuple("dfsph", true, 100)),
    [](const auto& info) {
      return std::string(std::get<0>(info.param)) +
             (std::get<1>(info.param) ? "_strong_" : "_weak_") +
             std::to_string(std::get<2>(info.param)) + "_iterations";
    });

}  // namespace
}  // namespace flotsam::coupling
