#pragma once
// Private to the fluid core: gravity, viscosity and cohesion accelerations.

#include <flotsam/kernels.h>

#include "../world_state.h"

namespace flotsam {

struct NonPressureParams {
  Vec3 gravity = Vec3::Zero();
  Real restDensity = 0;
  Real viscosity = 0;          ///< fluid ν, m²/s; 0 skips the term
  Real boundaryViscosity = 0;  ///< fluid–solid ν, m²/s; 0 skips the term
  Real surfaceTension = 0;     ///< cohesion coefficient; 0 skips the term
  Real smoothingLength = 0;    ///< h in the viscosity's 0.01 h² regulariser, m
};

/// Writes a_i = g + viscosity + cohesion for every fluid particle into s.a,
/// and, when a boundary set reports its load, the boundary viscosity's part
/// per fluid–boundary pair into s.boundaryPairAccel (zero otherwise).
void computeNonPressureAccelerations(KernelType kernel, Real support, const NonPressureParams& p,
                                     FluidWorld::State& s, int threads);

}  // namespace flotsam
