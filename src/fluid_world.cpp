// FluidWorld: creation, accessors, adding fluid and the order of a step's
// phases, each in its own file: boundary/boundary_sets.cpp (the sets and
// gathering their samples), density.cpp, forces/non_pressure.cpp, the
// pressure solvers in solvers/, integration.cpp, boundary/boundary_loads.cpp,
// time_step.cpp, diagnostics.cpp, neighbors/reorder.cpp.
#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include "boundary/boundary_loads.h"
#include "boundary/boundary_sets.h"
#include "density.h"
#include "diagnostics.h"
#include "emission.h"
#include "fluid_def_check.h"
#include "forces/air_drag_gissler2017.h"
#include "forces/non_pressure.h"
#include "forces/surface_tension_akinci2013.h"
#include "forces/viscosity_weiler2018.h"
#include "forces/vorticity_bender2017.h"
#include "integration.h"
#include "neighbors/reorder.h"
#include "sleep.h"
#include "solvers/pressure_solver.h"
#include "time_step.h"
#include "world_state.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>

namespace flotsam {

namespace {
using Clock = std::chrono::steady_clock;
double secondsBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}
}  // namespace

// The mass makes the rest lattice read ρ0: m = ρ0 / Σ_k W(x_k). With
// m = ρ0 (2r)³ a Wendland block would start 3.4% compressed, which DFSPH
// removes in its first step, violently.
FluidWorld::FluidWorld(const FluidDef& def) : m_def(def), m_s(std::make_unique<WorldState>()) {
  const Real d = 2 * def.particleRadius;
  m_mass = def.particleRadius > 0
               ? def.restDensity / latticeKernelSum(def.kernel, def.particleRadius)
               : def.restDensity * d * d * d;
  if (m_def.boundaryViscosity < 0) m_def.boundaryViscosity = m_def.viscosity;
  m_s->spinning = def.vorticity.has_value();  // ω stored only with the model on
  if (def.particleRadius > 0) initEmitters(*m_s, m_def);
  for (std::size_t i = 0; i < m_def.emitters.size(); ++i)
    m_emitterIds.push_back(EmitterId{m_nextSourceSerial++, 1});
  for (std::size_t i = 0; i < m_def.drains.size(); ++i)
    m_drainIds.push_back(DrainId{m_nextSourceSerial++, 1});
}

std::unique_lock<std::shared_mutex> FluidWorld::lockForChange() {
  if (m_holder.load() == std::this_thread::get_id()) return {};
  return std::unique_lock(m_stepping);
}

FluidWorld::QueryHold FluidWorld::holdQueriesOff() {
  if (m_holder.load() == std::this_thread::get_id()) return QueryHold(nullptr);
  m_stepping.lock();
  m_holder.store(std::this_thread::get_id());
  return QueryHold(this);
}

FluidWorld::QueryHold::~QueryHold() {
  if (!m_world) return;
  m_world->m_holder.store(std::thread::id{});
  m_world->m_stepping.unlock();
}

Result<EmitterId> FluidWorld::addEmitter(const EmitterDef& def) {
  std::string problems;
  for (const std::string& e : validateEmitter(def, "emitter"))
    problems += (problems.empty() ? "" : "; ") + e;
  if (problems.empty() && emitterLayerSize(def, double(m_def.particleRadius)) > kMaxEmitterLayer)
    problems = "emitter: one layer would hold more than " + std::to_string(kMaxEmitterLayer) +
               " particles at r = " + std::to_string(double(m_def.particleRadius)) + " m";
  if (problems.empty() && m_nextSourceSerial == std::numeric_limits<std::uint32_t>::max())
    problems = "emitter: no handles left";
  if (!problems.empty()) return fail(problems);
  // Not while a step of another thread runs: it reads the lists.
  const auto stepping = lockForChange();
  EmitterDef opened = def;
  opened.start = std::max(opened.start, m_time);
  if (opened.stop < opened.start) opened.stop = opened.start;
  m_s->emitters.push_back(makeEmitterRun(opened, m_def.particleRadius));
  m_def.emitters.push_back(opened);
  m_emitterIds.push_back(EmitterId{m_nextSourceSerial++, 1});
  return m_emitterIds.back();
}

