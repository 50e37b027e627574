#pragma once
// A hash grid of points for welding and for thinning samples (internal to
// the coupling). Cells are keyed by their integer coordinates themselves,
// floor(x / cell) per axis, not by a hash of them: the hash only picks a
// slot and the full key is compared, so two cells never merge (a keyed hash
// of rounded coordinates once collided for sign-swapped points in
// shape_sampling.cpp and dropped distinct samples).
//
// Open addressing with linear probing and the points of a cell in a linked
// list through one array: a sampler makes 27 lookups per candidate, and
// std::unordered_map's node per cell is several times slower at that.

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace flotsam::coupling::detail {

struct CellKey {
  std::int64_t x = 0, y = 0, z = 0;
  friend bool operator==(const CellKey&, const CellKey&) = default;
};

class PointHashGrid {
 public:
  // cell > 0 (m): queries see every point within `cell` of them.
  explicit PointHashGrid(double cell) : m_inv(1.0 / cell) { rehash(1024); }

  [[nodiscard]] CellKey keyOf(const Eigen::Vector3d& p) const {
    return {quantise(p.x()), quantise(p.y()), quantise(p.z())};
  }

  // Adds point `id` (any number; ids need not be dense, but the list array
  // grows to the largest id).
  void insert(const Eigen::Vector3d& p, std::uint32_t id) {
    if (2 * (m_used + 1) > m_slots.size()) rehash(2 * m_slots.size());
    const CellKey key = keyOf(p);
    std::size_t s = find(key);
    if (m_slots[s].head == kNone) {
      m_slots[s].key = key;
      ++m_used;
    }
    if (m_next.size() <= id) m_next.resize(std::max<std::size_t>(id + 1, 2 * m_next.size()), kNone);
    m_next[id] = m_slots[s].head;
    m_slots[s].head = id;
  }

  // Calls f(id) for every point in the 27 cells around p's cell (newest
  // first within a cell); f returns false to stop. Returns false if stopped.
  template <class F>
  bool forEachNear(const Eigen::Vector3d& p, F&& f) const {
    const CellKey c = keyOf(p);
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const Slot& slot = m_slots[find({c.x + dx, c.y + dy, c.z + dz})];
          for (std::uint32_t id = slot.head; id != kNone; id = m_next[id])
            if (!f(id)) return false;
        }
    return true;
  }

 private:
  static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  struct Slot {
    CellKey key;
    std::uint32_t head = kNone;  // kNone: an empty slot
  };

  static std::uint64_t hashOf(const CellKey& k) {
    // Any mixing works: equality decides.
    std::uint64_t h = std::uint64_t(k.x) * 0x9e3779b97f4a7c15ull;
    h ^= std::uint64_t(k.y) * 0xc2b2ae3d27d4eb4full + (h << 6) + (h >> 2);
    h ^= std::uint64_t(k.z) * 0x165667b19e3779f9ull + (h << 6) + (h >> 2);
    return h ^ (h >> 29);
  }

  // The slot holding `key`, or the empty slot where it would go.
  [[nodiscard]] std::size_t find(const CellKey& key) const {
    const std::size_t mask = m_slots.size() - 1;
    std::size_t s = std::size_t(hashOf(key)) & mask;
    while (m_slots[s].head != kNone && !(m_slots[s].key == key)) s = (s + 1) & mask;
    return s;
  }

  void rehash(std::size_t size) {
    std::vector<Slot> old;
    old.swap(m_slots);
    m_slots.assign(size, Slot{});
    for (const Slot& s : old)
      if (s.head != kNone) m_slots[find(s.key)] = s;
  }

  // Clamped so that a far point cannot overflow the key (the neighbour
  // offsets ±1 stay representable).
  [[nodiscard]] std::int64_t quantise(double v) const {
    const double q = std::floor(v * m_inv);
    constexpr double kLimit = 4.0e18;
    return std::int64_t(std::clamp(q, -kLimit, kLimit));
  }

  double m_inv;
  std::vector<Slot> m_slots;  // power-of-two size, at most half full
  std::size_t m_used = 0;
  std::vector<std::uint32_t> m_next;  // per point id: the next point of its cell
};

}  // namespace flotsam::coupling::detail
