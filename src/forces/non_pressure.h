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
