#pragma once
// Private to the fluid core (tests include it from src/): boundary volumes
// after Akinci et al. 2012, "Versatile rigid-fluid coupling for
// incompressible SPH", ACM TOG 31(4), eq. 4.
#include "parallel.h"

#include <flotsam/kernels.h>
#include <flotsam/real.h>

#include <span>
#include <vector>

namespace flotsam {

/// Akinci volumes V_b = 1/Σ_k W_bk for `points` (self term included), computed
/// with the given kernel support (Akinci et al. 2012, eq. 4), on `par`;
/// the result is the same for any task system.
[[nodiscard]] std::vector<Real> akinciVolumes(std::span<const Vec3> points, KernelType kernel,
                                              Real support, const Parallel& par);

}  // namespace flotsam
