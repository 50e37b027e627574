// WCSPH against analytic and experimental truths: a tank of water at rest
// (hydrostatic pressure p = ρ0 g d) and the collapse of a water column
// (Martin & Moyce 1952). Scenes are small so that the whole file runs in
// well under a minute on two cores in a Release build.
#include "fluid_test_util.h"

#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <ostream>
#include <string>
#include <vector>

namespace flotsam {
namespace {

using test::addContainer;
using test::createWorld;
using test::fitLine;
using test::Line;

constexpr double kG = 9.81;
constexpr double kRho0 = 1000;
constexpr int kThreads = 2;

// ---------------------------------------------------------------------------
// Hydrostatic tank

struct TankCase {
  const char* name;
  Real radius;
  Real cfl;
};
// Printed as its name, so test names stay readable (and free of pointer bytes).
void PrintTo(const TankCase& c, std::ostream* os) { *os << c.name; }

class HydrostaticTank : public ::testing::TestWithParam<TankCase> {};

TEST_P(HydrostaticTank, SettlesToHydrostaticPressureWhenLeftAtRest) {
  // A 0.2 × 0.3 × 0.2 m block of water in a 0.4 m tall open-top tank,
  // started on the rest lattice and left for 1.5 s (≈ 3 periods of the
  // slowest sloshing mode, ω² = g k tanh(kH) with k = π/0.2, T ≈ 0.51 s,
  // which the default viscosity damps).
  constexpr double kSettleTime = 1.5;  // s
  // Truth: hydrostatics, p(d) = ρ0 g d at depth d below the free surface.
  // 5%: the weak compressibility (the column is ρ0 g H / κ ≈ 0.5% denser at
  // the bottom), the ±1 r uncertainty of where the surface is (r/H = 3%) and
  // the discretisation error of the SPH pressure gradient on the settled,
  // no longer cubic, particle arrangement all stay under it. The last is the
  // largest: the bulk pressure slope reads 3.7–4.8% high (r = 10 mm and
  // 7.5 mm; so this check has under 1% of margin at r = 10 mm), and a
  // brute-force evaluation on the settled state gives Σ_j m ∇W_ij ≠ 0 (a
  // zeroth-order term of −2.2% g) and Σ_j V_j x_ij,y ∂_y W_ij = 0.989 instead
  // of 1 — the known lack of first-order consistency of the symmetric form.
  constexpr double kPressureTol = 0.05;         // relative, slope and mid-depth value
  constexpr double kAvgDensityErrorMax = 0.01;  // WCSPH targets (v/c)² = 1%; at rest it is far less
  // "At rest": residual sloshing and noise below 5% of the free-fall speed
  // from the fluid's height (a dam-break flow would reach about 1).
  constexpr double kRestSpeedFraction = 0.05;  // × √(2 g H)

  const TankCase tc = GetParam();
  const Real r = tc.radius;
  const double H = 0.3;
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.2), Real(0.4), Real(0.2))};
  FluidDef def;
  def.solver = "wcsph";  // this file tests the weakly compressible solver
  def.particleRadius = r;
  def.cfl = tc.cfl;
  def.domain = inner.inflated(2 * r);
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  const std::size_t n = world->addBlock(inner.lo, Vec3(inner.hi.x(), Real(H), inner.hi.z()));
  ASSERT_GT(n, 1000u);
  addContainer(*world, inner, kAllFaces & ~kFaceYMax);

  StepStats last;
  std::uint32_t flags = 0;
  while (world->time() < kSettleTime) {
    last = world->step({.threads = kThreads});
    flags |= last.flags;
  }
  EXPECT_EQ(flags, kStepOk);

  // No particle may be past a wall's face: that is inside the solid.
  std::size_t outside = 0;
  for (const Vec3& x : world->positions())
    if (!inner.contains(x)) ++outside;
  EXPECT_EQ(outside, 0u) << "particles outside the container";

  EXPECT_LT(last.avgDensityError, kAvgDensityErrorMax);
  EXPECT_LT(last.maxSpeed, kRestSpeedFraction * std::sqrt(2 * kG * H)) << "m/s";

  // Pressure against depth below the free surface, d = (top y + r) − y
  // (the surface is the top layer's outer edge). Particles within 3r of the
  // floor, the surface or a side wall are left out: the kernel there is cut
  // by the boundary and their pressure carries the boundary's error, not the
  // bulk's. A least-squares line through the rest is robust to the ±5%
  // particle-to-particle noise of WCSPH pressure.
  const auto x = world->positions();
  Real top = inner.lo.y();
  for (const Vec3& xi : x) top = std::max(top, xi.y());
  const double surface = double(top) + r;
  const double depth = surface - double(inner.lo.y());
  const double margin = 3 * double(r);
  std::vector<double> ds, ps;
  test::bulkPressureByDepth(*world, inner, surface, depth, margin, ds, ps);
  ASSERT_GT(ds.size(), 100u);
  const Line line = fitLine(ds, ps);
  const double slope = line.b / (kRho0 * kG);
  const double dMid = depth / 2;
  const double midRatio = line.at(dMid) / (kRho0 * kG * dMid);
  std::printf(
      "[ tank %s ] n=%zu steps=%llu depth=%.4f dp/dd=%.4f ρ0g p(d_mid)=%.4f ρ0g d_mid "
      "avg ρ err=%.4f%% max speed=%.4f m/s\n",
      tc.name, n, static_cast<unsigned long long>(world->steps()), depth, slope, midRatio,
      100 * last.avgDensityError, last.maxSpeed);
  EXPECT_NEAR(slope, 1.0, kPressureTol) << "dp/dd over ρ0 g";
  EXPECT_NEAR(midRatio, 1.0, kPressureTol) << "p at mid-depth over ρ0 g d_mid, d_mid = " << dMid;
}

