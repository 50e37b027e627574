#pragma once
/// @file fluid_world.h
/// The SPH fluid: particles, boundary sets and the time step.
///
/// Data flow of one step (FluidWorld::step):
///   neighbour search → density → non-pressure accelerations (gravity,
///   viscosity, cohesion) → pressure solve → symplectic Euler → loads on
///   boundary sets → diagnostics.
/// The core knows nothing of Bullet: rigid bodies appear only as boundary sets
/// whose pose is set before a step and whose load is read after it.

#include <flotsam/boundary.h>
#include <flotsam/fluid_def.h>
#include <flotsam/kernels.h>
#include <flotsam/real.h>
#include <flotsam/result.h>
#include <flotsam/snapshot.h>
#include <flotsam/sources.h>
#include <flotsam/task_system.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <span>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

namespace flotsam {

class FluidQuery;
class PressureSolver;
struct WorldState;  // the particles and the step's scratch, defined in the core's sources
struct ImplicitViscosityScratch;  // forces/viscosity_weiler2018.h

/// What went wrong in a step, each naming the setting to change.
enum StepFlag : std::uint32_t {
  kStepOk = 0,
  kStepNonFinite = 1u << 0,  ///< NaN or inf in positions or velocities: lower dt_max or cfl
  kStepEscaped = 1u << 1,    ///< fluid left the domain in bulk: lower cfl, raise stiffness
  kStepDtCollapsed =
      1u
      << 2,  ///< adaptive step fell below 1e-6 of a healthy fluid's (dt_max, the CFL step at the expected speed): the fluid blew up
  kStepSolverNotConverged =
      1u << 3,  ///< an iterative solver (pressure, implicit viscosity) hit its iteration cap
};

/// Wall time of a step's phases, s (steady clock), for profiling.
struct StepTimes {
  double search = 0;       ///< neighbour search, with gathering the boundary samples near the fluid
  double density = 0;      ///< densities
  double nonPressure = 0;  ///< gravity, viscosity, cohesion
  double pressure = 0;     ///< the pressure solver
  double integrate = 0;    ///< time integration, confinement, loads on boundary sets, diagnostics
};

/// Figures of the last step.
struct StepStats {
  double dt = 0;             ///< s
  int solverIterations = 0;  ///< pressure solver iterations (1 for WCSPH)
  /// Of solverIterations, those of DFSPH's divergence solve (0 for WCSPH);
  /// the rest are its constant-density solve's.
  int divergenceIterations = 0;
  /// Iterations of the implicit viscosity solve (0 with "explicit").
  int viscosityIterations = 0;
  double avgDensityError = 0;  ///< mean of max(0, ρ−ρ0)/ρ0 over fluid particles
  double maxDensityError = 0;  ///< max of the same
  double maxSpeed = 0;         ///< m/s, after the step
  double kineticEnergy = 0;    ///< J, after the step
  std::size_t escapedParticles = 0;
  std::size_t rescuedParticles = 0;         ///< put back inside the confinement this step
  std::size_t emittedParticles = 0;         ///< added by the emitters at the end of this step
  std::size_t drainedParticles = 0;         ///< removed by the drains at the end of this step
  std::size_t activeBoundaryParticles = 0;  ///< boundary samples in this step's search
  /// Fluid particles solved and integrated in this step: all of them unless
  /// FluidDef::sleep put some to sleep. In a step whose drains or emitters
  /// changed the count, the awake particles after them (those drained leave
  /// it, those emitted join it), so that it never exceeds particleCount().
  std::size_t awakeParticles = 0;
  std::uint32_t flags = kStepOk;
  StepTimes times;  ///< where the step's wall time went
};

/// Dependencies of a step, passed in rather than taken from globals.
struct StepContext {
  /// Largest dt this step may take, s (e.g. to land on an output time); ≤ 0:
  /// none. A step shortened by this limit never raises kStepDtCollapsed: that
  /// flag looks at the step the fluid itself asked for.
  double dtLimit = 0;
  /// The task system that runs the step's parallel loops (task_system.h),
  /// e.g. a game engine's job system; it outlives the call. Null: the
  /// world's own ThreadPool of `threads` threads. The results are the same
  /// bits either way.
  const TaskSystem* tasks = nullptr;
  /// A step stretched to meet a frame budget (CouplingDef::maxStepsPerTick):
  /// when > 0, the CFL number of this step instead of FluidDef::cfl, and
  /// dt_max is lifted (to 10 dt_max); the viscous and the pressure solver's
  /// own bounds (WCSPH's speed of sound) still hold. 0: the fluid's own step.
  double stretchCfl = 0;
  /// When > 0, this step's iteration cap for each of its solves (the lesser
  /// of it and FluidDef::maxIterations for the pressure solver's, of it and
  /// viscosityMaxIterations for the implicit viscosity's), e.g. for a frame
  /// budget; a step that hits it raises kStepSolverNotConverged as usual.
  int maxIterations = 0;
  /// Threads of the world's own pool when `tasks` is null, the calling
  /// thread included; ≤ 0: defaultThreadCount(). The pool is made at the
  /// first step and again only when this changes.
  int threads = 0;
};

/// A step's figures into a snapshot payload and back (field by field: the
/// struct's padding would make two saves of one state differ), for the
/// coupling's and a program's own saved state. getStepStats leaves the
/// reader failed on a short payload.
void putStepStats(SnapshotWriter& w, const StepStats& s);
void getStepStats(SnapshotReader& r, StepStats& s);

/// What the length of an array of FluidWorld::memory() grows with.
enum class MemoryScale : std::uint8_t {
  Particle,      ///< fluid particles
  FluidPair,     ///< fluid–fluid neighbour pairs
  BoundaryPair,  ///< fluid–sample neighbour pairs
  Sample,        ///< boundary samples (of every set, or of this step's gather)
  Cell,          ///< cells of the neighbour grids
  Other,         ///< bodies, emitters, threads: small
};

/// One array the fluid holds (FluidWorld::memory).
struct MemoryItem {
  const char* name;   ///< the array, e.g. "x" or "fluid pairs: indices"
  MemoryScale scale;  ///< what its length grows with
  std::size_t bytes;  ///< its capacity, bytes (what the allocator holds for it)
};

/// The fluid. Create with FluidWorld::create; not copyable.
class FluidWorld {
 public:
  /// Checks `def` and builds an empty world; an error naming the setting
  /// when one is out of range or a name is unknown.
  [[nodiscard]] static Result<std::unique_ptr<FluidWorld>> create(const FluidDef& def);
  ~FluidWorld();
  FluidWorld(const FluidWorld&) = delete;
  FluidWorld& operator=(const FluidWorld&) = delete;

