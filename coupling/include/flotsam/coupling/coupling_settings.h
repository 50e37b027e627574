#pragma once
/// @file coupling_settings.h
/// The settings of a FluidCoupling (CouplingDef), the kinds of message it
/// sends (MessageKind, MessageHook) and the constants of its frame budget;
/// fluid_coupling.h includes it and says the contract they serve.

#include <flotsam/fluid_world.h>
#include <flotsam/task_system.h>

#include <functional>
#include <string_view>

namespace flotsam::coupling {

/// True when the coupling library itself was built without NDEBUG: the
/// default of CouplingDef::abortOnMisuse. Defined in the library, so that
/// the library's build decides, never the NDEBUG of the program including
/// this header.
[[nodiscard]] bool isLibraryDebugBuild();

/// What a message of the coupling (CouplingDef::onMessage) is about.
enum class MessageKind {
  BodyLeftWorld,     ///< a registered body left the world: dropped, its handle stale
  BodyReshaped,      ///< a body's collision shape or local scaling changed: resampled in place
  BodyJumped,        ///< a body moved further than its own size in one tick: fluid pushed out
  CallbackReplaced,  ///< a tick callback installed after the coupling: chained again
  MissedTick,        ///< Bullet ticked without the coupling's pre-tick: the fluid lost a tick
  FluidDestroyed,    ///< the FluidWorld was destroyed before the coupling: detached
  BadGravity,        ///< the world's gravity is not finite: the fluid keeps the last finite one
  FluidBlewUp,       ///< a fluid without a domain far faster than it can be: diverged, stopped
  FluidBehind,     ///< the frame budget could not cover a tick: the fluid fell behind (slow motion)
  WorldDestroyed,  ///< the Bullet world went before the coupling (world_watch.h): detached
  /// A tank's Bullet walls, or one of them, left the world (its Tank, which
  /// owns them, was destroyed, or the game removed a wall) while the fluid
  /// keeps its walls: bodies fall through there
  TankWallsLeftWorld,
};

/// The name of a message kind, e.g. "body_left_world".
[[nodiscard]] const char* messageKindName(MessageKind kind);

/// Receives the coupling's messages: what happened and what the coupling did.
using MessageHook = std::function<void(MessageKind kind, std::string_view text)>;

/// How much faster than energy allows (√(v0² + 2 g H + v_body²)) a fluid
/// without a domain may move before it counts as blown up: spray from a
/// plunging jet or a body's impact reaches a few times that, a blow-up
/// hundreds of times.
inline constexpr double kBlowUpFactor = 20;

/// How far past CouplingDef::tickBudgetSeconds a tick's wall time may go: a
/// tick stops taking steps when the next one, predicted from the measured
/// cost of steps, would end past this many times the budget.
inline constexpr double kTickBudgetSlack = 1.5;

/// The least iteration cap a wall budget (CouplingDef::tickBudgetSeconds)
/// sets for one solve of a step: what a DFSPH solve needs to do anything.
inline constexpr int kMinBudgetIterations = 2;

/// A step that a budget stretched or whose solves it cut short
/// (CouplingDef::maxStepsPerTick, tickBudgetSeconds, budgetMaxIterations)
/// may leave at most this many times FluidDef::maxDensityError as mean
/// compression (StepStats::avgDensityError, measured, not the solver's
/// prediction); past it, the budget's next steps are shortened (the
/// compression a step leaves grows as dt², so by the square root of the
/// excess, at least halving), and they lengthen again by kBudgetStepRecovery
/// a step that leaves under half of it, up to the stretched step. A budget
/// then trades time (slow motion) for a step the solver can hold, never
/// stability: solves cut to a few iterations on long steps leave the water
/// compressed, and compression left step after step blows the fluid up.
inline constexpr double kBudgetErrorFactor = 4;
inline constexpr double kBudgetStepRecovery = 1.25;
/// The shortest step the scale above gives, as a fraction of the stretched one.
inline constexpr double kMinBudgetStepScale = 1.0 / 64;

/// CouplingDef::addedMass's default, a sphere's added-mass coefficient, and
/// the largest a scene may ask for.
inline constexpr double kDefaultAddedMass = 0.5;
inline constexpr double kMaxAddedMass = 10;

/// Settings of a coupling.
struct CouplingDef {
  /// The task system the fluid steps run their parallel loops on, e.g. the
  /// game engine's job system (flotsam/task_system.h); it outlives the
  /// coupling. Null: the fluid world's own ThreadPool of `threads`.
  const TaskSystem* tasks = nullptr;
  /// Threads of the fluid world's own pool when `tasks` is null, the calling
  /// thread included; ≤ 0: embeddedThreadCount() (one less than the
  /// machine's, at least 1: the game's own threads keep a core).
  int threads = 0;
  /// Frame budget: the most fluid steps in one Bullet tick, ≥ 0; 0: no
  /// bound. A tick never takes more. When the fluid's own steps (CFL,
  /// dt_max) would take more, the tick's steps are stretched to tick /
  /// maxStepsPerTick, past dt_max, up to the CFL bound at `budgetCfl`
  /// (StepContext::stretchCfl). A tick that would need more steps even then
  /// takes the cap's steps, each of the CFL-safe length at budgetCfl (the
  /// fluid is never given a step it cannot survive; steps that leave the
  /// water too compressed are shortened further, kBudgetErrorFactor), and the fluid falls
  /// behind Bullet's time by what they do not cover (slow motion; the file
  /// comment; TickStats::overBudget, slowMotion, shortfall). Deterministic:
  /// the same scene takes the same steps on any machine.
  int maxStepsPerTick = 0;
  /// Wall-time budget per tick, s, ≥ 0; 0: none. Turned into a step cap as
  /// above from the wall time per fluid step measured over the ticks so far
  /// (the least of it and maxStepsPerTick applies), so that a game's frame
  /// holds when the machine is busy. Within a tick, a step is not started
  /// when it would end past kTickBudgetSlack (1.5) times the budget,
  /// predicted from the larger of the tick's last step and the cost per
  /// step measured so far; the fluid then falls behind as above
  /// (TickStats::wallBound). The first step of a tick is always taken, so
  /// that the fluid advances; the iteration caps below keep it short. The
  /// steps then depend on the machine's speed: use maxStepsPerTick alone
  /// where runs must repeat bit for bit.
  double tickBudgetSeconds = 0;
  /// Largest CFL number of a step stretched for the budget, > 0. SPH with
  /// symplectic Euler stays stable to about 1 (a particle moves at most one
  /// spacing a step); the default leaves a margin, and the scene's own cfl
  /// (0.4) is the accurate choice.
  double budgetCfl = 0.8;
  /// Iteration cap of each of the pressure solver's solves (and of the
  /// implicit viscosity's, FluidDef::viscositySolver) in a tick whose steps
  /// the budget stretched, ≥ 0; 0: FluidDef::maxIterations. A longer
  /// step needs more iterations for the same compression (about dt²), so
  /// stretching alone may cost more than it saves: the cap bounds the cost,
  /// and the compression it leaves shows in the density error and in
  /// kStepSolverNotConverged. With tickBudgetSeconds, every step's cap is
  /// also lowered to the iterations the wall time left in the tick affords
  /// at the measured cost per iteration (shared by the solves, DFSPH having
  /// two and the implicit viscosity one; at least kMinBudgetIterations; a
  /// step its cut solves leave too compressed shortens the next ones,
  /// kBudgetErrorFactor), so that a single step stays
  /// within the budget even where the solver would take FluidDef::
  /// maxIterations (a teleported body's compressed water).
  int budgetMaxIterations = 0;
  /// Seconds on a monotonic clock, read for the wall budget and
  /// TickStats::wallSeconds; empty (the default): std::chrono::steady_clock.
  /// A seam for a game's own frame clock, or a test's. CouplingTimes keeps
  /// the steady clock.
  std::function<double()> clock;
  /// Abort with a message when the coupling finds itself misused: Bullet
  /// ticked without its pre-tick callback (MessageKind::MissedTick), or
  /// takeReport finds both of its callbacks replaced. False: report it
  /// (onMessage, TickStats::missedTicks, callbacksReplaced()) and go on.
  /// Default: isLibraryDebugBuild(), the library's build.
  bool abortOnMisuse = isLibraryDebugBuild();
  /// Receives every message, on the thread that called stepSimulation (or
  /// the coupling's call that found the problem), at the tick it happens.
  /// Empty (the default): the first message of each kind goes to stderr as
  /// one line, the rest of that kind are only counted (messageCount).
  MessageHook onMessage;
  /// Called after every fluid step with its figures, on the thread that
  /// called stepSimulation, inside Bullet's tick (touch nothing of Bullet's
  /// there). Optional; e.g. for statistics or a progress bar.
  std::function<void(const StepStats&)> onFluidStep;
  /// After every fluid step, put back fluid particles that ended inside a
  /// body that fluid touches (leak_guard.h: libccd's MPR for convex shapes
  /// and compounds of them, the inside test for closed triangle meshes) or
  /// inside the wall slabs of a tank made by makeTank(coupling, ...), and
  /// count them in StepStats::rescuedParticles. A safety net for the
  /// extremes (fast bodies, large steps, water squeezed under a heavy body
  /// on a tank's floor): an ordinary scene rescues nothing.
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
  /// The least inertia a dynamic body meets the fluid with, as a
  /// coefficient C of the water it displaces (a sphere's added mass is
  /// 1/2 of it), ≥ 0: a body lighter than m_a = C ρ0 V (V the least of its
  /// shape's bounding box and the box of its inertia: a box's own volume),
  /// with m_a at most the mass of the water within a support radius of its
  /// samples in the step (none in air), takes its fluid and external loads
  /// and its contacts in the sub-cycle as if it had the mass m_a (and the
  /// inertia I m_a / m). A stabilisation for light bodies: the water's
  /// pressure peaks no longer throw a 0.001 ρ0 body at hundreds of g, where
  /// SPH's own added mass cannot hold it back (it needs the water behind the
  /// body to pull it, which pressures ≥ 0 cannot at a free surface). A body
  /// at rest floats where Archimedes puts it, as before; one at least as
  /// heavy as C ρ0 V is not changed at all; for a lighter one the fluid's
  /// load (reported as it acts) changes its momentum by max(m, m_a) / m
  /// times less than it changes the water's. 0: off.
  double addedMass = kDefaultAddedMass;
};

}  // namespace flotsam::coupling