// Two step sizes at one resolution and a finer resolution (Jolt-style: the
// analytic answer must not depend on the step).
INSTANTIATE_TEST_SUITE_P(StepSizesAndRadii, HydrostaticTank,
                         ::testing::Values(TankCase{"r10mm_cfl0_4", Real(0.01), Real(0.4)},
                                           TankCase{"r10mm_cfl0_2", Real(0.01), Real(0.2)},
                                           TankCase{"r7_5mm_cfl0_4", Real(0.0075), Real(0.4)}),
                         [](const auto& info) { return std::string(info.param.name); });

// ---------------------------------------------------------------------------
// Dam break

// Martin & Moyce 1952, "An experimental study of the collapse of liquid
// columns on a rigid horizontal plane", Phil. Trans. R. Soc. A 244, 312–324,
// fig. 3, n² = 2 (height 2a, width a), a = 2.25 in: surge front Z = x/a
// against T = t √(2g/a), x measured from the column's back wall.
struct FrontPoint {
  double T, Z;
};
constexpr FrontPoint kMartinMoyce[] = {{1.219, 1.474}, {1.997, 2.292}, {2.547, 2.995}};

struct DamCase {
  const char* name;
  Real radius;
  Real slab;  // z thickness, m
};
void PrintTo(const DamCase& c, std::ostream* os) { *os << c.name; }

constexpr double kDamWidth = 0.1;             // a, m
constexpr double kDamHeight = 2 * kDamWidth;  // H = 2a, m
constexpr double kDamEndTime = 0.35;          // s; the front reaches the far wall near 0.25 s
constexpr double kFrontWindow = 0.01;         // s between front samples

struct DamResult {
  std::size_t particles = 0;
  std::uint64_t steps = 0;
  std::uint32_t flags = 0;
  std::vector<double> times, fronts;  // front = outermost particle's x + r, m
  // Deepest a particle centre got past a wall face (checked every step), m.
  double worstPenetration = 0;
  double worstPenetrationTime = 0;
};

// Column a = 0.1 m wide, 2a high, in a closed 0.4 × 0.3 m box, a thin slab in
// z (walls on both sides: quasi-2-D like the experiment's channel). The
// walls are free-slip (boundaryViscosity = 0): with wall friction the slab is
// a Hele-Shaw cell whose walls, d = 2–5 cm apart, brake the flow within
// d²/(12ν) = 3–20 ms at the default ν = 0.01 m²/s, which no 2-D experiment
// has; the experiment's own floor friction is negligible at its Reynolds
// number (~10⁵). The fluid keeps the default viscosity, which is what a user
// gets and what keeps WCSPH's pressure noise down. Each case is simulated
// once and shared by the tests below.
const DamResult& simulateDamBreak(const DamCase& dc) {
  static std::map<std::string, DamResult> cache;
  if (const auto it = cache.find(dc.name); it != cache.end()) return it->second;
  DamResult& res = cache[dc.name];
  const Real r = dc.radius;
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.4), Real(0.3), dc.slab)};
  FluidDef def;
  def.solver = "wcsph";  // this file tests the weakly compressible solver
  def.particleRadius = r;
  def.boundaryViscosity = 0;
  def.domain = inner.inflated(2 * r);
  auto world = createWorld(def);
  if (!world) return res;
  res.particles = world->addBlock(inner.lo, Vec3(Real(kDamWidth), Real(kDamHeight), dc.slab));
  addContainer(*world, inner, kAllFaces);
  auto front = [&] {
    Real xmax = inner.lo.x();
    for (const Vec3& xi : world->positions()) xmax = std::max(xmax, xi.x());
    return double(xmax) + r;
  };
  res.times = {0};
  res.fronts = {front()};
  double nextSample = kFrontWindow;
  while (world->time() < kDamEndTime - 1e-9) {
    // Land exactly on the sample times so that Z(T) is read, not extrapolated.
    const StepStats stats =
        world->step({.dtLimit = nextSample - world->time(), .threads = kThreads});
    res.flags |= stats.flags;
    for (const Vec3& x : world->positions()) {
      const double past = (inner.lo - x).cwiseMax(x - inner.hi).maxCoeff();
      if (past > res.worstPenetration) {
        res.worstPenetration = past;
        res.worstPenetrationTime = world->time();
      }
    }
    if (world->time() >= nextSample - 1e-9) {
      res.times.push_back(world->time());
      res.fronts.push_back(front());
      nextSample += kFrontWindow;
    }
  }
  res.steps = world->steps();
  return res;
}