  /// Appends fluid particles at `positions` (m) with `velocities` (m/s, or
  /// zero when empty). Returns the index of the first new particle. New
  /// particles get ids never given before, also after others were drained.
  std::size_t addParticles(std::span<const Vec3> positions, std::span<const Vec3> velocities = {});

  /// Removes the fluid particles whose centres lie in `box` (faces
  /// included), e.g. the water a solid placed in it displaces; the others
  /// keep their order and ids. Returns how many went. Between steps.
  std::size_t removeParticlesIn(const Aabb& box);

  /// Fills the box [lo, hi] with particles on a cubic lattice of spacing 2r,
  /// the first at lo + r and none past hi − r (tolerance 1e-6·2r). Lattice
  /// points that already hold a particle (overlapping blocks) or for which
  /// `keep` returns false (e.g. inside a solid) are skipped. Returns the
  /// number of particles added.
  std::size_t addBlock(const Vec3& lo, const Vec3& hi, const Vec3& velocity = Vec3::Zero(),
                       const std::function<bool(const Vec3&)>& keep = {});

  /// Adds a boundary set; its Akinci volumes are computed here (static sets
  /// together with every other static set) unless def.localVolumes gives
  /// them. Null when def.adhesion is negative or not finite, or
  /// def.localVolumes is neither empty nor one finite, positive volume per
  /// sample of a rigid set.
  BoundaryId addBoundary(const BoundaryDef& def);
  /// Removes a boundary set; the handle becomes stale. False if it was stale.
  bool removeBoundary(BoundaryId id);
  /// Sets a rigid set's pose and velocity for the next step. False if stale or static.
  bool setRigidState(BoundaryId id, const RigidState& state);
  /// Sets a set's adhesion β (BoundaryDef::adhesion), m⁴/(kg·s²), from the
  /// next step on. False, and nothing changed, if stale or β is negative or
  /// not finite.
  bool setAdhesion(BoundaryId id, Real adhesion);
  /// The fluid's force and torque on the set in the last step. nullopt if stale.
  [[nodiscard]] std::optional<BoundaryLoad> load(BoundaryId id) const;
  /// World positions of a set's samples (as of the last step). Empty if stale.
  [[nodiscard]] std::span<const Vec3> boundaryPositions(BoundaryId id) const;
  /// The live boundary sets, in slot order.
  [[nodiscard]] std::vector<BoundaryId> boundarySets() const;

