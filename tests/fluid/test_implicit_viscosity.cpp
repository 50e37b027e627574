// The implicit viscosity solve (FluidDef::viscositySolver = "implicit",
// Weiler et al. 2018): its answer against a dense solve of the same backward
// Euler system, its determinism, and its stability far past the explicit
// step bound 0.1 h²/ν.
#include "fluid_test_util.h"

#include <Eigen/Dense>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

namespace flotsam {
namespace {

using test::addContainer;
using test::createWorld;

constexpr double kPi = std::numbers::pi;

// A dilute block: a lattice of spacing 2.6 r holds 0.46 ρ0, so DFSPH's
// solves find no compression and the step is the viscous solve alone.
constexpr int kSide = 5;
constexpr double kDiluteSpacing = 2.6;

FluidDef diluteDef(double nu, double dt) {
  FluidDef def;
  def.particleRadius = Real(0.01);
  def.viscosity = Real(nu);
  def.viscositySolver = "implicit";
  def.gravity = Vec3::Zero();
  def.fixedDt = Real(dt);
  def.reorderInterval = 0;  // slot i stays particle i
  return def;
}

std::vector<Vec3> diluteLattice(Real r, int side) {
  std::vector<Vec3> x;
  const Real d = Real(kDiluteSpacing) * r;
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j)
      for (int k = 0; k < side; ++k) x.push_back(Vec3(Real(i), Real(j), Real(k)) * d);
  return x;
}

std::vector<Vec3> randomVelocities(std::size_t n, double speed, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-speed, speed);
  std::vector<Vec3> v(n);
  for (Vec3& vi : v) vi = Vec3(Real(u(rng)), Real(u(rng)), Real(u(rng)));
  return v;
}

// dW/dr / r of the cubic spline of support 4r, written out here (h = 2r,
// α = 3 / (2π h³)) rather than taken from the core.
double cubicGradOverR(double dist, double r) {
  const double h = 2 * r, q = dist / h, alpha = 3 / (2 * kPi * h * h * h);
  if (q < 1) return alpha / (h * h) * (-2 + 1.5 * q);
  if (q < 2) return -0.5 * alpha / h * (2 - q) * (2 - q) / dist;
  return 0;
}

// W of the same kernel, written out likewise.
double cubicW(double dist, double r) {
  const double h = 2 * r, q = dist / h, alpha = 3 / (2 * kPi * h * h * h);
  if (q < 1) return alpha * (2.0 / 3 - q * q + 0.5 * q * q * q);
  if (q < 2) return alpha / 6 * (2 - q) * (2 - q) * (2 - q);
  return 0;
}

// The factor on ν that makes the pair term shear the rest lattice (spacing
// 2r) at ν (FluidDef::viscosity): the continuum's Laplacian of u = (0, x², 0)
// is 2, and the term's lattice sum at ν = 1 gives 2 / scale. Summed here
// from the written-out kernel, not taken from the core.
double latticeShearScale(double r) {
  const double s = 2 * r, h = 2 * r;
  double kernelSum = 0, term = 0;
  for (int a = -2; a <= 2; ++a)
    for (int b = -2; b <= 2; ++b)
      for (int c = -2; c <= 2; ++c) {
        const double x = a * s, y = b * s, z = c * s, d = std::sqrt(x * x + y * y + z * z);
        kernelSum += cubicW(d, r);
        if (d > 0) term += -x * x * y * y * cubicGradOverR(d, r) / (d * d + 0.01 * h * h);
      }
  return 2 / (2 * 5 * term / kernelSum);
}

