// Densities of particles at rest and the Akinci boundary volumes behind them,
// against the continuum (a rest lattice is at ρ0; a wall stands in for the
// fluid it displaces) and against direct sums written out here.
#include "fluid_test_util.h"

#include <flotsam/boundary.h>
#include <flotsam/fluid_world.h>
#include <flotsam/kernels.h>
#include <flotsam/sampling.h>

#include "boundary/akinci2012.h"  // the core's own, from src/
#include "cpu_features.h"
#include "density.h"
#include "kernels/sph_kernels.h"
#include "world_state.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

namespace flotsam {
namespace {

using test::createWorld;
using test::nearestParticle;

constexpr Real kRadius = Real(0.01);
constexpr double kRho0 = 1000;
// A density is a float sum of ~30–60 kernel terms of one sign: relative
// rounding ≤ n ε ≈ 7e-6; anything above 1e-5 is a different sum.
constexpr double kSumRelTol = 1e-5;

FluidDef restDef(KernelType kernel) {
  FluidDef def;
  def.particleRadius = kRadius;
  def.kernel = kernel;
  def.gravity = Vec3::Zero();
  return def;
}

// m Σ_j W(|x_i − x_j|) over every particle (self included), in double.
double bruteForceDensity(const FluidWorld& world, std::size_t i) {
  const auto x = world.positions();
  return visitKernel(world.def().kernel, world.supportRadius(), [&](const auto& K) {
    double sum = 0;
    for (const Vec3& xj : x) sum += double(K.W((x[i] - xj).norm()));
    return double(world.particleMass()) * sum;
  });
}

// A 12³ rest lattice, 24r on a side: the centre particles are 5 spacings
// (2.5 supports) from the free faces, so they see a full neighbourhood.
constexpr int kLatticeSide = 12;
const Vec3 kLatticeHi = Vec3::Constant(kLatticeSide * 2 * kRadius);
const Vec3 kInterior = Vec3::Constant(kRadius + 5 * 2 * kRadius);

TEST(Density, IsRestDensityWhenInteriorOfCubicSplineRestLattice) {
  // Truth: a lattice of spacing 2r and mass ρ0 (2r)³ is fluid at ρ0. The cubic
  // spline at spacing h is a partition of unity to better than 1e-4 (its
  // lattice sum's error is the kernel's Fourier transform at the reciprocal
  // lattice vector 2π/h, which is tiny for a C² spline); 1% is the standard
  // of the issue and leaves room for the float sum.
  constexpr double kRestDensityTol = 0.01;  // fraction of ρ0
  auto world = createWorld(restDef(KernelType::CubicSpline));
  ASSERT_TRUE(world);
  ASSERT_EQ(world->addBlock(Vec3::Zero(), kLatticeHi),
            std::size_t(kLatticeSide * kLatticeSide * kLatticeSide));
  world->computeDensities(1);
  const std::size_t i = nearestParticle(*world, kInterior);
  ASSERT_LT((world->positions()[i] - kInterior).norm(), Real(1e-6));
  const double rho = world->densities()[i];
  EXPECT_NEAR(rho / kRho0, 1.0, kRestDensityTol) << "rho = " << rho;
  EXPECT_NEAR(rho, bruteForceDensity(*world, i), kSumRelTol * rho);
}

TEST(Density, IsRestDensityWhenInteriorOfWendlandRestLattice) {
  // With support 4r the Wendland C2 kernel spans only two lattice spacings,
  // and its lattice sum is not a partition of unity there: with m = ρ0 (2r)³
  // the sum overshoots by 3.4% (1033.8 kg/m³; Dehnen & Aly 2012, MNRAS 425,
  // 1068, sec. 5, describe this bias at low neighbour counts). The particle
  // mass is ρ0 / Σ W over the lattice, so a Wendland block starts at rest
  // too; the mass itself is checked against ρ0 (2r)³ / 1.034, the bias
  // computed from the kernel's formula by hand.
  constexpr double kRestDensityTol = 1e-4;  // fraction of ρ0: rounding of the float sum
  constexpr double kWendlandBias = 1.0338;  // lattice sum × (2r)³
  auto world = createWorld(restDef(KernelType::WendlandC2));
  ASSERT_TRUE(world);
  world->addBlock(Vec3::Zero(), kLatticeHi);
  world->computeDensities(1);
  const std::size_t i = nearestParticle(*world, kInterior);
  const double rho = world->densities()[i];
  EXPECT_NEAR(rho / kRho0, 1.0, kRestDensityTol) << "rho = " << rho;
  EXPECT_NEAR(rho, bruteForceDensity(*world, i), kSumRelTol * rho);
  const double d = 2 * double(world->def().particleRadius);
  EXPECT_NEAR(double(world->particleMass()) * kWendlandBias / (kRho0 * d * d * d), 1.0, 2e-4);
}

TEST(Density, IsNearRestDensityWhenFirstLayerNextToSampledWalls) {
  // Truth: Akinci walls stand in for the missing fluid, so a particle r from
  // a wall (the first layer of a filled container) should be at ρ0. The
  // two-layer sampling gives it within ~1.3% (sampling.h); 2% allows for the
  // rest of the Akinci approximation (V_b from a sum over samples, not fluid).
  constexpr double kWallDensityTol = 0.02;  // fraction of ρ0
  auto world = createWorld(restDef(KernelType::CubicSpline));
  ASSERT_TRUE(world);
  const Aabb inner{Vec3::Zero(), kLatticeHi};
  world->addBlock(inner.lo, inner.hi);
  test::addContainer(*world, inner, kAllFaces);
  world->computeDensities(1);
  const Real mid = kInterior[0];
  const Real first = kRadius, last = kLatticeHi[0] - kRadius;
  const struct {
    const char* wall;
    Vec3 at;
  } probes[] = {{"floor", Vec3(mid, first, mid)}, {"ceiling", Vec3(mid, last, mid)},
                {"x min", Vec3(first, mid, mid)}, {"x max", Vec3(last, mid, mid)},
                {"z min", Vec3(mid, mid, first)}, {"z max", Vec3(mid, mid, last)},
                {"interior", Vec3(mid, mid, mid)}};
  for (const auto& probe : probes) {
    const std::size_t i = nearestParticle(*world, probe.at);
    ASSERT_LT((world->positions()[i] - probe.at).norm(), Real(1e-6)) << probe.wall;
    const double rho = world->densities()[i];
    EXPECT_NEAR(rho / kRho0, 1.0, kWallDensityTol) << probe.wall << ": rho = " << rho;
  }
}

TEST(Density, IsLowWhenFirstLayerAtAnOpenFace) {
  // The counterpart of the wall test: without walls the first layer misses
  // the fluid beyond the face. The cubic spline's half-space integral at r
  // from the face is ~0.85 of the full one (the kernel mass beyond a plane at
  // distance h/2), so the face particle sits well below ρ0.
  constexpr double kOpenFaceMax = 0.9;  // × ρ0: well below rest, the walls' contribution is real
  auto world = createWorld(restDef(KernelType::CubicSpline));
  ASSERT_TRUE(world);
  world->addBlock(Vec3::Zero(), kLatticeHi);
  world->computeDensities(1);
  const std::size_t i = nearestParticle(*world, Vec3(kInterior[0], kRadius, kInterior[2]));
  EXPECT_LT(world->densities()[i] / kRho0, kOpenFaceMax);
}

// ∫∫ W(√(ρ² + d²)) dA over the plane at distance d, by Simpson's rule on the
// radial integral in double: what a plane of infinitely fine samples sums to.
template <class K>
double planeIntegral(const K& kernel, double d) {
  const double R = kernel.support;
  if (d >= R) return 0;
  const double rhoMax = std::sqrt(R * R - d * d);
  constexpr int kIntervals = 20000;  // even; the kinks of W cost O(Δ²) ≈ 1e-9
  const double step = rhoMax / kIntervals;
  double sum = 0;
  for (int k = 0; k <= kIntervals; ++k) {
    const double rho = k * step;
    const double f = double(kernel.W(Real(std::sqrt(rho * rho + d * d)))) * rho;
    sum += f * (k == 0 || k == kIntervals ? 1 : (k % 2 ? 4 : 2));
  }
  return 2 * std::numbers::pi * sum * step / 3;
}

// A square plane of samples y = 0, spacing s, out to `extent` in x and z.
std::vector<Vec3> planeSamples(Real spacing, Real extent) {
  std::vector<Vec3> points;
  const int n = int(std::round(extent / spacing));
  for (int i = -n; i <= n; ++i)
    for (int k = -n; k <= n; ++k) points.emplace_back(spacing * Real(i), 0, spacing * Real(k));
  return points;
}

TEST(AkinciVolumes, EqualsInverseOfBruteForceKernelSumWhenPointsAreIrregular) {
  // Eq. 4 of Akinci et al. 2012 written out: V_b = 1 / Σ_k W(|x_b − x_k|),
  // k over every sample (b included), for a noisy wall and a loose cluster.
  std::mt19937 rng(11);
  std::normal_distribution<Real> noise(0, Real(0.3) * kRadius);
  std::vector<Vec3> points;
  for (const Vec3& p : planeSamples(2 * kRadius, 10 * kRadius))
    points.push_back(p + Vec3(noise(rng), noise(rng), noise(rng)));
  std::uniform_real_distribution<Real> box(-5 * kRadius, 5 * kRadius);
  for (int k = 0; k < 300; ++k) points.emplace_back(box(rng), 8 * kRadius + box(rng), box(rng));
  const Real support = 4 * kRadius;
  for (KernelType type : {KernelType::CubicSpline, KernelType::WendlandC2})
    for (int threads : {1, 2}) {
      ThreadPool pool(threads);
      const std::vector<Real> volume =
          akinciVolumes(points, type, support, Parallel(&pool.taskSystem()));
      ASSERT_EQ(volume.size(), points.size());
      visitKernel(type, support, [&](const auto& K) {
        for (std::size_t b = 0; b < points.size(); ++b) {
          double sum = 0;
          for (const Vec3& xk : points)
            if ((xk - points[b]).squaredNorm() < support * support)
              sum += double(K.W((xk - points[b]).norm()));
          ASSERT_NEAR(double(volume[b]) * sum, 1.0, kSumRelTol)
              << kernelName(type) << " sample " << b << " threads " << threads;
        }
      });
    }
}

TEST(AkinciVolumes, ApproachesAreaPerSampleOverPlaneIntegralWhenPlaneIsFinelySampled) {
  // For a plane of spacing s the kernel sum at a sample is Σ_k W ≈ I(0)/s²
  // (I(0) = ∫∫W dA over the plane), so V_b ≈ s² / I(0): halving the spacing
  // quarters the volume. The 2-D lattice sum's error decays fast with s/R
  // (as in 3-D, where spacing h already gives 3e-5): measured 4e-5 (cubic)
  // and 1.2e-3 (Wendland, whose W is less smooth at r = 0) at s = h/2, and
  // less at h/4. A volume that does not scale with the sampling is off by
  // 4× between the two spacings.
  constexpr double kPlaneSumTol = 0.005;  // relative; 4× the worst lattice-sum error above
  const Real support = 4 * kRadius;
  for (KernelType type : {KernelType::CubicSpline, KernelType::WendlandC2})
    for (Real spacing : {kRadius, kRadius / 2}) {
      const auto points = planeSamples(spacing, 3 * support);
      const std::vector<Real> volume = akinciVolumes(points, type, support, Parallel());
      const std::size_t centre = points.size() / 2;
      ASSERT_EQ(points[centre], Vec3::Zero());
      const double I0 =
          visitKernel(type, support, [](const auto& K) { return planeIntegral(K, 0); });
      EXPECT_NEAR(double(volume[centre]) * I0 / (double(spacing) * spacing), 1.0, kPlaneSumTol)
          << kernelName(type) << " s=" << spacing;
    }
}

TEST(AkinciVolumes, GiveTheFluidTheSameWallWhenSamplingIsRefined) {
  // The point of eq. 4: a fluid particle at distance d from a wall feels
  // Σ_b ρ0 V_b W_ib ≈ ρ0 I(d)/I(0) whatever the spacing — I(d) the plane
  // integral of W at distance d. Measured through the world: the particle's
  // density minus its self term m W(0). Spacings 2r (what the container
  // walls use), r and r/2; d = r and 2r (the first fluid layer sees the two
  // wall layers at these distances). At s = 2r = h the 2-D lattice sum of the
  // cubic spline still holds the integral to ~2e-3 ρ0 (measured 1.4e-3 at
  // d = r); 1% allows for it, while a wall whose volumes ignore the
  // neighbouring samples (V_b = 1/W(0)) or is counted twice fails by far.
  constexpr double kWallFeelTol = 0.01;  // of ρ0: 2-D lattice-sum error at spacing ≤ h
  for (Real spacing : {2 * kRadius, kRadius, kRadius / 2})
    for (Real d : {kRadius, 2 * kRadius}) {
      auto world = createWorld(restDef(KernelType::CubicSpline));
      ASSERT_TRUE(world);
      const Vec3 at(0, d, 0);
      world->addParticles(std::vector<Vec3>{at});
      BoundaryDef plane;
      plane.localPoints = planeSamples(spacing, 3 * world->supportRadius());
      plane.reportLoad = false;
      world->addBoundary(plane);
      world->computeDensities(1);
      const CubicSplineKernel K(world->supportRadius());
      const double wall = double(world->densities()[0]) - double(world->particleMass()) * K.W0();
      const double expected = kRho0 * planeIntegral(K, d) / planeIntegral(K, 0);
      EXPECT_NEAR(wall / kRho0, expected / kRho0, kWallFeelTol)
          << "s=" << spacing << " d=" << d << ": wall adds " << wall << ", plane integral says "
          << expected;
    }
}

TEST(GivenVolumes, AreWhatTheFluidFeelsAndAreRefusedWhenMalformed) {
  // Truth: the density sum itself, by hand: a particle r over a plane of
  // samples whose volumes BoundaryDef::localVolumes gives (uneven, so that
  // Akinci's would differ) feels ρ0 Σ_b V_b W(x − x_b) from them. A list
  // of the wrong length, with a volume that is not positive and finite, or
  // for a static set is refused.
  {
    auto world = createWorld(restDef(KernelType::CubicSpline));
    ASSERT_TRUE(world);
    const Vec3 at(0, kRadius, 0);
    world->addParticles(std::vector<Vec3>{at});
    BoundaryDef plane;
    plane.localPoints = planeSamples(2 * kRadius, 3 * world->supportRadius());
    plane.motion = BoundaryMotion::Rigid;
    plane.reportLoad = false;
    const CubicSplineKernel K(world->supportRadius());
    double expected = 0;
    for (std::size_t b = 0; b < plane.localPoints.size(); ++b) {
      plane.localVolumes.push_back(Real(1e-6) * Real(1 + b % 3));
      expected +=
          kRho0 * double(plane.localVolumes[b]) * double(K.W((at - plane.localPoints[b]).norm()));
    }
    BoundaryDef shorter = plane, negative = plane, infinite = plane, fixed = plane;
    fixed.motion = BoundaryMotion::Static;
    shorter.localVolumes.pop_back();
    negative.localVolumes[1] = Real(-1e-6);
    infinite.localVolumes[2] = std::numeric_limits<Real>::infinity();
    EXPECT_TRUE(world->addBoundary(shorter).isNull());
    EXPECT_TRUE(world->addBoundary(negative).isNull());
    EXPECT_TRUE(world->addBoundary(infinite).isNull());
    EXPECT_TRUE(world->addBoundary(fixed).isNull());
    ASSERT_FALSE(world->addBoundary(plane).isNull());
    world->computeDensities(1);
    const double wall = double(world->densities()[0]) - double(world->particleMass()) * K.W0();
    EXPECT_NEAR(wall / kRho0, expected / kRho0, 1e-5);
  }
}

TEST(FittedVolumes, RecoverTheCellsOfALatticeStandingForItself) {
  // Truth: a solid sampled by the rest lattice's own points, those points
  // its missing fluid: volumes of one cell each, (2r)³, push every probe
  // exactly as the missing fluid does, so the fit must find them (within
  // the weak pull towards Akinci's start, 1e-3 of a sample's weight), the
  // corners and edges included, where Akinci's eq. 4 gives far more (the
  // block's own samples fill an eighth or a quarter of the kernel).
  const Real cell = 8 * kRadius * kRadius * kRadius;
  const Real support = 4 * kRadius;
  RestLattice lattice;
  for (int i = -6; i <= 6; ++i)
    for (int j = -6; j <= 6; ++j)
      for (int k = -6; k <= 6; ++k) {
        const Vec3 x = kRadius * Vec3(Real(2 * i + 1), Real(2 * j + 1), Real(2 * k + 1));
        const Real out = x.cwiseAbs().maxCoeff() - 4 * kRadius;  // a block 4 cells across
        if (out < 0)
          lattice.inside.push_back(x);
        else if (out < support)
          lattice.probes.push_back(x);
      }
  ASSERT_EQ(lattice.inside.size(), 64u);
  const std::vector<Real> fitted =
      fitBoundaryVolumes(lattice.inside, std::span<const RestLattice>(&lattice, 1), cell,
                         KernelType::CubicSpline, support);
  const std::vector<Real> akinci =
      akinciVolumes(lattice.inside, KernelType::CubicSpline, support, Parallel());
  double worstFit = 0, worstAkinci = 0;
  for (std::size_t b = 0; b < fitted.size(); ++b) {
    worstFit = std::max(worstFit, std::abs(double(fitted[b] / cell) - 1));
    worstAkinci = std::max(worstAkinci, std::abs(double(akinci[b] / cell) - 1));
  }
  EXPECT_LT(worstFit, 0.01);
  EXPECT_GT(worstAkinci, 0.1);  // the start is far from the answer
  std::printf("[ measured ] fitted volumes off a cell by at most %.5f (Akinci's %.3f)\n", worstFit,
              worstAkinci);
}

TEST(Density, GivesTheSameBitsOnItsVectorAndPortablePaths) {
  // The vector path takes the cubic spline's W and dW/dr / r eight pairs at
  // a time; each value, and so every density and gradient scale, must be
  // the scalar kernel's to the bit. Hand-made lists of squared distances:
  // random ones across the support, the branch points q = 1 and q = 2 and
  // the floats around them, r = 0, subnormal, beyond the support, infinite
  // and NaN, in lists of every length modulo 8.
  if (!densityHasVectorPath(KernelType::CubicSpline))
    GTEST_SKIP() << "no vector path on this processor or build";
  const Real support = 4 * kRadius, h = support / 2;
  std::vector<Real> d2;
  std::mt19937 rng(21);
  std::uniform_real_distribution<Real> u(0, Real(1.1) * support);
  for (int k = 0; k < 3000; ++k) {
    const Real r = u(rng);
    d2.push_back(r * r);
  }
  for (Real r : {h, 2 * h}) {
    Real below = r, above = r;
    for (int k = 0; k < 8; ++k) {
      d2.push_back(below * below);
      d2.push_back(above * above);
      below = std::nextafter(below, Real(0));
      above = std::nextafter(above, Real(1));
    }
  }
  const Real inf = std::numeric_limits<Real>::infinity();
  for (Real v : {Real(0), std::numeric_limits<Real>::denorm_min(), Real(1e-30), inf,
                 std::numeric_limits<Real>::quiet_NaN(), support * support})
    d2.push_back(v);
  // Queries with 0, 1, ..., 67 entries, then one with the rest.
  WorldState s;
  std::size_t at = 0;
  for (std::size_t len = 0; at < d2.size(); ++len) {
    const std::size_t take = len < 68 ? std::min(len, d2.size() - at) : d2.size() - at;
    for (NeighborLists* lists : {&s.fluidNbrs, &s.boundaryNbrs}) {
      lists->begin.push_back(std::uint32_t(at));
      lists->end.push_back(std::uint32_t(at + take));
    }
    at += take;
  }
  const std::size_t n = s.fluidNbrs.begin.size();
  s.x.assign(n, Vec3::Zero());
  s.rho.assign(n, 0);
  for (NeighborLists* lists : {&s.fluidNbrs, &s.boundaryNbrs}) {
    lists->distances2 = d2;
    lists->indices.resize(d2.size());
    for (std::size_t k = 0; k < d2.size(); ++k) lists->indices[k] = std::uint32_t(k % 7);
  }
  s.bpsi = {Real(0.3), Real(0.5), Real(0.7), Real(1.1), Real(1.3), Real(1.7), Real(1.9)};
  auto bitsOf = [](const std::vector<Real>& v) {
    std::vector<unsigned char> bits(v.size() * sizeof(Real));
    std::memcpy(bits.data(), v.data(), bits.size());
    return bits;
  };
  std::vector<unsigned char> rho[2], fluidScale[2], wallScale[2];
  for (int portable = 0; portable < 2; ++portable) {
    forcePortablePaths(portable == 1);
    // The pass takes the distances over (they become the scales).
    s.fluidNbrs.distances2 = d2;
    s.boundaryNbrs.distances2 = d2;
    computeDensitiesAndGradients(s, KernelType::CubicSpline, support, Real(0.064), Parallel());
    rho[portable] = bitsOf(s.rho);
    fluidScale[portable] = bitsOf(s.fluidGradScale);
    wallScale[portable] = bitsOf(s.boundaryGradScale);
  }
  forcePortablePaths(false);
  EXPECT_EQ(rho[0], rho[1]);
  EXPECT_EQ(fluidScale[0], fluidScale[1]);
  EXPECT_EQ(wallScale[0], wallScale[1]);
  // The portable path is the kernel itself.
  const CubicSplineKernel K(support);
  for (std::size_t k = 0; k < d2.size(); ++k) {
    const Real expected = K.dWdrOverR(std::sqrt(d2[k]));
    ASSERT_EQ(std::memcmp(&s.fluidGradScale[k], &expected, sizeof(Real)), 0) << "entry " << k;
  }
}

}  // namespace
}  // namespace flotsam