  /// Advances one time step, adaptive unless fixed_dt is set. At its end the
  /// drains remove the particles in them and the emitters add the layers
  /// due (sources.h), so positions() never shows a particle in a drain and
  /// slots change then (ids do not). While it runs, a FluidQuery made on
  /// another thread is refused (FluidQuery::refused); one made before keeps
  /// answering from its own copy. Trouble in the
  /// step comes back in StepStats::flags; the one exception is running out
  /// of memory (std::bad_alloc, as from any standard container, including
  /// neighbour lists past 2^32 entries); the core throws nothing else.
  StepStats step(const StepContext& ctx);
  /// The step size the next step would take, s (CFL, dt_max, solver bounds),
  /// with `ctx`'s stretchCfl (and its dtLimit) applied.
  [[nodiscard]] double nextTimeStep(const StepContext& ctx = {}) const;

  /// Particles added by the emitters and removed by the drains since the
  /// world was made (FluidDef::emitters, FluidDef::drains): particleCount()
  /// = the particles added directly + emitted − drained.
  [[nodiscard]] std::uint64_t emittedParticles() const;
  [[nodiscard]] std::uint64_t drainedParticles() const;

  /// Opens an emitter from the next step on (sources.h): a tap the game
  /// turns on. Its start and stop are the world's times; a start already
  /// past is taken as now, so that no burst of the layers that would have
  /// been due comes out. Returns its handle, or a message naming
  /// `emitter.field` when `def` is invalid or one layer would hold more than
  /// kMaxEmitterLayer points. The FluidDef's emitters have
  /// handles too (emitters()). Emitters and drains are part of what a
  /// snapshot must find (restore refuses a world with others): put them
  /// back as they were at the save before restoring.
  [[nodiscard]] Result<EmitterId> addEmitter(const EmitterDef& def);
  /// Closes and forgets an emitter; its particles stay. False if stale.
  bool removeEmitter(EmitterId id);
  /// Adds a drain from the next step's end on, as addEmitter (`drain.field`).
  [[nodiscard]] Result<DrainId> addDrain(const DrainDef& def);
  /// Removes a drain. False if stale.
  bool removeDrain(DrainId id);
  /// The handles of the emitters and drains, in def().emitters' and
  /// def().drains' order (those of the FluidDef first, then those added).
  [[nodiscard]] std::span<const EmitterId> emitters() const { return m_emitterIds; }
  [[nodiscard]] std::span<const DrainId> drains() const { return m_drainIds; }

  /// Simulated time, s, and steps taken.
  [[nodiscard]] double time() const { return m_time; }
  [[nodiscard]] std::uint64_t steps() const { return m_steps; }

  [[nodiscard]] const FluidDef& def() const { return m_def; }
  /// Sets the gravity of the next steps, m/s² (FluidDef::gravity), e.g. to
  /// follow a game world's. False, and nothing changed, when not finite. A
  /// WCSPH stiffness derived from the expected speed stays as the first
  /// step fixed it.
  bool setGravity(const Vec3& gravity);
  /// Expires when this world is destroyed: lets an object that borrows the
  /// world (a coupling) notice that it went first, without a callback.
  [[nodiscard]] std::weak_ptr<const void> lifetime() const { return m_lifetime; }
  /// Mass of a fluid particle, kg (see FluidDef::particleRadius).
  [[nodiscard]] Real particleMass() const { return m_mass; }
  [[nodiscard]] Real supportRadius() const { return 4 * m_def.particleRadius; }
  /// WCSPH stiffness, m²/s²: given, or derived from the particles and
  /// solids as they are now until the first step fixes it.
  [[nodiscard]] Real stiffness() const;

