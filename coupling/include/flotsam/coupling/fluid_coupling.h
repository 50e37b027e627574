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
///   The destructor restores the previous callbacks. One coupling per world
///   and per fluid: a second is refused (create() returns null, the
///   constructor throws std::logic_error).
/// - A callback installed after the coupling replaces it in Bullet; the
///   coupling notices and chains it after its own again, reporting it
///   through CouplingDef::onMessage at the tick it notices: a post-tick one
///   (the usual contact hook) in that tick's pre-tick, before it matters
///   (MessageKind::CallbackReplaced); a pre-tick one in that tick's
///   post-tick, the fluid having lost that one tick (MessageKind::MissedTick,
///   TickStats::missedTicks, CouplingReport::missedTicks). With both
///   replaced no hook of ours runs: takeReport finds it (callbacksReplaced())
///   and chains them. With CouplingDef::abortOnMisuse (the default where the
///   library was built without NDEBUG) a lost tick prints what happened and
///   aborts.
/// - Per Bullet tick of length Δt (the fixedTimeStep of stepSimulation), the
///   pre-tick callback advances the fluid by exactly Δt in as many CFL-limited
///   steps as it needs, on the calling thread, its parallel loops on
///   CouplingDef::tasks. Under a frame budget (CouplingDef::maxStepsPerTick,
///   tickBudgetSeconds) a tick takes at most the steps the budget allows,
///   each no longer than the fluid survives: when they cannot cover Δt, the
///   fluid covers what they do and falls behind Bullet's time (slow motion,
///   TickStats::slowMotion, MessageKind::FluidBehind; see "Slow motion"
///   below). Before each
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
///   its shape.
///
/// Slow motion
/// -----------
/// A tick whose budget cannot cover Δt (a body teleported into the water, a
/// burst of bodies: the fluid's CFL step shrinks to a fraction of a
/// millisecond) advances the fluid by the part its steps cover, τ < Δt,
/// instead of taking every step (frames of seconds) or stretching steps past
/// what the fluid survives. The time not covered is dropped, never made up
/// later: a game wants the fluid back at real time as soon as it calms, not
/// running fast to catch up, and catching up would need the bodies it
/// touches to run ahead of Bullet as well. So the fluid's time falls behind
/// Bullet's by Δt − τ (TickStats::shortfall, summed in fluidBehind) and goes
/// on at real time from the first tick its budget covers again. The bodies:
/// Bullet's time runs on for all of them. A dynamic body that fluid touches
/// is sub-cycled with the fluid over τ only (its fluid load, gravity and its
/// own forces, each for τ), and Bullet is given the velocity that lands it
/// on that pose in Δt: the fluid and the bodies in it slow down together,
/// consistently (the impulse the fluid gave is the one the body took, no
/// load is extrapolated past the fluid's time), while every other body
/// moves at Bullet's time. Its tickLoad() is the load averaged over τ. A
/// fluid that diverges instead (non-finite, escaped, blown up) is flagged
/// diverged() and stops advancing.
///
/// The game's side
/// ---------------
/// What a game does to its world between ticks is watched at the start of
/// every tick, before any body is read:
/// - A registered body no longer in the world (removeRigidBody, with or
///   without delete) is dropped: its samples leave the fluid, its handle
///   turns stale, one MessageKind::BodyLeftWorld. Presence is read from the
///   world's collision-object array (at the index the body had, else one
///   scan of the array a tick), never from the body, so a deleted body is
///   never touched. A body registered before it is added to the world is
///   held back: not read, not in the fluid, until a tick finds it there.
///   Limit: a body deleted without removeBody whose address a new body
///   takes, added in the same frame, is taken for the old one.
/// - A changed collision shape pointer or local scaling is sampled anew in
///   place (a new boundary set, the same handle), and a body that moved
///   further than its own size beyond where its last tick left it (a
///   teleport, a kinematic body's motion state set somewhere else) keeps its
///   samples; either way the fluid inside its new volume is pushed out
///   upwards, as at addBody, up its column to the first room at the surface
///   (never through another boundary's samples: under a lid it stays by the
///   body) (BodyReshaped, BodyJumped). A kinematic body's
///   velocity from the jump does not reach the fluid. Changes inside a
///   compound's children are not seen: set the shape again.
/// - The fluid follows the world's gravity, read every tick
///   (FluidWorld::setGravity): the game owns gravity, and a fluid falling
///   differently from the bodies in it would lift or sink them. A gravity
///   that is not finite is refused (BadGravity), the last one kept.
/// - Lifetimes: destroy the coupling before either world. A FluidWorld
///   destroyed first is noticed (FluidWorld::lifetime): the coupling
///   detaches (FluidDestroyed). So is a Bullet world destroyed first: the
///   coupling keeps one inert collision object of its own in the world
///   (world_watch.h; it collides with nothing and no ray or contact test
///   finds it), whose broadphase handle Bullet's destructor clears; the
///   coupling then detaches (WorldDestroyed) and touches neither that world
///   nor its bodies again, its destructor included. The same happens when
///   the game removes that object from the world or deletes it (a cleanup
///   loop over every object of the world). The create() that shares
///   ownership of both worlds makes the order safe by construction. A
///   Tank (tank.h) owns its Bullet walls: one that goes while the fluid
///   keeps its walls leaves the water in place and lets bodies sink through
///   the floor, which the next tick reports once per tank
///   (TankWallsLeftWorld); so does a single wall the game removes from the
///   world (the message names its face).
/// - Threads: the fluid's pool defaults to one thread less than the machine
///   (embeddedThreadCount()), leaving a core for the game's own threads.

