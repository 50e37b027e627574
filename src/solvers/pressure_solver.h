#pragma once
// Private to the fluid core: the interface every pressure solver implements,
// and the registry that maps a scene's solver name to one.
#include "parallel.h"

#include <flotsam/fluid_world.h>

#include <memory>
#include <string_view>
#include <vector>

namespace flotsam {

/// A pressure solver adds the pressure acceleration to WorldState::a, given
/// densities, neighbour lists and the non-pressure accelerations already in a,
/// and records per fluid–boundary pair the part it caused when loads are
/// reported (WorldState::boundaryPairAccel).
class PressureSolver {
 public:
  virtual ~PressureSolver() = default;
  /// Called once before the first step with the world fully populated.
  virtual void initialize(FluidWorld& world, WorldState& s) = 0;
  /// Adds pressure accelerations for a step of `dt`; returns iterations taken.
  virtual int solve(FluidWorld& world, WorldState& s, double dt, int maxIterations,
                    const Parallel& par) = 0;
  /// Upper bound on dt from the solver (e.g. the speed of sound), s.
  [[nodiscard]] virtual double maxTimeStep(const FluidWorld& world) const = 0;
  /// Whether the last solve reached its tolerance.
  [[nodiscard]] virtual bool converged() const { return true; }
  /// Of the last solve's iterations, those spent on the divergence (0 for
  /// a solver without a divergence solve).
  [[nodiscard]] virtual int divergenceIterations() const { return 0; }
  /// Appends the solver's own arrays (FluidWorld::memory).
  virtual void addMemory(std::vector<MemoryItem>& out) const { (void)out; }
};

/// The registry: a solver by its scene name, or nullptr for an unknown name.
[[nodiscard]] std::unique_ptr<PressureSolver> makePressureSolver(std::string_view name);

}  // namespace flotsam
