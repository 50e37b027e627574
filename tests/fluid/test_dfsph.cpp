// DFSPH (solvers/dfsph.cpp) against independent truths: a tank of water at
// rest (hydrostatic pressure p = ρ0 g d, density at ρ0 to the requested
// tolerance and divergence within its tolerance, both measured afresh from
// the final state), conservation of momentum by the pressure solves and the
// momentum balance against the walls' load, a dam break that stays bounded
// and follows Martin & Moyce at a time step several times WCSPH's acoustic
// one, and bit-identical results at 1 and 2 threads. Scenes are small so
// that the file runs in about 40 s on two cores in a Release build.
#include "fluid_test_util.h"

#include <flotsam/boundary.h>
#include <flotsam/fluid_world.h>
#include <flotsam/kernels.h>
#include <flotsam/sampling.h>

#include "boundary/akinci2012.h"  // the core's own, from src/
#include "kernels/sph_kernels.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <ostream>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace flotsam {
namespace {

using test::addContainer;
using test::createWorld;
using test::fitLine;
using test::Line;
using V3d = Eigen::Vector3d;

constexpr double kG = 9.81;
constexpr double kRho0 = 1000;
constexpr int kThreads = 2;

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// ---------------------------------------------------------------------------
// Registry

TEST(DfsphRegistry, IsListedAndAcceptedWhenNamed) {
  const auto names = pressureSolverNames();
  EXPECT_NE(std::find(names.begin(), names.end(), "dfsph"), names.end());
  FluidDef def;
  def.particleRadius = Real(0.01);
  def.solver = "dfsph";
  EXPECT_TRUE(createWorld(def));
}

// ---------------------------------------------------------------------------
// Hydrostatic tank

struct TankCase {
  const char* name;
  Real maxDensityError;
  int maxIterations;
};
void PrintTo(const TankCase& c, std::ostream* os) { *os << c.name; }

// Average over fluid particles of max(0, Dρ/Dt)·dt/ρ0, computed here by brute
// force from the world's positions and velocities and the walls' samples
// (Akinci volumes by eq. 4 over the one static set), not by the solver.
double divergenceError(const FluidWorld& w, const std::vector<Vec3>& walls, double dt) {
  const std::vector<Real> volume =
      akinciVolumes(walls, w.def().kernel, w.supportRadius(), Parallel());
  const auto x = w.positions();
  const auto v = w.velocities();
  const double m = w.particleMass();
  const double R = w.supportRadius();
  double sum = 0;
  visitKernel(w.def().kernel, w.supportRadius(), [&](const auto& K) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      double rate = 0;
      for (std::size_t j = 0; j < x.size(); ++j) {
        const Vec3 xij = x[i] - x[j];
        const Real r = xij.norm();
        if (i == j || r >= R) continue;
        rate += m * double((v[i] - v[j]).dot(K.gradW(xij, r)));
      }
      for (std::size_t b = 0; b < walls.size(); ++b) {
        const Vec3 xib = x[i] - walls[b];
        const Real r = xib.norm();
        if (r >= R) continue;
        rate += double(w.def().restDensity) * volume[b] * double(v[i].dot(K.gradW(xib, r)));
      }
      sum += std::max(0.0, rate) * dt / double(w.def().restDensity);
    }
  });
  return sum / double(x.size());
}

// Pressure against depth below the free surface, fitted with a
// least-squares line through the particles more than 3r from the floor, the
// surface and the side walls (there the kernel is cut by the boundary), as
// in test_wcsph_physics.cpp; slope and mid-depth value over the hydrostatic
// ρ0 g and ρ0 g d_mid. The surface is where an incompressible fluid's volume
// puts it, n (2r)³ over the tank's floor area (not the highest particle,
// which a single drop thrown up by the sloshing would move).
struct HydrostaticFit {
  double slope = 0, midRatio = 0;
  std::size_t samples = 0;
};
HydrostaticFit fitHydrostatic(const FluidWorld& world, const Aabb& inner) {
  const double r = world.def().particleRadius;
  const auto x = world.positions();
  const double area = double(inner.hi.x() - inner.lo.x()) * double(inner.hi.z() - inner.lo.z());
  const double depth = double(x.size()) * std::pow(2 * r, 3) / area;
  const double surface = double(inner.lo.y()) + depth;
  const double margin = 3 * r;
  std::vector<double> ds, ps;
  test::bulkPressureByDepth(world, inner, surface, depth, margin, ds, ps);
  HydrostaticFit fit;
  fit.samples = ds.size();
  if (ds.size() < 2) return fit;
  const Line line = fitLine(ds, ps);
  const double dMid = depth / 2;
  fit.slope = line.b / (kRho0 * kG);
  fit.midRatio = line.at(dMid) / (kRho0 * kG * dMid);
  return fit;
}