#include <flotsam/coupling/coupling_settings.h>
#include <flotsam/coupling/coupling_stats.h>
#include <flotsam/fluid_world.h>
#include <flotsam/snapshot.h>
#include <flotsam/task_system.h>

#include <LinearMath/btScalar.h>

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

class btDiscreteDynamicsWorld;
class btDynamicsWorld;
class btRigidBody;

namespace flotsam::coupling {

class WorldWatch;

/// Handle of a body registered with a FluidCoupling (flotsam/handle.h):
/// index + generation, null when index is 0; a removed body's is stale.
using BodyHandle = Handle<struct BodyTag>;

/// A tank made by makeTank(coupling, ...), as the coupling watches it
/// (FluidCoupling::watchTanks; not for games).
struct WatchedTank {
  Aabb box;
  BoundaryId walls;         ///< its fluid walls
  std::uint32_t faces = 0;  ///< flotsam::BoxFace bits of its Bullet walls
  /// Where the Bullet wall of each face (by bit number) stood at the last
  /// look; -1 before the first.
  std::array<int, 6> wallAt{-1, -1, -1, -1, -1, -1};
  bool reported = false;  ///< TankWallsLeftWorld said
  /// Its walls as the fluid has them (StaticWalls::slabs 3r thick, or the
  /// Bullet walls' thickness where thinner), solid: the fluid is kept out of
  /// them (FluidCoupling::guardTankWalls), one per face in `faces`, in face
  /// order; `outer` holds them all.
  std::vector<Aabb> slabs;
  Aabb outer;
};

/// The coupling; see the file comment for the contract.
class FluidCoupling {
 public:
  /// Couples `fluid` with `world`, borrowing both. Destroy the coupling
  /// before either world; one destroyed first is noticed (see the file
  /// comment): the coupling detaches itself (MessageKind::FluidDestroyed or
  /// WorldDestroyed, attached() false). Adds one inert collision object to
  /// `world` (world_watch.h), removed by the destructor. An error when
  /// either already has a coupling or a setting is out of range.
  [[nodiscard]] static Result<std::unique_ptr<FluidCoupling>> create(btDiscreteDynamicsWorld& world,
                                                                     FluidWorld& fluid,
                                                                     const CouplingDef& def = {});
  /// As above, sharing ownership of both worlds: the coupling keeps them
  /// alive until it is destroyed, whatever order the game drops its own
  /// pointers in (the world's dispatcher, broadphase, solver and collision
  /// configuration must live as long as the world, as Bullet requires). An
  /// error also when either pointer is null.
  [[nodiscard]] static Result<std::unique_ptr<FluidCoupling>> create(
      std::shared_ptr<btDiscreteDynamicsWorld> world, std::shared_ptr<FluidWorld> fluid,
      const CouplingDef& def = {});
  /// As create() borrowing both, throwing std::logic_error where create()
  /// returns an error.
  FluidCoupling(btDiscreteDynamicsWorld& world, FluidWorld& fluid, const CouplingDef& def = {});
  ~FluidCoupling();
  FluidCoupling(const FluidCoupling&) = delete;
  FluidCoupling& operator=(const FluidCoupling&) = delete;

