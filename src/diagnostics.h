#pragma once
// Private to the fluid core: a step's figures (density error, energy,
// escapes, non-finite values) and the state hash.
#include "parallel.h"

#include <flotsam/fluid_world.h>

#include <cstddef>
#include <cstdint>

namespace flotsam {

struct WorldState;

/// diagnose()'s partial sums over one fixed block of particles.
struct DiagnosticBlock {
  double sumErr = 0, maxErr = 0, ke = 0, v2max = 0;
  bool finite = true;
  std::size_t escaped = 0;
};

/// Fills stats' density errors, speed, energy, escapes and the
/// non-finite and escaped flags. Partial sums over fixed blocks of particles,
/// added in block order: in parallel, and the same bits whatever the thread
/// count. `mass` is a fluid particle's, kg.
void diagnose(WorldState& s, const FluidDef& def, Real mass, StepStats& stats, const Parallel& par);

/// FNV-1a over the bit patterns of positions, then velocities, in slot order.
[[nodiscard]] std::uint64_t hashState(const WorldState& s);

}  // namespace flotsam
