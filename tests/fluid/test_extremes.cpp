// Stability at the extremes, for every pressure solver, each case against an
// independent truth: a column 100 particles deep (hydrostatic pressure), very
// high viscosity ν = 1 and 10 m²/s (the explicit step bounded by the viscous
// limit, energy only dissipated, angular momentum kept), and a block thrown
// at 10 m/s against a wall (no fluid through it, energy bounded, momentum
// exchanged exactly with the wall). The scene-level extremes (time steps at
// and past the CFL limit, bodies of 0.05 and 20 ρ0) are in
// tests/cli/test_extremes_scenes.cpp.
//
// Cost: 900–1000 particles each; the column is the longest (0.7 s simulated,
// about 10 s with WCSPH's acoustic step), the rest well under a second each.
#include "fluid_test_util.h"

#include <flotsam/boundary.h>
#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <string>
#include <tuple>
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
constexpr double kPi = std::numbers::pi;
constexpr int kThreads = 2;
// Steps flagged with any of these stopped being a simulation; an iterative
// solver stopping at its cap is not among them (the runner does not stop
// for it either).
constexpr std::uint32_t kDivergenceFlags = kStepNonFinite | kStepEscaped | kStepDtCollapsed;

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

bool allFinite(const FluidWorld& w) {
  for (const Vec3& x : w.positions())
    if (!x.allFinite()) return false;
  for (const Vec3& v : w.velocities())
    if (!v.allFinite()) return false;
  return true;
}

std::string solverName(const ::testing::TestParamInfo<const char*>& info) { return info.param; }

// ---------------------------------------------------------------------------
// A tall column: hydrostatic pressure over 100 particles of depth.

class TallColumn : public ::testing::TestWithParam<const char*> {};

