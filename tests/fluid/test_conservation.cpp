// Conservation by the pairwise forces of a closed set of particles (no walls,
// no gravity): total linear momentum Σ m v and angular momentum Σ m x × v;
// and, with walls and gravity, the momentum balance against the walls' load.
//
// Truth: a pair force that is antisymmetric (F_ij = −F_ji) conserves linear
// momentum exactly; if it also acts along x_ij it conserves angular
// momentum. With symplectic Euler (v' = v + dt a, x' = x + dt v') the change
// over a step is ΔP = dt Σ m a_i and ΔL = dt Σ x_i × m a_i (the x' = x + dt v'
// part adds v' × v' = 0), both zero in exact arithmetic. What remains is
// float rounding, bounded here from the pair terms themselves: each a_i is a
// float sum of n_i terms, so its error is at most n_i ε Σ_j |a_ij|, and the
// stored v' and x' round by ε |v'| and ε |x'|. A force that is not
// antisymmetric violates conservation in proportion to its asymmetry (for a
// 1/ρ_j weight, the relative density differences, percent near a surface),
// which is orders of magnitude above this bound.
#include "fluid_test_util.h"

#include <flotsam/boundary.h>
#include <flotsam/fluid_world.h>
#include <flotsam/kernels.h>
#include <flotsam/sampling.h>

