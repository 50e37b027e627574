// The micropolar vorticity model (FluidDef::vorticity; the model in
// fluid_def.h, VorticityDef): Bender, Koschier, Kugelstadt & Weiler,
// "Turbulent micropolar SPH fluids with foam" (IEEE TVCG 25(6), 2019; first
// at SCA 2017), its linear and angular momentum equations
//   Dv/Dt = … + ν_t ∇×ω,   Dω/Dt = (ν_t/Θ) (∇×v − 2ω) + ζ ∇²ω.
//
// Discretisation, with V_j = m/ρ_j, x_ij = x_i − x_j, ∇W_ij = ∇_i W(x_ij)
// (x_ij times the step's gradient scale) and the core's symmetric weight
// ρ0/ρ_i (forces/non_pressure.cpp):
// - the velocity's curl in its difference form,
//     (∇×v)_i = (ρ0/ρ_i) Σ_j V_j (v_i − v_j) × ∇W_ij,
//   zero for a uniform velocity also where the neighbourhood is cut (a free
//   surface moving as one does not start to spin);
// - the angular velocity's curl in its symmetric form,
//     (∇×ω)_i = −(ρ0/ρ_i) Σ_j V_j (ω_i + ω_j) × ∇W_ij,
//   whose pair forces are equal and opposite (m_i a_ij = −m_j a_ji: the
//   coupling conserves linear momentum), and which is the difference form's
//   adjoint: the kinetic energy the coupling gives the flow,
//   ν_t Σ_i m ω_i · (∇×v)_i, is exactly the rate at which the curl drives ω
//   in the angular equation, as in the continuous model;
// - the angular viscosity with the scalar Laplacian of Brookshaw 1985 per
//   component, (∇²ω)_i = 2 (ρ0/ρ_i) Σ_j V_j (ω_i − ω_j) (x_ij · ∇W_ij) /
//   (|x_ij|² + 0.01 h²).
// The paper's discretisation of the curl (its eq. 9) is the difference form
// in both equations; the symmetric form for the force is our choice, for
// momentum. Time: ω^{n+1} = (ω^n + dt ((ν_t/Θ) ∇×v + ζ ∇²ω)) / (1 + 2 dt
// ν_t/Θ), the relaxation −2ω implicit so that a small Θ does not bound the
// step; both curls read the state at the start of the step.
//
// Only fluid neighbours enter the sums: a wall neither spins nor is spun,
// which suits free-slip walls; the wall's shear enters through the
// velocity, its no-slip viscosity (FluidDef::boundaryViscosity) as before.
#include "vorticity_bender2017.h"

#include "../sleep.h"

namespace flotsam {

void stepMicropolar(const MicropolarParams& p, Real dt, WorldState& s, const Parallel& par) {
  const std::size_t n = s.x.size();
  s.omegaNext.resize(n);
  const Real nuT = p.vorticity.coefficient;
  const Real spinRate = nuT / p.vorticity.inertia;  // ν_t/Θ, 1/s
  const Real zeta = p.vorticity.angularViscosity;
  const bool smoothing = zeta > 0;
  const Real eps = Real(0.01) * p.smoothingLength * p.smoothingLength;
  const Real relax = 1 / (1 + 2 * dt * spinRate);

  par.forEach(n, [&](std::size_t i) {
    if (isAsleep(s.asleep, i)) {
      s.omegaNext[i] = Vec3::Zero();
      return;
    }
    const Vec3 xi = s.x[i], vi = s.v[i], wi = s.omega[i];
    Vec3 curlV = Vec3::Zero(), curlW = Vec3::Zero(), lapW = Vec3::Zero();
    for (std::uint32_t k = s.fluidNbrs.begin[i]; k < s.fluidNbrs.end[i]; ++k) {
      const std::uint32_t j = s.fluidNbrs.indices[k];
      const Vec3 xij = xi - s.x[j];
      const Vec3 grad = xij * s.fluidGradScale[k];
      const Real vol = s.volume[j];
      curlV += vol * (vi - s.v[j]).cross(grad);
      curlW += vol * (wi + s.omega[j]).cross(grad);
      if (smoothing) lapW += (vol * xij.dot(grad) / (xij.squaredNorm() + eps)) * (wi - s.omega[j]);
    }
    const Real weight = p.restDensity / s.rho[i];
    s.a[i] -= (nuT * weight) * curlW;
    Vec3 drive = (spinRate * weight) * curlV;
    if (smoothing) drive += (2 * zeta * weight) * lapW;
    s.omegaNext[i] = relax * (wi + dt * drive);
  });
  s.omega.swap(s.omegaNext);
}

}  // namespace flotsam