TEST(ImplicitViscosity, SolvesTheBackwardEulerSystemOfADenseReference) {
  // Truth: the dense system of the explicit term's operator (every pair,
  // no neighbour lists, in double), solved by LDLᵀ:
  //   u_i + dt Σ_j β_ij x_ij x_ijᵀ (u_i − u_j) = v_i,
  //   β_ij = −2(d+2) s ν ρ0 m ∂W/∂r / (r ρ_i ρ_j (|x_ij|² + 0.01 h²)),
  // s the lattice shear scale the implicit solve applies (latticeShearScale).
  // At dt = 10 × 0.1 h²/ν
  // the explicit update would overshoot; the implicit one must land on this
  // solution.
  const double nu = 0.1, h = 0.02, dt = 10 * 0.1 * h * h / nu;
  FluidDef def = diluteDef(nu, dt);
  def.viscosityMaxError = Real(1e-5);
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  const double r = double(def.particleRadius);
  const std::vector<Vec3> x = diluteLattice(def.particleRadius, kSide);
  const std::vector<Vec3> v = randomVelocities(x.size(), 0.1, 7);
  world->addParticles(x, v);
  const StepStats stats = world->step({.threads = 2});
  ASSERT_EQ(stats.flags, kStepOk);
  for (Real p : world->pressures()) ASSERT_EQ(p, 0) << "the block was meant to be dilute";
  EXPECT_GT(stats.viscosityIterations, 1);

  const std::size_t n = x.size();
  const auto rho = world->densities();  // those the step started from
  const double m = double(world->particleMass()), rho0 = double(def.restDensity);
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(3 * long(n), 3 * long(n));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      if (i == j) continue;
      const Eigen::Vector3d xij = (x[i] - x[j]).cast<double>();
      const double dist = xij.norm();
      if (dist >= 4 * r) continue;
      const double beta = -2 * 5 * latticeShearScale(r) * nu * rho0 * m * cubicGradOverR(dist, r) /
                          (double(rho[i]) * double(rho[j]) * (dist * dist + 0.01 * h * h));
      const Eigen::Matrix3d block = dt * beta * xij * xij.transpose();
      A.block<3, 3>(3 * long(i), 3 * long(i)) += block;
      A.block<3, 3>(3 * long(i), 3 * long(j)) -= block;
    }
  Eigen::VectorXd b(3 * long(n));
  for (std::size_t i = 0; i < n; ++i) b.segment<3>(3 * long(i)) = v[i].cast<double>();
  const Eigen::VectorXd u = A.ldlt().solve(b);

  double change = 0, error = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d ref = u.segment<3>(3 * long(i));
    change = std::max(change, (ref - v[i].cast<double>()).cwiseAbs().maxCoeff());
    error = std::max(error, (ref - world->velocities()[i].cast<double>()).cwiseAbs().maxCoeff());
  }
  std::printf(
      "[ measured ] %d iterations; largest viscous change %.4g m/s, largest error %.3g m/s\n",
      stats.viscosityIterations, change, error);
  // The solve stops at a 1e-5 reduction of its residual or at the float
  // rounding of the velocities (64 ε |v|): both far below 0.1% of the change.
  constexpr double kRelativeError = 1e-3;
  EXPECT_GT(change, 0.01) << "the viscosity did too little for the test to mean anything";
  EXPECT_LE(error, kRelativeError * change);
}

TEST(ImplicitViscosity, GivesTheSameBitsOnOneAndTwoThreads) {
  // 12³ particles: several blocks of the solve's sums and several chunks of
  // its loops, so that two threads do split the work.
  auto run = [](int threads) {
    FluidDef def = diluteDef(0.1, 0.004);
    def.fixedDt = 0;
    auto world = FluidWorld::create(def).value();
    const std::vector<Vec3> x = diluteLattice(def.particleRadius, 12);
    world->addParticles(x, randomVelocities(x.size(), 0.1, 3));
    for (int k = 0; k < 5; ++k) world->step({.threads = threads});
    return world->stateHash();
  };
  EXPECT_EQ(run(1), run(2));
}

