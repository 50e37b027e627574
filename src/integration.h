#pragma once
// Private to the fluid core: time integration and the confinement box.
#include "parallel.h"

#include <flotsam/real.h>

#include <cstddef>

namespace flotsam {

struct WorldState;

/// Symplectic Euler: v += dt a, then x += dt v (the new velocity moves the particle).
void integrate(WorldState& s, double dt, const Parallel& par);

/// Puts every particle centre found outside `box` back on the face it
/// crossed and removes its velocity into that face (FluidDef::confinement);
/// returns how many were moved.
[[nodiscard]] std::size_t confine(WorldState& s, const Aabb& box, const Parallel& par);

}  // namespace flotsam
