// Reordering along a Z-curve of the neighbour grid's cells. Neighbours are
// near in memory, and the particles of a cell are consecutive, so that the
// search, taking its queries in index order, gathers a cell's candidates
// once for all of them and lays the lists out in the order the solvers'
// loops read them. The curve follows the grid's cells: the grid's own
// row-major order puts neighbours a slab apart, and a Z-curve not aligned
// with the cells gives lists an order of their own (bench/results/
// 2core-x86_64/NOTES.md, "Reordering").
#include "reorder.h"

#include "../world_state.h"

namespace flotsam {

void reorderParticles(WorldState& s, Real support, const Aabb& region, bool skipOutside,
                      const Parallel& par) {
  s.fluidGrid.build(s.x, support, region, skipOutside, std::size_t(1) << 24, par);
  const std::vector<std::uint32_t> perm = s.fluidGrid.zOrder();
  applyPermutation(s.x, perm, par);
  applyPermutation(s.v, perm, par);
  applyPermutation(s.rho, perm, par);
  applyPermutation(s.p, perm, par);
  applyPermutation(s.id, perm, par);
  applyPermutation(s.scratch0, perm, par);
  applyPermutation(s.scratch1, perm, par);
  applyPermutation(s.asleep, perm, par);
  applyPermutation(s.restTime, perm, par);
  applyPermutation(s.sleepDensity, perm, par);
  applyPermutation(s.restPressure, perm, par);
  applyPermutation(s.restAnchor, perm, par);
  if (s.spinning) applyPermutation(s.omega, perm, par);
  if (s.averagingPressure) {
    applyPermutation(s.pressureSum, perm, par);
    applyPermutation(s.pressureTime, perm, par);
  }
}

}  // namespace flotsam
