#pragma once
/// @file coupling_stats.h
/// What a FluidCoupling reports: the load on a body (AverageLoad), the last
/// Bullet tick (TickStats), the steps since the last report (CouplingReport)
/// and the time spent in its callbacks (CouplingTimes); fluid_coupling.h
/// includes it.

#include <flotsam/fluid_world.h>

#include <cstddef>
#include <cstdint>

namespace flotsam::coupling {

/// Force and torque of the fluid on a body, averaged over a time window.
struct AverageLoad {
  Vec3 force = Vec3::Zero();   ///< N, world frame
  Vec3 torque = Vec3::Zero();  ///< N·m about the centre of mass, world frame
};

/// What the last Bullet tick did to the fluid.
struct TickStats {
  double tick = 0;           ///< s, the tick's length (Bullet's fixedTimeStep)
  int fluidSteps = 0;        ///< fluid steps taken in the tick
  int stepsWanted = 0;       ///< steps the fluid's own step size would have taken
  int solverIterations = 0;  ///< pressure-solver iterations, summed over the steps
  double wallSeconds = 0;    ///< wall time of the pre-tick callback, s (CouplingDef::clock)
  bool budgetBound = false;  ///< the steps were stretched to meet the budget
  /// The step cap could not cover the tick even at budgetCfl: the fluid
  /// covered part of it (slowMotion).
  bool overBudget = false;
  /// The wall budget stopped the tick's steps (tickBudgetSeconds,
  /// kTickBudgetSlack): the fluid covered part of it (slowMotion).
  bool wallBound = false;
  /// The fluid covered less than the tick (overBudget or wallBound): it
  /// fell behind Bullet's time by `shortfall` (the file comment, "Slow
  /// motion"); MessageKind::FluidBehind at the first tick of each such run.
  bool slowMotion = false;
  double fluidAdvanced = 0;  ///< s the fluid advanced in the tick: `tick`, less in slow motion
  double shortfall = 0;      ///< s of the tick the fluid did not cover (dropped, not made up)
  /// s the fluid's time has fallen behind Bullet's since the coupling was
  /// made: the sum of the shortfalls (ticks lost to a diverged fluid or a
  /// missed callback are counted elsewhere: diverged(), missedTicks).
  double fluidBehind = 0;
  /// A fluid without FluidDef::domain moved kBlowUpFactor times faster than
  /// its fall (from the highest point it held to its lowest now), its start
  /// speed and its bodies allow: flagged diverged (MessageKind::FluidBlewUp).
  /// A kinematic body allows its speed; a dynamic one what the energy its
  /// start, the game and Bullet gave it makes at its height, never what the
  /// fluid gave it (a 0.001 ρ0 body the fluid threw at 50 m/s let the
  /// fluid run at 90 m/s unflagged).
  bool blewUp = false;
  std::uint64_t missedTicks =
      0;  ///< ticks so far in which the fluid did not run: callback replaced
  /// Fluid particles solved in the tick's last step (StepStats::awakeParticles;
  /// FluidDef::sleep), 0 when the tick took none.
  std::size_t awakeParticles = 0;
};

/// What the fluid did during the ticks since the last call to takeReport.
struct CouplingReport {
  std::uint64_t fluidSteps = 0;
  std::uint64_t missedTicks = 0;  ///< ticks Bullet took without the fluid (callback replaced)
  std::uint32_t flags = kStepOk;  ///< StepFlag bits seen in any step
  StepStats last;                 ///< the last fluid step's figures
  double failedAt = -1;           ///< fluid time of the first step that raised a divergence flag, s
};

/// Wall-clock time spent inside Bullet's ticks, split by who spent it.
struct CouplingTimes {
  double fluidSeconds = 0;     ///< in FluidWorld::step
  double couplingSeconds = 0;  ///< the rest of the tick callbacks: poses, loads, sub-cycling
  double watchSeconds = 0;     ///< of couplingSeconds: the watch of the bodies and the gravity
};

}  // namespace flotsam::coupling
