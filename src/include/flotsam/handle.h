#pragma once
/// @file handle.h
/// Value handles to objects a Flotsam world owns: a 1-based slot index and
/// the slot's generation, null when the index is zero. Removing an object
/// bumps nothing until its slot is reused, when the generation goes up by
/// one: a handle kept past removal is stale, and every call refuses it
/// (returns false, nullopt or empty) instead of reaching the new occupant.

#include <cstdint>

namespace flotsam {

/// A handle; `Tag` only keeps handles of different kinds apart.
template <class Tag>
struct Handle {
  std::uint32_t index = 0;       ///< 1-based slot, 0 = null
  std::uint32_t generation = 0;  ///< the slot's generation when the handle was made
  [[nodiscard]] bool isNull() const { return index == 0; }
  friend bool operator==(Handle, Handle) = default;
};

}  // namespace flotsam
