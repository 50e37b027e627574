#pragma once
// Private to the fluid core: the state a FluidWorld shares with its solvers.

#include <flotsam/fluid_world.h>

#include "boundary/boundary_sets.h"
#include "diagnostics.h"
#include "neighbors/neighbor_search.h"
#include "slot_pool.h"

#include <span>
#include <vector>

namespace flotsam {

/// An emitter's run: its frame (the normal made unit, the opening's axes),
/// the half extents of its hold zone across the normal, one layer's points
/// relative to its centre, and how many layers have come due.
struct EmitterRun {
  Vec3 normal = Vec3::UnitX(), widthAxis = Vec3::UnitZ(), heightAxis = Vec3::UnitY();
  Real halfWidth = 0, halfHeight = 0;  ///< rectangle; a disc's radius in halfWidth
  std::vector<Vec3> layer;
  std::uint64_t layersDue = 0;
};

struct WorldState {
  // Fluid particles, one array per attribute (see FluidWorld for why).
  std::vector<Vec3> x, v, a;
  std::vector<Real> rho, p;
  /// m/ρ_i, m³, computed with the densities (the pair loops multiply by it
  /// instead of dividing per pair).
  std::vector<Real> volume;
  std::vector<std::uint32_t> id;
  // Scratch of the solvers, sized with the particles.
  std::vector<Real> scratch0, scratch1;
  /// The id the next new particle gets: ids are never reused, also after
  /// particles are removed.
  std::uint32_t nextId = 0;

  /// Emitters (FluidDef::emitters, same order); particles emitted and
  /// drained so far.
  std::vector<EmitterRun> emitters;
  std::uint64_t emittedParticles = 0, drainedParticles = 0;
  /// Scratch of the drains: 1 for a particle to remove.
  std::vector<std::uint8_t> removeFlags;
  /// For a particle in an open emitter's hold zone in this step, that
  /// emitter's index + 1 (its velocity is the emitter's); 0 elsewhere
  /// (holdParticlesAtEmitters). Rebuilt at the start of every step, empty
  /// when no emitter is open.
  std::vector<std::uint32_t> held;

  /// Particle sleeping (FluidDef::sleep, sleep.h), state kept across steps
  /// and permuted with the particles: 1 where asleep; how long the particle
  /// has been at rest, s; its density when it fell asleep, kg/m³; the average
  /// of its pressure over its last moments awake, Pa (sleep.cpp). A sleeping
  /// particle keeps its pressure in p and, for DFSPH, that average in
  /// scratch0 (its divergence impulse in scratch1 is zero).
  std::vector<std::uint8_t> asleep;
  std::vector<Real> restTime, sleepDensity, restPressure;
  /// Where the particle was when its rest timer started, m: it must stay
  /// near it for the whole window (sleep.cpp).
  std::vector<Vec3> restAnchor;
  /// Particles awake in this step (all with sleeping off).
  std::size_t awakeCount = 0;
  /// Scratch of the sleep passes: per particle, whether it changes state.
  std::vector<std::uint8_t> sleepChange;
  /// As workCosts, with a sleeping particle costing one unit: the running
  /// sum the solvers' and the integration's loops are cut by.
  std::vector<std::uint64_t> awakeCosts;

  /// The vorticity model's angular velocity ω per particle, 1/s
  /// (FluidDef::vorticity, forces/vorticity_bender2017.h), and its scratch
  /// (the next step's ω): sized with the particles when `spinning`, empty
  /// otherwise.
  std::vector<Vec3> omega, omegaNext;
  bool spinning = false;

  /// The pressure's time average (FluidWorld::startPressureAverage): per
  /// particle Σ p dt, Pa·s, and Σ dt, s, over the steps since its start;
  /// sized with the particles when `averagingPressure`, empty otherwise.
  /// Not saved: a restored world starts its average anew.
  std::vector<Real> pressureSum, pressureTime;
  bool averagingPressure = false;

