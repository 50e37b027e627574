// Non-pressure accelerations.
//
// Viscosity: the Laplacian approximation that needs only first kernel
// derivatives (Monaghan 2005, "Smoothed particle hydrodynamics", Rep. Prog.
// Phys. 68, eq. 6.5; as used by Bender & Koschier 2015), written with the
// dynamic viscosity μ = ρ0 ν:
//   a_i = 2(d+2) ν Σ_j m_j ρ0/(ρ_i ρ_j) (v_ij · x_ij) / (|x_ij|² + 0.01 h²) ∇W_ij,
// d = 3. At ρ_i = ρ0 it is the familiar (m_j/ρ_j) form; unlike that form its
// pair weight is symmetric in i and j, so m_i a_ij = −m_j a_ji and the term
// conserves linear and angular momentum exactly (with m_j/ρ_j, particles of
// unequal density, e.g. at the free surface, exchange unequal forces). Against a solid
// the boundary friction of Akinci et al. 2012 (sec. 4.2, in spirit: the sample
// b stands in for fluid of mass Ψ_b = ρ0 V_b at ρ0, with the solid's velocity).
//
// Artificial viscosity (FluidDef::artificialViscosity; Monaghan 1992, sec. 4):
// the same pair term with ν + ν_AV where the pair closes in (v_ij·x_ij < 0),
// ν alone where it separates; still symmetric in i and j.
//
// Cohesion (Becker & Teschner 2007, "Weakly compressible SPH for free surface
// flows", eq. 11): a_i = −(α / m_i) Σ_j m_j (x_i − x_j) W_ij.
#include "non_pressure.h"

#include "../kernels/sph_kernels.h"
#include "../sleep.h"

#include <cmath>
#include <type_traits>
#include <vector>

