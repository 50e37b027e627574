#pragma once
// Private to the fluid core: the micropolar vorticity model (FluidDef::
// vorticity, VorticityDef in fluid_def.h for the model).
#include "parallel.h"

#include <flotsam/fluid_def.h>

#include "../world_state.h"

namespace flotsam {

/// What the model needs of a world besides the particles.
struct MicropolarParams {
  VorticityDef vorticity;
  Real restDensity = 0;      ///< ρ0, kg/m³
  Real smoothingLength = 0;  ///< h in the Laplacian's 0.01 h² regulariser, m
};

/// One step of the model, with this step's neighbour lists and gradient
/// scales: adds ν_t ∇×ω to s.a of every awake particle and advances s.omega
/// over `dt`, s, from the velocities and ω at the start of the step (both
/// read only; the new ω goes through s.omegaNext, so that the result does
/// not depend on the order the particles are visited in). A sleeping
/// particle gets no acceleration and ω = 0. Needs s.spinning.
void stepMicropolar(const MicropolarParams& p, Real dt, WorldState& s, const Parallel& par);

}  // namespace flotsam