  /// Every per-particle array above that carries state from one step to
  /// the next, by name, for FluidWorld::save and restore (fluid_world_snapshot.cpp):
  /// a new per-particle array is added here, one line, and saving, restoring
  /// and their checks follow. Scratch that a step rebuilds before reading
  /// (the neighbour lists, DFSPH's own arrays) stays out.
  template <class Fn>
  void forEachParticleArray(Fn&& fn) {
    fn("x", x);
    fn("v", v);
    fn("a", a);
    fn("rho", rho);
    fn("p", p);
    fn("volume", volume);
    fn("id", id);
    fn("scratch0", scratch0);  // DFSPH: the density solve's pressure (its warm start)
    fn("scratch1", scratch1);  // DFSPH: the divergence solve's impulse (its warm start)
    fn("asleep", asleep);      // sleeping (sleep.h): its state and timers
    fn("rest_time", restTime);
    fn("sleep_density", sleepDensity);
    fn("rest_pressure", restPressure);
    fn("rest_anchor", restAnchor);
    if (spinning) fn("omega", omega);  // the vorticity model's ω
  }

  /// The boundary sets by slot (boundary/boundary_sets.h).
  SlotPool<BoundarySlot> sets;
  /// The static sets' samples by cell (hideCoveredStaticSamples); derived
  /// from the sets, stale when a static set comes or goes.
  StaticSampleIndex staticIndex;

  // Boundary samples taking part in this step, gathered from the active sets.
  // Ψ_b = ρ0 V_b is stored so that the loops multiply once.
  std::vector<Vec3> bx, bv;
  std::vector<Real> bpsi;
  std::vector<std::uint32_t> bset;  ///< slot of the sample's set
  bool anyLoadReported = false;
  /// Scratch of gatherBoundarySamples: per fluid-grid cell, whether fluid
  /// lies within a cell of it; per sample of a set, whether it is kept.
  std::vector<std::uint8_t> nearFluid, sampleKept;

  UniformGrid fluidGrid, boundaryGrid;
  NeighborLists fluidNbrs, boundaryNbrs;
  /// Running sum of the particles' shares of a neighbour loop (a fixed part
  /// and the fluid neighbours), n + 1 entries from 0: the step's particle
  /// loops are cut into ranges of equal cost (Parallel).
  std::vector<std::uint64_t> workCosts;
  /// dW/dr / r of each entry of fluidNbrs and of boundaryNbrs, 1/m⁵, so that
  /// ∇W_ij = x_ij · fluidGradScale[k]. Computed once per step with the
  /// densities; the solvers' iterations and the non-pressure forces read it
  /// instead of taking a square root and evaluating the kernel per pair.
  std::vector<Real> fluidGradScale, boundaryGradScale;
  /// Acceleration of fluid particle i caused by boundary sample k, one per
  /// entry of boundaryNbrs (filled only when a set reports its load). The
  /// sample's force is −m a, summed per set in a fixed order after the step.
  std::vector<Vec3> boundaryPairAccel;

  /// diagnose()'s partial sums, one per fixed block of particles.
  std::vector<DiagnosticBlock> diagnosticBlocks;

  Aabb fluidBounds;
  bool staticVolumesDirty = true;
  /// The step this step would have taken without StepContext::dtLimit
  /// (CFL, dt_max, solver bounds), s: a step cut short to land on a frame
  /// or a Bullet tick is a fraction dt/naturalDt of it.
  double naturalDt = 0;
};

/// Appends fluid particles at `x` with velocities `v` (zero past v's end),
/// density ρ0, no pressure, fresh ids; returns the first one's slot. The one
/// place where particles are added: every per-particle array of WorldState
/// grows here.
std::size_t appendFluidParticles(WorldState& s, std::span<const Vec3> x, std::span<const Vec3> v,
                                 Real restDensity);

/// Removes the particles whose `remove` flag (one per particle) is non-zero,
/// keeping the others' order and ids; returns how many went. The one place
/// where particles are removed: every per-particle array of WorldState
/// shrinks here.
std::size_t removeFluidParticles(WorldState& s, std::span<const std::uint8_t> remove);

}  // namespace flotsam
