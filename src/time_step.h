#pragma once
// Private to the fluid core: the time-step rule and the WCSPH stiffness.

#include <flotsam/fluid_world.h>

#include <limits>
#include <optional>

namespace flotsam {

struct WorldState;

// Steps whose adaptive size falls below this fraction of healthyTimeStep are
// taken as a blow-up: particles a million times faster than expected.
constexpr double kCollapsedDtFraction = 1e-6;

/// The step a healthy fluid takes, s: the least of dt_max, the CFL bound at
/// the expected speed (√κ / 10, see deriveStiffness) and the viscous bound.
/// Not dt_max alone: dt_max = 1e30 s ("no cap") made every step a collapse.
[[nodiscard]] double healthyTimeStep(const FluidDef& def, Real stiffness);

/// The next step's size, s: fixed_dt if set, else the least of dt_max, the
/// CFL bound cfl·2r/v for the fastest fluid particle and for the fastest
/// rigid set near the fluid, `solverBound` (the pressure solver's, e.g. the
/// speed of sound), and the viscous bound 0.1 h²/ν. `stretchCfl` > 0
/// replaces cfl in the CFL bounds and lifts dt_max (StepContext::stretchCfl).
[[nodiscard]] double chooseTimeStep(const FluidDef& def, const WorldState& s, double solverBound,
                                    double stretchCfl = 0);

/// Where the fluid's fall leaves everything behind: the unit vector along
/// gravity, and the level along it (down·x) past which a particle is
/// farther than `reach` beyond every boundary set's bounds. `past` is
/// infinite without gravity or without boundary sets.
struct FallLevel {
  Vec3 down = Vec3::Zero();
  Real past = std::numeric_limits<Real>::infinity();
};
[[nodiscard]] FallLevel fallLevel(const WorldState& s, const Vec3& gravity, Real reach);

/// The largest fluid speed, m/s, of the particles that may still meet
/// something: inside `domain` (all of them without one); a particle past
/// every boundary set along `gravity` by more than `reach` while moving on
/// along it counts with its speed relative to the mean velocity of all such
/// particles (a clump falling together still needs steps for its own
/// motion). A droplet thrown out of an open tank falls on outside it, faster and
/// faster, and would otherwise shorten every step after (a tank that threw
/// one particle over its rim slowed to 0.36 ms steps in 3 s). NaN speeds
/// are skipped; diagnose() reports them.
[[nodiscard]] double maxFluidSpeed(const WorldState& s, const std::optional<Aabb>& domain,
                                   const Vec3& gravity, Real reach);

/// WCSPH stiffness κ = c², m²/s², from c = 10 × the expected maximum speed:
/// FluidDef::expectedSpeed, or √(2 |g| H + v0²) from the particles and
/// solids as they are now (FluidDef::stiffness documents H and v0).
[[nodiscard]] Real deriveStiffness(const FluidDef& def, const WorldState& s);

}  // namespace flotsam