class DfsphTank : public ::testing::TestWithParam<TankCase> {};

TEST_P(DfsphTank, SettlesToRestDensityAndHydrostaticPressureWhenLeftAtRest) {
  // The scene of test_wcsph_physics.cpp: a 0.2 × 0.3 × 0.2 m block of water
  // at r = 10 mm in a 0.4 m tall open-top tank, left for 2.5 s (≈ 5 periods
  // of the slowest sloshing mode, T ≈ 0.51 s, which the default viscosity
  // damps). The pressure settles more slowly than the motion: at η = 0.1% the
  // mid-depth value averaged over the last half second reads 0.969 of
  // hydrostatic after 1.5 s and 0.984 after 2.5 s.
  constexpr double kSettleTime = 2.5;  // s
  // Truth: hydrostatics, p(d) = ρ0 g d. 3%: DFSPH has no compressibility
  // error to speak of (ρ within the tolerance of ρ0, so the surface is where
  // the volume puts it); what remains is the SPH pressure gradient's
  // discretisation error on the settled arrangement (see
  // test_wcsph_physics.cpp). Measured by brute force on the settled state:
  // the symmetric-form gradient of the exact hydrostatic field falls 2.6–3.5%
  // short of ρ0 g (its zeroth-order term), while the solver's own pressure
  // balances gravity to 0.4%, so the solver's field differs from ρ0 g d by
  // about that much (1.6% at mid-depth measured at η = 0.1%, 1.2% at 0.01%).
  constexpr double kPressureTol = 0.03;
  // The pressure the solver leaves is an iterate stopped at an average
  // density tolerance, not a converged field, and the tank still sloshes a
  // little: the fit is averaged over the last sloshing period.
  constexpr double kAverageWindow = 0.5;  // s
  // "At rest": residual sloshing below 5% of the free-fall speed √(2 g H).
  constexpr double kRestSpeedFraction = 0.05;
  // The final velocities are those of the density solve, which leaves the
  // divergence for the next step's divergence solve to remove; at rest that
  // divergence must already be within the divergence tolerance (measured
  // 4–8% of it).
  constexpr double kDivergenceBound = 1;  // × maxDivergenceError

  const TankCase tc = GetParam();
  const Real r = Real(0.01);
  const double H = 0.3;
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.2), Real(0.4), Real(0.2))};
  FluidDef def;
  def.particleRadius = r;
  def.solver = "dfsph";
  def.maxDensityError = tc.maxDensityError;
  def.maxIterations = tc.maxIterations;
  def.domain = inner.inflated(2 * r);
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  const std::size_t n = world->addBlock(inner.lo, Vec3(inner.hi.x(), Real(H), inner.hi.z()));
  ASSERT_GT(n, 1000u);
  const std::vector<Vec3> walls = sampleContainerWalls(inner, r, kAllFaces & ~kFaceYMax);
  addContainer(*world, inner, kAllFaces & ~kFaceYMax);

  // WCSPH's step on the same tank, for the record: its acoustic bound.
  FluidDef wcsphDef = def;
  wcsphDef.solver = "wcsph";
  auto wcsph = createWorld(wcsphDef);
  ASSERT_TRUE(wcsph);
  wcsph->addBlock(inner.lo, Vec3(inner.hi.x(), Real(H), inner.hi.z()));
  addContainer(*wcsph, inner, kAllFaces & ~kFaceYMax);
  const double wcsphDt = wcsph->nextTimeStep();

  const auto start = std::chrono::steady_clock::now();
  StepStats last;
  std::uint32_t flags = 0;
  long iterations = 0, lateIterations = 0, lateSteps = 0;
  int maxIterationsTaken = 0, notConverged = 0;
  double slopeSum = 0, midSum = 0;
  int averaged = 0;
  while (world->time() < kSettleTime) {
    last = world->step({.threads = kThreads});
    flags |= last.flags;
    if (last.flags & (kStepNonFinite | kStepEscaped | kStepDtCollapsed)) break;
    iterations += last.solverIterations;
    maxIterationsTaken = std::max(maxIterationsTaken, last.solverIterations);
    if (last.flags & kStepSolverNotConverged) ++notConverged;
    if (world->time() > kSettleTime / 2) {
      lateIterations += last.solverIterations;
      ++lateSteps;
    }
    if (world->time() > kSettleTime - kAverageWindow) {
      const HydrostaticFit fit = fitHydrostatic(*world, inner);
      ASSERT_GT(fit.samples, 100u);
      slopeSum += fit.slope;
      midSum += fit.midRatio;
      ++averaged;
    }
  }
  const double runTime = seconds(start);
  EXPECT_EQ(flags & ~kStepSolverNotConverged, kStepOk);
  EXPECT_EQ(notConverged, 0) << "steps that hit max_iterations = " << tc.maxIterations;

  std::size_t outside = 0;
  for (const Vec3& x : world->positions())
    if (!inner.contains(x)) ++outside;
  EXPECT_EQ(outside, 0u) << "particles outside the container";
  EXPECT_LT(last.maxSpeed, kRestSpeedFraction * std::sqrt(2 * kG * H)) << "m/s";

  const double divergence = divergenceError(*world, walls, last.dt);
  EXPECT_LT(divergence, kDivergenceBound * def.maxDivergenceError);

  // Density afresh at the final positions (not the solver's prediction).
  world->computeDensities(kThreads);
  double densityError = 0;
  for (Real rho : world->densities()) densityError += std::max(0.0, (double(rho) - kRho0) / kRho0);
  densityError /= double(n);
  EXPECT_LT(densityError, double(tc.maxDensityError)) << "average of max(0, ρ − ρ0)/ρ0";

  EXPECT_GT(averaged, 0);
  const double slope = slopeSum / averaged;
  const double midRatio = midSum / averaged;
  std::printf(
      "[ dfsph tank %s ] n=%zu steps=%llu dt=%.4g s (WCSPH %.4g s, ratio %.1f) "
      "iterations/step %.2f (last half %.2f, max %d) dp/dd=%.4f ρ0g p(d_mid)=%.4f ρ0g d_mid (mean "
      "of %d) "
      "ρ err=%.3g (solver %.3g) div err=%.3g max speed=%.4f m/s run %.1f s\n",
      tc.name, n, static_cast<unsigned long long>(world->steps()), last.dt, wcsphDt,
      last.dt / wcsphDt, double(iterations) / double(world->steps()),
      double(lateIterations) / double(std::max(1L, lateSteps)), maxIterationsTaken, slope, midRatio,
      averaged, densityError, last.avgDensityError, divergence, last.maxSpeed, runTime);
  EXPECT_NEAR(slope, 1.0, kPressureTol) << "dp/dd over ρ0 g";
  EXPECT_NEAR(midRatio, 1.0, kPressureTol) << "p at mid-depth over ρ0 g d_mid";
}