class DamBreak : public ::testing::TestWithParam<DamCase> {};

TEST_P(DamBreak, SurgeFrontFollowsMartinMoyceWhenColumnCollapses) {
  // The experiment's front trails ideal theory (gate removal, wall friction);
  // SPH at 10–20 particles across the column is coarse. ±25% in Z is a band
  // for "the right physics at this resolution": a missing or doubled gravity
  // changes the front's timing by √2 (Z−1 by 2×), a front that never moves or
  // is shot out fails by far more.
  constexpr double kFrontBand = 0.25;  // relative to the measured Z
  // Shallow-water theory (Ritter 1892) gives the ideal, frictionless front
  // speed 2√(gH) = 1.41 √(2gH); nothing physical moves the front faster. The
  // bound adds 6% for the finite-difference measurement over a window.
  constexpr double kFrontSpeedFactor = 1.5;  // × √(2 g H)
  // The front is the outermost particle's edge; it may fall back into the
  // bulk by less than one particle without the fluid retreating.
  constexpr double kFrontRetreatMax = 1;  // × r

  const DamCase dc = GetParam();
  const DamResult& res = simulateDamBreak(dc);
  ASSERT_GT(res.particles, 500u);
  EXPECT_EQ(res.flags & (kStepNonFinite | kStepEscaped | kStepDtCollapsed), 0u)
      << "flags " << res.flags;

  const double a = kDamWidth, H = kDamHeight;
  double fastest = 0;
  for (std::size_t k = 1; k < res.times.size(); ++k) {
    const double speed = (res.fronts[k] - res.fronts[k - 1]) / (res.times[k] - res.times[k - 1]);
    fastest = std::max(fastest, speed);
    EXPECT_GT(res.fronts[k], res.fronts[k - 1] - kFrontRetreatMax * dc.radius)
        << "front retreats at t = " << res.times[k];
  }
  EXPECT_LT(fastest, kFrontSpeedFactor * std::sqrt(2 * kG * H)) << "fastest front speed, m/s";
  EXPECT_GT(res.fronts.back(), a + 0.5 * H) << "the front must have advanced";

  auto frontAt = [&](double t) {  // linear between samples
    for (std::size_t k = 1; k < res.times.size(); ++k)
      if (res.times[k] >= t) {
        const double w = (t - res.times[k - 1]) / (res.times[k] - res.times[k - 1]);
        return res.fronts[k - 1] + w * (res.fronts[k] - res.fronts[k - 1]);
      }
    return res.fronts.back();
  };
  const double scale = std::sqrt(2 * kG / a);  // T = t · scale
  std::printf("[ dam %s ] n=%zu steps=%llu fastest front %.3f m/s (bound %.3f)", dc.name,
              res.particles, static_cast<unsigned long long>(res.steps), fastest,
              kFrontSpeedFactor * std::sqrt(2 * kG * H));
  for (const FrontPoint& mm : kMartinMoyce) {
    const double Z = frontAt(mm.T / scale) / a;
    std::printf("  T=%.2f Z=%.3f (M&M %.3f)", mm.T, Z, mm.Z);
    EXPECT_NEAR(Z / mm.Z, 1.0, kFrontBand) << "T = " << mm.T << ", t = " << mm.T / scale << " s";
  }
  std::printf("\n");
}

TEST_P(DamBreak, KeepsEveryParticleInsideTheWallSamplesWhenColumnCollapses) {
  // Checked after every step, splash and run-up included.
  // Run without FluidDef::confinement (the safety net the flotsam program
  // adds for a container), so that this tests the wall itself. The wall's
  // first layer of samples sits r outside the face: a centre that passes it
  // has gone through the wall. A centre may dip a little past the face
  // itself: a splash particle below ρ0 has p = 0, the mirrored wall pressure
  // is then zero too, and only the density it gains by approaching stops it
  // (measured: 0.26 r at r = 5 mm, 0 at r = 2.5 mm).
  const DamCase dc = GetParam();
  const DamResult& res = simulateDamBreak(dc);
  ASSERT_GT(res.particles, 500u);
  EXPECT_LT(res.worstPenetration, double(dc.radius))
      << "a particle centre got " << res.worstPenetration / dc.radius
      << " r past a wall face (through the first sample layer) at t = " << res.worstPenetrationTime
      << " s";
  std::printf("  deepest centre past a face: %.3f r\n", res.worstPenetration / dc.radius);
}

INSTANTIATE_TEST_SUITE_P(Resolutions, DamBreak,
                         ::testing::Values(DamCase{"r5mm", Real(0.005), Real(0.05)},
                                           DamCase{"r2_5mm", Real(0.0025), Real(0.02)}),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace flotsam