TEST_P(TallColumn, HoldsHydrostaticPressureWhenOneHundredParticlesDeep) {
  // 3 × 100 × 3 particles (r = 5 mm: a 1 m column in a 3 cm square duct,
  // open at the top, no-slip walls with the fluid's ν = 0.01 m²/s), left to
  // settle from the lattice at rest. Truth: hydrostatics, p(d) = ρ0 g d, at
  // every depth, so also at the bottom where p is 100 particles' weight.
  //
  // Settling: beside the duct's walls the lattice starts 2% under rest
  // density, so the column first compacts by about 4% of its height (8r)
  // while the wall friction holds it back (a slow plug flow, ≈ 0.15 m/s,
  // over ≈ 0.5 s); then it stands. WCSPH's acoustic period, 4H/c with
  // c = 10 √(2 g H) = 44 m/s, is 0.09 s: the fit is averaged over the
  // 0.1 s after 0.6 s.
  constexpr double kSettleTime = 0.6;     // s
  constexpr double kAverageWindow = 0.1;  // s
  // 5%, the project's hydrostatic standard (test_wcsph_physics.cpp): the
  // symmetric SPH pressure gradient lacks first-order consistency and, on a
  // settled arrangement, reads 2–5% off ρ0 g whatever the solver; WCSPH adds
  // its compression, ρ0 g H/κ = 0.5% at the bottom. Depth 100 particles does
  // not change either error: both are per particle layer.
  constexpr double kPressureTol = 0.05;
  // "At rest": the column's rms speed under 5% of the free-fall speed
  // √(2 g H), the tank tests' bound. The rms, not the largest speed: WCSPH
  // lets density fluctuate by about 1% by design, and sound of amplitude ε
  // moves a particle at ε c (0.44 m/s at 1% here); a particle trapped in
  // the edge between floor and wall rings so, at about 400 Hz with 0.06 mm
  // of travel (largest speed printed).
  constexpr double kRestSpeedFraction = 0.05;
  constexpr int kSide = 3, kDepth = 100;

  const Real r = Real(0.005);
  const double H = kDepth * 2 * double(r);
  const Aabb inner{Vec3::Zero(), Vec3(kSide * 2 * r, Real(1.1 * H), kSide * 2 * r)};
  FluidDef def;
  def.particleRadius = r;
  def.solver = GetParam();
  def.domain = inner.inflated(2 * r);
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  const std::size_t n = world->addBlock(inner.lo, Vec3(inner.hi.x(), Real(H), inner.hi.z()));
  ASSERT_EQ(n, std::size_t(kSide * kDepth * kSide));
  addContainer(*world, inner, kAllFaces & ~kFaceYMax);

  // The surface is where the top layer's outer edge is (its centres + r),
  // as in test_wcsph_physics.cpp, not where the lattice's volume would put
  // it: the compaction moves it 8r down. The top layer's height is the
  // median of the kSide² highest centres, so that a drop thrown up does not
  // move it. Particles within 3r of the surface or the floor are left out
  // (the kernel is cut there); in a 3-particle duct every particle is
  // beside a wall, so none can be left out for that.
  struct Fit {
    double slope = 0, bottom = 0, depth = 0;
  };
  auto fit = [&] {
    const auto x = world->positions();
    const auto p = world->pressures();
    std::vector<Real> ys;
    for (const Vec3& xi : x) ys.push_back(xi.y());
    const auto topLayerMedian = ys.begin() + std::ptrdiff_t(kSide * kSide / 2);
    std::nth_element(ys.begin(), topLayerMedian, ys.end(), std::greater<>());
    const double surface = double(*topLayerMedian) + double(r);
    const double depth = surface - double(inner.lo.y());
    const double margin = 3 * double(r);
    std::vector<double> ds, ps;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double d = surface - double(x[i].y());
      if (d > margin && d < depth - margin) {
        ds.push_back(d);
        ps.push_back(double(p[i]));
      }
    }
    const Line line = fitLine(ds, ps);
    const double dBottom = depth - margin;
    return Fit{line.b / (kRho0 * kG), line.at(dBottom) / (kRho0 * kG * dBottom), depth};
  };

  const auto start = std::chrono::steady_clock::now();
  std::uint32_t flags = 0;
  long iterations = 0;
  int capped = 0, averaged = 0;
  double slopeSum = 0, bottomSum = 0, depth = 0, windowSpeed = 0, windowRms = 0;
  double slopeMin = std::numeric_limits<double>::max(),
         slopeMax = std::numeric_limits<double>::lowest();
  while (world->time() < kSettleTime + kAverageWindow) {
    const StepStats s = world->step({.threads = kThreads});
    flags |= s.flags;
    if (s.flags & kDivergenceFlags) break;
    iterations += s.solverIterations;
    if (s.flags & kStepSolverNotConverged) ++capped;
    if (world->time() > kSettleTime) {
      const Fit f = fit();
      slopeSum += f.slope;
      bottomSum += f.bottom;
      slopeMin = std::min(slopeMin, f.slope);
      slopeMax = std::max(slopeMax, f.slope);
      depth = f.depth;
      windowSpeed = std::max(windowSpeed, s.maxSpeed);
      windowRms = std::max(
          windowRms, std::sqrt(2 * s.kineticEnergy / (double(world->particleMass()) * double(n))));
      ++averaged;
    }
  }
  const double runTime = seconds(start);
  EXPECT_EQ(flags & kDivergenceFlags, 0u)
      << "flags " << flags << " at t = " << world->time() << " s";
  EXPECT_TRUE(allFinite(*world));
  ASSERT_GT(averaged, 0) << "stopped before the averaging window";
  const double slope = slopeSum / averaged, bottom = bottomSum / averaged;
  // Water standing in a duct stays in it: no centre past a wall or above
  // the duct's top (0.1 m over the water).
  std::size_t outside = 0;
  for (const Vec3& x : world->positions())
    if (!inner.contains(x)) ++outside;
  const double restSpeed = kRestSpeedFraction * std::sqrt(2 * kG * H);
  std::printf(
      "[ measured ] %s column %dx%dx%d: depth %.4f m, dp/dd = %.4f ρ0 g (range over the window "
      "%.3f to %.3f), p near the bottom = %.4f ρ0 g d (mean of %d steps), largest rms speed in the "
      "window "
      "%.4f m/s (bound %.3f; largest particle speed %.3f m/s), %zu particles out of the duct, %llu "
      "steps, "
      "%.2f iterations/step, %d at the cap, run %.1f s\n",
      GetParam(), kSide, kDepth, kSide, depth, slope, slopeMin, slopeMax, bottom, averaged,
      windowRms, restSpeed, windowSpeed, outside, static_cast<unsigned long long>(world->steps()),
      double(iterations) / double(world->steps()), capped, runTime);
  EXPECT_EQ(outside, 0u) << "particles out of the duct";
  EXPECT_NEAR(slope, 1.0, kPressureTol) << "dp/dd over ρ0 g";
  EXPECT_NEAR(bottom, 1.0, kPressureTol) << "p over ρ0 g d, 3r above the floor";
  EXPECT_LT(windowRms, restSpeed) << "m/s, rms: the column does not stand still";
}