INSTANTIATE_TEST_SUITE_P(Tolerances, DfsphTank,
                         ::testing::Values(TankCase{"eta1e_3", Real(1e-3), 100},
                                           TankCase{"eta1e_4", Real(1e-4), 100}),
                         [](const auto& info) { return std::string(info.param.name); });

// ---------------------------------------------------------------------------
// Solver parity

TEST(SolverParity, WcsphAndDfsphAgreeOnTheHydrostaticProfileWhenTankSettles) {
  // The tank of DfsphTank, settled 2.5 s under each solver, and the bulk's
  // pressure fitted against depth (fitHydrostatic: slope over ρ0 g, value at
  // mid-depth over ρ0 g d_mid), averaged over the last 0.5 s. Truth: both
  // are hydrostatic, WCSPH to its 5% standard (test_wcsph_physics.cpp),
  // DFSPH to its 3% (DfsphTank); so the two fits must agree to the sum.
  constexpr double kSettleTime = 2.5, kAverageWindow = 0.5;  // s
  constexpr double kParityTol = 0.05 + 0.03;
  const Real r = Real(0.01);
  const double H = 0.3;
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.2), Real(0.4), Real(0.2))};
  auto settle = [&](const char* solver) {
    FluidDef def;
    def.particleRadius = r;
    def.solver = solver;
    def.domain = inner.inflated(2 * r);
    HydrostaticFit mean;
    auto world = createWorld(def);
    if (!world) return mean;
    world->addBlock(inner.lo, Vec3(inner.hi.x(), Real(H), inner.hi.z()));
    addContainer(*world, inner, kAllFaces & ~kFaceYMax);
    while (world->time() < kSettleTime) {
      const StepStats st = world->step({.threads = kThreads});
      EXPECT_EQ(st.flags & ~kStepSolverNotConverged, kStepOk)
          << solver << " at t = " << world->time();
      if (st.flags & ~kStepSolverNotConverged) break;
      if (world->time() <= kSettleTime - kAverageWindow) continue;
      const HydrostaticFit fit = fitHydrostatic(*world, inner);
      mean.slope += fit.slope;
      mean.midRatio += fit.midRatio;
      ++mean.samples;
    }
    if (mean.samples > 0) {
      mean.slope /= double(mean.samples);
      mean.midRatio /= double(mean.samples);
    }
    return mean;
  };
  const HydrostaticFit wcsph = settle("wcsph"), dfsph = settle("dfsph");
  ASSERT_GT(wcsph.samples, 0u);
  ASSERT_GT(dfsph.samples, 0u);
  std::printf(
      "[ measured ] dp/dd: wcsph %.4f, dfsph %.4f rho0 g; p(d_mid): wcsph %.4f, dfsph %.4f rho0 g "
      "d_mid\n",
      wcsph.slope, dfsph.slope, wcsph.midRatio, dfsph.midRatio);
  EXPECT_NEAR(wcsph.slope, dfsph.slope, kParityTol);
  EXPECT_NEAR(wcsph.midRatio, dfsph.midRatio, kParityTol);
}

