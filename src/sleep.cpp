// Particle sleeping (FluidDef::sleep; sleep.h).
//
// What puts a particle to sleep: it has been at rest for the window (speed
// under the threshold, staying near where the window began, acceleration
// small, compression within the solver's reach), all its fluid neighbours are at rest or asleep (a particle at the
// edge of moving fluid stays awake, as a body touching an awake body does
// in Box2D's islands), and no sample of a moving set lies within its
// support: a body rests on the pressure of the particles around it, which
// must be solved, not frozen, or its load would miss them. A set at rest
// as a wall is (BoundarySlot::immovable: static, or rigid with zero
// velocities, no response to the fluid and its samples where they were: a
// mass-0 body held in the water) is a wall here: the water around it may
// sleep, as the water along the tank's walls does, unless the set's load is
// reported (BoundaryDef::reportLoad, as every body of the coupling's is): a
// sleeper's frozen pressure keeps the noise of its last 0.05 s awake, which
// a solved particle's averages away, and a tall block held at 5° in a pool
// falling asleep felt 3.2 times its hydrostatic torque after 3 s (1.1–1.25
// times with every particle solved).
//
// What wakes it, checked every step before the solve:
//   - an awake fluid neighbour moving faster than the rest speed (a wave
//     front or a splash; see kWakeSpeedFactor): the wake crosses one
//     support, 4r, per step, while under the CFL step nothing moves more
//     than cfl · 2r < 4r, so no moving fluid outruns it;
//   - a moving set's sample within the support (a body arriving, or one
//     at rest starting to move, given a velocity or a new pose): under the
//     CFL step a body moves at most cfl · 2r a step, so the particle wakes
//     before the body's samples are within 2r of it;
//   - its density leaving a band around the density it fell asleep with
//     (see kWakeCompressionFactor): an awake neighbour pressing on it below
//     the speed threshold (which the first rule misses: a slow squeeze over
//     many steps), a wall added or removed next to it, a particle written
//     into its neighbourhood. The frozen pressure belongs to that density;
//   - a non-zero velocity written to it between steps.
// A sleeper keeps its pressure averaged over its last kPressureAverage s
// awake, so that awake fluid on top of sleeping fluid is held up as before.
// Not the pressure of its last step: DFSPH's pressure swings from step to
// step, and a sleeper frozen with one step's swing pushes its awake
// neighbours too hard or too little; they press into it or leave it, and
// its density band wakes it (a settled 2,048-particle lake stayed 68% awake
// after 12 s so; with the average 13%).
//
// A sleeper woken by something it meets falls asleep again after
// kResleepWindow at rest, not a whole window: it has shown it was at rest,
// and what woke it is tested again every step (a neighbour still fast, a
// density still off, a body still near keep it awake; moving resets the
// timer). With a whole window the edge of a sleeping region, whose
// sleepers the jiggle of awake water next to them wakes now and then,
// stayed awake for good.
#include "sleep.h"

#include "world_state.h"

#include <algorithm>
#include <cmath>

