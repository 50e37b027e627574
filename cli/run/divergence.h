#pragma once
// Private to flotsam::scene: how a run tells that it went wrong (runner.h,
// "Divergence"), and the messages that say what to change.

#include <flotsam/cli/scene.h>
#include <flotsam/coupling/body_watch.h>
#include <flotsam/fluid_world.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace flotsam::cli {

class SceneBodies;

/// The step flags that end a run as diverged.
inline constexpr std::uint32_t kDivergenceFlags = kStepNonFinite | kStepEscaped | kStepDtCollapsed;

/// What went wrong in a step flagged with `flags`, and which setting to change.
[[nodiscard]] std::string divergenceReason(std::uint32_t flags, const StepStats& stats,
                                           const FluidWorld& world, const Scene& scene);

/// The bounds a body keeps in this scene until something goes wrong, and
/// what they were made of, for the messages.
struct BodyWatch {
  coupling::BodyLimits limits;
  std::vector<Real> reach;  // per body, m
  double size = 0;          // m, the scene box's largest side
  double fallSpeed = 0;     // m/s, across the domain's height
  double initialSpeed = 0;  // m/s, the fastest body centre or rim at the start
};

/// The bounds of the scene's bodies as they are at the start (runner.h,
/// "Divergence"): the domain, kBodyDomainMargin times its largest side
/// beyond the container, blocks and bodies, and the speed bound.
[[nodiscard]] BodyWatch watchBodies(const Scene& scene, const SceneBodies& bodies);

/// The first body in trouble and what is wrong with it, or nothing.
[[nodiscard]] std::optional<std::string> bodyTrouble(const BodyWatch& watch,
                                                     const SceneBodies& bodies);

/// "SIGINT", "SIGTERM" or "a signal".
[[nodiscard]] const char* signalName(int signal);

}  // namespace flotsam::cli
