#pragma once
// Private to the fluid core: surface tension and adhesion after Akinci,
// Akinci & Teschner 2013 (FluidDef::surfaceTensionModel "akinci2013",
// BoundaryDef::adhesion).
#include "parallel.h"

#include "../world_state.h"

#include <vector>

namespace flotsam {

/// What the model needs of a world besides the particles.
struct SurfaceTensionAkinci2013Params {
  Real cohesion = 0;     ///< γ (FluidDef::surfaceTension); 0 skips cohesion and curvature
  Real restDensity = 0;  ///< ρ0, kg/m³
  Real mass = 0;         ///< of a fluid particle, kg
  Real support = 0;      ///< h, m
};

/// Whether some active boundary set of this step has adhesion (> 0): the
/// adhesion pass runs only then.
[[nodiscard]] bool anyAdhesion(const WorldState& s);

/// Adds to s.a of every awake particle the cohesion and curvature terms
/// (when p.cohesion > 0) and the adhesion to the boundary samples of sets
/// with adhesion (when `adhesion`); the adhesion's pair accelerations join
/// s.boundaryPairAccel where a set reports its load, so that the body feels
/// the pull back. `normals` is scratch (sized here). Needs this step's
/// densities, neighbour lists and gradient scales.
void addSurfaceTensionAkinci2013(const SurfaceTensionAkinci2013Params& p, bool adhesion,
                                 WorldState& s, std::vector<Vec3>& normals, const Parallel& par);

}  // namespace flotsam