namespace flotsam {

namespace {
// Fraction of the reference speed √(2 |g| 2r) below which a particle may
// be at rest: at r = 10 mm, 31 mm/s. A settled DFSPH tank is not still: its
// particles jiggle at 0.5–3% of that speed (a 0.2 m deep tank at r = 10 mm,
// after 1 to 4 s: median 3–10 mm/s, 99th percentile 10–30 mm/s), with an
// amplitude under 0.1 r. A speed threshold under the jiggle never lets the
// tank sleep; so, as Jolt's sleep test spheres, the particle must also stay
// within kSleepDriftRadii r of where its timer started: that tells the
// jiggle of water at rest from a slow current. (Within r/4, 0.15–0.45% of
// the settled tank's particles left it in every step, and hardly any
// neighbourhood of ~30 particles came to rest together.)
constexpr Real kSleepSpeedFraction = Real(0.05);
constexpr Real kSleepDriftRadii = Real(0.5);
constexpr Real kMinReferenceSpeed = Real(0.1);  // m/s, without gravity
// Acceleration of a particle at rest, in units of |g|: the pressure of
// settled DFSPH water jitters, and |a| passes |g| for 1–2% of its particles
// in a step (3 |g|: none in the settled tank). The window on speed and
// place already bounds the mean acceleration; this only refuses a particle
// being kicked at the moment it would fall asleep.
constexpr Real kSleepAccelerationFactor = 3;
constexpr Real kMinSleepAcceleration = 1;  // m/s², without gravity
// Compression allowed to a particle at rest, in units of maxDensityError.
constexpr Real kSleepCompressionFactor = 10;
constexpr Real kSleepWindow = Real(0.5);  // s
// The time over which the pressure a particle falls asleep with is
// averaged (an exponential average, restarted with the rest timer), and
// the time at rest after which a woken sleeper falls asleep again: each
// about ten steps of 5 ms (see the file's head).
constexpr Real kPressureAverage = Real(0.05);  // s
constexpr Real kResleepWindow = Real(0.05);    // s
// A sleeper wakes when an awake neighbour moves faster than this many
// times the sleep speed (once, no hysteresis: a wave running into sleeping
// water moves it slower than the jiggle's tail; with twice the sleep speed
// the water ahead of a towed boat slept through its waves, and a probe
// behind it read a wave 27% lower than with every particle solved), or
// when its density leaves a band around its density when it fell asleep:
// compressed by more than kWakeCompressionFactor maxDensityError ρ0 (it no
// longer pushes back as hard as it should: awake fluid would sink into
// it), or rarefied by more than kWakeRarefactionFactor of it (its frozen
// pressure pushes on fluid that is leaving). The compression band is the
// solver's own tolerance: a sleeper is never compressed by more than the
// solve would leave on it. Three times the tolerance let the sleepers of a
// settled tank hold 1.2–1.6 times the tolerance's compression on average
// (the tank's mean then passed the tolerance); with frozen pressures of one
// step, not averaged, a band of the tolerance woke the sleepers as fast as
// they fell asleep (bench/results/2core-x86_64/NOTES.md).
constexpr Real kWakeSpeedFactor = 1;
constexpr Real kWakeCompressionFactor = 1;
constexpr Real kWakeRarefactionFactor = 10;
}  // namespace

SleepRule sleepRule(const FluidDef& def) {
  const Real g = def.gravity.norm();
  SleepRule rule;
  const Real reference = std::max(kMinReferenceSpeed, std::sqrt(2 * g * 2 * def.particleRadius));
  rule.speed = kSleepSpeedFraction * reference;
  rule.drift = kSleepDriftRadii * def.particleRadius;
  rule.acceleration = std::max(kMinSleepAcceleration, kSleepAccelerationFactor * g);
  rule.compression = kSleepCompressionFactor * def.maxDensityError;
  rule.compressionDrift = kWakeCompressionFactor * def.maxDensityError * def.restDensity;
  rule.rarefactionDrift = kWakeRarefactionFactor * def.maxDensityError * def.restDensity;
  rule.wakeSpeed = kWakeSpeedFactor * rule.speed;
  rule.window = kSleepWindow;
  rule.resleepWindow = kResleepWindow;
  rule.pressureAverage = kPressureAverage;
  return rule;
}

void updateSleep(WorldState& s, const SleepRule& rule, const Parallel& par) {
  const std::size_t n = s.x.size();
  s.sleepChange.assign(n, 0);
  const Real speed2 = rule.wakeSpeed * rule.wakeSpeed;
  // A sample of a set that is not at rest as a wall is
  // (BoundarySlot::immovable), or whose load is reported.
  auto nearMoving = [&](std::size_t i) {
    for (std::uint32_t k = s.boundaryNbrs.begin[i]; k < s.boundaryNbrs.end[i]; ++k) {
      const BoundarySlot& set = s.sets[s.bset[s.boundaryNbrs.indices[k]]];
      if (!set.immovable || set.reportLoad) return true;
    }
    return false;
  };
  // Wake: decided from the state before the pass, applied after it.
  par.forEach(n, [&](std::size_t i) {
    if (!s.asleep[i]) return;
    const Real change = s.rho[i] - s.sleepDensity[i];
    bool wake = s.v[i] != Vec3::Zero() ||
                !(change <= rule.compressionDrift && -change <= rule.rarefactionDrift);
    for (std::uint32_t k = s.fluidNbrs.begin[i]; k < s.fluidNbrs.end[i] && !wake; ++k) {
      const std::uint32_t j = s.fluidNbrs.indices[k];
      wake = !s.asleep[j] && s.v[j].squaredNorm() > speed2;
    }
    s.sleepChange[i] = wake || nearMoving(i);
  });
  par.forEach(n, [&](std::size_t i) {
    if (!s.sleepChange[i]) return;
    s.asleep[i] = 0;
    s.restTime[i] = rule.window - rule.resleepWindow;
    s.restAnchor[i] = s.x[i];
    s.sleepChange[i] = 0;
  });
  // Sleep: at rest for the window, every neighbour at rest or asleep.
  par.forEach(n, [&](std::size_t i) {
    if (s.asleep[i] || !(s.restTime[i] >= rule.window)) return;
    bool still = true;
    for (std::uint32_t k = s.fluidNbrs.begin[i]; k < s.fluidNbrs.end[i] && still; ++k) {
      const std::uint32_t j = s.fluidNbrs.indices[k];
      still = s.asleep[j] || s.restTime[j] >= rule.window;
    }
    s.sleepChange[i] = still && !nearMoving(i);
  });
  par.forEach(n, [&](std::size_t i) {
    if (!s.sleepChange[i]) return;
    s.asleep[i] = 1;
    s.v[i] = Vec3::Zero();
    s.a[i] = Vec3::Zero();
    s.sleepDensity[i] = s.rho[i];
    // Its averaged pressure stays (DFSPH keeps its density pressure in
    // scratch0 and its divergence impulse in scratch1; WCSPH's follows its
    // density).
    s.scratch0[i] = s.restPressure[i];
    s.scratch1[i] = 0;
  });
  // The awake count and the cost of the solvers' loops (serial: a count).
  constexpr std::uint64_t kParticleCost = 8;
  s.awakeCosts.resize(n + 1);
  s.awakeCosts[0] = 0;
  std::size_t awake = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool on = !s.asleep[i];
    awake += on ? 1 : 0;
    s.awakeCosts[i + 1] =
        s.awakeCosts[i] + (on ? kParticleCost + (s.fluidNbrs.end[i] - s.fluidNbrs.begin[i]) : 1);
  }
  s.awakeCount = awake;
}

void advanceRestTimers(WorldState& s, const SleepRule& rule, Real restDensity, double dt,
                       const Parallel& par) {
  const Real speed2 = rule.speed * rule.speed;
  const Real accel2 = rule.acceleration * rule.acceleration;
  const Real maxDensity = restDensity * (1 + rule.compression);
  const Real drift2 = rule.drift * rule.drift;
  const Real weight = Real(std::min(1.0, dt / double(rule.pressureAverage)));
  par.forEach(s.x.size(), [&](std::size_t i) {
    if (s.asleep[i]) return;
    // The average restarts with the timer (a particle just woken keeps
    // averaging from the pressure it slept with).
    s.restPressure[i] =
        s.restTime[i] > 0 ? s.restPressure[i] + weight * (s.p[i] - s.restPressure[i]) : s.p[i];
    const bool rest = s.v[i].squaredNorm() < speed2 && s.a[i].squaredNorm() < accel2 &&
                      s.rho[i] <= maxDensity && (s.x[i] - s.restAnchor[i]).squaredNorm() < drift2;
    if (rest) {
      s.restTime[i] += Real(dt);
    } else {
      s.restTime[i] = 0;
      s.restAnchor[i] = s.x[i];
    }
  });
}

}  // namespace flotsam