  /// Registers `body`, already in the world or not: samples its collision
  /// shape into boundary particles and pushes fluid particles found inside
  /// it out to its surface. A body not yet in the world is held back: the
  /// coupling does not read it, and its samples join the fluid at the first
  /// tick that finds it in the world; from then on, a tick that no longer
  /// finds it there drops it (see the file comment). Static, kinematic and
  /// dynamic bodies all work; static and kinematic ones are moved by nobody
  /// but the user and report their load. Its handle, or an error when the
  /// shape cannot be sampled or the coupling is detached.
  [[nodiscard]] Result<BodyHandle> addBody(btRigidBody& body);
  /// Unregisters a body; its samples leave the fluid. False if stale.
  bool removeBody(BodyHandle handle);

  /// Average fluid load on the body since the last resetAverages, nullopt if stale.
  [[nodiscard]] std::optional<AverageLoad> averageLoad(BodyHandle handle) const;
  /// Fluid load on the body averaged over the last Bullet tick (over the
  /// part of it the fluid covered, TickStats::fluidAdvanced, in slow motion;
  /// zero when the fluid did not touch it), nullopt if stale; needs no reset.
  [[nodiscard]] std::optional<AverageLoad> tickLoad(BodyHandle handle) const;
  /// Starts a new averaging window for every body.
  void resetAverages();
  /// The registered bodies, in handle order (borrowed, as registered).
  [[nodiscard]] std::vector<btRigidBody*> bodies() const;
  /// Number of boundary samples of a body (0 if stale).
  [[nodiscard]] std::size_t sampleCount(BodyHandle handle) const;
  /// The fluid's boundary set of a body (null if stale, or while the body
  /// has not yet been found in the world), e.g. for output. The coupling
  /// owns the set: read it, never remove it. A resampled body (a new shape
  /// or scaling) gets a new set.
  [[nodiscard]] BoundaryId boundaryOf(BodyHandle handle) const;
  /// The fluid's adhesion to the body (BoundaryDef::adhesion: β,
  /// m⁴/(kg·s²), ≥ 0 and finite; 0, the default, beads), kept across
  /// resampling and for a body held back. An error when the handle is stale
  /// or β out of range.
  [[nodiscard]] Result<void> setAdhesion(BodyHandle handle, Real adhesion);

  /// Figures of the fluid steps since the last call; clears them. With
  /// abortOnMisuse, aborts with a message when callbacksReplaced().
  CouplingReport takeReport();
  /// Time spent in the tick callbacks since the coupling was made.
  [[nodiscard]] const CouplingTimes& times() const { return m_times; }
  /// True once a fluid step raised a divergence flag; the fluid stops
  /// advancing from then on (Bullet keeps ticking).
  [[nodiscard]] bool diverged() const { return m_diverged; }
  /// False once either world was destroyed before the coupling (or the
  /// coupling's watch object left the Bullet world): the coupling then
  /// touches the gone one never again (with the Bullet world still there it
  /// restores the world's callbacks on destruction, nothing else), and
  /// neither fluid() nor world() may be called.
  [[nodiscard]] bool attached() const;
  /// The fluid and the world this couples, while attached().
  [[nodiscard]] FluidWorld& fluid() const { return *m_fluid; }
  [[nodiscard]] btDiscreteDynamicsWorld& world() const { return *m_world; }
  /// Threads the fluid steps run on when CouplingDef::tasks is null (the
  /// calling thread included); 0 with a task system of the game's.
  [[nodiscard]] int threads() const { return m_threads; }
  /// Figures of the last Bullet tick: steps, wall time, budget, and whether
  /// the fluid fell behind Bullet's time (slowMotion, fluidBehind).
  [[nodiscard]] const TickStats& lastTick() const { return m_tick; }
  /// True when the world's tick callbacks are no longer the coupling's: a
  /// callback installed after the coupling replaced it (see the file comment).
  [[nodiscard]] bool callbacksReplaced() const;
  /// Messages of `kind` so far, whether or not a hook received them.
  [[nodiscard]] std::uint64_t messageCount(MessageKind kind) const;

