// SPH density summation with the boundary samples' contribution after
// Akinci et al. 2012, eq. 6 (each sample b counts as fluid of mass Ψ_b).
#include "density.h"

#include "kernels/sph_kernels.h"
#include "world_state.h"

#include <cmath>

namespace flotsam {

void computeDensitiesAndGradients(WorldState& s, KernelType kernel, Real support, Real mass,
                                  const Parallel& par) {
  const std::size_t n = s.x.size();
  const Real m = mass;
  s.volume.resize(n);
  resizeWithoutCopy(s.fluidGradScale, s.fluidNbrs.indices.size());
  resizeWithoutCopy(s.boundaryGradScale, s.boundaryNbrs.indices.size());
  visitKernel(kernel, support, [&](const auto& K) {
    const Real w0 = K.W0();
    par.forEach(n, [&](std::size_t i) {
      Real fluid = w0;
      // The squared distances the search kept (NeighborLists::keepDistances):
      // a contiguous read instead of a gather of the neighbours' positions.
      for (std::uint32_t k = s.fluidNbrs.begin[i]; k < s.fluidNbrs.end[i]; ++k) {
        const Real r = std::sqrt(s.fluidNbrs.distances2[k]);
        fluid += K.W(r);
        s.fluidGradScale[k] = K.dWdrOverR(r);
      }
      // Akinci et al. 2012, eq. 6: Σ_b Ψ_b W_ib.
      Real solid = 0;
      for (std::uint32_t k = s.boundaryNbrs.begin[i]; k < s.boundaryNbrs.end[i]; ++k) {
        const std::uint32_t b = s.boundaryNbrs.indices[k];
        const Real r = std::sqrt(s.boundaryNbrs.distances2[k]);
        solid += s.bpsi[b] * K.W(r);
        s.boundaryGradScale[k] = K.dWdrOverR(r);
      }
      s.rho[i] = m * fluid + solid;
      s.volume[i] = m / s.rho[i];
    });
  });
}

// To within 0.01% of 1/(2r)³ for the cubic spline and 3.4% above it for
// Wendland C2 (its support of two spacings is too short for its lattice sum
// to be a partition of unity).
Real latticeKernelSum(KernelType kernel, Real radius) {
  const Real spacing = 2 * radius;
  return visitKernel(kernel, 4 * radius, [&](const auto& K) {
    Real sum = 0;
    for (int a = -2; a <= 2; ++a)
      for (int b = -2; b <= 2; ++b)
        for (int c = -2; c <= 2; ++c) sum += K.W(spacing * Vec3(Real(a), Real(b), Real(c)).norm());
    return sum;
  });
}

}  // namespace flotsam
