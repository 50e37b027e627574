// Time integration (symplectic Euler) and the confinement safety net.
#include "integration.h"

#include "world_state.h"

#include <algorithm>

namespace flotsam {

void integrate(WorldState& s, double dt, int threads) {
  const int nthreads = threads > 0 ? threads : 0;
  const Real h = Real(dt);
  const std::size_t n = s.x.size();
#pragma omp parallel for schedule(static) num_threads(nthreads) if (nthreads != 1)
  for (std::size_t i = 0; i < n; ++i) {
    s.v[i] += h * s.a[i];
    s.x[i] += h * s.v[i];
  }
}

std::size_t confine(WorldState& s, const Aabb& box, int threads) {
  const int nthreads = threads > 0 ? threads : 0;
  const std::ptrdiff_t n = std::ptrdiff_t(s.x.size());
  std::size_t rescued = 0;
#pragma omp parallel for schedule(static) num_threads(nthreads) if (nthreads != 1) reduction(+ : rescued)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    Vec3& x = s.x[std::size_t(i)];
    Vec3& v = s.v[std::size_t(i)];
    bool moved = false;
    for (int a = 0; a < 3; ++a) {
      if (x[a] < box.lo[a]) {
        x[a] = box.lo[a];
        v[a] = std::max(v[a], Real(0));
        moved = true;
      } else if (x[a] > box.hi[a]) {
        x[a] = box.hi[a];
        v[a] = std::min(v[a], Real(0));
        moved = true;
      }
    }
    rescued += moved ? 1 : 0;
  }
  return rescued;
}

}  // namespace flotsam