  /// The fluid's state and the coupling's, between two Bullet ticks (not
  /// from inside a callback), as one snapshot (snapshot.h, kind "CPLG", the
  /// fluid's FluidWorld::save inside): per body, the fluid's impulse over
  /// the averaging window and over the last tick and the sub-cycled state
  /// of the last tick; the averaging window; the report since the last
  /// takeReport; the last tick's figures; the measured cost per step of the
  /// wall budget; diverged(); the time spent. The Bullet world's bodies are
  /// the game's: it saves and restores their transforms, velocities and
  /// activation itself (saveBulletState in bullet_state.h does that for a
  /// whole world) — the coupling reads them from Bullet at every tick and
  /// keeps no copy that outlives the tick but the sub-cycled velocities it
  /// restores here.
  [[nodiscard]] SnapshotBytes save(std::uint64_t fingerprint = 0) const;
  /// Puts the fluid and the coupling back in the state save() captured; with
  /// the bodies' Bullet state restored too, the ticks after it give the same
  /// bits as those after save() (any thread count). The coupling must have
  /// the same bodies registered in the same order (same handles and
  /// samples) and the same settings (the thread count and task system
  /// aside); the fluid the same settings and boundary sets (FluidWorld::
  /// restore). The reason, nothing changed, otherwise, or for bytes that are
  /// not a whole CPLG snapshot of this build's precision and `fingerprint`.
  [[nodiscard]] Result<void> restore(std::span<const std::byte> bytes,
                                     std::uint64_t fingerprint = 0);

  /// Internal: the pre- and post-tick hooks (public for Bullet's C callback).
  void preTick(btDynamicsWorld& world, double dt);
  void postTick(btDynamicsWorld& world, double dt);

 private:
  struct Body;
  struct Bodies;  // the bodies' slots (the core's SlotPool), by handle
  // The boxes of the tanks made through makeTank(coupling, ...) (tank.cpp).
  friend std::vector<WatchedTank>& tanksOf(FluidCoupling& coupling);

