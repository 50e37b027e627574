#pragma once
// Private to the fluid core: air drag on fluid particles (FluidDef::airDrag,
// AirDragDef in fluid_world.h for the model).
#include "parallel.h"

#include <flotsam/fluid_world.h>

#include "../world_state.h"

namespace flotsam {

/// What the drag needs of a world besides the particles.
struct AirDragParams {
  AirDragDef air;
  Real restDensity = 0;  ///< ρ0 of the liquid, kg/m³
  Real mass = 0;         ///< of a particle, kg
  Real radius = 0;       ///< particle radius r, m
  Real support = 0;      ///< kernel support, m: who counts as a neighbour
};

/// The drag coefficient of a sphere at Reynolds number `re` (> 0), as the
/// model uses it: 24/Re (1 + Re^⅔/6) up to Re = 1000, 0.424 above.
[[nodiscard]] double sphereDragCoefficient(double re);

/// The steady deformation of a droplet of radius L, m, over the square of
/// the air's speed against it (the Taylor analogy's, Gissler et al. 2017
/// eqs. 6–8), s²/m²: y = min(1, this × |v_a − v|²). Only the Weber number
/// depends on the speed, so this is computed once a step, not per particle.
[[nodiscard]] double deformationPerSpeedSquared(const AirDragDef& air, double restDensity,
                                                double L);

/// The particles' droplet radius L = ∛(3V/4π), V = m/ρ0, m.
[[nodiscard]] double dropletRadius(Real mass, Real restDensity);

/// Fluid neighbours a particle has in a full lattice neighbourhood: the
/// lattice points (spacing 2r) within `support` of one, itself excluded.
[[nodiscard]] int fullNeighborCount(Real radius, Real support);

/// Adds the drag's acceleration to s.a of every awake particle, each capped
/// so that it would not reverse the particle's velocity relative to the air
/// within `dt`, s. Needs this step's neighbour lists.
void addAirDrag(const AirDragParams& p, Real dt, WorldState& s, const Parallel& par);

}  // namespace flotsam