#include "boundary/akinci2012.h"  // the core's own, from src/
#include "kernels/sph_kernels.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace flotsam {
namespace {

using test::createWorld;
using V3d = Eigen::Vector3d;

constexpr Real kRadius = Real(0.01);
constexpr double kEps = std::numeric_limits<Real>::epsilon();
// Worst-case rounding is n ε |term|; the bound below is already the sum of
// worst cases, so a factor 4 only covers the few roundings not counted
// (forming each term, dt·a). Being a worst case it is loose: the measured
// |ΔP| of the pressure tests is ~1e-4 of it. A real asymmetry still shows:
// the m/ρ_j weight of the viscosity (see below) exceeds it 100×.
constexpr double kRoundingSafety = 4;

// A jittered cubic lattice of `side`³ particles at `spacing`, centred on the
// origin (small |x| keeps the rounding of x × v small), with random velocities.
struct Cluster {
  std::vector<Vec3> x, v;
};
Cluster makeCluster(int side, Real spacing, Real jitter, Real speed, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<Real> u(-1, 1);
  Cluster c;
  const Real centre = spacing * Real(side - 1) / 2;
  for (int k = 0; k < side; ++k)
    for (int j = 0; j < side; ++j)
      for (int i = 0; i < side; ++i) {
        c.x.push_back(Vec3(spacing * Real(i), spacing * Real(j), spacing * Real(k)) -
                      Vec3::Constant(centre) + jitter * Vec3(u(rng), u(rng), u(rng)));
        c.v.push_back(speed * Vec3(u(rng), u(rng), u(rng)));
      }
  return c;
}

struct Totals {
  V3d P = V3d::Zero();  // Σ m v
  V3d L = V3d::Zero();  // Σ m x × v
  double absP = 0;      // Σ m |v|
  double absL = 0;      // Σ m |x| |v|
};
Totals totals(const FluidWorld& w) {
  Totals t;
  const double m = w.particleMass();
  for (std::size_t i = 0; i < w.particleCount(); ++i) {
    const V3d x = w.positions()[i].cast<double>(), v = w.velocities()[i].cast<double>();
    t.P += m * v;
    t.L += m * x.cross(v);
    t.absP += m * v.norm();
    t.absL += m * x.norm() * v.norm();
  }
  return t;
}

// The pair terms |a_ij| of one step, from the positions and velocities before
// it and the densities and pressures the step computed, written out from the
// formulas in wcsph.cpp and non_pressure.cpp. Only their size is used: it
// sets the rounding bound, not the expected value (which is zero).
struct PairSums {
  double dtForce = 0;   // dt Σ_i n_i Σ_j m |a_ij|
  double dtTorque = 0;  // dt Σ_i n_i |x_i| Σ_j m |a_ij|
};
PairSums pairSums(const FluidWorld& w, const std::vector<Vec3>& x, const std::vector<Vec3>& v,
                  double dt) {
  const FluidDef& def = w.def();
  const double m = w.particleMass();
  const double R = w.supportRadius();
  const double h = 2 * double(def.particleRadius);
  PairSums s;
  visitKernel(def.kernel, w.supportRadius(), [&](const auto& K) {
    const auto rho = w.densities();
    const auto p = w.pressures();
    for (std::size_t i = 0; i < x.size(); ++i) {
      double sum = 0;
      int n = 0;
      for (std::size_t j = 0; j < x.size(); ++j) {
        if (i == j) continue;
        const Vec3 xij = x[i] - x[j];
        const double r = xij.norm();
        if (r >= R) continue;
        ++n;
        const double grad = std::abs(double(K.dWdrOverR(Real(r)))) * r;
        const double dpi = double(p[i]) / (double(rho[i]) * rho[i]);
        const double dpj = double(p[j]) / (double(rho[j]) * rho[j]);
        sum += m * (dpi + dpj) * grad;
        const double vx = std::abs((v[i] - v[j]).cast<double>().dot(xij.cast<double>()));
        sum += 10 * double(def.viscosity) * m * double(def.restDensity) /
               (double(rho[i]) * rho[j]) * vx / (r * r + 0.01 * h * h) * grad;
        sum += double(def.surfaceTension) * r * double(K.W(Real(r)));
      }
      s.dtForce += dt * n * m * sum;
      s.dtTorque += dt * n * double(x[i].norm()) * m * sum;
    }
  });
  return s;
}

struct Conservation {
  V3d dP, dL;
  double tolP, tolL;
  double exchanged;  // dt Σ m |a_i|: how much momentum the step moved around
};
// Steps once and returns the change of P and L with their rounding bounds.
Conservation stepOnce(FluidWorld& w) {
  const std::vector<Vec3> x(w.positions().begin(), w.positions().end());
  const std::vector<Vec3> v(w.velocities().begin(), w.velocities().end());
  const Totals before = totals(w);
  const StepStats stats = w.step({.threads = 1});
  EXPECT_EQ(stats.flags, kStepOk);
  const Totals after = totals(w);
  const PairSums sums = pairSums(w, x, v, stats.dt);
  Conservation c;
  c.dP = after.P - before.P;
  c.dL = after.L - before.L;
  c.tolP = kRoundingSafety * kEps * (sums.dtForce + after.absP + before.absP);
  c.tolL = kRoundingSafety * kEps * (sums.dtTorque + 2 * (after.absL + before.absL));
  c.exchanged = 0;
  const double m = w.particleMass();
  for (std::size_t i = 0; i < x.size(); ++i)
    c.exchanged += m * (w.velocities()[i] - v[i]).cast<double>().norm();
  return c;
}

FluidDef closedDef() {
  FluidDef def;
  def.particleRadius = kRadius;
  def.gravity = Vec3::Zero();
  def.reorderInterval = 0;  // keep slots fixed so before and after line up
  def.stiffness = 100;      // c = 10 m/s, set rather than derived from a zero gravity
  return def;
}

void expectConserved(FluidWorld& w, int steps) {
  for (int k = 0; k < steps; ++k) {
    const Conservation c = stepOnce(w);
    ASSERT_GT(c.exchanged, 1e3 * c.tolP)
        << "the forces must do something for the test to mean anything";
    EXPECT_LT(c.dP.norm(), c.tolP)
        << "step " << k << ": |ΔP| = " << c.dP.norm() << " kg·m/s, rounding bound " << c.tolP
        << ", momentum exchanged " << c.exchanged;
    EXPECT_LT(c.dL.norm(), c.tolL)
        << "step " << k << ": |ΔL| = " << c.dL.norm() << " kg·m²/s, rounding bound " << c.tolL;
  }
}

TEST(Momentum, IsConservedByPressureWhenClusterIsCompressed) {
  // Spacing 1.7r: ρ ≈ ρ0 (2/1.7)³ ≈ 1.6 ρ0 inside, so every interior pair
  // pushes; the jitter makes the forces irregular.
  FluidDef def = closedDef();
  def.viscosity = 0;
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  const Cluster c = makeCluster(8, Real(1.7) * kRadius, Real(0.3) * kRadius, Real(0.2), 21);
  world->addParticles(c.x, c.v);
  expectConserved(*world, 5);
}

TEST(Momentum, IsConservedByPressureWithWendlandKernelWhenClusterIsCompressed) {
  FluidDef def = closedDef();
  def.viscosity = 0;
  def.kernel = KernelType::WendlandC2;
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  const Cluster c = makeCluster(8, Real(1.7) * kRadius, Real(0.3) * kRadius, Real(0.2), 22);
  world->addParticles(c.x, c.v);
  expectConserved(*world, 5);
}

TEST(Momentum, IsConservedByCohesionWhenClusterIsLoose) {
  // Spacing 2.6r: ρ ≈ 0.45 ρ0, so the clamped equation of state gives p = 0
  // everywhere and only cohesion acts (a central, antisymmetric pair force).
  FluidDef def = closedDef();
  def.viscosity = 0;
  def.surfaceTension = 50;
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  const Cluster c = makeCluster(8, Real(2.6) * kRadius, Real(0.3) * kRadius, Real(0.2), 23);
  world->addParticles(c.x, c.v);
  expectConserved(*world, 5);
}

TEST(Momentum, IsConservedByViscosityWhenClusterIsLoose) {
  // As above but viscosity only: the Laplacian viscosity of Monaghan 2005
  // eq. 6.5 with a pair weight symmetric in i and j (non_pressure.cpp). A
  // loose cluster has uneven densities (the surface particles have fewer
  // neighbours), which is where an asymmetric weight such as m_j/ρ_j shows:
  // it broke conservation here by 0.22% of the momentum exchanged per step,
  // 100× the rounding bound.
  FluidDef def = closedDef();
  def.viscosity = Real(0.01);
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  const Cluster c = makeCluster(8, Real(2.6) * kRadius, Real(0.3) * kRadius, Real(0.5), 24);
  world->addParticles(c.x, c.v);
  expectConserved(*world, 5);
}

TEST(Momentum, IsConservedByViscosityWhenDensitiesAreEqual) {
  // Two particles alone have the same density, so any pair weighting is
  // symmetric: this isolates the form of the pair term from the weights.
  FluidDef def = closedDef();
  def.viscosity = Real(0.01);
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  const std::vector<Vec3> x = {Vec3(0, 0, 0), Vec3(Real(0.015), Real(0.01), Real(-0.005))};
  const std::vector<Vec3> v = {Vec3(Real(0.3), Real(-0.1), 0),
                               Vec3(Real(-0.2), Real(0.2), Real(0.4))};
  world->addParticles(x, v);
  expectConserved(*world, 3);
}

TEST(Momentum, ChangesByGravityMinusWallLoadWhenFluidPushesOnWalls) {
  // Newton's third law across the fluid–solid interface, which the coupling
  // relies on: over a step the fluid's momentum changes by
  //   ΔP = dt (M g − F),   ΔL = dt (Σ m x_i × g − τ)
  // with F and τ the load the walls report (the fluid's force on them and its
  // torque about the set's origin, here the world origin); the fluid's
  // internal forces cancel as above, and each wall pair force acts along
  // x_ib, so moving it from x_i to x_b changes no torque. A block filling a
  // closed box, thrown against the +x wall under gravity, loads every wall.
  FluidDef def = closedDef();
  def.gravity = Vec3(0, Real(-9.81), 0);
  def.viscosity = Real(0.01);          // fluid–fluid friction cancels in pairs
  def.boundaryViscosity = Real(0.01);  // wall friction: its pair terms are loads too
  auto world = createWorld(def);
  ASSERT_TRUE(world);
  const auto [id, samples] = test::addThrownBlockInClosedBox(*world);
  // Ψ_b = ρ0 V_b for the rounding bound, by eq. 4 over the one static set.
  const std::vector<Real> volume =
      akinciVolumes(samples, def.kernel, world->supportRadius(), Parallel());
  const double m = world->particleMass();
  const double M = m * double(world->particleCount());
  const V3d g = def.gravity.cast<double>();
  const CubicSplineKernel K(world->supportRadius());
  // The rest lattice starts just below ρ0 at the walls (no pressure, no
  // load); a few steps of sinking and sloshing load them.
  for (int k = 0; k < 20; ++k) world->step({.threads = 1});
  for (int k = 0; k < 10; ++k) {
    const std::vector<Vec3> x(world->positions().begin(), world->positions().end());
    const std::vector<Vec3> v(world->velocities().begin(), world->velocities().end());
    const Totals before = totals(*world);
    const StepStats stats = world->step({.threads = 1});
    ASSERT_EQ(stats.flags, kStepOk);
    const Totals after = totals(*world);
    const V3d F = world->load(id)->force.cast<double>();
    const V3d tau = world->load(id)->torque.cast<double>();
    V3d gravityTorque = V3d::Zero();
    for (const Vec3& xi : x) gravityTorque += m * xi.cast<double>().cross(g);
    const V3d residual = (after.P - before.P) - stats.dt * (M * g - F);
    const V3d residualL = (after.L - before.L) - stats.dt * (gravityTorque - tau);
    // Rounding: the fluid pairs as above, plus each wall pair term (pressure
    // Ψ_b 2 p_i/ρ_i² |∇W_ib| and friction 10 ν_b Ψ_b/ρ_i |v_i · x_ib| /
    // (r² + 0.01 h²) |∇W_ib|) rounded in a sum of n_b terms, and |F| in float.
    const PairSums fluid = pairSums(*world, x, v, stats.dt);
    double wallTerms = 0, wallTorqueTerms = 0;
    const auto p = world->pressures();
    const auto rho = world->densities();
    for (std::size_t i = 0; i < x.size(); ++i) {
      double sum = 0;
      int n = 0;
      for (std::size_t b = 0; b < samples.size(); ++b) {
        const Vec3 xib = x[i] - samples[b];
        const Real r = xib.norm();
        if (r >= world->supportRadius()) continue;
        ++n;
        const double psi = double(def.restDensity) * volume[b];
        const double grad = std::abs(double(K.dWdrOverR(r))) * r;
        const double h = 2 * double(kRadius);
        sum += psi * 2 * double(p[i]) / (double(rho[i]) * rho[i]) * grad;
        sum += 10 * double(def.boundaryViscosity) * psi / rho[i] * std::abs(double(v[i].dot(xib))) /
               (double(r) * r + 0.01 * h * h) * grad;
      }
      wallTerms += stats.dt * n * m * sum;
      // Arms of the fluid particle and of the samples, at most |x_i| + R.
      wallTorqueTerms +=
          stats.dt * n * m * sum * (double(x[i].norm()) + double(world->supportRadius()));
    }
    const double tol = kRoundingSafety * kEps *
                       (fluid.dtForce + wallTerms + after.absP + before.absP + stats.dt * F.norm());
    const double tolL = kRoundingSafety * kEps *
                        (fluid.dtTorque + wallTorqueTerms + 2 * (after.absL + before.absL) +
                         stats.dt * (tau.norm() + gravityTorque.norm()));
    ASSERT_GT(F.norm() * stats.dt, 1e3 * tol)
        << "the walls must be loaded for the test to mean anything";
    EXPECT_LT(residual.norm(), tol)
        << "step " << k << ": ΔP − dt (M g − F) = " << residual.transpose()
        << " kg·m/s, rounding bound " << tol << ", F = " << F.transpose();
    EXPECT_LT(residualL.norm(), tolL)
        << "step " << k << ": ΔL − dt (Σ m x × g − τ) = " << residualL.transpose()
        << " kg·m²/s, rounding bound " << tolL << ", τ = " << tau.transpose();
  }
}

}  // namespace
}  // namespace flotsam
