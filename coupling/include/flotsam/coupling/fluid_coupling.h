#pragma once
/// @file fluid_coupling.h
/// Two-way coupling of a flotsam::FluidWorld with a btDiscreteDynamicsWorld.
///
/// Contract with Bullet
/// --------------------
/// - The coupling installs Bullet's internal pre-tick and post-tick callbacks
///   (btDynamicsWorld::setInternalTickCallback). Callbacks installed before
///   the coupling was created keep running, chained after ours; install yours
///   first (one installed later replaces the coupling's). The world's user
///   info pointer stays the user's: Bullet shares one pointer between both
///   callbacks, so the coupling finds itself by the world's address instead.
///   The destructor restores the previous callbacks. One coupling per world.
/// - Per Bullet tick of length Δt (the fixedTimeStep of stepSimulation), the
///   pre-tick callback advances the fluid by exactly Δt in as many CFL-limited
///   steps as it needs, on the calling thread (OpenMP inside). Before each
///   fluid step it moves every registered body's samples to the body's pose
///   and velocity; after it, the step's fluid force and torque act on the body
///   for exactly that step.
/// - Sub-cycling: a light body in water feels many times its weight, and one
///   explicit impulse per 1/60 s tick overshoots (the instability users of
///   explicit couplings report). So a dynamic body that touches fluid is
///   integrated along with the fluid steps (symplectic Euler, with the
///   fluid's force and the force and torque Bullet holds for it: gravity and
///   the user's own forces, getTotalForce/getTotalTorque). The tick's
///   velocity is then set so that Bullet's own integration lands on the
///   sub-cycled pose, with contacts and constraints solved by Bullet as usual,
///   and the post-tick callback restores the sub-cycled end velocity plus
///   whatever Bullet's solver added. Forces are never accumulated into the
///   body (Bullet clears them once per stepSimulation, not per tick), so
///   nothing is applied twice or lost across ticks.
/// - A registered body that no fluid touched during a tick is left exactly
///   as Bullet has it. Bodies never registered are never touched.
/// - A body that fluid touches is woken (activate) every tick, so resting
///   floaters do not fall asleep under a changing load.
/// - Bodies are borrowed: the coupling never owns or deletes a btRigidBody or
///   its shape. Remove a body (removeBody) before deleting it.

#include <flotsam/fluid_world.h>

#include <LinearMath/btScalar.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

class btDiscreteDynamicsWorld;
class btDynamicsWorld;
class btRigidBody;

