#pragma once
// Private to the fluid core: the check of a FluidDef that FluidWorld::create
// makes before it builds a world (fluid_def.cpp).
#include <flotsam/fluid_def.h>
#include <flotsam/result.h>

#include <cmath>

namespace flotsam {

/// A setting that must be finite and > 0, or finite and ≥ 0.
[[nodiscard]] inline bool positive(Real v) { return std::isfinite(v) && v > 0; }
[[nodiscard]] inline bool nonNegative(Real v) { return std::isfinite(v) && v >= 0; }

/// Success when every field of `def` is in its documented range; else the
/// first problem, naming the field (`viscosity: must be >= 0 m²/s`). The
/// pressure solver's name is create's to check: it builds the solver.
[[nodiscard]] Result<void> checkFluidDef(const FluidDef& def);

}  // namespace flotsam
