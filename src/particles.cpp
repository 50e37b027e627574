// Adding and removing fluid particles: the one place each, so that every
// per-particle array of WorldState changes size together.
#include "invariants.h"
#include "world_state.h"

namespace flotsam {

std::size_t appendFluidParticles(WorldState& s, std::span<const Vec3> x, std::span<const Vec3> v,
                                 Real restDensity) {
  const std::size_t first = s.x.size();
  const std::size_t n = x.size();
  FLOTSAM_ASSERT(std::uint64_t(s.nextId) + n <= std::uint64_t(UINT32_MAX),
                 "particle ids exhausted");
  s.x.insert(s.x.end(), x.begin(), x.end());
  for (std::size_t i = 0; i < n; ++i) s.v.push_back(i < v.size() ? v[i] : Vec3::Zero());
  s.a.resize(first + n, Vec3::Zero());
  s.rho.resize(first + n, restDensity);
  s.p.resize(first + n, 0);
  s.scratch0.resize(first + n, 0);
  s.scratch1.resize(first + n, 0);
  // The volumes follow with the next densities; sized now, so that a world
  // saved between an emission and its next step holds arrays of one length.
  if (!s.volume.empty()) s.volume.resize(first + n, 0);
  // New particles are awake, their rest timers starting where they are.
  s.asleep.resize(first + n, 0);
  s.restTime.resize(first + n, 0);
  s.sleepDensity.resize(first + n, 0);
  s.restPressure.resize(first + n, 0);
  s.restAnchor.insert(s.restAnchor.end(), x.begin(), x.end());
  if (s.spinning) s.omega.resize(first + n, Vec3::Zero());  // new fluid does not spin
  if (s.averagingPressure) {
    // Its average starts with its first step.
    s.pressureSum.resize(first + n, 0);
    s.pressureTime.resize(first + n, 0);
  }
  s.awakeCount += n;
  for (std::size_t i = 0; i < n; ++i) s.id.push_back(s.nextId + std::uint32_t(i));
  s.nextId += std::uint32_t(n);
  return first;
}

std::size_t removeFluidParticles(WorldState& s, std::span<const std::uint8_t> remove) {
  const std::size_t n = s.x.size();
  FLOTSAM_ASSERT(remove.size() == n, "one flag per particle");
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (remove[i]) continue;
    if (kept != i) {
      s.x[kept] = s.x[i];
      s.v[kept] = s.v[i];
      s.rho[kept] = s.rho[i];
      s.p[kept] = s.p[i];
      s.id[kept] = s.id[i];
      s.scratch0[kept] = s.scratch0[i];
      s.scratch1[kept] = s.scratch1[i];
      s.asleep[kept] = s.asleep[i];
      s.restTime[kept] = s.restTime[i];
      s.sleepDensity[kept] = s.sleepDensity[i];
      s.restPressure[kept] = s.restPressure[i];
      s.restAnchor[kept] = s.restAnchor[i];
      if (s.spinning) s.omega[kept] = s.omega[i];
      if (s.averagingPressure) {
        s.pressureSum[kept] = s.pressureSum[i];
        s.pressureTime[kept] = s.pressureTime[i];
      }
      if (s.a.size() == n) s.a[kept] = s.a[i];
      if (s.volume.size() == n) s.volume[kept] = s.volume[i];
    }
    ++kept;
  }
  // a and volume are rewritten by the next step; they only keep the size.
  for (auto* arr : {&s.x, &s.v, &s.a}) arr->resize(std::min(arr->size(), kept));
  for (auto* arr : {&s.rho, &s.p, &s.scratch0, &s.scratch1, &s.volume})
    arr->resize(std::min(arr->size(), kept));
  s.id.resize(kept);
  s.asleep.resize(kept);
  s.restTime.resize(kept);
  s.sleepDensity.resize(kept);
  s.restPressure.resize(kept);
  s.restAnchor.resize(kept);
  if (s.spinning) s.omega.resize(kept);
  if (s.averagingPressure) {
    s.pressureSum.resize(kept);
    s.pressureTime.resize(kept);
  }
  std::size_t awake = 0;
  for (std::uint8_t a : s.asleep) awake += a ? 0 : 1;
  s.awakeCount = awake;
  return n - kept;
}

}  // namespace flotsam
