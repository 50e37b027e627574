// The registry of boundary sets (Akinci et al. 2012, "Versatile rigid-fluid
// coupling for incompressible SPH", ACM TOG 31(4)): slots by handle, poses,
// the sets' Akinci volumes (eq. 4, akinci2012.cpp) and gathering the
// samples near the fluid into the step's arrays.
#include "boundary_sets.h"

#include "../world_state.h"
#include "akinci2012.h"

#include <algorithm>
#include <limits>

namespace flotsam {

BoundaryId addBoundarySet(WorldState& s, const BoundaryDef& def, KernelType kernel, Real support) {
  const std::uint32_t slot = s.sets.acquire();
  BoundarySlot& set = s.sets[slot];
  set.motion = def.motion;
  set.reportLoad = def.reportLoad;
  set.adhesion = def.adhesion;
  set.local = def.localPoints;
  set.state.rotation = def.rotation.normalized();
  set.state.translation = def.translation;
  set.world.resize(set.local.size());
  const Mat3 R = set.state.rotation.toRotationMatrix();
  for (std::size_t k = 0; k < set.local.size(); ++k)
    set.world[k] = R * set.local[k] + set.state.translation;
  if (!set.local.empty()) {
    set.localBounds = {set.local[0], set.local[0]};
    for (const Vec3& p : set.local) {
      set.localBounds.lo = set.localBounds.lo.cwiseMin(p);
      set.localBounds.hi = set.localBounds.hi.cwiseMax(p);
    }
  }
  if (def.motion == BoundaryMotion::Static) {
    s.staticVolumesDirty = true;
    s.staticIndex.stale = true;
  } else if (def.localVolumes.empty())
    // On the calling thread, outside any step: a body's own samples take
    // milliseconds, and thousands of small bodies each waking threads spent
    // their set-up doing so.
    set.volume = akinciVolumes(set.local, kernel, support, Parallel());
  else
    set.volume = def.localVolumes;
  return s.sets.handleOf<BoundaryTag>(slot);
}

bool removeBoundarySet(WorldState& s, BoundaryId id) {
  BoundarySlot* set = s.sets.find(id);
  if (!set) return false;
  if (set->motion == BoundaryMotion::Static) {
    s.staticVolumesDirty = true;
    s.staticIndex.stale = true;
  }
  s.sets.release(id.index - 1);
  return true;
}

bool setBoundaryRigidState(WorldState& s, BoundaryId id, const RigidState& state) {
  BoundarySlot* set = s.sets.find(id);
  if (!set || set->motion != BoundaryMotion::Rigid) return false;
  set->state = state;
  set->state.rotation.normalize();
  return true;
}

void updateStaticVolumes(WorldState& s, KernelType kernel, Real support, const Parallel& par) {
  // A wall sample next to another wall's samples must count them, or
  // corners get too much volume.
  std::vector<Vec3> all;
  for (const BoundarySlot& set : s.sets)
    if (set.alive && set.motion == BoundaryMotion::Static)
      all.insert(all.end(), set.world.begin(), set.world.end());
  const std::vector<Real> volume = akinciVolumes(all, kernel, support, par);
  std::size_t k = 0;
  for (BoundarySlot& set : s.sets)
    if (set.alive && set.motion == BoundaryMotion::Static) {
      set.volume.assign(volume.begin() + std::ptrdiff_t(k),
                        volume.begin() + std::ptrdiff_t(k + set.world.size()));
      k += set.world.size();
    }
  s.staticVolumesDirty = false;
}

Aabb worldBounds(const BoundarySlot& set) {
  const Mat3 R = set.state.rotation.toRotationMatrix();
  Aabb world{Vec3::Constant(std::numeric_limits<Real>::max()),
             Vec3::Constant(std::numeric_limits<Real>::lowest())};
  for (int c = 0; c < 8; ++c) {
    const Vec3 corner((c & 1) ? set.localBounds.hi[0] : set.localBounds.lo[0],
                      (c & 2) ? set.localBounds.hi[1] : set.localBounds.lo[1],
                      (c & 4) ? set.localBounds.hi[2] : set.localBounds.lo[2]);
    const Vec3 p = R * corner + set.state.translation;
    world.lo = world.lo.cwiseMin(p);
    world.hi = world.hi.cwiseMax(p);
  }
  return world;
}

bool overlaps(const Aabb& a, const Aabb& b) {
  return (a.lo.array() <= b.hi.array()).all() && (a.hi.array() >= b.lo.array()).all();
}

namespace {

// Sorts every static sample into cells of `cell` (widened so that the grid
// has at most 2^21 cells) over the static samples' bounds, in slot and
// sample order within a cell.
void buildStaticIndex(WorldState& s, Real cell) {
  StaticSampleIndex& index = s.staticIndex;
  index.entries.clear();
  index.start.clear();
  index.stale = false;
  ++index.epoch;
  Aabb box{Vec3::Constant(std::numeric_limits<Real>::max()),
           Vec3::Constant(std::numeric_limits<Real>::lowest())};
  for (const BoundarySlot& set : s.sets)
    if (set.alive && set.motion == BoundaryMotion::Static)
      for (const Vec3& p : set.world) {
        box.lo = box.lo.cwiseMin(p);
        box.hi = box.hi.cwiseMax(p);
      }
  if (!(box.lo.array() <= box.hi.array()).all() || !(box.hi - box.lo).allFinite()) {
    index.dims[0] = index.dims[1] = index.dims[2] = 0;
    return;
  }
  const Vec3 extent = box.hi - box.lo;
  constexpr double kMaxCells = double(1 << 21);
  index.cell = cell;
  const auto cellsAt = [&](Real size) {
    double cells = 1;
    for (int a = 0; a < 3; ++a) cells *= std::floor(double(extent[a] / size)) + 1;
    return cells;
  };
  while (cellsAt(index.cell) > kMaxCells) index.cell *= 2;
  index.origin = box.lo;
  std::size_t count = 1;
  for (int a = 0; a < 3; ++a) {
    index.dims[a] = int(std::floor(extent[a] / index.cell)) + 1;
    count *= std::size_t(index.dims[a]);
  }
  const auto key = [&](const Vec3& p) {
    std::size_t k = 0;
    for (int a = 2; a >= 0; --a) {
      const int c =
          std::clamp(int(std::floor((p[a] - index.origin[a]) / index.cell)), 0, index.dims[a] - 1);
      k = k * std::size_t(index.dims[a]) + std::size_t(c);
    }
    return k;
  };
  index.start.assign(count + 1, 0);
  for (std::uint32_t slot = 0; slot < s.sets.size(); ++slot) {
    const BoundarySlot& set = s.sets[slot];
    if (!set.alive || set.motion != BoundaryMotion::Static) continue;
    for (const Vec3& p : set.world) ++index.start[key(p) + 1];
  }
  for (std::size_t c = 0; c < count; ++c) index.start[c + 1] += index.start[c];
  index.entries.resize(index.start[count]);
  std::vector<std::uint32_t> fill(index.start.begin(), index.start.end() - 1);
  for (std::uint32_t slot = 0; slot < s.sets.size(); ++slot) {
    const BoundarySlot& set = s.sets[slot];
    if (!set.alive || set.motion != BoundaryMotion::Static) continue;
    for (std::uint32_t k = 0; k < set.world.size(); ++k)
      index.entries[fill[key(set.world[k])]++] = {slot, k};
  }
}

}  // namespace

void hideCoveredStaticSamples(WorldState& s, Real particleRadius, const Aabb& reach) {
  StaticSampleIndex& index = s.staticIndex;
  for (BoundarySlot& set : s.sets)
    if (set.alive && set.motion == BoundaryMotion::Static) {
      if (set.hidden.size() != set.local.size())
        set.hidden.assign(set.local.size(), 0);
      else if (index.marked)
        std::fill(set.hidden.begin(), set.hidden.end(), std::uint8_t(0));
    }
  index.marked = false;
  const Real contact = kContactDistanceRadii * particleRadius;
  const Real contact2 = contact * contact;
  const Real touch = kTouchDistanceRadii * particleRadius;
  const Real touch2 = touch * touch;
  for (BoundarySlot& body : s.sets) {
    // Only a body held still: under a body that moves, fluid may still be
    // squeezed out of the gap (a landing brick), and a wall that vanished
    // under it would let it through.
    const RigidState& st = body.state;
    if (!body.alive || body.motion != BoundaryMotion::Rigid || body.local.empty() ||
        st.linearVelocity != Vec3::Zero() || st.angularVelocity != Vec3::Zero() || st.responds())
      continue;
    const Aabb box = worldBounds(body).inflated(contact);
    if (!overlaps(box, reach)) continue;
    if (index.stale) buildStaticIndex(s, contact);
    if (index.entries.empty()) return;
    if (!body.localGridBuilt) {
      body.localGrid.build(body.local, contact, body.localBounds, false);
      body.localGridBuilt = true;
    }
    int lo[3], hi[3];
    bool empty = false;
    for (int a = 0; a < 3; ++a) {
      // Clamped before the conversion: a body far from the walls has cell
      // indices no int holds.
      const double top = double(index.dims[a]);
      lo[a] =
          int(std::clamp(std::floor(double((box.lo[a] - index.origin[a]) / index.cell)), 0.0, top));
      hi[a] = int(std::clamp(std::floor(double((box.hi[a] - index.origin[a]) / index.cell)), -1.0,
                             top - 1));
      empty = empty || lo[a] > hi[a];
    }
    if (empty) continue;
    const Vec3 t = body.state.translation;
    const bool cached = body.coverEpoch == index.epoch && body.coverTranslation == t &&
                        body.coverRotation.coeffs() == body.state.rotation.coeffs();
    if (!cached) {
      // The static samples in the body's box that its samples cover, in
      // the index's order (which the hiding below keeps).
      body.cover.clear();
      const Mat3 Rt = body.state.rotation.toRotationMatrix().transpose();
      for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y) {
          const std::size_t row = (std::size_t(z) * std::size_t(index.dims[1]) + std::size_t(y)) *
                                  std::size_t(index.dims[0]);
          for (std::uint32_t e = index.start[row + std::size_t(lo[0])];
               e < index.start[row + std::size_t(hi[0]) + 1]; ++e) {
            const auto [slot, k] = index.entries[e];
            const BoundarySlot& wall = s.sets[slot];
            if (!box.contains(wall.world[k])) continue;
            const Vec3 local = Rt * (wall.world[k] - t);
            bool covered = false;
            body.localGrid.forEachCandidate(local, [&](std::uint32_t j) {
              covered = covered || (body.local[j] - local).squaredNorm() < contact2;
            });
            if (covered) body.cover.emplace_back(slot, k);
          }
        }
      body.coverEpoch = index.epoch;
      body.coverTranslation = t;
      body.coverRotation = body.state.rotation;
    }
    for (const auto& [slot, k] : body.cover) {
      BoundarySlot& wall = s.sets[slot];
      if (wall.hidden[k]) continue;  // an earlier body hid it
      // A fluid particle that touches the wall here (trapped in a gap too
      // thin for it) keeps the wall's sample: it would otherwise fall
      // through.
      bool touched = false;
      const Vec3 x = wall.world[k];
      s.fluidGrid.forEachCandidate(
          x, [&](std::uint32_t i) { touched = touched || (s.x[i] - x).squaredNorm() < touch2; });
      wall.hidden[k] = touched ? 0 : 1;
      index.marked = index.marked || !touched;
    }
  }
}

