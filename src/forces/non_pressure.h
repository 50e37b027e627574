#pragma once
// Private to the fluid core: gravity, viscosity and cohesion accelerations.
#include "parallel.h"

#include <flotsam/kernels.h>

#include "../world_state.h"

#include <vector>

namespace flotsam {

struct NonPressureParams {
  Vec3 gravity = Vec3::Zero();
  Real restDensity = 0;
  Real viscosity = 0;          ///< fluid ν, m²/s; 0 skips the term
  Real boundaryViscosity = 0;  ///< fluid–solid ν, m²/s; 0 skips the term
  Real surfaceTension = 0;     ///< cohesion coefficient; 0 skips the term
  /// ν added on approaching fluid pairs, m²/s (FluidDef::artificialViscosity);
  /// 0 skips it
  Real artificialViscosity = 0;
  Real smoothingLength = 0;  ///< h in the viscosity's 0.01 h² regulariser, m
};

/// The factor on ν that makes the viscosity's pair term give ν in simple
/// shear on the rest lattice (spacing 2r, shear along its axes): for
/// u = (0, x², 0), whose Laplacian is (0, 2, 0), the lattice sum of the term
/// at ν = 1 gives 2 / scale. The term's 2(d+2) is the continuum's, for a
/// neighbourhood that samples every direction alike; the rest lattice within
/// the support 4r (the spacing is the smoothing length) does not, and with
/// the cubic spline the unscaled term shears it at 0.708 ν: a plane
/// Poiseuille flow fell 1.4 times too fast and a viscous current spread as
/// at 0.6 ν. A property of the kernel alone (1.41 for the cubic spline).
/// FluidWorld applies it under the implicit viscosity, to the fluid's and
/// the walls' ν alike (both shear the lattice; on one alone the no-slip
/// plane moves), not to the artificial viscosity, which acts on
/// compression only. The explicit term keeps ν unscaled: scaled, its
/// stable step falls from 0.1 to 0.057 h²/ν (README, "Known defects").
[[nodiscard]] double latticeShearViscosityScale(KernelType kernel, Real radius);

/// Writes a_i = g + viscosity (with the artificial viscosity on approaching
/// pairs) + cohesion for every fluid particle into s.a,
/// and, when a boundary set reports its load, the boundary viscosity's part
/// per fluid–boundary pair into s.boundaryPairAccel (zero otherwise).
void computeNonPressureAccelerations(KernelType kernel, Real support, const NonPressureParams& p,
                                     WorldState& s, const Parallel& par);

/// Scales the boundary viscosity between the fluid and each free body (a
/// rigid set whose RigidState responds to force) by β = 1 / (1 + dt tr(W K)),
/// W the body's inverse mass matrix and K = −∂F/∂V the friction's stiffness
/// on the body's six velocities, in the fluid's accelerations and the
/// recorded pairs alike (so the exchange still conserves momentum). The
/// friction is explicit: a body lighter than the fluid it touches would have
/// its velocity overshot by dt λ(W K) > 2 within one step, and oscillate
/// until it flies off. With β, dt β
/// λ(W K) < 1 for every mode, so the body relaxes to the fluid's velocity
/// instead; a heavy body (W K dt ≪ 1) keeps its friction. Needs the pairs
/// recorded (s.boundaryPairAccel). For the explicit term only: the implicit
/// solve takes β into its matrix (freeBodyFrictionKeep).
void limitFreeBodyFriction(const NonPressureParams& p, Real mass, Real dt, WorldState& s,
                           const Parallel& par);

/// The factor β of limitFreeBodyFriction per boundary slot (1 for a set that
/// is not a free body), from positions alone; empty when no free body is
/// near the fluid or there is no wall friction. The implicit viscosity
/// takes it into its matrix (solveViscosityWeiler2018's `wallKeep`):
/// applied after the solve, it took from each fluid particle a share of a
/// wall pair that the solve had balanced against the fluid pairs, and mud
/// (ν = 2 m²/s, ν dt/h² = 13) on which a crate sat threw particles off at
/// 4 m/s.
[[nodiscard]] std::vector<Real> freeBodyFrictionKeep(const NonPressureParams& p, Real mass, Real dt,
                                                     const WorldState& s);

}  // namespace flotsam