  void message(MessageKind kind, const std::string& text);
  // A misuse by the game: aborts with `text` under CouplingDef::abortOnMisuse,
  // else a message of `text` and `done` (what the coupling did about it).
  void misuse(MessageKind kind, const std::string& text, const std::string& done);
  // False (and detached) when the FluidWorld is gone.
  bool checkFluid();
  // False (and detached) when the Bullet world is gone (m_watch).
  bool checkWorld();
  // Why `def` cannot couple `fluid` with `world`; empty when it can. Call
  // with the registry locked.
  static std::string refusal(const btDynamicsWorld& world, const FluidWorld& fluid,
                             const CouplingDef& def);
  void installCallbacks();
  // The watch of the pre-tick: the world's gravity, bodies gone, reshaped or
  // jumped; run before any body is read.
  void watchBodies(double tick);
  // Says once of each tank made through this coupling whose Bullet walls
  // left the world while its fluid walls stay (TankWallsLeftWorld).
  void watchTanks();
  // True when `b` is in the world's collision-object array now; reads no body.
  bool inWorld(Body& b);
  // Adds b's samples to the fluid (its first tick in the world, or resampled).
  void activate(Body& b, std::vector<Vec3> samples);
  // Moves fluid particles inside b at its current pose out to its surface.
  std::size_t pushFluidOut(const Body& b);
  // ½v² + ½(ω reach)² − g·x, J/kg, with the fluid's gravity.
  [[nodiscard]] double mechanicalEnergy(const Vec3& x, const Vec3& v, const Vec3& w,
                                        Real reach) const;
  void drop(std::uint32_t slot, const std::string& why);
  // A body's saved state, field by field (fluid_coupling_snapshot.cpp).
  template <class Fn, class... B>
  static void forEachBodyState(Fn&& fn, B&... b);
  // m/s above which a fluid without a domain has blown up (0: no check).
  double blowUpSpeed(double bodySpeed);
  // Shortens or lengthens the budget's steps from a step's compression
  // (kBudgetErrorFactor); `budgeted`: the budget stretched the step or cut
  // its solves.
  void adaptBudgetStep(const StepStats& stats, bool budgeted);
  // The phases of a pre-tick, in their order: the bodies read from Bullet;
  // per fluid step, posed for it, the fluid's loads applied to them and the
  // leak guard; slow motion when the steps fell short; the bodies handed
  // back to Bullet (fluid_coupling_subcycle.cpp); the steps' cost measured
  // (fluid_coupling_tick.cpp).
  struct LiveBody;
  // The speed a body licenses the fluid's blow-up bound (blowUpSpeed): a
  // kinematic one its own, a dynamic one what its licensed energy gives at
  // its height (Body::licensedEnergy, updated here).
  double licensedSpeed(const LiveBody& l);
  std::vector<LiveBody> gatherLiveBodies(double tick, double& bodySpeed);
  void poseBodiesForStep(std::vector<LiveBody>& live);
  void applyFluidLoads(std::vector<LiveBody>& live, Real h);
  void guardLeaks(const std::vector<LiveBody>& live, StepStats& stats);
  void guardTankWalls(StepStats& stats);
  void fallBehind(std::vector<LiveBody>& live, double tick, double elapsed, int cap, bool wasSlow);
  void handBodiesToBullet(std::vector<LiveBody>& live, double tick);
  void measureStepCost(double stepSeconds, long long iterations);

  btDiscreteDynamicsWorld* m_world;
  FluidWorld* m_fluid;  // null once detached
  CouplingDef m_def;
  std::unique_ptr<Bodies> m_bodies;
  CouplingReport m_report;
  CouplingTimes m_times;
  TickStats m_tick;
  bool m_preTickRan = false;         // since the last post-tick
  double m_secondsPerStep = 0;       // measured, for tickBudgetSeconds
  double m_secondsPerIteration = 0;  // measured: a step's wall time over its iterations
  double m_budgetStepScale = 1;      // ≤ 1: kBudgetErrorFactor's shortening of the budget's steps
  bool m_diverged = false;
  double m_window = 0;
  // The callbacks and user info the world had before us, chained.
  void (*m_prevPre)(btDynamicsWorld*, btScalar) = nullptr;
  void (*m_prevPost)(btDynamicsWorld*, btScalar) = nullptr;
  // The game's side: lifetimes, messages, threads, tanks.
  std::weak_ptr<const void> m_fluidAlive;                  // expires with the FluidWorld
  std::shared_ptr<btDiscreteDynamicsWorld> m_sharedWorld;  // the sharing create() only
  std::shared_ptr<FluidWorld> m_sharedFluid;
  std::unique_ptr<WorldWatch> m_watch;    // notices the Bullet world going first
  bool m_worldGone = false;               // it did: m_world must not be touched
  std::vector<std::uint64_t> m_messages;  // by MessageKind
  int m_threads = 0;
  std::vector<WatchedTank> m_tanks;     // made by makeTank(coupling, ...)
  std::size_t m_tanksWithoutWalls = 0;  // of m_tanks, those watchTanks has reported
  double m_highest = -1e300;       // m: the highest the fluid started or was added at, along up
  std::size_t m_fluidCounted = 0;  // its particles at the last check (blowUpSpeed)
  double m_fluidStart = -1;        // m/s: its fastest particle at the first tick
};

}  // namespace flotsam::coupling
