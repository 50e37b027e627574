#pragma once
// Private to Flotsam's libraries: the slots behind a Handle (handle.h), with
// the one rule for reusing them and the one validity check. `Slot` is
// default-constructible with `bool alive` and `std::uint32_t generation`.

#include <flotsam/handle.h>

#include "invariants.h"

#include <algorithm>
#include <cstdint>
#include <functional>
#include <vector>

namespace flotsam {

template <class Slot>
class SlotPool {
 public:
  /// Takes the lowest free slot (or a new one at the end), resets it to
  /// Slot{} with `alive` set and its generation bumped, and returns its
  /// 0-based index. The free slots are a min-heap: a scan for one made
  /// adding n objects cost n².
  std::uint32_t acquire() {
    std::uint32_t index = std::uint32_t(m_slots.size());
    if (!m_free.empty()) {
      std::pop_heap(m_free.begin(), m_free.end(), std::greater<>());
      index = m_free.back();
      m_free.pop_back();
    } else {
      m_slots.emplace_back();
    }
    Slot& slot = m_slots[index];
    const std::uint32_t generation = slot.generation + 1;
    slot = Slot{};
    slot.alive = true;
    slot.generation = generation;
    return index;
  }

  /// Frees the live slot `index`: reset to Slot{}, generation kept.
  void release(std::uint32_t index) {
    FLOTSAM_ASSERT(index < m_slots.size() && m_slots[index].alive,
                   "releasing a slot that is not live");
    const std::uint32_t generation = m_slots[index].generation;
    m_slots[index] = Slot{};
    m_slots[index].generation = generation;
    m_free.push_back(index);
    std::push_heap(m_free.begin(), m_free.end(), std::greater<>());
  }

  /// The handle of live slot `index`.
  template <class Tag>
  [[nodiscard]] Handle<Tag> handleOf(std::uint32_t index) const {
    return {index + 1, m_slots[index].generation};
  }

  /// The live slot `h` names; nullptr when `h` is null, out of range or stale.
  template <class Tag>
  [[nodiscard]] Slot* find(Handle<Tag> h) {
    if (h.isNull() || h.index > m_slots.size()) return nullptr;
    Slot& slot = m_slots[h.index - 1];
    return slot.alive && slot.generation == h.generation ? &slot : nullptr;
  }
  template <class Tag>
  [[nodiscard]] const Slot* find(Handle<Tag> h) const {
    return const_cast<SlotPool*>(this)->find(h);
  }

  // The slots, live or free, by 0-based index.
  [[nodiscard]] std::size_t size() const { return m_slots.size(); }
  [[nodiscard]] Slot& operator[](std::size_t i) { return m_slots[i]; }
  [[nodiscard]] const Slot& operator[](std::size_t i) const { return m_slots[i]; }
  [[nodiscard]] auto begin() { return m_slots.begin(); }
  [[nodiscard]] auto end() { return m_slots.end(); }
  [[nodiscard]] auto begin() const { return m_slots.begin(); }
  [[nodiscard]] auto end() const { return m_slots.end(); }

 private:
  std::vector<Slot> m_slots;
  std::vector<std::uint32_t> m_free;  ///< a min-heap of free indices
};

}  // namespace flotsam