// ---------------------------------------------------------------------------
// Momentum

// Jittered cubic lattice of side³ particles centred on the origin.
std::vector<Vec3> jitteredCluster(int side, Real spacing, Real jitter, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<Real> u(-1, 1);
  std::vector<Vec3> x;
  const Real centre = spacing * Real(side - 1) / 2;
  for (int k = 0; k < side; ++k)
    for (int j = 0; j < side; ++j)
      for (int i = 0; i < side; ++i)
        x.push_back(Vec3(spacing * Real(i), spacing * Real(j), spacing * Real(k)) -
                    Vec3::Constant(centre) + jitter * Vec3(u(rng), u(rng), u(rng)));
  return x;
}

// The fluid's momentum change over a step, kg·m/s, and the momentum its
// particles exchanged, Σ m |Δv_i| (the scale that round-off is measured against).
struct MomentumChange {
  V3d dP = V3d::Zero();
  double exchanged = 0;
};
MomentumChange momentumChange(std::span<const Vec3> before, std::span<const Vec3> after, double m) {
  MomentumChange c;
  for (std::size_t i = 0; i < before.size(); ++i) {
    const V3d dv = (after[i] - before[i]).cast<double>();
    c.dP += m * dv;
    c.exchanged += m * dv.norm();
  }
  return c;
}

TEST(DfsphMomentum, IsConservedByBothSolvesWhenClusterIsCompressedAndMoving) {
  // Truth: the symmetric pair form is antisymmetric, F_ij = −F_ji, so the
  // fluid's momentum is unchanged by the pressure solves (no walls, no
  // gravity, no viscosity: nothing else acts). Spacing 1.9r compresses the
  // cluster to ρ ≈ 1.17 ρ0 (density solve active); the converging velocity
  // field v = −5 x (plus noise) gives an average divergence error of about
  // 15 ρ0 · dt / ρ0 = 1.5%, 15× the tolerance (divergence solve active).
  // The bound, 8 float ε of the momentum exchanged: what is left is the
  // rounding of the per-particle sums (measured 0.5–2·10⁻⁸ of it); an
  // asymmetric pair weight breaks conservation outright (with p_i/ρ_i² in
  // place of p_j/ρ_j², measured 0.09–0.4 of it).
  constexpr double kRelativeTol = 1e-6;  // of Σ m |Δv_i|
  constexpr Real kRadius = Real(0.01);
  FluidDef def;
  def.particleRadius = kRadius;
  def.solver = "dfsph";
  def.gravity = Vec3::Zero();
  def.viscosity = 0;
  def.reorderInterval = 0;  // slots fixed so that before and after line up
  def.fixedDt = Real(1e-3);
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  const std::vector<Vec3> x = jitteredCluster(8, Real(1.9) * kRadius, Real(0.3) * kRadius, 31);
  std::mt19937 rng(32);
  std::uniform_real_distribution<Real> u(-1, 1);
  std::vector<Vec3> v;
  for (const Vec3& xi : x) v.push_back(Real(-5) * xi + Real(0.05) * Vec3(u(rng), u(rng), u(rng)));
  world->addParticles(x, v);
  const double m = world->particleMass();
  for (int step = 0; step < 5; ++step) {
    const std::vector<Vec3> before(world->velocities().begin(), world->velocities().end());
    const StepStats stats = world->step({.threads = kThreads});
    ASSERT_EQ(stats.flags & ~kStepSolverNotConverged, kStepOk);
    const auto [dP, exchanged] = momentumChange(before, world->velocities(), m);
    std::printf(
        "[ dfsph momentum ] step %d iterations %d |ΔP| = %.3g kg·m/s, Σ m|Δv| = %.3g (ratio "
        "%.2g)\n",
        step, stats.solverIterations, dP.norm(), exchanged, dP.norm() / exchanged);
    ASSERT_GT(exchanged, 0.0);
    EXPECT_LT(dP.norm(), kRelativeTol * exchanged) << "step " << step;
  }
}