bool FluidWorld::removeEmitter(EmitterId id) {
  const auto stepping = lockForChange();
  const auto it = std::find(m_emitterIds.begin(), m_emitterIds.end(), id);
  if (id.isNull() || it == m_emitterIds.end()) return false;
  const auto k = it - m_emitterIds.begin();
  m_emitterIds.erase(it);
  m_def.emitters.erase(m_def.emitters.begin() + k);
  m_s->emitters.erase(m_s->emitters.begin() + k);
  return true;
}

Result<DrainId> FluidWorld::addDrain(const DrainDef& def) {
  std::string problems;
  for (const std::string& e : validateDrain(def, "drain"))
    problems += (problems.empty() ? "" : "; ") + e;
  if (problems.empty() && m_nextSourceSerial == std::numeric_limits<std::uint32_t>::max())
    problems = "drain: no handles left";
  if (!problems.empty()) return fail(problems);
  const auto stepping = lockForChange();
  m_def.drains.push_back(def);
  m_drainIds.push_back(DrainId{m_nextSourceSerial++, 1});
  return m_drainIds.back();
}

bool FluidWorld::removeDrain(DrainId id) {
  const auto stepping = lockForChange();
  const auto it = std::find(m_drainIds.begin(), m_drainIds.end(), id);
  if (id.isNull() || it == m_drainIds.end()) return false;
  m_def.drains.erase(m_def.drains.begin() + (it - m_drainIds.begin()));
  m_drainIds.erase(it);
  return true;
}

FluidWorld::~FluidWorld() = default;

bool FluidWorld::setGravity(const Vec3& gravity) {
  if (!gravity.allFinite()) return false;
  m_def.gravity = gravity;
  return true;
}

Result<std::unique_ptr<FluidWorld>> FluidWorld::create(const FluidDef& def) {
  // The settings first (fluid_def.cpp), then the solver by name.
  if (Result<void> checked = checkFluidDef(def); !checked) return fail(checked.error());
  auto solver = makePressureSolver(def.solver);
  if (!solver) {
    std::string names;
    for (std::string_view n : pressureSolverNames())
      names += (names.empty() ? "" : ", ") + std::string(n);
    return fail("solver: unknown solver \"" + def.solver + "\" (available: " + names + ")");
  }
  std::unique_ptr<FluidWorld> world(new FluidWorld(def));
  world->m_solver = std::move(solver);
  world->m_implicitViscosity = def.viscositySolver == "implicit";
  if (world->m_implicitViscosity && def.particleRadius > 0)
    world->m_viscosityScale = Real(latticeShearViscosityScale(def.kernel, def.particleRadius));
  return world;
}

std::size_t FluidWorld::particleCount() const { return m_s->x.size(); }
std::span<const Vec3> FluidWorld::positions() const { return m_s->x; }
std::span<const Vec3> FluidWorld::velocities() const { return m_s->v; }
std::span<Vec3> FluidWorld::correctablePositions() { return m_s->x; }
std::span<Vec3> FluidWorld::correctableVelocities() { return m_s->v; }
std::span<const Real> FluidWorld::densities() const { return m_s->rho; }
std::span<const Real> FluidWorld::pressures() const { return m_s->p; }

void FluidWorld::startPressureAverage() {
  WorldState& s = *m_s;
  s.averagingPressure = true;
  s.pressureSum.assign(s.x.size(), 0);
  s.pressureTime.assign(s.x.size(), 0);
}

std::vector<Real> FluidWorld::averagedPressures() const {
  const WorldState& s = *m_s;
  std::vector<Real> out(s.p.begin(), s.p.end());
  if (!s.averagingPressure) return out;
  for (std::size_t i = 0; i < out.size(); ++i)
    if (s.pressureTime[i] > 0) out[i] = s.pressureSum[i] / s.pressureTime[i];
  return out;
}
std::span<const std::uint32_t> FluidWorld::ids() const { return m_s->id; }
std::span<const std::uint8_t> FluidWorld::asleep() const { return m_s->asleep; }
std::size_t FluidWorld::awakeParticleCount() const { return m_s->awakeCount; }
std::span<const Vec3> FluidWorld::angularVelocities() const { return m_s->omega; }

std::size_t FluidWorld::boundaryParticleCount() const {
  std::size_t n = 0;
  for (const BoundarySlot& set : m_s->sets)
    if (set.alive) n += set.local.size();
  return n;
}

std::size_t FluidWorld::addParticles(std::span<const Vec3> positions,
                                     std::span<const Vec3> velocities) {
  return appendFluidParticles(*m_s, positions, velocities, m_def.restDensity);
}