namespace flotsam::coupling {

/// Handle of a body registered with a FluidCoupling (flotsam/handle.h):
/// index + generation, null when index is 0; a removed body's is stale.
using BodyHandle = Handle<struct BodyTag>;

/// Settings of a coupling.
struct CouplingDef {
  /// OpenMP threads for the fluid steps; ≤ 0 uses OpenMP's default.
  int threads = 0;
  /// Called after every fluid step with its figures, on the thread that
  /// called stepSimulation, inside Bullet's tick (touch nothing of Bullet's
  /// there). Optional; e.g. for statistics or a progress bar.
  std::function<void(const StepStats&)> onFluidStep;
  /// After every fluid step, put back fluid particles that ended inside a
  /// body that fluid touches (leak_guard.h: libccd's MPR for convex shapes
  /// and compounds of them, the inside test for closed triangle meshes) and
  /// count them in StepStats::rescuedParticles. A safety net for the
  /// extremes (fast bodies, large steps): an ordinary scene rescues nothing.
  bool leakGuard = true;
  /// Strong coupling: with a pressure solver that has a strong form (DFSPH),
  /// a dynamic body's velocity is solved together with the fluid's pressure
  /// in every iteration (boundary.h, RigidState), so heavy bodies land and
  /// light ones float without the pressure overshooting. False: the weak
  /// form, in which the body's velocity is fixed while the fluid's pressure
  /// is solved and its load applied afterwards (the sub-cycling below
  /// applies either way). Solvers without a strong form (WCSPH) are always
  /// coupled weakly.
  bool strongCoupling = true;
};

/// Force and torque of the fluid on a body, averaged over a time window.
struct AverageLoad {
  Vec3 force = Vec3::Zero();   ///< N, world frame
  Vec3 torque = Vec3::Zero();  ///< N·m about the centre of mass, world frame
};

/// What the fluid did during the ticks since the last call to takeReport.
struct CouplingReport {
  std::uint64_t fluidSteps = 0;
  std::uint32_t flags = kStepOk;  ///< StepFlag bits seen in any step
  StepStats last;                 ///< the last fluid step's figures
  double failedAt = -1;           ///< fluid time of the first step that raised a divergence flag, s
};

/// Wall-clock time spent inside Bullet's ticks, split by who spent it.
struct CouplingTimes {
  double fluidSeconds = 0;     ///< in FluidWorld::step
  double couplingSeconds = 0;  ///< the rest of the tick callbacks: poses, loads, sub-cycling
};

/// The coupling; see the file comment for the contract.
class FluidCoupling {
 public:
  /// Couples `fluid` with `world`; both are borrowed and must outlive this.
  FluidCoupling(btDiscreteDynamicsWorld& world, FluidWorld& fluid, const CouplingDef& def = {});
  ~FluidCoupling();
  FluidCoupling(const FluidCoupling&) = delete;
  FluidCoupling& operator=(const FluidCoupling&) = delete;

  /// Registers `body` (already in the world or not): samples its collision
  /// shape into boundary particles. Static, kinematic and dynamic bodies all
  /// work; static and kinematic ones are moved by nobody but the user and
  /// report their load. Null handle and a message in `error` when the shape
  /// cannot be sampled.
  [[nodiscard]] BodyHandle addBody(btRigidBody& body, std::string* error = nullptr);
  /// Unregisters a body; its samples leave the fluid. False if stale.
  bool removeBody(BodyHandle handle);

  /// Average fluid load on the body since the last resetAverages, nullopt if stale.
  [[nodiscard]] std::optional<AverageLoad> averageLoad(BodyHandle handle) const;
  /// Starts a new averaging window for every body.
  void resetAverages();
  /// Number of boundary samples of a body (0 if stale).
  [[nodiscard]] std::size_t sampleCount(BodyHandle handle) const;
  /// The fluid's boundary set of a body (null if stale), e.g. for output.
  /// The coupling owns the set: read it, never remove it.
  [[nodiscard]] BoundaryId boundaryOf(BodyHandle handle) const;

  /// Figures of the fluid steps since the last call; clears them.
  CouplingReport takeReport();
  /// Time spent in the tick callbacks since the coupling was made.
  [[nodiscard]] const CouplingTimes& times() const { return m_times; }
  /// True once a fluid step raised a divergence flag; the fluid stops
  /// advancing from then on (Bullet keeps ticking).
  [[nodiscard]] bool diverged() const { return m_diverged; }

  /// Internal: the pre- and post-tick hooks (public for Bullet's C callback).
  void preTick(btDynamicsWorld& world, double dt);
  void postTick(btDynamicsWorld& world, double dt);

 private:
  struct Body;
  struct Bodies;  // the bodies' slots (the core's SlotPool), by handle
  btDiscreteDynamicsWorld* m_world;
  FluidWorld* m_fluid;
  CouplingDef m_def;
  std::unique_ptr<Bodies> m_bodies;
  CouplingReport m_report;
  CouplingTimes m_times;
  bool m_diverged = false;
  double m_window = 0;
  // The callbacks and user info the world had before us, chained.
  void (*m_prevPre)(btDynamicsWorld*, btScalar) = nullptr;
  void (*m_prevPost)(btDynamicsWorld*, btScalar) = nullptr;
};

}  // namespace flotsam::coupling