INSTANTIATE_TEST_SUITE_P(Solvers, TallColumn, ::testing::Values("wcsph", "dfsph"), solverName);

// ---------------------------------------------------------------------------
// Very high viscosity.
//
// A cube of fluid, 10 particles a side (L = 0.1 m, r = 5 mm), gravity off,
// set turning as one vortex cell, v = U (sin πx/L cos πy/L, −cos πx/L sin πy/L, 0):
// divergence-free and tangential to the cube's faces, so it starts with no
// compression and no pressure to do work. Re = U L/ν = 0.1 and 0.01: the
// motion is viscous through and through, and dies in a fraction of a
// millisecond; at h = 2r the explicit viscous limit 0.1 h²/ν is 10 µs and 1 µs.

// (solver, ν m²/s); the solver a std::string so that test names print it,
// not a pointer.
using ViscousCase = std::tuple<std::string, double>;
std::string viscousName(const ::testing::TestParamInfo<ViscousCase>& info) {
  const double nu = std::get<1>(info.param);
  return std::get<0>(info.param) + "_nu" + std::to_string(int(nu));
}

constexpr double kVortexSpeed = 1;  // U, m/s
constexpr int kVortexSide = 10;     // particles along each edge

struct Vortex {
  std::vector<Vec3> x, v;
  double L = 0;
};
Vortex vortexCell(Real r) {
  Vortex c;
  c.L = kVortexSide * 2 * double(r);
  c.x = latticeInBox(Vec3::Zero(), Vec3::Constant(Real(c.L)), r);
  for (const Vec3& p : c.x) {
    const double a = kPi * double(p.x()) / c.L, b = kPi * double(p.y()) / c.L;
    c.v.push_back(Vec3(Real(kVortexSpeed * std::sin(a) * std::cos(b)),
                       Real(-kVortexSpeed * std::cos(a) * std::sin(b)), 0));
  }
  return c;
}

class HighViscosity : public ::testing::TestWithParam<ViscousCase> {};