  /// Fluid particle data, structure of arrays. Order changes when particles
  /// are reordered for locality; ids() maps a slot to the particle's id
  /// (its creation index), which never changes.
  [[nodiscard]] std::size_t particleCount() const;
  [[nodiscard]] std::span<const Vec3> positions() const;
  [[nodiscard]] std::span<const Vec3> velocities() const;
  [[nodiscard]] std::span<const Real> densities() const;
  [[nodiscard]] std::span<const Real> pressures() const;
  /// Starts (or starts again) a time average of each particle's pressure:
  /// from now on every step adds its pressure times its dt. For readings
  /// that must not depend on which step they land on: a single step's
  /// pressure is noisy (README, "Known defects"), and so are a frame's
  /// sensors read off it. Off until first called, at no cost; on, 8 bytes a
  /// particle and one pass a step. A restore starts the average anew.
  void startPressureAverage();
  /// Each particle's pressure averaged over the steps since
  /// startPressureAverage() (a particle added since, over its own steps),
  /// Pa, same order as positions(); pressures() for a particle with no step
  /// since, and for all of them before the first call.
  [[nodiscard]] std::vector<Real> averagedPressures() const;
  [[nodiscard]] std::span<const std::uint32_t> ids() const;
  /// Per particle, 1 where it sleeps (FluidDef::sleep), else 0; same order
  /// as positions().
  [[nodiscard]] std::span<const std::uint8_t> asleep() const;
  /// Particles awake now (all of them unless FluidDef::sleep).
  [[nodiscard]] std::size_t awakeParticleCount() const;
  /// Per particle, the vorticity model's angular velocity ω, 1/s (FluidDef::
  /// vorticity), same order as positions(); empty when the model is off.
  [[nodiscard]] std::span<const Vec3> angularVelocities() const;
  [[nodiscard]] std::size_t boundaryParticleCount() const;
  /// Every array the fluid holds on the heap, by capacity: the particles'
  /// attributes, the neighbour grids and lists, the boundary sets' samples,
  /// the solvers' scratch (sized by the last step). The sum is the fluid's
  /// memory less the objects themselves (a few kB) and the allocator's
  /// overhead; the bench's memory model is built on it.
  [[nodiscard]] std::vector<MemoryItem> memory() const;

  /// Writable positions (m) and velocities (m/s) of the fluid particles, for
  /// corrections between steps, e.g. a leak guard putting back particles
  /// found inside a solid. Same order as positions(); nothing is cached
  /// across steps (the next step searches neighbours anew), so any change
  /// is safe. Do not call during a step.
  [[nodiscard]] std::span<Vec3> correctablePositions();
  [[nodiscard]] std::span<Vec3> correctableVelocities();

  /// Holds FluidQuery off while it lives, as a step does: a query made on
  /// another thread meanwhile is refused (FluidQuery::refused) instead of
  /// copying particles half-corrected. For a caller that changes particles
  /// between steps (correctablePositions) or takes several steps a query
  /// must not see half-done, as the coupling does through each Bullet tick.
  /// The holding thread's own steps and calls go on inside it; another
  /// thread's wait for it. A second hold on the holding thread holds
  /// nothing more.
  class QueryHold {
   public:
    QueryHold(QueryHold&& other) noexcept : m_world(std::exchange(other.m_world, nullptr)) {}
    QueryHold& operator=(QueryHold&&) = delete;
    ~QueryHold();

   private:
    friend class FluidWorld;
    explicit QueryHold(FluidWorld* world) : m_world(world) {}
    FluidWorld* m_world;  // null: holds nothing
  };
  [[nodiscard]] QueryHold holdQueriesOff();

  /// Recomputes densities (not pressures, which belong to the solver) for the
  /// current positions without advancing, on the world's own pool of
  /// `threads` threads (≤ 0: defaultThreadCount()); for diagnostics and tests.
  void computeDensities(int threads);