std::size_t FluidWorld::removeParticlesIn(const Aabb& box) {
  WorldState& s = *m_s;
  std::vector<std::uint8_t> remove(s.x.size());
  bool any = false;
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    remove[i] = box.contains(s.x[i]) ? 1 : 0;
    any = any || remove[i];
  }
  return any ? removeFluidParticles(s, remove) : 0;
}

std::uint64_t FluidWorld::emittedParticles() const { return m_s->emittedParticles; }
std::uint64_t FluidWorld::drainedParticles() const { return m_s->drainedParticles; }

std::size_t FluidWorld::addBlock(const Vec3& lo, const Vec3& hi, const Vec3& velocity,
                                 const std::function<bool(const Vec3&)>& keep) {
  const Real r = m_def.particleRadius;
  const std::vector<Vec3> lattice = latticeInBox(lo, hi, r);
  // Overlapping blocks: a lattice point closer than half a spacing to an
  // existing particle counts as taken; the grid's 27 cells around a point
  // hold every particle that close.
  const Real d = 2 * r;
  const WorldState& s = *m_s;
  UniformGrid existing;
  existing.build(s.x, d / 2, finiteBounds(s.x), false);
  auto taken = [&](const Vec3& p) {
    bool near = false;
    existing.forEachCandidate(p, [&](std::uint32_t e) {
      near = near || (s.x[e] - p).squaredNorm() < Real(0.25) * d * d;
    });
    return near;
  };
  std::vector<Vec3> accepted;
  accepted.reserve(lattice.size());
  for (const Vec3& p : lattice)
    if ((!keep || keep(p)) && !taken(p)) accepted.push_back(p);
  const std::vector<Vec3> v(accepted.size(), velocity);
  addParticles(accepted, v);
  return accepted.size();
}

BoundaryId FluidWorld::addBoundary(const BoundaryDef& def) {
  if (!nonNegative(def.adhesion)) return {};
  if (!def.localVolumes.empty()) {
    if (def.motion != BoundaryMotion::Rigid || def.localVolumes.size() != def.localPoints.size())
      return {};
    for (const Real v : def.localVolumes)
      if (!(v > 0) || !std::isfinite(v)) return {};
  }
  return addBoundarySet(*m_s, def, m_def.kernel, supportRadius());
}
bool FluidWorld::removeBoundary(BoundaryId id) { return removeBoundarySet(*m_s, id); }
bool FluidWorld::setRigidState(BoundaryId id, const RigidState& state) {
  return setBoundaryRigidState(*m_s, id, state);
}

bool FluidWorld::setAdhesion(BoundaryId id, Real adhesion) {
  BoundarySlot* set = m_s->sets.find(id);
  if (!set || !nonNegative(adhesion)) return false;
  set->adhesion = adhesion;
  return true;
}

std::optional<BoundaryLoad> FluidWorld::load(BoundaryId id) const {
  const BoundarySlot* set = m_s->sets.find(id);
  if (!set) return std::nullopt;
  return set->load;
}

std::span<const Vec3> FluidWorld::boundaryPositions(BoundaryId id) const {
  const BoundarySlot* set = m_s->sets.find(id);
  if (!set) return {};
  return set->world;
}

std::vector<BoundaryId> FluidWorld::boundarySets() const {
  std::vector<BoundaryId> ids;
  for (std::uint32_t slot = 0; slot < m_s->sets.size(); ++slot)
    if (m_s->sets[slot].alive) ids.push_back(m_s->sets.handleOf<BoundaryTag>(slot));
  return ids;
}

namespace {
// The step's loops over particles, cut by the particles' costs
// (WorldState::workCosts, set by prepareStep).
Parallel balancedOn(const TaskSystem& tasks, const WorldState& s) {
  return Parallel(&tasks, s.workCosts);
}
// The loops that skip sleeping particles (sleep.h), cut by the awake
// particles' costs; with sleeping off, balancedOn's.
Parallel awakeBalancedOn(const TaskSystem& tasks, const WorldState& s, bool sleep) {
  return sleep ? Parallel(&tasks, s.awakeCosts) : balancedOn(tasks, s);
}
}  // namespace