TEST_P(HighViscosity, DecaysMonotonicallyUnderTheViscousStepBoundWhenStirredInANoSlipTank) {
  // The cell inside a closed tank with no-slip walls (wall friction = ν).
  // Truths: (1) every adaptive step respects the explicit viscous limit
  // dt ≤ 0.1 h²/ν (explicit diffusion on a stencil of spacing h is stable
  // up to h²/(2 d ν) = 0.17 h²/ν in 3D; past it the term overshoots and the
  // motion grows instead of decaying). (2) With gravity off and nothing
  // driving, viscosity and wall friction only dissipate: the kinetic energy
  // falls at every step. (3) It falls at least as fast as the slowest
  // no-slip mode: by Poincaré's inequality a velocity field that vanishes on
  // the walls of a cube of side L' has ∫|∇v|² ≥ (3π²/L'²) ∫|v|², so
  // dKE/dt ≤ −2ν (3π²/L'²) KE. L' = L + 4r: the no-slip plane lies no farther
  // out than the outer layer of wall samples, 2r behind each face (a larger
  // box, a weaker bound). Run for three e-foldings of that bound.
  const auto& [solver, nu] = GetParam();
  const Real r = Real(0.005);
  const Vortex cell = vortexCell(r);
  const Aabb inner{Vec3::Zero(), Vec3::Constant(Real(cell.L))};
  FluidDef def;
  def.particleRadius = r;
  def.solver = solver;
  def.viscosity = Real(nu);
  def.gravity = Vec3::Zero();
  def.domain = inner.inflated(2 * r);
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  world->addParticles(cell.x, cell.v);
  addContainer(*world, inner, kAllFaces);

  const double h = 2 * double(r);
  const double dtBound = 0.1 * h * h / nu;
  const double Lp = cell.L + 4 * double(r);
  const double rate = 2 * nu * 3 * kPi * kPi / (Lp * Lp);  // 1/s, of KE
  const double endTime = 3 / rate;
  double ke0 = 0;
  for (const Vec3& v : cell.v) ke0 += 0.5 * double(world->particleMass()) * double(v.squaredNorm());

  const auto start = std::chrono::steady_clock::now();
  std::uint32_t flags = 0;
  double previous = ke0, largestDt = 0, largestRise = 0;
  int rises = 0, overBound = 0;
  while (world->time() < endTime) {
    const StepStats s = world->step({.threads = kThreads});
    flags |= s.flags;
    if (s.flags & kDivergenceFlags) break;
    largestDt = std::max(largestDt, s.dt);
    if (s.dt > dtBound * (1 + 1e-6))
      ++overBound;  // the bound is computed in double from a float radius
    if (s.kineticEnergy > previous) {
      ++rises;
      largestRise = std::max(largestRise, s.kineticEnergy / previous - 1);
    }
    previous = s.kineticEnergy;
  }
  const double runTime = seconds(start);
  const double bound = std::exp(-rate * world->time());
  std::printf(
      "[ measured ] %s ν = %g m²/s in a no-slip tank: %llu steps, largest dt %.4g s (bound 0.1 "
      "h²/ν = "
      "%.4g s), KE rose in %d steps (largest rise %.3g), KE/KE0 after %.3g ms = %.3g (Poincaré "
      "bound "
      "%.3g), run %.2f s\n",
      solver.c_str(), nu, static_cast<unsigned long long>(world->steps()), largestDt, dtBound,
      rises, largestRise, 1e3 * world->time(), previous / ke0, bound, runTime);
  EXPECT_EQ(flags & kDivergenceFlags, 0u) << "flags " << flags;
  EXPECT_TRUE(allFinite(*world));
  EXPECT_EQ(overBound, 0) << "steps longer than 0.1 h²/ν = " << dtBound << " s (largest "
                          << largestDt << ")";
  EXPECT_EQ(rises, 0) << "steps in which the kinetic energy rose (largest by " << largestRise
                      << ")";
  EXPECT_LE(previous / ke0, bound) << "KE/KE0 at t = " << world->time() << " s";
}

INSTANTIATE_TEST_SUITE_P(SolversAndViscosities, HighViscosity,
                         ::testing::Combine(::testing::Values(std::string("wcsph"),
                                                              std::string("dfsph")),
                                            ::testing::Values(1.0, 10.0)),
                         viscousName);

class HighViscosityFreeBlock : public ::testing::TestWithParam<const char*> {};

