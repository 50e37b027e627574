#pragma once
// Private to the fluid core: densities from the step's neighbour lists.
#include "parallel.h"

#include <flotsam/kernels.h>
#include <flotsam/real.h>

namespace flotsam {

struct WorldState;

/// ρ_i = m W(0) + Σ_j m W_ij + Σ_b Ψ_b W_ib (Akinci et al. 2012, eq. 6)
/// into s.rho, m/ρ_i into s.volume, and each pair's dW/dr / r into
/// s.fluidGradScale and s.boundaryGradScale, from one distance per pair:
/// the lists' distances2 (NeighborLists::keepDistances), which this turns
/// into the gradient scales in place and swaps into the scale arrays (the
/// lists' distances2 then hold what the scale arrays held).
/// `mass` is a fluid particle's, kg; the loops run on `par`.
void computeDensitiesAndGradients(WorldState& s, KernelType kernel, Real support, Real mass,
                                  const Parallel& par);

/// Whether computeDensitiesAndGradients takes the kernel values of eight
/// pairs at a time (AVX2, chosen at run time on x86-64 in float builds; the
/// cubic spline only; forcePortablePaths in cpu_features.h turns it off).
/// The results are the same either way, to the bit.
[[nodiscard]] bool densityHasVectorPath(KernelType kernel);

/// Σ_k W(x_k) over the rest lattice (spacing 2r) around a particle, itself
/// included, 1/m³: the particle mass is ρ0 over it, so that a block at rest
/// reads ρ0 with either kernel.
[[nodiscard]] Real latticeKernelSum(KernelType kernel, Real radius);

}  // namespace flotsam