TEST(DfsphMomentum, ChangesByGravityMinusWallLoadWhenFluidPushesOnWalls) {
  // Newton's third law across the fluid–solid interface, which the coupling
  // relies on: over a step the fluid's momentum changes by ΔP = dt (M g − F),
  // F the load the walls report (the fluid's force on them). Both pressure
  // solves push on the walls, so each wall term must be recorded once and
  // exactly. A block filling a closed box, thrown against the +x wall under
  // gravity, loads every wall. The bound, 8 float ε of the momentum moved
  // (dt |F| + Σ m |Δv|), as above (measured 2–3·10⁻⁸ of it); leaving the
  // divergence solve's wall terms out of the load, measured, leaves 0.03–0.7
  // of it.
  constexpr double kRelativeTol = 1e-6;
  constexpr Real kRadius = Real(0.01);
  FluidDef def;
  def.particleRadius = kRadius;
  def.solver = "dfsph";
  def.boundaryViscosity = Real(0.01);  // wall friction: its pair terms are loads too
  def.reorderInterval = 0;
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  const auto [id, samples] = test::addThrownBlockInClosedBox(*world);
  const double m = world->particleMass();
  const double M = m * double(world->particleCount());
  const V3d g = def.gravity.cast<double>();
  for (int k = 0; k < 30; ++k) {
    const std::vector<Vec3> before(world->velocities().begin(), world->velocities().end());
    const StepStats stats = world->step({.threads = kThreads});
    ASSERT_EQ(stats.flags & ~kStepSolverNotConverged, kStepOk);
    const auto [dP, exchanged] = momentumChange(before, world->velocities(), m);
    const V3d F = world->load(id)->force.cast<double>();
    const V3d residual = dP - stats.dt * (M * g - F);
    const double moved = stats.dt * F.norm() + exchanged;
    if (k % 10 == 0)
      std::printf(
          "[ dfsph wall load ] step %d iterations %d |F| = %.4g N, |ΔP − dt (M g − F)| = %.3g "
          "(%.2g of the momentum moved)\n",
          k, stats.solverIterations, F.norm(), residual.norm(), residual.norm() / moved);
    EXPECT_LT(residual.norm(), kRelativeTol * moved) << "step " << k << ", F = " << F.transpose();
  }
}

TEST(DfsphMomentum, IsExchangedWithEveryFreeBodyWhenAParticleTouchesMoreThanSixteen) {
  // A particle may have samples of many free bodies in its support (a coarse
  // radius over packed bricks): each body needs its contact entry, or its
  // samples are summed into another body's entries or past the array (the
  // strong coupling's per-particle list had a cap of 16; the checked build's
  // address sanitizer stops there). Truth: Newton's third law with no walls
  // and no gravity, ΔP_fluid = −dt Σ_b F_b over a step, to 8 float ε of the
  // momentum moved as above; and every body next to the compressed fluid
  // is loaded. A 3×3×3 cluster thrown at 24 one-sample free bodies on a
  // sphere of 3.5 r about its centre, all in its centre particle's support.
  constexpr double kRelativeTol = 1e-6;
  constexpr Real kRadius = Real(0.01);
  constexpr int kBodies = 24;
  FluidDef def;
  def.particleRadius = kRadius;
  def.solver = "dfsph";
  def.gravity = Vec3::Zero();
  def.reorderInterval = 0;
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  const Real d = 2 * kRadius;  // the lattice spacing
  world->addBlock(Vec3::Constant(-Real(1.5) * d), Vec3::Constant(Real(1.5) * d),
                  Vec3(Real(0.5), 0, 0));
  ASSERT_EQ(world->particleCount(), 27u);
  std::vector<BoundaryId> bodies;
  RigidState free;
  free.inverseMass = Vec3::Constant(Real(200));  // 5 g each
  free.inverseInertia = Mat3::Identity() * Real(1e6);
  for (int b = 0; b < kBodies; ++b) {
    // Spread over the sphere (a golden-angle spiral).
    const double z = 1 - 2 * (b + 0.5) / kBodies, rho = std::sqrt(1 - z * z);
    const double phi = 2.399963229728653 * b;
    BoundaryDef body;
    body.localPoints = {Vec3::Zero()};
    body.motion = BoundaryMotion::Rigid;
    body.translation =
        Real(2.5) * kRadius * Vec3(Real(rho * std::cos(phi)), Real(rho * std::sin(phi)), Real(z));
    bodies.push_back(world->addBoundary(body));
    free.translation = body.translation;
    ASSERT_TRUE(world->setRigidState(bodies.back(), free));
  }
  const double m = world->particleMass();
  std::size_t loaded = 0;
  for (int k = 0; k < 5; ++k) {
    const std::vector<Vec3> before(world->velocities().begin(), world->velocities().end());
    const StepStats stats = world->step({.threads = kThreads});
    ASSERT_EQ(stats.flags & ~kStepSolverNotConverged, kStepOk);
    const auto [dP, exchanged] = momentumChange(before, world->velocities(), m);
    V3d F = V3d::Zero();
    std::size_t loadedNow = 0;
    for (const BoundaryId id : bodies) {
      const BoundaryLoad load = *world->load(id);
      ASSERT_TRUE(load.force.allFinite());
      F += load.force.cast<double>();
      loadedNow += load.force.norm() > 0;
    }
    loaded = std::max(loaded, loadedNow);
    const V3d residual = dP + stats.dt * F;
    EXPECT_LT(residual.norm(), kRelativeTol * (stats.dt * F.norm() + exchanged)) << "step " << k;
    for (const BoundaryId id : bodies) {
      RigidState st = free;
      st.translation = world->boundaryPositions(id)[0];
      ASSERT_TRUE(world->setRigidState(id, st));
    }
  }
  std::printf("[ measured ] %zu of %d free bodies loaded by the cluster at once\n", loaded,
              kBodies);
  EXPECT_GT(loaded, std::size_t(16));
}

