// Surface tension and adhesion (FluidDef::surfaceTensionModel "akinci2013",
// BoundaryDef::adhesion): Akinci, Akinci & Teschner 2013, "Versatile surface
// tension and adhesion for SPH fluids", ACM TOG 32(6), as accelerations:
//   cohesion  a_i += −γ Σ_j K_ij m_j C(|x_ij|) x̂_ij            (eq. 1)
//   curvature a_i += −γ Σ_j K_ij (n_i − n_j)                   (eq. 5)
//   K_ij = 2ρ0 / (ρ_i + ρ_j)                                   (eq. 6)
//   n_i = h Σ_j m_j/ρ_j ∇W_ij                                  (eq. 4)
//   adhesion  a_i += −β_b Σ_b Ψ_b A(|x_ib|) x̂_ib               (eq. 8)
// with h the support radius and β_b the adhesion of sample b's set. Every
// pair term is antisymmetric in i and j (K_ij symmetric, equal masses), so
// the fluid's momentum is conserved; the adhesion's reaction on a body is
// recorded with the boundary friction's. The normals are a pass of their own
// before the forces (a particle's force reads its neighbours' normals), in a
// scratch array only the model allocates.
#include "surface_tension_akinci2013.h"

#include "../sleep.h"

#include <cmath>
#include <numbers>

namespace flotsam {

namespace {
// The model's kernels of the support radius h, 1/m³, with their constants
// taken out of the pair loops: C, the cohesion's (eq. 2), attracting from
// h/2 to h and repelling below; A, the adhesion's (eq. 7), attracting from
// h/2 to h only.
struct Kernels {
  Real h, h6over64, cohesionScale, adhesionScale;
  explicit Kernels(Real support)
      : h(support),
        h6over64(std::pow(support, Real(6)) / 64),
        cohesionScale(Real(32 / std::numbers::pi) / std::pow(support, Real(9))),
        adhesionScale(Real(0.007) / std::pow(support, Real(3.25))) {}
  [[nodiscard]] Real C(Real r) const {
    if (!(r > 0) || r > h) return 0;
    const Real d = (h - r) * (h - r) * (h - r) * r * r * r;
    return cohesionScale * (2 * r > h ? d : 2 * d - h6over64);
  }
  [[nodiscard]] Real A(Real r) const {
    if (!(2 * r > h) || r > h) return 0;
    const Real q = -4 * r * r / h + 6 * r - 2 * h;
    return q > 0 ? adhesionScale * std::sqrt(std::sqrt(q)) : 0;  // q^¼
  }
};
}  // namespace

bool anyAdhesion(const WorldState& s) {
  for (const BoundarySlot& set : s.sets)
    if (set.alive && set.active && set.adhesion > 0) return true;
  return false;
}

void addSurfaceTensionAkinci2013(const SurfaceTensionAkinci2013Params& p, bool adhesion,
                                 WorldState& s, std::vector<Vec3>& normals, const Parallel& par) {
  const std::size_t n = s.x.size();
  const Real h = p.support;
  const Kernels kernels(h);
  const bool cohesive = p.cohesion > 0;
  if (cohesive) {
    normals.resize(n);
    // Every particle's, asleep or not: an awake neighbour reads it.
    par.forEach(n, [&](std::size_t i) {
      Vec3 sum = Vec3::Zero();
      for (std::uint32_t k = s.fluidNbrs.begin[i]; k < s.fluidNbrs.end[i]; ++k) {
        const std::uint32_t j = s.fluidNbrs.indices[k];
        sum += s.volume[j] * s.fluidGradScale[k] * (s.x[i] - s.x[j]);
      }
      normals[i] = h * sum;
    });
  }
  const bool recordPairs =
      adhesion && s.anyLoadReported && s.boundaryPairAccel.size() == s.boundaryNbrs.indices.size();
  par.forEach(n, [&](std::size_t i) {
    if (isAsleep(s.asleep, i)) return;
    const Vec3 xi = s.x[i];
    Vec3 a = Vec3::Zero();
    if (cohesive) {
      const Vec3 ni = normals[i];
      const Real rhoi = s.rho[i];
      for (std::uint32_t k = s.fluidNbrs.begin[i]; k < s.fluidNbrs.end[i]; ++k) {
        const std::uint32_t j = s.fluidNbrs.indices[k];
        const Vec3 xij = xi - s.x[j];
        const Real r = xij.norm();
        const Real Kij = 2 * p.restDensity / (rhoi + s.rho[j]);
        Vec3 pair = ni - normals[j];
        if (r > 0) pair += (p.mass * kernels.C(r) / r) * xij;
        a -= Kij * pair;
      }
      a *= p.cohesion;
    }
    if (adhesion) {
      for (std::uint32_t k = s.boundaryNbrs.begin[i]; k < s.boundaryNbrs.end[i]; ++k) {
        const std::uint32_t b = s.boundaryNbrs.indices[k];
        const Real beta = s.sets[s.bset[b]].adhesion;
        if (!(beta > 0)) continue;
        const Vec3 xib = xi - s.bx[b];
        const Real r = xib.norm();
        if (!(r > 0)) continue;
        const Vec3 ab = (-beta * s.bpsi[b] * kernels.A(r) / r) * xib;
        a += ab;
        if (recordPairs) s.boundaryPairAccel[k] += ab;
      }
    }
    s.a[i] += a;
  });
}

}  // namespace flotsam
