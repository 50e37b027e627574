#pragma once
// Private to the fluid core: particle sleeping (FluidDef::sleep), the
// inactive particles of time-adaptive SPH (Goswami & Pajarola 2011, "Time
// adaptive approximate SPH", VRIPHYS) with the sleep rules of rigid-body
// engines (a speed threshold held for a time window, as Box2D's
// b2_timeToSleep and Jolt's mTimeBeforeSleep, 0.5 s; waking by contact).
#include "parallel.h"

#include <flotsam/fluid_world.h>

#include <cstddef>

namespace flotsam {

struct WorldState;

/// The thresholds of a world's sleeping, derived from its settings.
struct SleepRule {
  Real speed = 0;             ///< m/s: slower than this counts as at rest
  Real drift = 0;             ///< m: farther than this from its anchor is not at rest
  Real acceleration = 0;      ///< m/s²: a particle accelerated harder is not at rest
  Real compression = 0;       ///< fraction of ρ0: more compressed is still being solved
  Real compressionDrift = 0;  ///< kg/m³: a sleeper compressed this much more wakes
  Real rarefactionDrift = 0;  ///< kg/m³: a sleeper rarefied this much wakes
  Real wakeSpeed = 0;         ///< m/s: an awake neighbour faster than this wakes a sleeper
  Real window = 0;            ///< s: how long a particle must have been at rest
  Real resleepWindow = 0;     ///< s: how long a woken sleeper must be at rest again
  Real pressureAverage = 0;   ///< s: the time a sleeper's frozen pressure is averaged over
};
[[nodiscard]] SleepRule sleepRule(const FluidDef& def);

/// At the start of a step, after the densities: wakes the sleepers that
/// something reached, then puts to sleep the particles at rest whose
/// neighbours are all at rest or asleep (both passes decide from the state
/// before them, so the result is the same whatever the thread count), and
/// sets s.awakeCount and s.awakeCosts. Needs s.asleep etc. sized.
void updateSleep(WorldState& s, const SleepRule& rule, const Parallel& par);

/// After the step: advances the rest timers of the awake particles by dt
/// (or resets them), from their velocity and acceleration of the step, and
/// the average of their pressure they would fall asleep with.
void advanceRestTimers(WorldState& s, const SleepRule& rule, Real restDensity, double dt,
                       const Parallel& par);

/// True when particle i sleeps (never with sleeping off: the array is zeros).
inline bool isAsleep(const std::vector<std::uint8_t>& asleep, std::size_t i) {
  return asleep[i] != 0;
}

}  // namespace flotsam
