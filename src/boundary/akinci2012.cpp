// Boundary volumes after Akinci et al. 2012, eq. 4: V_b = 1 / Σ_k W(x_b − x_k),
// the sum over the boundary samples k near b (b itself included).
#include "akinci2012.h"

#include "../kernels/sph_kernels.h"
#include "../neighbors/neighbor_search.h"

namespace flotsam {

std::vector<Real> akinciVolumes(std::span<const Vec3> points, KernelType kernel, Real support,
                                const Parallel& par) {
  std::vector<Real> volume(points.size(), 0);
  if (points.empty()) return volume;
  Aabb box{points[0], points[0]};
  for (const Vec3& p : points) {
    box.lo = box.lo.cwiseMin(p);
    box.hi = box.hi.cwiseMax(p);
  }
  UniformGrid grid;
  grid.build(points, support, box, false);
  visitKernel(kernel, support, [&](const auto& K) {
    const Real r2 = support * support;
    par.forEach(points.size(), [&](std::size_t b) {
      const Vec3 xb = points[b];
      Real sum = 0;
      grid.forEachCandidate(xb, [&](std::uint32_t k) {
        const Real d2 = (points[k] - xb).squaredNorm();
        if (d2 < r2) sum += K.W(std::sqrt(d2));
      });
      volume[b] = Real(1) / sum;  // sum ≥ W(0) > 0: b is its own neighbour
    });
  });
  return volume;
}

}  // namespace flotsam