TEST_P(HighViscosityFreeBlock, SpinsDownToRigidRotationKeepingAngularMomentumWhenStirred) {
  // The same cell at ν = 10 m²/s with no walls: a free block of fluid.
  // Truths: nothing acts from outside, and every pair force (pressure and
  // viscosity alike) acts along the line between the two particles, so the
  // angular momentum L about the centre of mass is kept exactly, up to
  // rounding. For a given L the least kinetic energy is that of rigid
  // rotation, ½ Lᵀ I⁻¹ L (I the block's inertia tensor about its centre of
  // mass): KE can never fall below it. Viscosity damps every motion but the
  // rigid ones, so KE falls to it: after five e-foldings of the cell's own
  // viscous decay, 2ν·2π²/L², the excess over the rigid energy must be down
  // to e⁻³ of its start (two e-foldings of slack for the free faces, where
  // the kernel misses neighbours and the viscous term is weaker). At
  // Re = U L/ν = 0.01 inertia plays no part: a rotating drop without
  // cohesion flies apart, but by about 10⁻³ of its size in the time this
  // takes (U · 5/rate = 0.13 mm).
  //
  // Rounding bound for L: each step rounds every velocity to float, a
  // relative ε = 2⁻²³ per component, so L moves by at most √3 ε Σ m |x| |v|
  // per step (|x| about the centre), summed over the steps.
  constexpr double kNu = 10;            // m²/s
  constexpr double kExcessLeft = 0.05;  // e⁻³
  const Real r = Real(0.005);
  const Vortex cell = vortexCell(r);
  FluidDef def;
  def.particleRadius = r;
  def.solver = GetParam();
  def.viscosity = Real(kNu);
  def.gravity = Vec3::Zero();
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  world->addParticles(cell.x, cell.v);
  const double m = world->particleMass();

  struct Spin {
    V3d L = V3d::Zero();
    double rigidEnergy = 0, ke = 0, gross = 0;
  };
  auto spin = [&] {
    Spin s;
    const auto x = world->positions();
    const auto v = world->velocities();
    V3d c = V3d::Zero();
    for (const Vec3& xi : x) c += xi.cast<double>() / double(x.size());
    Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < x.size(); ++i) {
      const V3d xi = x[i].cast<double>() - c, vi = v[i].cast<double>();
      s.L += m * xi.cross(vi);
      I += m * (xi.squaredNorm() * Eigen::Matrix3d::Identity() - xi * xi.transpose());
      s.ke += 0.5 * m * vi.squaredNorm();
      s.gross += m * xi.norm() * vi.norm();
    }
    s.rigidEnergy = 0.5 * s.L.dot(I.ldlt().solve(s.L));
    return s;
  };
  const Spin s0 = spin();
  ASSERT_GT(s0.rigidEnergy, 0.1 * s0.ke) << "the cell must carry angular momentum for this test";

  const double rate = 2 * kNu * 2 * kPi * kPi / (cell.L * cell.L);
  const double endTime = 5 / rate;
  const double eps = std::numeric_limits<float>::epsilon();
  const auto start = std::chrono::steady_clock::now();
  std::uint32_t flags = 0;
  double lTolerance = 0, worstL = 0, lowest = std::numeric_limits<double>::max();
  Spin s = s0;
  while (world->time() < endTime) {
    const StepStats stats = world->step({.threads = kThreads});
    flags |= stats.flags;
    if (stats.flags & kDivergenceFlags) break;
    s = spin();
    lTolerance += std::sqrt(3.0) * eps * s.gross;
    worstL = std::max(worstL, (s.L - s0.L).norm() / lTolerance);
    lowest = std::min(lowest, s.ke / s.rigidEnergy);
  }
  const double runTime = seconds(start);
  const double excess = (s.ke - s.rigidEnergy) / (s0.ke - s0.rigidEnergy);
  std::printf(
      "[ measured ] %s ν = %g m²/s free block: %llu steps, |ΔL| at most %.3g of its rounding "
      "bound, "
      "KE/KE0 at the end %.5f, rigid rotation's %.5f, lowest KE/KE_rigid %.6f, excess left %.3g "
      "(bound %.3g), run %.2f s\n",
      GetParam(), kNu, static_cast<unsigned long long>(world->steps()), worstL, s.ke / s0.ke,
      s0.rigidEnergy / s0.ke, lowest, excess, kExcessLeft, runTime);
  EXPECT_EQ(flags & kDivergenceFlags, 0u) << "flags " << flags;
  EXPECT_TRUE(allFinite(*world));
  EXPECT_LE(worstL, 1.0) << "angular momentum changed by more than rounding: L0 = "
                         << s0.L.transpose() << ", L = " << s.L.transpose();
  EXPECT_GE(lowest, 1 - 1e-6) << "KE below the rigid rotation's: impossible at fixed L";
  EXPECT_LT(excess, kExcessLeft) << "KE above rigid rotation, as a fraction of the start's excess";
}

INSTANTIATE_TEST_SUITE_P(Solvers, HighViscosityFreeBlock, ::testing::Values("wcsph", "dfsph"),
                         solverName);

