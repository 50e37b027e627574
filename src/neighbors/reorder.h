#pragma once
// Private to the fluid core: reordering the particles for locality.

#include "../invariants.h"
#include "../parallel.h"

#include <flotsam/real.h>

#include <cstdint>
#include <vector>

namespace flotsam {

struct WorldState;

/// data[k] = old data[perm[k]]; `perm` is a permutation of data's indices.
template <class T>
void applyPermutation(std::vector<T>& data, const std::vector<std::uint32_t>& perm,
                      const Parallel& par = Parallel()) {
  FLOTSAM_ASSERT(data.size() == perm.size(),
                 "a particle array is out of step with the particle count");
  std::vector<T> out(data.size());
  par.forEach(perm.size(), [&](std::size_t k) { out[k] = data[perm[k]]; });
  data.swap(out);
}

/// Sorts every per-particle array of `s` along a Z-curve of the cells of
/// the grid the next search builds (the same points, `region` and cell size,
/// `support`, m; with `skipOutside`, the particles outside `region` go last,
/// in their order).
void reorderParticles(WorldState& s, Real support, const Aabb& region, bool skipOutside,
                      const Parallel& par = Parallel());

}  // namespace flotsam