void gatherBoundarySamples(WorldState& s, Real restDensity, Real particleRadius, const Aabb& reach,
                           const std::vector<std::uint8_t>& nearFluid, const Parallel& par) {
  hideCoveredStaticSamples(s, particleRadius, reach);
  s.bx.clear();
  s.bv.clear();
  s.bpsi.clear();
  s.bset.clear();
  s.anyLoadReported = false;
  for (std::size_t slot = 0; slot < s.sets.size(); ++slot) {
    BoundarySlot& set = s.sets[slot];
    set.load = BoundaryLoad{};
    set.active = false;
    if (!set.alive || set.local.empty()) continue;
    const Mat3 R = set.state.rotation.toRotationMatrix();
    if (s.x.empty() || !overlaps(worldBounds(set), reach)) continue;
    FLOTSAM_ASSERT(set.volume.size() == set.local.size(), "a boundary set's volumes are stale");
    set.active = true;
    s.anyLoadReported = s.anyLoadReported || set.reportLoad;
    const std::size_t count = set.local.size();
    const bool rigid = set.motion == BoundaryMotion::Rigid;
    const RigidState st = set.state;
    // Moved (a rigid set's samples are all moved: boundaryPositions reports
    // them) and tested in parallel, kept in index order. A sample that
    // moved is marked 2 (kept) or 3 (not), for `immovable` below.
    s.sampleKept.resize(count);
    par.forEach(count, [&](std::size_t k) {
      std::uint8_t moved = 0;
      if (rigid) {
        const Vec3 w = R * set.local[k] + st.translation;
        moved = w != set.world[k] ? 2 : 0;
        set.world[k] = w;
      }
      const bool hidden = !rigid && !set.hidden.empty() && set.hidden[k];
      s.sampleKept[k] =
          std::uint8_t(moved | (!hidden && reach.contains(set.world[k]) &&
                                        s.fluidGrid.mayHaveNeighbors(nearFluid, set.world[k])
                                    ? 1
                                    : 0));
    });
    bool moved = rigid && (st.linearVelocity != Vec3::Zero() ||
                           st.angularVelocity != Vec3::Zero() || st.responds());
    for (std::size_t k = 0; k < count; ++k) {
      moved = moved || s.sampleKept[k] >= 2;
      if (!(s.sampleKept[k] & 1)) continue;
      const Vec3& w = set.world[k];
      s.bx.push_back(w);
      s.bv.push_back(rigid ? Vec3(st.linearVelocity + st.angularVelocity.cross(w - st.translation))
                           : Vec3::Zero());
      // Ψ_b = ρ0 V_b, the mass of the fluid a sample stands for (Akinci et al. 2012).
      s.bpsi.push_back(restDensity * set.volume[k]);
      s.bset.push_back(std::uint32_t(slot));
    }
    set.immovable = !moved;
  }
}

}  // namespace flotsam