// ---------------------------------------------------------------------------
// A 10 m/s impact.

class Impact : public ::testing::TestWithParam<const char*> {};

TEST_P(Impact, StopsAtTheWallWithoutPassingItWhenThrownAtTenMetresPerSecond) {
  // A 0.1 m cube of water (1000 particles, r = 5 mm), gravity off, thrown at
  // 10 m/s along +x from 0.15 m off the far wall of a closed 0.3 × 0.2 × 0.2 m
  // box (clear of the other walls): it hits at t = 15 ms and splashes over
  // the wall. Run to 30 ms. No safety net (FluidDef::confinement unset): the
  // wall's own samples must stop it. Truths:
  // (1) Nothing passes the wall: no particle centre gets past the first
  //     layer of samples, r behind a face (there it sits on a sample; past
  //     it, it has gone between them), as in test_dfsph.cpp's dam break.
  // (2) Energy: nothing drives the fluid, so the kinetic energy never
  //     exceeds its start, ½ M v² (a relative 10⁻⁶ for rounding).
  // (3) Momentum: the fluid's momentum changes over each step by exactly
  //     −dt F, F the load the walls report (Newton's third law at the wall,
  //     what the coupling's body forces rest on), to 8 float ε of the
  //     momentum carried and moved (each velocity is rounded to float, a
  //     relative ε, every step).
  // (4) Volume: the water cannot be squeezed into the wall; it can at most
  //     spread into a layer of its volume over the wall's area, V/A thick,
  //     so its centre of mass stays at least V/(2A) = 12.5 mm off the wall.
  constexpr double kSpeed = 10;      // m/s
  constexpr double kEndTime = 0.03;  // s
  constexpr double kRelativeTol = 1e-6;
  const Real r = Real(0.005);
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.3), Real(0.2), Real(0.2))};
  FluidDef def;
  def.particleRadius = r;
  def.solver = GetParam();
  def.gravity = Vec3::Zero();
  def.reorderInterval = 0;  // slots fixed, so that velocities before and after a step line up
  def.domain = inner.inflated(2 * r);
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  const std::size_t n =
      world->addBlock(Vec3(Real(0.05), Real(0.05), Real(0.05)),
                      Vec3(Real(0.15), Real(0.15), Real(0.15)), Vec3(Real(kSpeed), 0, 0));
  ASSERT_EQ(n, 1000u);
  BoundaryDef walls;
  walls.localPoints = sampleContainerWalls(inner, r, kAllFaces);
  walls.reportLoad = true;
  const BoundaryId id = world->addBoundary(walls);
  const double m = world->particleMass(), M = m * double(n);
  const double ke0 = 0.5 * M * kSpeed * kSpeed;
  const double wallX = double(inner.hi.x());
  const double area = double(inner.hi.y() - inner.lo.y()) * double(inner.hi.z() - inner.lo.z());
  const double closestCentre = wallX - double(n) * std::pow(2 * double(r), 3) / (2 * area);

  const auto start = std::chrono::steady_clock::now();
  std::uint32_t flags = 0;
  double deepest = -std::numeric_limits<double>::max(), keMax = 0, worstResidual = 0, impulse = 0;
  double xcmMax = 0, densityErrorMax = 0;
  while (world->time() < kEndTime) {
    const std::vector<Vec3> before(world->velocities().begin(), world->velocities().end());
    const StepStats s = world->step({.threads = kThreads});
    flags |= s.flags;
    if (s.flags & kDivergenceFlags) break;
    V3d dP = V3d::Zero();
    double scale = 0, xcm = 0;
    const auto x = world->positions();
    const auto v = world->velocities();
    for (std::size_t i = 0; i < n; ++i) {
      const V3d dv = (v[i] - before[i]).cast<double>();
      dP += m * dv;
      scale += m * (double(v[i].norm()) + dv.norm());
      xcm += double(x[i].x()) / double(n);
      deepest = std::max(deepest, double((inner.lo - x[i]).cwiseMax(x[i] - inner.hi).maxCoeff()));
    }
    const V3d F = world->load(id)->force.cast<double>();
    scale += s.dt * F.norm();
    worstResidual = std::max(worstResidual, (dP + s.dt * F).norm() / scale);
    impulse += s.dt * F.x();
    keMax = std::max(keMax, s.kineticEnergy);
    xcmMax = std::max(xcmMax, xcm);
    densityErrorMax = std::max(densityErrorMax, s.maxDensityError);
  }
  const double runTime = seconds(start);
  double px = 0;
  for (const Vec3& v : world->velocities()) px += m * double(v.x());
  std::printf(
      "[ measured ] %s 10 m/s impact: %llu steps, deepest centre %+.3f r past a face (bound r), "
      "largest KE/KE0 %.6f, momentum residual at most %.2g of the momentum moved (bound %.0e), "
      "wall "
      "impulse %.3f M v, x-momentum at the end %+.3f M v, closest centre of mass %.4f m off the "
      "wall "
      "(bound %.4f), largest density error %.3f, run %.2f s\n",
      GetParam(), static_cast<unsigned long long>(world->steps()), deepest / double(r), keMax / ke0,
      worstResidual, kRelativeTol, impulse / (M * kSpeed), px / (M * kSpeed), wallX - xcmMax,
      wallX - closestCentre, densityErrorMax, runTime);
  EXPECT_EQ(flags & kDivergenceFlags, 0u) << "flags " << flags;
  EXPECT_TRUE(allFinite(*world));
  EXPECT_LT(deepest, double(r)) << "m: a centre went through the wall's first sample layer";
  EXPECT_LE(keMax, ke0 * (1 + kRelativeTol)) << "J: kinetic energy above the throw's";
  EXPECT_LT(worstResidual, kRelativeTol) << "fluid momentum change against −dt × wall load";
  EXPECT_LT(xcmMax, closestCentre)
      << "m: the centre of mass came closer to the wall than a flattened layer";
}