namespace flotsam {

double latticeShearViscosityScale(KernelType kernel, Real radius) {
  const double spacing = 2 * double(radius), h = spacing;
  const double eps = 0.01 * h * h;
  return visitKernel(kernel, 4 * radius, [&](const auto& K) {
    // a_y = 2(d+2) Σ_j V_j (u_i − u_j) y_ij² (dW/dr / r) / (r² + 0.01 h²) at
    // the origin for u_j = x_j², V_j = 1/Σ_k W_k the rest lattice's volume.
    double kernelSum = 0, term = 0;
    for (int a = -2; a <= 2; ++a)
      for (int b = -2; b <= 2; ++b)
        for (int c = -2; c <= 2; ++c) {
          const double x = a * spacing, y = b * spacing, z = c * spacing;
          const double r = std::sqrt(x * x + y * y + z * z);
          kernelSum += double(K.W(Real(r)));
          if (r > 0) term += -x * x * y * y * double(K.dWdrOverR(Real(r))) / (r * r + eps);
        }
    const double laplacian = 2 * (3 + 2) * term / kernelSum;
    return laplacian > 0 ? 2 / laplacian : 1.0;
  });
}

void computeNonPressureAccelerations(KernelType kernel, Real support, const NonPressureParams& p,
                                     WorldState& s, const Parallel& par) {
  const std::size_t n = s.x.size();
  const bool artificial = p.artificialViscosity > 0;
  const bool viscous = p.viscosity > 0 || artificial;
  const bool wallFriction = p.boundaryViscosity > 0;
  const bool cohesive = p.surfaceTension > 0;
  const bool recordPairs = s.anyLoadReported;
  if (recordPairs) s.boundaryPairAccel.assign(s.boundaryNbrs.indices.size(), Vec3::Zero());
  constexpr Real kDim = 3;
  const Real eps = Real(0.01) * p.smoothingLength * p.smoothingLength;
  const Real viscFactor = 2 * (kDim + 2) * p.viscosity;
  const Real artificialFactor = 2 * (kDim + 2) * p.artificialViscosity;
  const Real wallFactor = 2 * (kDim + 2) * p.boundaryViscosity;

  visitKernel(kernel, support, [&](const auto& K) {
    // The artificial viscosity's test per pair only where it is on: off, the
    // pair loop is the one it was before the term existed (its branch in the
    // loop cost the dam break 6% of its non-pressure time).
    const auto run = [&](auto artificialOn) {
      constexpr bool kArtificial = decltype(artificialOn)::value;
      par.forEach(n, [&](std::size_t i) {
        // A sleeping particle is not integrated (sleep.h); at rest against a
        // wall at rest its friction pairs are zero.
        if (isAsleep(s.asleep, i)) {
          s.a[i] = Vec3::Zero();
          return;
        }
        Vec3 a = p.gravity;
        const Vec3 xi = s.x[i];
        const Vec3 vi = s.v[i];
        // Each term is skipped, loop and all, when its coefficient is zero.
        if (viscous || cohesive) {
          Vec3 visc = Vec3::Zero();
          Vec3 coh = Vec3::Zero();
          Vec3 closing = Vec3::Zero();  // the pairs closing in (artificial viscosity)
          for (std::uint32_t k = s.fluidNbrs.begin[i]; k < s.fluidNbrs.end[i]; ++k) {
            const std::uint32_t j = s.fluidNbrs.indices[k];
            const Vec3 xij = xi - s.x[j];
            const Real r2 = xij.squaredNorm();
            if (viscous) {
              const Real vx = (vi - s.v[j]).dot(xij);
              const Vec3 pair = s.volume[j] * vx / (r2 + eps) * (xij * s.fluidGradScale[k]);
              visc += pair;
              if constexpr (kArtificial)
                if (vx < 0) closing += pair;
            }
            if (cohesive) coh += xij * K.W(std::sqrt(r2));
          }
          // The ρ0/ρ_i of the symmetric weight, taken out of the sum.
          a += (viscFactor * p.restDensity / s.rho[i]) * visc - p.surfaceTension * coh;
          if constexpr (kArtificial) a += (artificialFactor * p.restDensity / s.rho[i]) * closing;
        }
        if (wallFriction) {
          const std::uint32_t begin = s.boundaryNbrs.begin[i];
          const auto list = s.boundaryNbrs.of(i);
          for (std::size_t k = 0; k < list.size(); ++k) {
            const std::uint32_t b = list[k];
            const Vec3 xib = xi - s.bx[b];
            const Real r2 = xib.squaredNorm();
            const Real vx = (vi - s.bv[b]).dot(xib);
            const Vec3 ab = wallFactor * (s.bpsi[b] / s.rho[i]) * vx / (r2 + eps) *
                            (xib * s.boundaryGradScale[begin + k]);
            a += ab;
            if (recordPairs) s.boundaryPairAccel[begin + k] = ab;
          }
        }
        s.a[i] = a;
      });
    };
    if (artificial)
      run(std::true_type{});
    else
      run(std::false_type{});
  });
}

std::vector<Real> freeBodyFrictionKeep(const NonPressureParams& p, Real mass, Real dt,
                                       const WorldState& s) {
  if (!(p.boundaryViscosity > 0) || !s.anyLoadReported) return {};
  const std::size_t sets = s.sets.size();
  bool any = false;
  for (std::size_t slot = 0; slot < sets; ++slot)
    any = any || (s.sets[slot].active && s.sets[slot].motion == BoundaryMotion::Rigid &&
                  s.sets[slot].state.responds());
  if (!any) return {};
  std::vector<double> trace(sets, 0.0);
  constexpr Real kDim = 3;
  const Real eps = Real(0.01) * p.smoothingLength * p.smoothingLength;
  const Real wallFactor = 2 * (kDim + 2) * p.boundaryViscosity;
  const std::size_t n = s.x.size();
  // tr(W K) = Σ_pairs m |c| u_bᵀ W u_b with u_b = [x_ib; r_b × x_ib] and the
  // pair's friction m |c| x_ib x_ibᵀ (v_i − v_b); serial, in index order.
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = s.boundaryNbrs.begin[i]; k < s.boundaryNbrs.end[i]; ++k) {
      const std::uint32_t b = s.boundaryNbrs.indices[k];
      const BoundarySlot& set = s.sets[s.bset[b]];
      if (set.motion != BoundaryMotion::Rigid || !set.state.responds()) continue;
      const Vec3 xib = s.x[i] - s.bx[b];
      const double c =
          std::abs(double(wallFactor * (s.bpsi[b] / s.rho[i]) * s.boundaryGradScale[k]) /
                   double(xib.squaredNorm() + eps));
      const Eigen::Vector3d x = xib.cast<double>();
      const Eigen::Vector3d moment = (s.bx[b] - set.state.translation).cast<double>().cross(x);
      const double linear = x.dot(set.state.inverseMass.cast<double>().cwiseProduct(x));
      const double angular = moment.dot(set.state.inverseInertia.cast<double>() * moment);
      trace[s.bset[b]] += double(mass) * c * (linear + angular);
    }
  std::vector<Real> keep(sets, 1);
  for (std::size_t slot = 0; slot < sets; ++slot)
    keep[slot] = Real(1 / (1 + double(dt) * trace[slot]));
  return keep;
}

void limitFreeBodyFriction(const NonPressureParams& p, Real mass, Real dt, WorldState& s,
                           const Parallel& par) {
  if (s.boundaryPairAccel.size() != s.boundaryNbrs.indices.size()) return;
  const std::vector<Real> keep = freeBodyFrictionKeep(p, mass, dt, s);
  if (keep.empty()) return;
  par.forEach(s.x.size(), [&](std::size_t i) {
    for (std::uint32_t k = s.boundaryNbrs.begin[i]; k < s.boundaryNbrs.end[i]; ++k) {
      const Real beta = keep[s.bset[s.boundaryNbrs.indices[k]]];
      if (beta == 1) continue;
      s.a[i] -= (1 - beta) * s.boundaryPairAccel[k];
      s.boundaryPairAccel[k] *= beta;
    }
  });
}

}  // namespace flotsam