  /// Fixed-order hash of positions and velocities (bit patterns), for
  /// determinism checks.
  [[nodiscard]] std::uint64_t stateHash() const;

  /// Everything that decides the world's future, as a snapshot (snapshot.h,
  /// kind "FLUD"): time, step count (which drives reordering), the fixed
  /// stiffness, every per-particle array that carries across steps (the
  /// pressure solver's warm start included) with the ids, and every
  /// boundary set's slot (samples, volumes, pose, velocity, last load).
  /// `fingerprint` is the caller's (e.g. a hash of its build and scene);
  /// restore() asks for the same. The settings (FluidDef) are saved to be
  /// compared, not restored. Do not call during a step.
  [[nodiscard]] SnapshotBytes save(std::uint64_t fingerprint = 0) const;
  /// Puts the world back in the state save() captured: the steps after it
  /// give the same bits as those after save() in the world that was saved,
  /// on any thread count. The world must be made with the same settings and
  /// hold the same boundary sets (same handles, motion and samples: build it
  /// as the saved one was built); its particles are replaced. The reason,
  /// the world untouched, when the bytes are not a whole FLUD snapshot of
  /// this build's precision and `fingerprint`, or the settings or the
  /// boundary sets differ (the message names which).
  [[nodiscard]] Result<void> restore(std::span<const std::byte> bytes,
                                     std::uint64_t fingerprint = 0);
  /// save() into `path` (through a temporary file and a rename); the reason
  /// when it cannot be written.
  [[nodiscard]] Result<void> saveFile(const std::filesystem::path& path,
                                      std::uint64_t fingerprint = 0) const;
  /// restore() from the bytes of `path`; the reason (naming the file) when
  /// it cannot be read or is refused.
  [[nodiscard]] Result<void> restoreFile(const std::filesystem::path& path,
                                         std::uint64_t fingerprint = 0);

 private:
  explicit FluidWorld(const FluidDef& def);

  /// Neighbour search and densities; their wall times into `times` if given.
  void prepareStep(const TaskSystem& tasks, StepTimes* times = nullptr);
  /// Non-pressure accelerations into the state; the implicit viscosity's
  /// iterations into `stats`.
  void computeNonPressure(double dt, int iterationCap, const TaskSystem& tasks, StepStats& stats);
  /// ctx.tasks, or the world's own pool sized for ctx.threads.
  const TaskSystem& taskSystem(const StepContext& ctx);

  FluidDef m_def;
  Real m_mass = 0;
  Real m_stiffness = 0;
  double m_time = 0;
  std::uint64_t m_steps = 0;

  std::unique_ptr<WorldState> m_s;
  std::unique_ptr<PressureSolver> m_solver;
  bool m_implicitViscosity = false;  // viscositySolver == "implicit"
  Real m_viscosityScale = 1;  // on the implicit solve's ν and walls' ν (latticeShearViscosityScale)
  std::unique_ptr<ImplicitViscosityScratch> m_viscous;  // its scratch, made by the first step
  std::vector<Vec3> m_surfaceNormals;  // "akinci2013"'s normals, sized by its first step
  std::unique_ptr<ThreadPool> m_pool;  // made by the first step without StepContext::tasks
  // Handles of def().emitters and def().drains, same order; their index is
  // a serial number never given twice, so a removed one's is stale.
  std::vector<EmitterId> m_emitterIds;
  std::vector<DrainId> m_drainIds;
  std::uint32_t m_nextSourceSerial = 1;
  std::shared_ptr<const int> m_lifetime = std::make_shared<const int>(0);  // see lifetime()
  // Held by step(); a FluidQuery copies the particles only when it can
  // share it, so that it never reads a state a step is moving.
  mutable std::shared_mutex m_stepping;
  // The thread holding m_stepping through a QueryHold, none otherwise.
  std::atomic<std::thread::id> m_holder{};
  // m_stepping for a change of the state: locked, unless this thread holds
  // it through a QueryHold already.
  std::unique_lock<std::shared_mutex> lockForChange();
  friend class FluidQuery;
};

}  // namespace flotsam
