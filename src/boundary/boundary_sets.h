#pragma once
// Private to the fluid core: the registry of boundary sets (slots, adding,
// removing, poses), their Akinci volumes, and gathering the samples near
// the fluid into the step's arrays.
#include "neighbors/neighbor_search.h"
#include "parallel.h"

#include <flotsam/boundary.h>
#include <flotsam/kernels.h>
#include <flotsam/real.h>

#include <cstdint>
#include <vector>

namespace flotsam {

struct WorldState;

/// One boundary set's slot.
struct BoundarySlot {
  bool alive = false;
  std::uint32_t generation = 0;
  BoundaryMotion motion = BoundaryMotion::Static;
  bool reportLoad = true;
  Real adhesion = 0;         ///< BoundaryDef::adhesion
  std::vector<Vec3> local;   ///< samples in the set's frame
  std::vector<Real> volume;  ///< Akinci V_b, m³ (Akinci et al. 2012, eq. 4)
  std::vector<Vec3> world;   ///< samples in the world, as of the last update
  RigidState state;
  Aabb localBounds;
  BoundaryLoad load;
  bool active = false;  ///< near the fluid in this step
  /// At rest in this step, as a wall is (set with `active`): static, or
  /// rigid with zero velocities, no response to the fluid (not a free body
  /// of the strong coupling) and every sample where it was at the last
  /// gathering. Fluid next to it may sleep (sleep.h); a set that moves
  /// wakes the fluid within the support of its samples.
  bool immovable = true;
  /// Static sets: 1 for a sample covered by a rigid set in this step
  /// (hideCoveredStaticSamples), which the fluid does not see.
  std::vector<std::uint8_t> hidden;
  /// Rigid sets: `local` in cells of the contact distance, for
  /// hideCoveredStaticSamples; built when first needed (a restored slot
  /// comes without it).
  UniformGrid localGrid;
  bool localGridBuilt = false;
  /// Rigid sets held still: the static samples (slot, sample) their
  /// samples cover, in index order, at the pose and static index they were
  /// found for (hideCoveredStaticSamples). A still body covers the same
  /// samples step after step; only whether fluid touches them is tested
  /// again. Derived: a restored slot comes without it.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> cover;
  Vec3 coverTranslation = Vec3::Zero();
  Quat coverRotation = Quat::Identity();
  std::uint64_t coverEpoch = 0;  ///< the StaticSampleIndex::epoch it is for; 0: none
};

/// The static sets' samples in cells, for finding those near a rigid set:
/// entries (slot, sample) sorted by cell, rebuilt when the static sets change.
struct StaticSampleIndex {
  bool stale = true;
  bool marked = false;      ///< some static sample was hidden in the last step
  std::uint64_t epoch = 0;  ///< counts the builds (BoundarySlot::coverEpoch)
  Real cell = 0;            ///< m
  Vec3 origin = Vec3::Zero();
  int dims[3] = {0, 0, 0};
  std::vector<std::uint32_t> start;  ///< per cell (x fastest), one past the end
  std::vector<std::pair<std::uint32_t, std::uint32_t>> entries;
};

/// Adds a set in the lowest free slot: a rigid set's volumes are computed
/// here in its own frame; a static set marks the static volumes stale.
BoundaryId addBoundarySet(WorldState& s, const BoundaryDef& def, KernelType kernel, Real support);
/// Removes a set; false if `id` is stale.
bool removeBoundarySet(WorldState& s, BoundaryId id);
/// Sets a rigid set's pose and velocities; false if stale or static.
bool setBoundaryRigidState(WorldState& s, BoundaryId id, const RigidState& state);

/// Recomputes the Akinci volumes of all static sets together: they are one
/// solid as far as the fluid can tell.
void updateStaticVolumes(WorldState& s, KernelType kernel, Real support, const Parallel& par);

/// World bounds of a set from its local bounds' eight corners.
[[nodiscard]] Aabb worldBounds(const BoundarySlot& set);
[[nodiscard]] bool overlaps(const Aabb& a, const Aabb& b);

/// Contact distance between boundaries, in particle radii: a static sample
/// closer than this to a sample of a rigid set is covered by it. Two solids
/// whose surfaces touch have their first sample layers (r inside each
/// surface) 2r apart; closer than 2.5 r, no fluid particle (2r across) fits
/// between the surfaces, and a sample behind or inside the other solid is
/// closer still.
inline constexpr Real kContactDistanceRadii = Real(2.5);
/// A fluid particle closer than this (particle radii) to a covered sample
/// touches the wall there (within 1.5 r of a face whose first layer lies r
/// inside it), and the sample stays.
inline constexpr Real kTouchDistanceRadii = Real(2.5);

/// Marks, in each static set's `hidden`, the samples that a rigid set held
/// still (zero velocities, no strong-coupling response: a static body, a
/// kinematic one at rest) reaching `reach` covers: within
/// kContactDistanceRadii · `particleRadius` (m) of one of its samples at its
/// pose for this step, and no fluid particle within kTouchDistanceRadii ·
/// `particleRadius` (s.fluidGrid, built for this step). These are a
/// container's samples under, against or inside the body: the fluid that
/// reaches them meets the body's surface, not the wall's. The body's own
/// samples stand for that surface; the wall's, left in, doubled the solid's
/// mass there and took the load that belongs to the body (a static box
/// closing a tank's end over its full width felt 0.87 of the hydrostatic
/// load, its centre of pressure 5% high: the side walls and the floor behind
/// and under it took the rest). A body that moves is left out: under a
/// landing body fluid may still be squeezed out of the gap. Serial; the
/// marks do not depend on the order of the sets.
void hideCoveredStaticSamples(WorldState& s, Real particleRadius, const Aabb& reach);

/// Moves the samples of every set that reaches `reach` (the fluid's bounds
/// grown by the support) and gathers them into s.bx, s.bv, s.bpsi
/// (Ψ_b = ρ0 V_b, the mass of fluid a sample stands for: Akinci et al.
/// 2012, with V_b of eq. 4) and s.bset; marks those sets
/// active, sets their `immovable`, and clears every set's load. A set farther away is left out
/// entirely: its samples are neither moved nor searched. Of an active set,
/// only the samples that a fluid particle may reach are gathered: those
/// within `reach` in a cell of s.fluidGrid (built for this step) marked in `nearFluid`
/// (UniformGrid::markNeighborhoods). The others could be no particle's
/// neighbour: leaving them out changes no neighbour list, and a container's
/// samples far from the water cost nothing. Static samples covered by a
/// rigid set (hideCoveredStaticSamples, run here first with
/// `particleRadius`, m) are left out too.
void gatherBoundarySamples(WorldState& s, Real restDensity, Real particleRadius, const Aabb& reach,
                           const std::vector<std::uint8_t>& nearFluid, const Parallel& par);

}  // namespace flotsam