TEST(ImplicitViscosity, DissipatesAtStepsAHundredTimesTheExplicitBoundInANoSlipTank) {
  // A vortex cell, v = U (sin πx/L cos πy/L, −cos πx/L sin πy/L, 0), in a
  // closed tank whose walls hold it (wall friction = ν), gravity off, ν = 1
  // m²/s, r = 5 mm: the explicit limit 0.1 h²/ν is 10 µs; here dt = 1 ms.
  // Truths: nothing drives the flow, so the kinetic energy falls at every
  // step; and backward Euler damps every mode of the viscous operator by at
  // least 1/(1 + dt ν λ) a step, λ ≥ 3π²/L'² by Poincaré's inequality for a
  // field held at rest on a cube of side L' = L + 4r (the no-slip plane lies
  // no farther out than the outer wall samples), so KE_n ≤ KE_0 (1 + dt ν λ)^(−2n).
  const Real r = Real(0.005);
  const double L = 10 * 2 * double(r), nu = 1, dt = 1e-3;
  std::vector<Vec3> x = latticeInBox(Vec3::Zero(), Vec3::Constant(Real(L)), r), v;
  for (const Vec3& p : x) {
    const double a = kPi * double(p.x()) / L, b = kPi * double(p.y()) / L;
    v.push_back(Vec3(Real(std::sin(a) * std::cos(b)), Real(-std::cos(a) * std::sin(b)), 0));
  }
  FluidDef def;
  def.particleRadius = r;
  def.viscosity = Real(nu);
  def.viscositySolver = "implicit";
  def.gravity = Vec3::Zero();
  def.fixedDt = Real(dt);
  const Aabb inner{Vec3::Zero(), Vec3::Constant(Real(L))};
  def.domain = inner.inflated(2 * r);
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  world->addParticles(x, v);
  addContainer(*world, inner, kAllFaces);
  double ke = 0;
  for (const Vec3& vi : v) ke += 0.5 * double(world->particleMass()) * double(vi.squaredNorm());
  const double ke0 = ke;
  const double Lp = L + 4 * double(r);
  const double perStep = 1 / std::pow(1 + dt * nu * 3 * kPi * kPi / (Lp * Lp), 2);
  std::uint32_t flags = 0;
  int rises = 0, iterations = 0;
  constexpr int kSteps = 5;
  for (int k = 0; k < kSteps; ++k) {
    const StepStats s = world->step({.threads = 2});
    flags |= s.flags;
    iterations = std::max(iterations, s.viscosityIterations);
    if (s.kineticEnergy > ke) ++rises;
    ke = s.kineticEnergy;
  }
  const double bound = std::pow(perStep, kSteps);
  std::printf("[ measured ] %d steps of %g s: KE/KE0 = %.3g (bound %.3g), at most %d iterations\n",
              kSteps, dt, ke / ke0, bound, iterations);
  EXPECT_EQ(flags & (kStepNonFinite | kStepEscaped | kStepDtCollapsed), 0u) << "flags " << flags;
  EXPECT_EQ(rises, 0);
  EXPECT_LE(ke / ke0, bound);
}

TEST(ImplicitViscosity, LeavesTheStepUnboundedByViscosityAndRefusesUnknownNames) {
  FluidDef def = diluteDef(10, 0);
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  world->addParticles(diluteLattice(def.particleRadius, 3));
  // At rest: dt_max, not 0.1 h²/ν = 4 µs.
  EXPECT_EQ(world->nextTimeStep(), double(def.dtMax));
  def.viscositySolver = "explicit";
  auto explicitWorld = createWorld(def);
  ASSERT_TRUE(explicitWorld);
  explicitWorld->addParticles(diluteLattice(def.particleRadius, 3));
  EXPECT_NEAR(explicitWorld->nextTimeStep(), 0.1 * 0.02 * 0.02 / 10, 1e-9);
  def.viscositySolver = "weiler";
  const auto unknown = FluidWorld::create(def);
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().find("viscosity_solver"), std::string::npos) << unknown.error();
  def.viscositySolver = "implicit";
  def.viscosityMaxError = 1;
  EXPECT_FALSE(FluidWorld::create(def));
  // ν dt / h² past what the precision resolves (kMaxImplicitViscousNumber).
  def.viscosityMaxError = Real(0.01);
  def.viscosity = Real(1e30);
  const auto stiff = FluidWorld::create(def);
  ASSERT_FALSE(stiff);
  EXPECT_EQ(stiff.error().rfind("viscosity:", 0), 0u) << stiff.error();
}

}  // namespace
}  // namespace flotsam
