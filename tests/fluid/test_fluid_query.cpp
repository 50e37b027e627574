// FluidQuery (fluid_query.h): the water surface height and the fluid
// velocity at a point, against truths that do not come from SPH: the level
// a block's volume gives (N (2r)³ over its floor), a uniform flow (Shepard
// interpolation returns it exactly), a linear flow (a weighted mean of
// values within 4r is within |∇v| · 4r of the value, exact at a centre of
// symmetry of the lattice), and the absence of fluid.
#include "fluid_test_util.h"

#include <flotsam/fluid_query.h>
#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include "kernels/sph_kernels.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace flotsam {
namespace {

using test::createWorld;

constexpr Real kR = Real(0.02);  // particle radius, m
// A block 16 × 8 × 16 particles: its middle is more than 4r from every side.
const Aabb kBlock{Vec3::Zero(), Vec3(Real(0.64), Real(0.32), Real(0.64))};

std::unique_ptr<FluidWorld> blockWorld(const Vec3& velocity = Vec3::Zero(),
                                       KernelType kernel = KernelType::CubicSpline) {
  FluidDef def;
  def.particleRadius = kR;
  def.kernel = kernel;
  auto world = createWorld(def);
  if (world) world->addBlock(kBlock.lo, kBlock.hi, velocity);
  return world;
}

TEST(FluidQuery, FindsTheSurfaceOfABlockAtTheLevelItsVolumeGives) {
  // Truth: the lattice fills the block, N (2r)³ = its volume, so the level
  // over its floor is the block's top. On a flat surface the fluid fraction
  // crosses 1/2 where half the kernel is in the fluid; a lattice puts its
  // top layer r below the top, and the crossing within a tenth of r of it
  // with either kernel (the crossing of a sum over layers 2r apart is the
  // continuum's to a small fraction of the spacing).
  constexpr Real kLatticeSurfaceTol = Real(0.1) * kR;
  for (const KernelType kernel : {KernelType::CubicSpline, KernelType::WendlandC2}) {
    auto world = blockWorld(Vec3::Zero(), kernel);
    ASSERT_TRUE(world);
    const Real area = kBlock.hi.x() * kBlock.hi.z();
    const Real level = Real(world->particleCount()) * 8 * kR * kR * kR / area;
    ASSERT_NEAR(level, kBlock.hi.y(), Real(1e-5));  // the truth itself, checked
    const FluidQuery query(*world);
    Real worst = 0;
    for (const Real x : {Real(0.2), Real(0.31), Real(0.44)})
      for (const Real z : {Real(0.25), Real(0.32), Real(0.39)}) {
        const auto h = query.surfaceHeight(Vec3(x, 5, z));  // the height given is ignored
        ASSERT_TRUE(h) << x << ", " << z;
        EXPECT_NEAR(*h, level, kLatticeSurfaceTol)
            << kernelName(kernel) << " at " << x << ", " << z;
        worst = std::max(worst, std::abs(*h - level));
      }
    // At a particle of the bulk the fraction is 1: the mass rule
    // (FluidDef::particleRadius) makes a particle of the rest lattice read ρ0.
    constexpr Real kMassRuleTol = Real(1e-4);  // float sum of ~100 weights
    EXPECT_NEAR(query.fluidFraction(Vec3(Real(0.30), Real(0.14), Real(0.30))), 1, kMassRuleTol);
    std::printf(
        "[ measured ] %s: surface within %.3f r of the level; fraction between particles "
        "%.3f\n",
        kernelName(kernel), double(worst / kR),
        double(query.fluidFraction(Vec3(Real(0.32), Real(0.16), Real(0.32)))));
  }
}

TEST(FluidQuery, FindsNoWaterWhereThereIsNone) {
  // Truth: beyond 4r of every particle there is no fluid; a lone particle
  // (spray) reaches a fluid fraction of V W(0) = 1/π < 1/2, no surface.
  auto world = blockWorld();
  ASSERT_TRUE(world);
  const FluidQuery query(*world);
  EXPECT_FALSE(query.surfaceHeight(Vec3(Real(0.64) + 5 * kR, 0, Real(0.32))));
  EXPECT_FALSE(query.surfaceHeight(Vec3(-1, 0, -1)));
  EXPECT_FALSE(query.velocity(Vec3(Real(0.32), Real(0.32) + 5 * kR, Real(0.32))));
  EXPECT_EQ(query.fluidFraction(Vec3(-1, 0, 0)), 0);

  FluidDef def;
  def.particleRadius = kR;
  auto drop = createWorld(def);
  ASSERT_TRUE(drop);
  const Vec3 at(1, 2, 3);
  drop->addParticles(std::span<const Vec3>(&at, 1));
  const FluidQuery one(*drop);
  EXPECT_NEAR(one.fluidFraction(at), 1 / std::numbers::pi_v<Real>, Real(1e-3));
  EXPECT_FALSE(one.surfaceHeight(at));
  ASSERT_TRUE(one.velocity(at + Vec3(kR, 0, 0)));  // but it has a velocity
}

TEST(FluidQuery, ReturnsAUniformFlowExactly) {
  // Truth: a Shepard-normalised mean of equal values is that value, up to
  // float rounding of the weights' sum (a few ulps of |v|).
  const Vec3 v0(Real(0.7), Real(-0.2), Real(1.3));
  constexpr Real kUniformTol = Real(1e-6) * Real(1.3);
  auto world = blockWorld(v0);
  ASSERT_TRUE(world);
  const FluidQuery query(*world);
  for (const Vec3& p : {Vec3(Real(0.32), Real(0.16), Real(0.32)), Vec3(Real(0.013), Real(0.3), 0),
                        Vec3(Real(0.5), Real(0.33), Real(0.61))}) {
    const auto v = query.velocity(p);
    ASSERT_TRUE(v) << p.transpose();
    EXPECT_LT((*v - v0).norm(), kUniformTol) << p.transpose();
  }
}

TEST(FluidQuery, InterpolatesALinearFlowWithinTheSupportTimesItsGradient) {
  // Truth: v(x) = A x + b. The Shepard value is a weighted mean of v at
  // particles within 4r, so within ‖A‖ · 4r of v(p) anywhere (near the
  // surface too); at a lattice point deep inside, the neighbourhood is
  // symmetric about it and the mean is exact up to float.
  Mat3 A;
  A << Real(0.5), Real(-1), Real(0.2), Real(0.3), Real(0.1), Real(-0.4), Real(1), Real(0.6),
      Real(-0.2);
  const Vec3 b(Real(0.1), Real(0.2), Real(-0.3));
  FluidDef def;
  def.particleRadius = kR;
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  const std::vector<Vec3> x = latticeInBox(kBlock.lo, kBlock.hi, kR);
  std::vector<Vec3> v;
  for (const Vec3& p : x) v.push_back(A * p + b);
  world->addParticles(x, v);
  const FluidQuery query(*world);
  const Real bound = A.norm() * world->supportRadius();  // Frobenius ≥ the operator norm
  Real worst = 0;
  for (const Vec3& p :
       {Vec3(Real(0.1), Real(0.05), Real(0.6)), Vec3(Real(0.33), Real(0.31), Real(0.2)),
        Vec3(Real(0.63), Real(0.17), Real(0.01)), Vec3(Real(0.4), Real(0.2), Real(0.4))}) {
    const auto q = query.velocity(p);
    ASSERT_TRUE(q) << p.transpose();
    const Real err = (*q - (A * p + b)).norm();
    EXPECT_LE(err, bound) << p.transpose();
    worst = std::max(worst, err);
  }
  // The block's centre, and a lattice point (r + 2r·k on each axis) more
  // than 4r from every face: the particles within 4r lie symmetrically.
  constexpr Real kSymmetricTol = Real(1e-5);  // float sums of ~100 terms of ~1 m/s
  for (const Vec3& centre :
       {Vec3(Real(0.32), Real(0.16), Real(0.32)), Vec3(Real(0.30), Real(0.14), Real(0.22))}) {
    const auto q = query.velocity(centre);
    ASSERT_TRUE(q);
    EXPECT_LT((*q - (A * centre + b)).norm(), kSymmetricTol) << centre.transpose();
  }
  std::printf("[ measured ] linear flow: worst error %.4f m/s (bound %.4f m/s)\n", double(worst),
              double(bound));
}

TEST(FluidQuery, AnswersAQueryInMicrosecondsNotInTheParticleCount) {
  // Truth: a time bound. A query reads the particles within 4r of a point
  // or column (~1000 for a column 8 deep), not all 4096. 1 ms a query is
  // ten times what a column takes on one loaded core in a Release build and
  // still far below a frame (16.7 ms).
  constexpr double kQuerySeconds = 1e-3;
  auto world = blockWorld();
  ASSERT_TRUE(world);
  const auto start = std::chrono::steady_clock::now();
  const FluidQuery query(*world);
  constexpr int kQueries = 200;
  double sum = 0;
  for (int i = 0; i < kQueries; ++i) {
    const Real t = Real(i) / kQueries;
    sum += double(query.surfaceHeight(Vec3(Real(0.1) + Real(0.4) * t, 0, Real(0.3))).value_or(0));
    sum += double(
        query.velocity(Vec3(Real(0.3), Real(0.3) * t, Real(0.2))).value_or(Vec3::Zero()).x());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds / kQueries, kQuerySeconds) << sum;
  std::printf("[ measured ] index and %d height + velocity queries: %.3f ms (%.1f µs each)\n",
              kQueries, seconds * 1e3, seconds / kQueries * 1e6);
}

// The block in an open tank that fits it, after `steps` steps under
// gravity on one thread (the probe tests' pressures from the solver).
std::unique_ptr<FluidWorld> blockInTank(int steps) {
  auto world = blockWorld();
  if (!world) return world;
  test::addContainer(*world, Aabb{kBlock.lo, kBlock.hi + Vec3(0, 1, 0)},
                     kAllFaces & ~std::uint32_t(kFaceYMax));
  for (int k = 0; k < steps; ++k) (void)world->step({.threads = 1});
  return world;
}

// The pressure probe and the water-top probe against brute force over every
// particle of a block after a few steps under gravity (pressures from the
// solver): the same sums, computed here without the query's index.
TEST(FluidQuery, ProbesAgreeWithABruteForceSumOverEveryParticle) {
  auto world = blockInTank(5);
  ASSERT_TRUE(world);
  const FluidQuery query(*world);
  const Real support = world->supportRadius();
  const auto x = world->positions();
  const auto p = world->pressures();
  const auto rho = world->densities();
  const Vec3 g = world->def().gravity;
  for (const Vec3& at : {Vec3(Real(0.32), Real(0.1), Real(0.32)), Vec3(0, Real(0.1), Real(0.32)),
                         Vec3(Real(0.32), 0, Real(0.32)), Vec3(Real(0.01), Real(0.3), Real(0.6))}) {
    double sum = 0, weight = 0;
    visitKernel(world->def().kernel, support, [&](const auto& W) {
      for (std::size_t j = 0; j < x.size(); ++j) {
        const Real d = (at - x[j]).norm();
        if (d >= support) continue;
        const double w = W.W(d);
        sum += w * std::max(0.0, double(p[j] + rho[j] * g.dot(at - x[j])));
        weight += w;
      }
    });
    const auto probe = query.pressure(at);
    ASSERT_TRUE(probe);
    ASSERT_GT(weight, 0);
    EXPECT_NEAR(double(*probe), sum / weight, 1e-4 * std::abs(sum / weight) + 1e-3)
        << at.transpose();
    // The top: the highest particle within 2r of the vertical line, plus r.
    double top = -1e30;
    for (const Vec3& xj : x)
      if (std::hypot(double(xj.x() - at.x()), double(xj.z() - at.z())) < 2 * kR)
        top = std::max(top, double(xj.y()));
    const auto waterTop = query.waterTop(at);
    ASSERT_TRUE(waterTop);
    EXPECT_NEAR(double(*waterTop), top + kR, 1e-6);
  }
  EXPECT_FALSE(query.pressure(Vec3(5, 5, 5)));
  EXPECT_FALSE(query.waterTop(Vec3(5, 0, 5)));
}

// Truth: the air over the water is at the surface's (gauge) pressure, 0,
// and the water under it at a little more; a fluid never pulls. Probes over
// the middle of the block's top, from r under the top particles' centres to
// 3r over them (within the kernel's reach of them): none reads below zero,
// and those over the top read less than ρ0 g r, the pressure one particle
// radius down. (2r over the top they read −500 Pa, −2.6 ρ0 g r, before
// the clip.)
TEST(FluidQuery, ReadsNoNegativePressureOverTheWater) {
  auto world = blockInTank(20);
  ASSERT_TRUE(world);
  const FluidQuery query(*world);
  const Vec3 column(Real(0.32), 0, Real(0.32));
  const auto top = query.waterTop(column);  // the top particles' centres + r
  ASSERT_TRUE(top);
  const double rhogr = 1000 * 9.81 * double(kR);
  for (const double above : {-2.0, -1.0, 0.0, 1.0, 2.0}) {
    const Vec3 at(column.x(), *top + Real(above) * kR, column.z());
    const auto p = query.pressure(at);
    ASSERT_TRUE(p) << above;
    std::printf("[ measured ] %+.0f r over the water's top: %.1f Pa\n", above, double(*p));
    EXPECT_GE(*p, 0) << above << " r over the top";
    if (above >= 0) {
      EXPECT_LT(*p, rhogr) << above << " r over the top";
    }
  }
}

}  // namespace
}  // namespace flotsam