// ---------------------------------------------------------------------------
// Dam break

TEST(DfsphDamBreak, StaysBoundedAtSeveralTimesTheWcsphStepWhenColumnCollapses) {
  // The r = 5 mm column of test_wcsph_physics.cpp (a = 0.1 m wide, 2a high,
  // in a closed 0.4 × 0.3 × 0.05 m box, free-slip walls), run for 0.6 s:
  // the front hits the far wall near 0.25 s and runs up it, the splash falls
  // back. Truth: a contained fluid stays finite and in its box; a particle
  // centre past the first sample layer (r outside a face) has gone through.
  constexpr double kEndTime = 0.6;  // s
  // "Several times" WCSPH's step, mean over the run. WCSPH's is its acoustic
  // bound, 0.4 · 2r / c with c = 10 √(2 g H) ≈ 20 m/s: 0.2 ms. DFSPH's is the
  // adaptive step of the world's other bounds, here the explicit viscosity's
  // 0.1 h²/ν = 1 ms (the CFL bound stays above it: 1.2 ms at the fastest,
  // a 3.3 m/s run-up jet on the far wall).
  constexpr double kMinDtRatio = 3;
  const Real r = Real(0.005);
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.4), Real(0.3), Real(0.05))};
  FluidDef def;
  def.particleRadius = r;
  def.solver = "dfsph";
  def.boundaryViscosity = 0;
  def.domain = inner.inflated(2 * r);
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  const std::size_t n = world->addBlock(inner.lo, Vec3(Real(0.1), Real(0.2), inner.hi.z()));
  addContainer(*world, inner, kAllFaces);

  FluidDef wcsphDef = def;
  wcsphDef.solver = "wcsph";
  auto wcsph = createWorld(wcsphDef);
  ASSERT_TRUE(wcsph);
  wcsph->addBlock(inner.lo, Vec3(Real(0.1), Real(0.2), inner.hi.z()));
  addContainer(*wcsph, inner, kAllFaces);
  const double wcsphDt = wcsph->nextTimeStep();

  auto front = [&] {  // outermost particle's edge, m
    Real xmax = inner.lo.x();
    for (const Vec3& xi : world->positions()) xmax = std::max(xmax, xi.x());
    return double(xmax) + r;
  };
  std::vector<double> times = {0}, fronts = {front()};
  const auto start = std::chrono::steady_clock::now();
  std::uint32_t flags = 0;
  double worstPenetration = 0, minDt = std::numeric_limits<double>::max();
  long iterations = 0;
  int maxIterationsTaken = 0, notConverged = 0;
  while (world->time() < kEndTime) {
    const StepStats stats = world->step({.threads = kThreads});
    flags |= stats.flags;
    if (stats.flags & (kStepNonFinite | kStepEscaped | kStepDtCollapsed)) break;
    minDt = std::min(minDt, stats.dt);
    iterations += stats.solverIterations;
    maxIterationsTaken = std::max(maxIterationsTaken, stats.solverIterations);
    if (stats.flags & kStepSolverNotConverged) ++notConverged;
    for (const Vec3& x : world->positions())
      worstPenetration =
          std::max(worstPenetration, double((inner.lo - x).cwiseMax(x - inner.hi).maxCoeff()));
    times.push_back(world->time());
    fronts.push_back(front());
  }
  const double runTime = seconds(start);
  const double meanDt = world->time() / double(world->steps());
  std::printf(
      "[ dfsph dam ] n=%zu steps=%llu mean dt=%.4g s min %.4g s (WCSPH %.4g s, ratio %.1f) "
      "iterations/step %.2f (max %d, %d steps at the cap) deepest %.3f r run %.1f s\n",
      n, static_cast<unsigned long long>(world->steps()), meanDt, minDt, wcsphDt, meanDt / wcsphDt,
      double(iterations) / double(world->steps()), maxIterationsTaken, notConverged,
      worstPenetration / r, runTime);
  EXPECT_EQ(flags & (kStepNonFinite | kStepEscaped | kStepDtCollapsed), 0u) << "flags " << flags;
  for (const Vec3& x : world->positions()) ASSERT_TRUE(x.allFinite());
  EXPECT_LT(worstPenetration, double(r)) << "a centre went through the first sample layer";
  EXPECT_GT(meanDt, kMinDtRatio * wcsphDt);

  // The physics at that step: the surge front against Martin & Moyce 1952
  // (fig. 3, n² = 2; the same points and ±25% band as test_wcsph_physics.cpp).
  constexpr double kFrontBand = 0.25;
  const double a = 0.1, scale = std::sqrt(2 * kG / a);  // T = t · scale
  auto frontAt = [&](double t) {                        // linear between steps
    for (std::size_t k = 1; k < times.size(); ++k)
      if (times[k] >= t) {
        const double w = (t - times[k - 1]) / (times[k] - times[k - 1]);
        return fronts[k - 1] + w * (fronts[k] - fronts[k - 1]);
      }
    return fronts.back();
  };
  for (const auto& [T, Z] :
       {std::pair{1.219, 1.474}, std::pair{1.997, 2.292}, std::pair{2.547, 2.995}}) {
    const double z = frontAt(T / scale) / a;
    std::printf("  T=%.2f Z=%.3f (M&M %.3f)", T, z, Z);
    EXPECT_NEAR(z / Z, 1.0, kFrontBand) << "T = " << T;
  }
  std::printf("\n");
}