INSTANTIATE_TEST_SUITE_P(Solvers, Impact, ::testing::Values("wcsph", "dfsph"), solverName);

// ---------------------------------------------------------------------------
// dt_max as "no cap".

class NoStepCap : public ::testing::TestWithParam<const char*> {};

TEST_P(NoStepCap, RunsHealthyWhenDtMaxIsFarAboveEveryOtherBound) {
  // A 0.2 m column at rest in a tank, dt_max = 1e30 s: the CFL and solver
  // bounds set every step, and a healthy fluid must not be called a blow-up
  // (kStepDtCollapsed once compared the step with a millionth of dt_max).
  // Truth: the steps are those of the same tank with dt_max at its default,
  // since dt_max never binds there either, to the bit.
  constexpr int kSteps = 20;
  const Real r = Real(0.01);
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.2), Real(0.4), Real(0.2))};
  const auto run = [&](double dtMax) {
    FluidDef def;
    def.particleRadius = r;
    def.solver = GetParam();
    def.dtMax = dtMax;
    def.domain = inner.inflated(2 * r);
    auto world = createWorld(def);
    EXPECT_TRUE(world);
    world->addBlock(Vec3::Zero(), Vec3(Real(0.2), Real(0.2), Real(0.2)));
    addContainer(*world, inner, kAllFaces);
    std::uint32_t flags = 0;
    std::vector<double> steps;
    for (int k = 0; k < kSteps; ++k) {
      const StepStats st = world->step({.threads = kThreads});
      flags |= st.flags;
      steps.push_back(st.dt);
    }
    return std::make_pair(flags, steps);
  };
  const auto [flags, steps] = run(1e30);
  const auto [defaultFlags, defaultSteps] = run(FluidDef{}.dtMax);
  EXPECT_EQ(flags & kDivergenceFlags, 0u) << "flags " << flags;
  EXPECT_EQ(defaultFlags & kDivergenceFlags, 0u) << "flags " << defaultFlags;
  EXPECT_EQ(steps, defaultSteps) << "dt_max bound a step it should not have";
}

INSTANTIATE_TEST_SUITE_P(Solvers, NoStepCap, ::testing::Values("wcsph", "dfsph"), solverName);

}  // namespace
}  // namespace flotsam