namespace {
// The region the neighbour grid spans: every finite particle, except water
// that fell far past every wall and body (fallLevel), farther than the
// rest of the fluid is deep, plus the support, beyond its bounds. Such water
// can meet nothing again; left out, it falls on with no neighbours (its lists
// are empty, so no particle in the grid lists it either), and it no longer
// stretches the grid: one particle that passed a tank's floor and fell for
// ever had grown the search from 1.5 to 68 ms a step within 4 s, and a
// grid past 2^24 cells widens its cells until every particle shares a few.
// `leavesOut` says whether any particle lies outside the region.
Aabb searchRegion(const WorldState& s, const Vec3& gravity, Real support, bool& leavesOut) {
  leavesOut = false;
  const FallLevel level = fallLevel(s, gravity, support);
  if (!std::isfinite(double(level.past))) return finiteBounds(s.x);
  const Vec3 lowest = Vec3::Constant(std::numeric_limits<Real>::lowest());
  const Vec3 highest = Vec3::Constant(std::numeric_limits<Real>::max());
  Aabb all{highest, lowest}, kept{highest, lowest};
  bool fell = false;
  for (const Vec3& p : s.x) {
    if (!p.allFinite()) continue;
    all = Aabb{all.lo.cwiseMin(p), all.hi.cwiseMax(p)};
    if (level.down.dot(p) > level.past) {
      fell = true;
    } else {
      kept = Aabb{kept.lo.cwiseMin(p), kept.hi.cwiseMax(p)};
    }
  }
  if (!(all.lo.array() <= all.hi.array()).all()) return Aabb{};
  if (!fell || !(kept.lo.array() <= kept.hi.array()).all()) return all;
  // The fluid's own depth along gravity: water falls that far past the
  // level with its neighbours (a stream off a ledge, a sheet).
  const Real depth = level.down.cwiseAbs().dot(kept.hi - kept.lo);
  const Aabb grown = kept.inflated(support + depth);
  const Aabb region{grown.lo.cwiseMax(all.lo), grown.hi.cwiseMin(all.hi)};
  leavesOut =
      (region.lo.array() > all.lo.array()).any() || (region.hi.array() < all.hi.array()).any();
  return leavesOut ? region : all;
}
}  // namespace

void FluidWorld::prepareStep(const TaskSystem& tasks, StepTimes* times) {
  const Parallel par(&tasks);
  const auto searchStart = Clock::now();
  WorldState& s = *m_s;
  const Real support = supportRadius();
  bool leavesOut = false;
  const Aabb bounds = searchRegion(s, m_def.gravity, support, leavesOut);
  if (m_def.reorderInterval > 0 && m_steps % std::uint64_t(m_def.reorderInterval) == 0)
    reorderParticles(s, support, bounds, leavesOut, par);
  if (s.staticVolumesDirty) updateStaticVolumes(s, m_def.kernel, support, par);

  s.fluidBounds = bounds;
  const Aabb reach = bounds.inflated(support);
  constexpr std::size_t kMaxCells = std::size_t(1) << 24;
  s.fluidGrid.build(s.x, support, bounds, leavesOut, kMaxCells, par);
  s.fluidGrid.markNeighborhoods(s.nearFluid);
  gatherBoundarySamples(s, m_def.restDensity, m_def.particleRadius, reach, s.nearFluid, par);
  s.boundaryGrid.build(s.bx, support, reach, true, kMaxCells, par);
  s.fluidNbrs.keepDistances = s.boundaryNbrs.keepDistances = true;  // for the densities
  // The last step's gradient scales give their storage to this step's
  // distances, which the density pass turns into scales in place: one
  // array per list, not two (computeDensitiesAndGradients).
  s.fluidNbrs.distances2.swap(s.fluidGradScale);
  s.boundaryNbrs.distances2.swap(s.boundaryGradScale);
  buildNeighborLists(s.fluidGrid, s.x, s.x, support, true, s.fluidNbrs, par);
  buildNeighborLists(s.boundaryGrid, s.bx, s.x, support, false, s.boundaryNbrs, par);
  // Each particle's share of the neighbour loops: its fluid neighbours
  // (the pressure solve's iterations visit those alone) and a fixed part.
  constexpr std::uint64_t kParticleCost = 8;
  const std::size_t n = s.x.size();
  s.workCosts.resize(n + 1);
  s.workCosts[0] = 0;
  for (std::size_t i = 0; i < n; ++i)
    s.workCosts[i + 1] =
        s.workCosts[i] + kParticleCost + (s.fluidNbrs.end[i] - s.fluidNbrs.begin[i]);
  const auto densityStart = Clock::now();
  if (times) times->search = secondsBetween(searchStart, densityStart);

  computeDensitiesAndGradients(s, m_def.kernel, support, m_mass, balancedOn(tasks, s));
  if (times) times->density = secondsBetween(densityStart, Clock::now());
}

