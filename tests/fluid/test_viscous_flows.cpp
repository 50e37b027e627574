// Highly viscous flows under the implicit viscosity (FluidDef::viscositySolver
// = "implicit", Weiler et al. 2018) against their analytic truths: plane
// Poiseuille flow between two plates, a viscous gravity current spreading on
// a plane (Huppert 1982), and the solve's convergence and dissipation from
// ν = 1 to 10⁹ m²/s.
#include "fluid_test_util.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

namespace flotsam {
namespace {

using test::createWorld;

// A sheet of fluid falling between two vertical plates x = 0 and x = d (no
// slip: the wall friction is the fluid's ν), open at its front and back
// (z): a free surface is stress free, so the exact flow of a long slug is
// the plane Poiseuille parabola u_y(x) = −g/(2ν) x (d − x), driven by
// gravity alone (no pressure gradient: the slug's ends are free surfaces).
// The profile is read in the middle third of the slug, once steady (the
// start-up decays as exp(−π² ν t / d²), 1 ms here). 20 particles across the
// gap, 12 through the sheet: at 6 the free faces' particles (ρ_i < ρ0, the
// pair term's ρ0/ρ_i) made the sheet read 6% more viscous.
struct PoiseuilleRun {
  std::vector<double> centres, speeds;  ///< bins across the gap: x, m; −v_y, m/s
  std::uint32_t flags = 0;
  int maxIterations = 0;
  double radius = 0;  ///< r, m
};

PoiseuilleRun runPoiseuille(double nu, double boundaryNu, double dt, double duration) {
  const Real r = Real(0.0025);
  const double d = 20 * 2 * double(r), length = 48 * 2 * double(r), width = 12 * 2 * double(r);
  FluidDef def;
  def.particleRadius = r;
  def.viscosity = Real(nu);
  def.boundaryViscosity = Real(boundaryNu);
  def.viscositySolver = "implicit";
  def.viscosityMaxError = Real(1e-4);
  def.viscosityMaxIterations = 400;
  def.fixedDt = Real(dt);
  def.sleep = false;
  auto world = createWorld(def);
  PoiseuilleRun run;
  if (!world) return run;
  const Vec3 lo(0, Real(0.1), 0), hi(Real(d), Real(0.1 + length), Real(width));
  world->addParticles(latticeInBox(lo, hi, r));
  BoundaryDef plates;
  plates.localPoints = sampleContainerWalls(
      Aabb{Vec3(0, 0, 0), Vec3(Real(d), Real(0.1 + length + 0.05), Real(width))}, r,
      kFaceXMin | kFaceXMax);
  plates.reportLoad = false;
  world->addBoundary(plates);
  const int steps = int(std::lround(duration / dt));
  for (int k = 0; k < steps; ++k) {
    const StepStats s = world->step({.threads = 2});
    run.flags |= s.flags;
    run.maxIterations = std::max(run.maxIterations, s.viscosityIterations);
  }
  // The slug's middle third, by its particles' heights.
  const auto x = world->positions();
  const auto v = world->velocities();
  double ylo = 1e9, yhi = -1e9;
  for (const Vec3& p : x) {
    ylo = std::min(ylo, double(p.y()));
    yhi = std::max(yhi, double(p.y()));
  }
  constexpr int kBins = 20;
  std::vector<double> sum(kBins, 0), count(kBins, 0);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double y = double(x[i].y());
    if (y < ylo + (yhi - ylo) / 3 || y > yhi - (yhi - ylo) / 3) continue;
    const int bin = std::clamp(int(double(x[i].x()) / d * kBins), 0, kBins - 1);
    sum[bin] += -double(v[i].y());
    count[bin] += 1;
  }
  for (int b = 0; b < kBins; ++b) {
    run.centres.push_back((b + 0.5) * d / kBins);
    run.speeds.push_back(count[b] > 0 ? sum[b] / count[b] : 0);
  }
  run.radius = double(r);
  return run;
}

TEST(ViscousFlows, PlanePoiseuilleMatchesTheParabolaWithinThreePercentOfTheCentreSpeed) {
  // Truth: u(ξ) = g/(2ν) (D²/4 − ξ²), ξ from the gap's centre, with the
  // no-slip planes where the wall friction holds the fluid at the wall's
  // velocity: at the nearest layer of wall samples, r outside each face
  // (sampleContainerWalls), so D = d + 2r. Without the pair term's lattice
  // shear scale (latticeShearViscosityScale) the profile read ν = 0.712 m²/s,
  // 42% of the centre speed off the parabola.
  const double nu = 1, dt = 1e-3, g = 9.81;
  const PoiseuilleRun run = runPoiseuille(nu, nu, dt, 0.02);
  ASSERT_FALSE(run.speeds.empty());
  const double d = run.centres.back() + run.centres.front(), r = run.radius;
  const double D = d + 2 * r, centreTruth = g * D * D / (8 * nu);
  double worst = 0;
  std::vector<double> xi2, u;
  for (std::size_t b = 0; b < run.centres.size(); ++b) {
    const double xi = run.centres[b] - d / 2;
    const double truth = g / (2 * nu) * (D * D / 4 - xi * xi);
    worst = std::max(worst, std::abs(run.speeds[b] - truth));
    xi2.push_back(xi * xi);
    u.push_back(run.speeds[b]);
  }
  // The profile's own parabola: its curvature gives the ν the fluid shows,
  // its zero the no-slip plane.
  const test::Line fit = test::fitLine(xi2, u);
  const double nuShown = -g / (2 * fit.b), noSlip = std::sqrt(-fit.a / fit.b) - d / 2;
  std::printf(
      "[ measured ] centre %.5f m/s (truth %.5f), worst |u - truth| %.2f%% of it; the profile's "
      "parabola: nu = %.4f m2/s, no-slip plane %.2f r outside the face; at most %d iterations\n",
      fit.a, centreTruth, 100 * worst / centreTruth, nuShown, noSlip / r, run.maxIterations);
  EXPECT_EQ(run.flags, 0u);
  EXPECT_LE(worst, 0.03 * centreTruth);
}

// A viscous gravity current: a cylinder of fluid (radius 0.1 m, 0.12 m
// tall, ν = 0.1 m²/s) released on a no-slip plane spreads as Huppert's
// (1982, J. Fluid Mech. 121) axisymmetric similarity solution once thin and
// slow, r_N(t) = η_N (g V³ t / (3ν))^(1/8) with η_N = (1024 / (81 π³))^(1/8)
// = 0.894, V its volume. At 3 s and 4 s the current is 5-6 particles thick
// and 0.2 m wide (aspect 0.2), at a Reynolds number U h / ν ≈ 0.006: thin
// and slow, as the solution assumes. Its front reads 0.92 of r_N at 0.25 s
// and catches up as the slump from rest becomes self-similar.
// The front: the 99.5th percentile of the particles' distances from the
// axis plus r (the front's last particles are its sparse rim). Tolerance 3%:
// the front's place is known to ±r (2% of r_N) and the approach above. The
// spread goes as ν^(−1/8): the unscaled pair term (0.71 ν in shear) put the
// front 6.4% ahead at 4 s.
TEST(ViscousFlows, AxisymmetricGravityCurrentSpreadsAsHupperts1982SimilaritySolution) {
  const Real r = Real(0.004);
  const double nu = 0.1, g = 9.81, R0 = 0.1, H0 = 0.12, s = 2 * double(r);
  FluidDef def;
  def.particleRadius = r;
  def.viscosity = Real(nu);
  def.viscositySolver = "implicit";
  def.sleep = false;
  const Aabb floor{Vec3(Real(-0.5), 0, Real(-0.5)), Vec3(Real(0.5), Real(0.4), Real(0.5))};
  def.domain = floor.inflated(4 * r);
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  std::vector<Vec3> cylinder;
  for (double y = double(r); y < H0; y += s)
    for (double x = -R0 + double(r); x < R0; x += s)
      for (double z = -R0 + double(r); z < R0; z += s)
        if (x * x + z * z <= R0 * R0) cylinder.emplace_back(Real(x), Real(y), Real(z));
  world->addParticles(cylinder);
  BoundaryDef plane;
  plane.localPoints = sampleContainerWalls(floor, r, kFaceYMin);
  plane.reportLoad = false;
  world->addBoundary(plane);
  const double V = double(cylinder.size()) * s * s * s;
  const double etaN = std::pow(1024 / (81 * std::pow(std::numbers::pi, 3)), 1.0 / 8);
  auto similarity = [&](double t) {
    return etaN * std::pow(g * V * V * V * t / (3 * nu), 1.0 / 8);
  };
  std::uint32_t flags = 0;
  for (const double at : {3.0, 4.0}) {
    while (world->time() < at - 1e-9) flags |= world->step({.threads = 2}).flags;
    const auto x = world->positions();
    std::vector<double> radial;
    for (const Vec3& p : x) radial.push_back(std::hypot(double(p.x()), double(p.z())));
    std::sort(radial.begin(), radial.end());
    const double front = radial[radial.size() * 995 / 1000] + double(r);
    const double truth = similarity(world->time());
    std::printf("[ measured ] t = %.2f s: front %.4f m, Huppert's r_N %.4f m, ratio %.4f\n",
                world->time(), front, truth, front / truth);
    EXPECT_NEAR(front / truth, 1, 0.03) << "at t = " << world->time();
  }
  EXPECT_EQ(flags & (kStepNonFinite | kStepEscaped), 0u);
}

// A block of fluid slumping in a tank with no-slip walls at ν = 1, 10, 100
// and 10⁴ m²/s, and at 10⁹ (ν dt/h² = 5·10¹⁰, just under
// kMaxImplicitViscousNumber in float), 5 ms steps. Truths: the matrix
// I + dt ν L is symmetric positive definite, so conjugate gradients converge
// and the solve only dissipates: every step converges within the default
// cap (100), nothing turns NaN, and the block, which starts at rest, never
// holds more kinetic energy than the potential energy it has released.
TEST(ViscousFlows,
     ImplicitSolveConvergesWithinItsCapAndDissipatesFromOneToABillionSquareMetresPerSecond) {
  const Real r = Real(0.005);
  const Aabb tank{Vec3::Zero(), Vec3(Real(0.2), Real(0.15), Real(0.1))};
  for (const double nu : {1.0, 10.0, 100.0, 1e4, 1e9}) {
    FluidDef def;
    def.particleRadius = r;
    def.viscosity = Real(nu);
    def.viscositySolver = "implicit";
    def.fixedDt = Real(0.005);
    def.domain = tank.inflated(4 * r);
    auto world = createWorld(def);
    ASSERT_TRUE(world);
    world->addBlock(Vec3::Zero(), Vec3(Real(0.1), Real(0.1), Real(0.1)));
    test::addContainer(*world, tank, kAllFaces & ~kFaceYMax);
    std::uint32_t flags = 0;
    int iterations = 0;
    double ke = 0, released = 0;
    auto potential = [&] {
      double e = 0;
      for (const Vec3& x : world->positions())
        e += double(world->particleMass()) * 9.81 * double(x.y());
      return e;
    };
    const double e0 = potential();
    for (int k = 0; k < 20; ++k) {
      const StepStats st = world->step({.threads = 2});
      flags |= st.flags;
      iterations = std::max(iterations, st.viscosityIterations);
      ke = st.kineticEnergy;
      released = e0 - potential();
      EXPECT_LE(ke, std::max(released, 0.0) + 1e-9) << "nu = " << nu << ", step " << k;
    }
    std::printf(
        "[ measured ] nu = %g m2/s: at most %d iterations a step, KE %.3g J of %.3g J released, "
        "flags %u\n",
        nu, iterations, ke, released, flags);
    EXPECT_EQ(flags, 0u) << "nu = " << nu;
    EXPECT_TRUE(std::isfinite(ke)) << "nu = " << nu;
  }
}

// The trade-off's tank at rest (assets/scenes/tradeoff/hydrostatic.json):
// 0.1 × 0.1 × 0.05 m of water 0.1 m deep at r = 2.5 mm (20 layers), ν =
// 0.01 m²/s with no-slip walls, under DFSPH, whose steps the implicit
// viscosity leaves to dt_max and DFSPH's own bound √(0.02 · 2r/|g|) = 3.2 ms
// while the water is still. Truth: water let go at rest on the lattice
// stays at rest; nothing in it may move faster than a fall through one
// particle diameter, √(2 g 2r) = 0.31 m/s (the push-out speed of the strong
// coupling). At dt_max's 5 ms alone DFSPH's solves stopped at their caps in
// the third and fourth steps and the tank blew up at 0.026 s (inviscid too:
// 0.99 m/s); with the bound at 3% of 2r, 1.4 m/s within 0.1 s; at 2%,
// 0.14 m/s.
TEST(ViscousFlows, FineTankAtRestStaysAtRestUnderDfsphsLongStepsWithTheImplicitViscosity) {
  const Real r = Real(0.0025);
  const Aabb tank{Vec3::Zero(), Vec3(Real(0.1), Real(0.15), Real(0.05))};
  FluidDef def;
  def.particleRadius = r;
  def.solver = "dfsph";
  def.viscositySolver = "implicit";
  def.sleep = false;
  def.domain = tank.inflated(4 * r);
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  world->addBlock(Vec3::Zero(), Vec3(Real(0.1), Real(0.1), Real(0.05)));
  test::addContainer(*world, tank, kAllFaces & ~kFaceYMax);
  const double bound = std::sqrt(2 * 9.81 * 2 * double(r));
  double fastest = 0;
  std::uint32_t flags = 0;
  int steps = 0;
  while (world->time() < 0.1 && fastest < 10 * bound) {
    const StepStats st = world->step({.threads = 2});
    flags |= st.flags;
    fastest = std::max(fastest, st.maxSpeed);
    ++steps;
  }
  std::printf(
      "[ measured ] fine tank at rest: fastest %.3f m/s (bound %.2f) in %d steps to %.3f s, "
      "flags %u\n",
      fastest, bound, steps, world->time(), flags);
  EXPECT_LT(fastest, bound);
  EXPECT_EQ(flags & (kStepNonFinite | kStepEscaped), 0u);
}

}  // namespace
}  // namespace flotsam