// The first instants of a dam break, against the potential-flow solution for
// small times (Stansby, Chegini & Barnes 1998, JFM 374, sec. 3): when the
// gate of a reservoir of depth H at rest and hydrostatic is removed, the
// face starts to move with the horizontal acceleration
//   a_x(y) = (2 g / π) ln cot(π y / 4H),
// y above the floor (zero at the surface, a logarithmic singularity at the
// floor), so its particles have moved a_x t² / 2 at small t. The solver
// starts from a lattice at rest and with no pressure, which it must build in
// its first steps: this checks that the collapse nonetheless starts on time
// (SPHERIC test 2's late front, README "Known defects", is not its start).
TEST(DfsphDamBreak, FaceStartsAsPotentialFlowSaysWhenGateIsRemoved) {
  // H = 0.1 m deep, 2H long against the far wall, 20 layers deep; a slab
  // 20 particles thick between free-slip side walls, so that the flow is
  // 2-D. (In a slab 4 particles thick every particle is next to a side wall,
  // where the start is noisier still: 1.5-1.6 times the solution.)
  constexpr double kH = 0.1;
  const Real r = Real(0.0025);
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.5), Real(0.3), Real(0.1))};
  const Real gate = Real(0.3);  // the face, x (m); the fluid lies beyond it
  FluidDef def;
  def.particleRadius = r;
  def.solver = "dfsph";
  def.viscosity = Real(1e-6);  // water's, as SPHERIC test 2
  def.boundaryViscosity = 0;
  def.domain = inner.inflated(2 * r);
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  world->addBlock(Vec3(gate, 0, 0), Vec3(inner.hi.x(), Real(kH), inner.hi.z()));
  addContainer(*world, inner, kAllFaces & ~kFaceYMax);
  // The face layer's starting positions, by particle id.
  std::vector<double> startX, startY;
  for (std::size_t i = 0; i < world->positions().size(); ++i) {
    const std::uint32_t id = world->ids()[i];
    if (startX.size() <= id) {
      startX.resize(id + 1, std::numeric_limits<double>::quiet_NaN());
      startY.resize(id + 1, 0);
    }
    startX[id] = double(world->positions()[i].x());
    startY[id] = double(world->positions()[i].y());
  }
  // The face's acceleration, fitted to its displacement d = a t² / 2 by
  // least squares over the steps up to T = t √(g/H) = 0.2, where the
  // small-time solution still holds (its next order grows as T²); a fit over
  // every step, not one instant, since DFSPH's pressure swings from step to
  // step (README, "Known defects"). The band: with dt_max from 0.25 to 5 ms
  // the fit reads 0.84-1.19 of the solution (the pressure's swings at the
  // start, not monotonic in dt; 1.02-1.13 at the default 5 ms); a start late
  // by ΔT = 0.03 (7 ms at SPHERIC test 2's depth) would read about
  // (1 − ΔT/0.2)² ≈ 0.72, and a lattice 1% too light, which falls before it
  // has any pressure, reads 0.30-0.72.
  constexpr double kBand = 0.25;
  const double tEnd = 0.2 * std::sqrt(kH / kG);
  constexpr int kBands = 3;  // y/H in [0.2, 0.4), [0.4, 0.6), [0.6, 0.8)
  double dt2[kBands] = {}, t4 = 0, height[kBands] = {};
  int count[kBands] = {};
  const double faceX = double(gate) + double(r);
  bool first = true;
  while (world->time() < tEnd - 1e-12) {
    world->step({.dtLimit = tEnd - world->time(), .threads = kThreads});
    const double t = world->time();
    double moved[kBands] = {};
    for (std::size_t i = 0; i < world->positions().size(); ++i) {
      const std::uint32_t id = world->ids()[i];
      if (!(std::fabs(startX[id] - faceX) < 1e-6)) continue;
      const int band = int(std::floor(startY[id] / kH * 5)) - 1;
      if (band < 0 || band >= kBands) continue;
      moved[band] += startX[id] - double(world->positions()[i].x());
      if (first) {
        height[band] += startY[id];
        ++count[band];
      }
    }
    first = false;
    for (int b = 0; b < kBands; ++b) dt2[b] += moved[b] / std::max(1, count[b]) * t * t;
    t4 += 0.5 * t * t * t * t;
  }
  for (int b = 0; b < kBands; ++b) {
    ASSERT_GT(count[b], 0);
    const double y = height[b] / count[b];
    const double theory =
        (2 * kG / std::numbers::pi) * std::log(1 / std::tan(std::numbers::pi * y / (4 * kH)));
    const double measured = dt2[b] / t4;
    std::printf("  y/H=%.2f a=%.2f m/s² (solution %.2f)", y / kH, measured, theory);
    EXPECT_NEAR(measured / theory, 1.0, kBand) << "y/H = " << y / kH;
  }
  std::printf("\n");
}