void FluidWorld::computeDensities(int threads) { prepareStep(taskSystem({.threads = threads})); }

void FluidWorld::computeNonPressure(double dt, int iterationCap, const TaskSystem& tasks,
                                    StepStats& stats) {
  WorldState& s = *m_s;
  const Parallel par = awakeBalancedOn(tasks, s, m_def.sleep);
  NonPressureParams params;
  params.gravity = m_def.gravity;
  params.restDensity = m_def.restDensity;
  // The pair term's ν: under the implicit solve scaled so that the rest
  // lattice shears at the ν asked for (latticeShearViscosityScale).
  params.viscosity = m_viscosityScale * m_def.viscosity;
  params.boundaryViscosity = m_viscosityScale * m_def.boundaryViscosity;
  // Akinci 2013's cohesion is its own pass (below), not the pair loop's.
  const bool akinci = m_def.surfaceTensionModel != kDefaultSurfaceTensionModel;
  params.surfaceTension = akinci ? 0 : m_def.surfaceTension;
  params.artificialViscosity = Real(artificialViscosityNu(m_def));
  params.smoothingLength = 2 * m_def.particleRadius;
  if (m_implicitViscosity) {
    // Gravity and cohesion explicitly, then the viscous solve on top.
    NonPressureParams inviscid = params;
    inviscid.viscosity = inviscid.boundaryViscosity = 0;
    computeNonPressureAccelerations(m_def.kernel, supportRadius(), inviscid, s, par);
    if (!m_viscous) m_viscous = std::make_unique<ImplicitViscosityScratch>();
    const int cap = iterationCap > 0 ? std::min(iterationCap, m_def.viscosityMaxIterations)
                                     : m_def.viscosityMaxIterations;
    // A light free body's friction limit inside the matrix: applied after
    // the solve it unbalanced it (freeBodyFrictionKeep).
    const std::vector<Real> keep = freeBodyFrictionKeep(params, m_mass, Real(dt), s);
    const ImplicitViscosityResult solve = solveViscosityWeiler2018(
        params, Real(dt), m_def.viscosityMaxError, cap, s, *m_viscous, par, keep);
    stats.viscosityIterations = solve.iterations;
    if (!solve.converged) stats.flags |= kStepSolverNotConverged;
  } else {
    computeNonPressureAccelerations(m_def.kernel, supportRadius(), params, s, par);
    limitFreeBodyFriction(params, m_mass, Real(dt), s, par);
  }
  // After the friction's limit, which scales the friction's pairs only.
  const bool cohesive = akinci && m_def.surfaceTension > 0;
  const bool adhesive = anyAdhesion(s);
  if (cohesive || adhesive) {
    const SurfaceTensionAkinci2013Params tension{cohesive ? m_def.surfaceTension : 0,
                                                 m_def.restDensity, m_mass, supportRadius()};
    addSurfaceTensionAkinci2013(tension, adhesive, s, m_surfaceNormals, par);
  }
  if (m_def.airDrag) {
    const AirDragParams air{*m_def.airDrag, m_def.restDensity, m_mass, m_def.particleRadius,
                            supportRadius()};
    addAirDrag(air, Real(dt), s, par);
  }
  if (m_def.vorticity) {
    const MicropolarParams spin{*m_def.vorticity, m_def.restDensity, 2 * m_def.particleRadius};
    stepMicropolar(spin, Real(dt), s, par);
  }
}

Real FluidWorld::stiffness() const {
  if (m_stiffness > 0) return m_stiffness;
  return m_def.stiffness > 0 ? m_def.stiffness : deriveStiffness(m_def, *m_s);
}

double FluidWorld::nextTimeStep(const StepContext& ctx) const {
  double dt = m_def.fixedDt > 0
                  ? m_def.fixedDt
                  : chooseTimeStep(m_def, *m_s, m_solver->maxTimeStep(*this), ctx.stretchCfl);
  if (ctx.dtLimit > 0) dt = std::min(dt, ctx.dtLimit);
  return dt;
}

const TaskSystem& FluidWorld::taskSystem(const StepContext& ctx) {
  if (ctx.tasks) return *ctx.tasks;
  const int threads = ctx.threads > 0 ? ctx.threads : defaultThreadCount();
  if (!m_pool || m_pool->threadCount() != threads) {
    m_pool.reset();  // its threads end before the new pool's start
    m_pool = std::make_unique<ThreadPool>(threads);
  }
  return m_pool->taskSystem();
}