// ---------------------------------------------------------------------------
// Determinism

TEST(DfsphDeterminism, IsBitIdenticalWhenThreadCountChanges) {
  // Per-particle results into arrays and the solver's error sums in index
  // order: the thread count may not change a bit, nor the iteration counts
  // (which a differently rounded error sum would). 60 steps of the tank at
  // η = 0.01%, whose column lands on the floor and then keeps the density
  // solve iterating (≈ 42 per step).
  constexpr int kSteps = 60;
  auto run = [](int threads, long* iterations) {
    const Real r = Real(0.01);
    const Aabb inner{Vec3::Zero(), Vec3(Real(0.2), Real(0.4), Real(0.2))};
    FluidDef def;
    def.particleRadius = r;
    def.solver = "dfsph";
    def.maxDensityError = Real(1e-4);
    auto world = createWorld(def);
    if (!world) return std::uint64_t(0);
    world->addBlock(inner.lo, Vec3(inner.hi.x(), Real(0.3), inner.hi.z()));
    addContainer(*world, inner, kAllFaces & ~kFaceYMax);
    for (int k = 0; k < kSteps; ++k)
      *iterations += world->step({.threads = threads}).solverIterations;
    return world->stateHash();
  };
  long iterations1 = 0, iterations2 = 0;
  const std::uint64_t one = run(1, &iterations1);
  const std::uint64_t two = run(kThreads, &iterations2);
  std::printf("[ dfsph determinism ] hash %016llx, %ld iterations in %d steps\n",
              static_cast<unsigned long long>(one), iterations1, kSteps);
  EXPECT_EQ(one, two) << "1 thread: " << one << ", " << kThreads << " threads: " << two;
  EXPECT_EQ(iterations1, iterations2);
}

}  // namespace
}  // namespace flotsam