StepStats FluidWorld::step(const StepContext& ctx) {
  const auto stepping = lockForChange();
  StepStats stats;
  if (m_steps == 0 && m_stiffness == 0) {
    m_stiffness = m_def.stiffness > 0 ? m_def.stiffness : deriveStiffness(m_def, *m_s);
    m_solver->initialize(*this, *m_s);
  }
  const TaskSystem& tasks = taskSystem(ctx);
  prepareStep(tasks, &stats.times);
  const SleepRule sleepRules = sleepRule(m_def);
  if (m_def.sleep) {
    const auto sleepStart = Clock::now();
    updateSleep(*m_s, sleepRules, balancedOn(tasks, *m_s));
    stats.times.search += secondsBetween(sleepStart, Clock::now());
  } else {
    m_s->awakeCount = m_s->x.size();
  }
  stats.awakeParticles = m_s->awakeCount;
  const Parallel par = awakeBalancedOn(tasks, *m_s, m_def.sleep);
  double dt = nextTimeStep();
  if (m_def.fixedDt <= 0 && dt < kCollapsedDtFraction * healthyTimeStep(m_def, m_stiffness))
    stats.flags |= kStepDtCollapsed;
  if (ctx.stretchCfl > 0) dt = nextTimeStep({.stretchCfl = ctx.stretchCfl});
  m_s->naturalDt = dt;
  if (ctx.dtLimit > 0) dt = std::min(dt, ctx.dtLimit);
  auto t = Clock::now();
  // The emitters' held particles move at their emitters' velocities from
  // the start of the step: the viscous solve takes them as known, and a
  // thread hangs from its tap instead of falling with it.
  if (!m_def.emitters.empty()) holdParticlesAtEmitters(*m_s, m_def, m_time, par);
  computeNonPressure(dt, ctx.maxIterations, tasks, stats);
  auto next = Clock::now();
  stats.times.nonPressure = secondsBetween(t, next);
  t = next;
  const int iterationCap = ctx.maxIterations > 0 ? std::min(ctx.maxIterations, m_def.maxIterations)
                                                 : m_def.maxIterations;
  stats.solverIterations = m_solver->solve(*this, *m_s, dt, iterationCap, par);
  if (m_s->averagingPressure) {
    WorldState& s = *m_s;
    par.forEach(s.p.size(), [&](std::size_t i) {
      s.pressureSum[i] += Real(dt) * s.p[i];
      s.pressureTime[i] += Real(dt);
    });
  }
  stats.divergenceIterations = m_solver->divergenceIterations();
  if (!m_solver->converged()) stats.flags |= kStepSolverNotConverged;
  next = Clock::now();
  stats.times.pressure = secondsBetween(t, next);
  t = next;
  if (!m_def.emitters.empty()) rehold(*m_s, m_def, par);
  integrate(*m_s, dt, par);
  if (m_def.sleep) advanceRestTimers(*m_s, sleepRules, m_def.restDensity, dt, par);
  stats.rescuedParticles = m_def.confinement ? confine(*m_s, *m_def.confinement, par) : 0;
  computeBoundaryLoads(*m_s, m_mass);
  // Drains and emitters change the particle count: after the loads, which
  // read this step's neighbour lists, and with loops cut by length (the
  // costs are the old particles').
  const Parallel plain(&tasks);
  if (!m_def.drains.empty()) stats.drainedParticles = drainParticles(*m_s, m_def, plain);
  if (!m_def.emitters.empty()) stats.emittedParticles = emitParticles(*m_s, m_def, m_time + dt);
  const bool resized = stats.drainedParticles > 0 || stats.emittedParticles > 0;
  // What a drain took leaves the count and what an emitter added joins it
  // awake: the count the next step solves, all of them when nothing sleeps.
  if (resized) {
    if (!m_def.sleep) m_s->awakeCount = m_s->x.size();
    stats.awakeParticles = m_s->awakeCount;
  }
  m_time += dt;
  ++m_steps;
  stats.dt = dt;
  diagnose(*m_s, m_def, m_mass, stats, resized ? plain : par);
  stats.times.integrate = secondsBetween(t, Clock::now());
  return stats;
}

std::uint64_t FluidWorld::stateHash() const { return hashState(*m_s); }

}  // namespace flotsam
