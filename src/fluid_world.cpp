#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include "forces/non_pressure.h"
#include "solvers/pressure_solver.h"
#include "world_state.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace flotsam {

namespace {
using Clock = std::chrono::steady_clock;
double secondsBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}
}  // namespace

namespace {

// Steps whose adaptive size falls below this fraction of dt_max are taken as
// a blow-up: a healthy fluid never needs a millionth of its largest step.
constexpr double kCollapsedDtFraction = 1e-6;
// Explicit Laplacian viscosity is stable for dt ≤ 0.1 h² / ν (h the smoothing
// length, 2r); past it the viscous term overshoots and rings.
constexpr double kViscousDtFactor = 0.1;
// Speed assumed when the scene gives no way to move (no gravity, no initial
// velocity), m/s: only sets the stiffness of an otherwise idle fluid.
constexpr Real kMinExpectedSpeed = Real(0.1);
// Speed of sound as a multiple of the expected maximum speed: density
// fluctuates by about (v/c)² = 1%.
constexpr Real kSoundSpeedFactor = 10;

template <class T>
void applyPermutation(std::vector<T>& data, const std::vector<std::uint32_t>& perm) {
  if (data.size() != perm.size()) return;
  std::vector<T> out(data.size());
  for (std::size_t k = 0; k < perm.size(); ++k) out[k] = data[perm[k]];
  data.swap(out);
}

std::uint64_t fnv1a(std::uint64_t h, const void* data, std::size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ULL;
  }
  return h;
}

bool positive(Real v) { return std::isfinite(v) && v > 0; }
bool nonNegative(Real v) { return std::isfinite(v) && v >= 0; }

// Σ_k W(x_k) over the rest lattice (spacing 2r) around a particle, itself
// included, 1/m³: ≈ 1/(2r)³, to within 0.01% for the cubic spline and 3.4%
// above it for Wendland C2 (its support of two spacings is too short for
// its lattice sum to be a partition of unity).
Real latticeKernelSum(KernelType kernel, Real radius) {
  const Real spacing = 2 * radius;
  return visitKernel(kernel, 4 * radius, [&](const auto& K) {
    Real sum = 0;
    for (int a = -2; a <= 2; ++a)
      for (int b = -2; b <= 2; ++b)
        for (int c = -2; c <= 2; ++c) sum += K.W(spacing * Vec3(Real(a), Real(b), Real(c)).norm());
    return sum;
  });
}

}  // namespace

// The mass makes the rest lattice read ρ0: m = ρ0 / Σ_k W(x_k). With
// m = ρ0 (2r)³ a Wendland block would start 3.4% compressed; WCSPH then
// pushes it apart over many steps, but DFSPH removes the whole error in its
// first step and the dam break blew up in 208 steps.
FluidWorld::FluidWorld(const FluidDef& def) : m_def(def), m_s(std::make_unique<State>()) {
  const Real d = 2 * def.particleRadius;
  m_mass = def.particleRadius > 0 ? def.restDensity / latticeKernelSum(def.kernel, def.particleRadius)
                                  : def.restDensity * d * d * d;
  if (m_def.boundaryViscosity < 0) m_def.boundaryViscosity = m_def.viscosity;
}

FluidWorld::~FluidWorld() = default;

std::unique_ptr<FluidWorld> FluidWorld::create(const FluidDef& def, std::string* error) {
  auto fail = [&](const std::string& message) -> std::unique_ptr<FluidWorld> {
    if (error) *error = message;
    return nullptr;
  };
  if (!positive(def.particleRadius)) return fail("particle_radius: must be > 0 m");
  if (!positive(def.restDensity)) return fail("rest_density: must be > 0 kg/m³");
  if (!nonNegative(def.viscosity)) return fail("viscosity: must be >= 0 m²/s");
  if (!std::isfinite(def.boundaryViscosity)) return fail("boundary_viscosity: must be finite");
  if (!nonNegative(def.surfaceTension)) return fail("surface_tension: must be >= 0");
  if (!std::isfinite(def.stiffness)) return fail("stiffness: must be finite");
  if (!positive(def.cfl)) return fail("cfl: must be > 0");
  if (!positive(def.dtMax)) return fail("dt_max: must be > 0 s");
  if (!std::isfinite(def.fixedDt)) return fail("fixed_dt: must be finite");
  if (!positive(def.maxDensityError)) return fail("max_density_error: must be > 0");
  if (!positive(def.maxDivergenceError)) return fail("max_divergence_error: must be > 0");
  if (def.maxIterations < 1) return fail("max_iterations: must be >= 1");
  if (!def.gravity.allFinite()) return fail("gravity: must be finite");
  auto solver = makePressureSolver(def.solver);
  if (!solver)
  {
    std::string names;
    for (std::string_view n : pressureSolverNames()) names += (names.empty() ? "" : ", ") + std::string(n);
    return fail("solver: unknown solver \"" + def.solver + "\" (available: " + names + ")");
  }
  std::unique_ptr<FluidWorld> world(new FluidWorld(def));
  world->m_solver = std::move(solver);
  return world;
}

std::size_t FluidWorld::particleCount() const { return m_s->x.size(); }
std::span<const Vec3> FluidWorld::positions() const { return m_s->x; }
std::span<const Vec3> FluidWorld::velocities() const { return m_s->v; }
std::span<Vec3> FluidWorld::correctablePositions() { return m_s->x; }
std::span<Vec3> FluidWorld::correctableVelocities() { return m_s->v; }
std::span<const Real> FluidWorld::densities() const { return m_s->rho; }
std::span<const Real> FluidWorld::pressures() const { return m_s->p; }
std::span<const std::uint32_t> FluidWorld::ids() const { return m_s->id; }

std::size_t FluidWorld::boundaryParticleCount() const {
  std::size_t n = 0;
  for (const BoundarySlot& set : m_s->sets)
    if (set.alive) n += set.local.size();
  return n;
}

std::size_t FluidWorld::addParticles(std::span<const Vec3> positions,
                                     std::span<const Vec3> velocities) {
  State& s = *m_s;
  const std::size_t first = s.x.size();
  const std::size_t n = positions.size();
  s.x.insert(s.x.end(), positions.begin(), positions.end());
  for (std::size_t i = 0; i < n; ++i)
    s.v.push_back(i < velocities.size() ? velocities[i] : Vec3::Zero());
  s.a.resize(first + n, Vec3::Zero());
  s.rho.resize(first + n, m_def.restDensity);
  s.p.resize(first + n, 0);
  s.scratch0.resize(first + n, 0);
  s.scratch1.resize(first + n, 0);
  // Ids continue from the largest so far, which survives reordering.
  std::uint32_t next = 0;
  for (std::uint32_t id : s.id) next = std::max(next, id + 1);
  for (std::size_t i = 0; i < n; ++i) s.id.push_back(next + std::uint32_t(i));
  return first;
}

std::size_t FluidWorld::addBlock(const Vec3& lo, const Vec3& hi, const Vec3& velocity,
                                 const std::function<bool(const Vec3&)>& keep) {
  const Real r = m_def.particleRadius;
  const std::vector<Vec3> lattice = latticeInBox(lo, hi, r);
  // Overlapping blocks: a lattice point closer than half a spacing to an
  // existing particle counts as taken. Existing particles are bucketed by
  // spacing-sized cells, so only the 27 cells around a point are looked at.
  const Real d = 2 * r;
  const State& s = *m_s;
  auto cellKey = [d](const Vec3& p, int dx, int dy, int dz) {
    const Eigen::Array3d c = (p.template cast<double>() / double(d)).array().floor();
    const auto pack = [](double v, int off) {
      return std::uint64_t(std::int64_t(v) + off + (1 << 20)) & 0x1fffff;
    };
    return pack(c[0], dx) | pack(c[1], dy) << 21 | pack(c[2], dz) << 42;
  };
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> buckets;
  for (std::size_t i = 0; i < s.x.size(); ++i) buckets[cellKey(s.x[i], 0, 0, 0)].push_back(std::uint32_t(i));
  auto taken = [&](const Vec3& p) {
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const auto it = buckets.find(cellKey(p, dx, dy, dz));
          if (it == buckets.end()) continue;
          for (std::uint32_t e : it->second)
            if ((s.x[e] - p).squaredNorm() < Real(0.25) * d * d) return true;
        }
    return false;
  };
  std::vector<Vec3> accepted;
  accepted.reserve(lattice.size());
  for (const Vec3& p : lattice)
    if ((!keep || keep(p)) && !taken(p)) accepted.push_back(p);
  const std::vector<Vec3> v(accepted.size(), velocity);
  addParticles(accepted, v);
  return accepted.size();
}

namespace {
// Threads for the volumes of a set of `samples`: one for a small body, whose
// few samples would cost less than opening a parallel region (thousands of
// bodies each opening one spent their set-up waking threads).
int smallSetThreads(std::size_t samples) {
  constexpr std::size_t kSerialBelow = 4096;
  return samples < kSerialBelow ? 1 : 0;
}
}  // namespace

BoundaryId FluidWorld::addBoundary(const BoundaryDef& def) {
  State& s = *m_s;
  std::size_t slot = s.sets.size();
  if (!s.freeSets.empty()) {  // the lowest free slot, as a scan would find
    std::pop_heap(s.freeSets.begin(), s.freeSets.end(), std::greater<>());
    slot = s.freeSets.back();
    s.freeSets.pop_back();
  } else {
    s.sets.emplace_back();
  }
  BoundarySlot& set = s.sets[slot];
  const std::uint32_t generation = set.generation + 1;
  set = BoundarySlot{};
  set.alive = true;
  set.generation = generation;
  set.motion = def.motion;
  set.reportLoad = def.reportLoad;
  set.local = def.localPoints;
  set.state.rotation = def.rotation.normalized();
  set.state.translation = def.translation;
  set.world.resize(set.local.size());
  const Mat3 R = set.state.rotation.toRotationMatrix();
  for (std::size_t k = 0; k < set.local.size(); ++k)
    set.world[k] = R * set.local[k] + set.state.translation;
  if (!set.local.empty()) {
    set.localBounds = {set.local[0], set.local[0]};
    for (const Vec3& p : set.local) {
      set.localBounds.lo = set.localBounds.lo.cwiseMin(p);
      set.localBounds.hi = set.localBounds.hi.cwiseMax(p);
    }
  }
  if (def.motion == BoundaryMotion::Static)
    s.staticVolumesDirty = true;
  else
    set.volume = akinciVolumes(set.local, m_def.kernel, supportRadius(), smallSetThreads(set.local.size()));
  return {std::uint32_t(slot + 1), generation};
}

namespace {
BoundarySlot* findSet(std::vector<BoundarySlot>& sets, BoundaryId id) {
  if (id.isNull() || id.index > sets.size()) return nullptr;
  BoundarySlot& set = sets[id.index - 1];
  return set.alive && set.generation == id.generation ? &set : nullptr;
}
}  // namespace

bool FluidWorld::removeBoundary(BoundaryId id) {
  BoundarySlot* set = findSet(m_s->sets, id);
  if (!set) return false;
  if (set->motion == BoundaryMotion::Static) m_s->staticVolumesDirty = true;
  const std::uint32_t generation = set->generation;
  *set = BoundarySlot{};
  set->generation = generation;
  m_s->freeSets.push_back(id.index - 1);
  std::push_heap(m_s->freeSets.begin(), m_s->freeSets.end(), std::greater<>());
  return true;
}

bool FluidWorld::setRigidState(BoundaryId id, const RigidState& state) {
  BoundarySlot* set = findSet(m_s->sets, id);
  if (!set || set->motion != BoundaryMotion::Rigid) return false;
  set->state = state;
  set->state.rotation.normalize();
  return true;
}

std::optional<BoundaryLoad> FluidWorld::load(BoundaryId id) const {
  BoundarySlot* set = findSet(m_s->sets, id);
  if (!set) return std::nullopt;
  return set->load;
}

std::span<const Vec3> FluidWorld::boundaryPositions(BoundaryId id) const {
  BoundarySlot* set = findSet(m_s->sets, id);
  if (!set) return {};
  return set->world;
}

void FluidWorld::updateBoundaryVolumes(int threads) {
  State& s = *m_s;
  // Static sets are one solid as far as the fluid can tell: a wall sample next
  // to another wall's samples must count them, or corners get too much volume.
  std::vector<Vec3> all;
  for (const BoundarySlot& set : s.sets)
    if (set.alive && set.motion == BoundaryMotion::Static)
      all.insert(all.end(), set.world.begin(), set.world.end());
  const std::vector<Real> volume = akinciVolumes(all, m_def.kernel, supportRadius(), threads);
  std::size_t k = 0;
  for (BoundarySlot& set : s.sets)
    if (set.alive && set.motion == BoundaryMotion::Static) {
      set.volume.assign(volume.begin() + std::ptrdiff_t(k),
                        volume.begin() + std::ptrdiff_t(k + set.world.size()));
      k += set.world.size();
    }
  s.staticVolumesDirty = false;
}

namespace {
// Bounds of the finite points; an empty box at the origin when there are none.
Aabb finiteBounds(std::span<const Vec3> x) {
  Aabb bounds{Vec3::Constant(std::numeric_limits<Real>::max()),
              Vec3::Constant(std::numeric_limits<Real>::lowest())};
  for (const Vec3& p : x)
    if (p.allFinite()) {
      bounds.lo = bounds.lo.cwiseMin(p);
      bounds.hi = bounds.hi.cwiseMax(p);
    }
  if (!(bounds.lo.array() <= bounds.hi.array()).all()) bounds = Aabb{};
  return bounds;
}
}  // namespace

void FluidWorld::reorder() {
  State& s = *m_s;
  // Along a Z-curve of the cells of the grid prepareStep builds next (the
  // same points, bounds and cell size): neighbours are near in memory, and
  // the particles of a cell are consecutive, so that the search, taking its
  // queries in index order, gathers a cell's candidates once for all of
  // them, and lays the lists out in the order the solvers' loops read them.
  // Measured on a 0.5 m layer of 100k particles (30 DFSPH steps): with the
  // particles in the grid's row-major cell order, DFSPH's iterations took
  // 30% longer (neighbours a slab apart in memory); with the queries taken
  // in cell order over a Z-curve not aligned with the cells, the lists came
  // in an order of their own and the iterations took 25% longer.
  s.fluidGrid.build(s.x, supportRadius(), finiteBounds(s.x), false);
  const std::vector<std::uint32_t> perm = s.fluidGrid.zOrder(s.x);
  applyPermutation(s.x, perm);
  applyPermutation(s.v, perm);
  applyPermutation(s.rho, perm);
  applyPermutation(s.p, perm);
  applyPermutation(s.id, perm);
  applyPermutation(s.scratch0, perm);
  applyPermutation(s.scratch1, perm);
}

namespace {
// World bounds of a set from its local bounds' eight corners.
Aabb worldBounds(const BoundarySlot& set) {
  const Mat3 R = set.state.rotation.toRotationMatrix();
  Aabb world{Vec3::Constant(std::numeric_limits<Real>::max()),
             Vec3::Constant(std::numeric_limits<Real>::lowest())};
  for (int c = 0; c < 8; ++c) {
    const Vec3 corner((c & 1) ? set.localBounds.hi[0] : set.localBounds.lo[0],
                      (c & 2) ? set.localBounds.hi[1] : set.localBounds.lo[1],
                      (c & 4) ? set.localBounds.hi[2] : set.localBounds.lo[2]);
    const Vec3 p = R * corner + set.state.translation;
    world.lo = world.lo.cwiseMin(p);
    world.hi = world.hi.cwiseMax(p);
  }
  return world;
}

bool overlaps(const Aabb& a, const Aabb& b) {
  return (a.lo.array() <= b.hi.array()).all() && (a.hi.array() >= b.lo.array()).all();
}
}  // namespace

void FluidWorld::prepareStep(int threads, StepTimes* times) {
  const auto searchStart = Clock::now();
  State& s = *m_s;
  const int nthreads = threads > 0 ? threads : 0;
  const Real support = supportRadius();
  if (m_def.reorderInterval > 0 && m_steps % std::uint64_t(m_def.reorderInterval) == 0) reorder();
  if (s.staticVolumesDirty) updateBoundaryVolumes(threads);

  const std::size_t n = s.x.size();
  const Aabb bounds = finiteBounds(s.x);
  s.fluidBounds = bounds;
  const Aabb reach = bounds.inflated(support);

  // Gather the boundary samples that can touch the fluid this step. A set
  // whose bounds are farther than the support from every fluid particle is
  // left out entirely: its samples are neither moved nor searched.
  s.bx.clear();
  s.bv.clear();
  s.bpsi.clear();
  s.bset.clear();
  s.anyLoadReported = false;
  for (std::size_t slot = 0; slot < s.sets.size(); ++slot) {
    BoundarySlot& set = s.sets[slot];
    set.load = BoundaryLoad{};
    set.active = false;
    if (!set.alive || set.local.empty()) continue;
    const Mat3 R = set.state.rotation.toRotationMatrix();
    if (n == 0 || !overlaps(worldBounds(set), reach)) continue;
    set.active = true;
    s.anyLoadReported = s.anyLoadReported || set.reportLoad;
    const std::size_t first = s.bx.size();
    const std::size_t count = set.local.size();
    s.bx.resize(first + count);
    s.bv.resize(first + count);
    if (set.motion == BoundaryMotion::Rigid) {
      const RigidState st = set.state;
#pragma omp parallel for schedule(static) num_threads(nthreads) if (nthreads != 1)
      for (std::size_t k = 0; k < count; ++k) {
        const Vec3 w = R * set.local[k] + st.translation;
        set.world[k] = w;
        s.bx[first + k] = w;
        s.bv[first + k] = st.linearVelocity + st.angularVelocity.cross(w - st.translation);
      }
    } else {
      std::copy(set.world.begin(), set.world.end(), s.bx.begin() + std::ptrdiff_t(first));
      std::fill(s.bv.begin() + std::ptrdiff_t(first), s.bv.end(), Vec3::Zero());
    }
    for (std::size_t k = 0; k < count; ++k) s.bpsi.push_back(m_def.restDensity * set.volume[k]);
    s.bset.insert(s.bset.end(), count, std::uint32_t(slot));
  }

  constexpr std::size_t kMaxCells = std::size_t(1) << 24;
  s.fluidGrid.build(s.x, support, bounds, false, kMaxCells, threads);
  s.boundaryGrid.build(s.bx, support, reach, true, kMaxCells, threads);
  buildNeighborLists(s.fluidGrid, s.x, s.x, support, true, s.fluidNbrs, threads);
  buildNeighborLists(s.boundaryGrid, s.bx, s.x, support, false, s.boundaryNbrs, threads);
  const auto densityStart = Clock::now();
  if (times) times->search = secondsBetween(searchStart, densityStart);

  // Density, ρ_i = m W(0) + Σ_j m W_ij + Σ_b Ψ_b W_ib (Akinci 2012, eq. 6),
  // and the pairs' kernel gradients, from one distance per pair.
  const Real m = m_mass;
  s.volume.resize(n);
  resizeWithoutCopy(s.fluidGradScale, s.fluidNbrs.indices.size());
  resizeWithoutCopy(s.boundaryGradScale, s.boundaryNbrs.indices.size());
  visitKernel(m_def.kernel, support, [&](const auto& K) {
    const Real w0 = K.W0();
#pragma omp parallel for schedule(static) num_threads(nthreads) if (nthreads != 1)
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 xi = s.x[i];
      Real fluid = w0;
      for (std::uint32_t k = s.fluidNbrs.begin[i]; k < s.fluidNbrs.end[i]; ++k) {
        const Real r = (xi - s.x[s.fluidNbrs.indices[k]]).norm();
        fluid += K.W(r);
        s.fluidGradScale[k] = K.dWdrOverR(r);
      }
      Real solid = 0;
      for (std::uint32_t k = s.boundaryNbrs.begin[i]; k < s.boundaryNbrs.end[i]; ++k) {
        const std::uint32_t b = s.boundaryNbrs.indices[k];
        const Real r = (xi - s.bx[b]).norm();
        solid += s.bpsi[b] * K.W(r);
        s.boundaryGradScale[k] = K.dWdrOverR(r);
      }
      s.rho[i] = m * fluid + solid;
      s.volume[i] = m / s.rho[i];
    }
  });
  if (times) times->density = secondsBetween(densityStart, Clock::now());
}

void FluidWorld::computeDensities(int threads) { prepareStep(threads); }

void FluidWorld::computeNonPressure(double dt, int threads) {
  State& s = *m_s;
  NonPressureParams params;
  params.gravity = m_def.gravity;
  params.restDensity = m_def.restDensity;
  params.viscosity = m_def.viscosity;
  params.boundaryViscosity = m_def.boundaryViscosity;
  params.surfaceTension = m_def.surfaceTension;
  params.smoothingLength = 2 * m_def.particleRadius;
  computeNonPressureAccelerations(m_def.kernel, supportRadius(), params, s, threads);
  limitFreeBodyFriction(params, m_mass, Real(dt), s, threads);
}

double FluidWorld::maxSpeed() const {
  const State& s = *m_s;
  Real v2 = 0;
  for (const Vec3& v : s.v) {
    const Real q = v.squaredNorm();
    // NaN fails the comparison; diagnose() reports it.
    if (q > v2) v2 = q;
  }
  return std::sqrt(double(v2));
}

Real FluidWorld::deriveStiffness() const {
  Real speed = m_def.expectedSpeed;
  if (!(speed > 0)) {
    const State& s = *m_s;
    const Real g = m_def.gravity.norm();
    Real v0 = 0;
    for (const Vec3& v : s.v) v0 = std::max(v0, v.norm());
    for (const BoundarySlot& set : s.sets)
      if (set.alive && set.motion == BoundaryMotion::Rigid)
        v0 = std::max(v0, set.state.linearVelocity.norm());
    Real drop = 0;
    if (g > 0 && !s.x.empty()) {
      const Vec3 up = -m_def.gravity / g;
      Real top = std::numeric_limits<Real>::lowest(), bottom = std::numeric_limits<Real>::max();
      for (const Vec3& p : s.x) {
        top = std::max(top, up.dot(p));
        bottom = std::min(bottom, up.dot(p));
      }
      // A solid above the fluid may fall into it: its height counts too.
      for (const BoundarySlot& set : s.sets)
        if (set.alive)
          for (const Vec3& p : set.world) {
            bottom = std::min(bottom, up.dot(p));
            if (set.motion == BoundaryMotion::Rigid) top = std::max(top, up.dot(p));
          }
      drop = std::max(Real(0), top - bottom);
    }
    speed = std::max(kMinExpectedSpeed, std::sqrt(2 * g * drop + v0 * v0));
  }
  const Real c = kSoundSpeedFactor * speed;
  return c * c;
}

Real FluidWorld::stiffness() const {
  if (m_stiffness > 0) return m_stiffness;
  return m_def.stiffness > 0 ? m_def.stiffness : deriveStiffness();
}

double FluidWorld::nextTimeStep() const {
  if (m_def.fixedDt > 0) return m_def.fixedDt;
  double dt = m_def.dtMax;
  const double v = maxSpeed();
  if (v > 0) dt = std::min(dt, double(m_def.cfl) * 2.0 * double(m_def.particleRadius) / v);
  // Solids near the fluid move its particles too: a fast body must not cross
  // more than the CFL fraction of a particle per step either.
  const State& s = *m_s;
  const Aabb reach = s.fluidBounds.inflated(supportRadius());
  double solidSpeed = 0;
  for (const BoundarySlot& set : s.sets) {
    if (!set.alive || set.motion != BoundaryMotion::Rigid || set.local.empty()) continue;
    if (!overlaps(worldBounds(set), reach)) continue;
    const Real arm = set.localBounds.lo.cwiseAbs().cwiseMax(set.localBounds.hi.cwiseAbs()).norm();
    solidSpeed = std::max(solidSpeed, double(set.state.linearVelocity.norm() +
                                             set.state.angularVelocity.norm() * arm));
  }
  if (solidSpeed > 0)
    dt = std::min(dt, double(m_def.cfl) * 2.0 * double(m_def.particleRadius) / solidSpeed);
  dt = std::min(dt, m_solver->maxTimeStep(*this));
  const double nu = std::max(m_def.viscosity, m_def.boundaryViscosity);
  if (nu > 0) {
    const double h = 2.0 * double(m_def.particleRadius);
    dt = std::min(dt, kViscousDtFactor * h * h / nu);
  }
  return dt;
}

void FluidWorld::integrate(double dt, int threads) {
  State& s = *m_s;
  const int nthreads = threads > 0 ? threads : 0;
  const Real h = Real(dt);
  const std::size_t n = s.x.size();
  // Symplectic Euler: the new velocity moves the particle.
#pragma omp parallel for schedule(static) num_threads(nthreads) if (nthreads != 1)
  for (std::size_t i = 0; i < n; ++i) {
    s.v[i] += h * s.a[i];
    s.x[i] += h * s.v[i];
  }
}

std::size_t FluidWorld::confine(int threads) {
  if (!m_def.confinement) return 0;
  State& s = *m_s;
  const Aabb box = *m_def.confinement;
  const int nthreads = threads > 0 ? threads : 0;
  const std::ptrdiff_t n = std::ptrdiff_t(s.x.size());
  std::size_t rescued = 0;
#pragma omp parallel for schedule(static) num_threads(nthreads) if (nthreads != 1) reduction(+ : rescued)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    Vec3& x = s.x[std::size_t(i)];
    Vec3& v = s.v[std::size_t(i)];
    bool moved = false;
    for (int a = 0; a < 3; ++a) {
      if (x[a] < box.lo[a]) {
        x[a] = box.lo[a];
        v[a] = std::max(v[a], Real(0));
        moved = true;
      } else if (x[a] > box.hi[a]) {
        x[a] = box.hi[a];
        v[a] = std::min(v[a], Real(0));
        moved = true;
      }
    }
    rescued += moved ? 1 : 0;
  }
  return rescued;
}

void FluidWorld::computeLoads() {
  State& s = *m_s;
  if (!s.anyLoadReported) return;
  // Serial and in list order: the load is the same bit for bit whatever the
  // thread count (no per-thread partial sums).
  std::vector<Eigen::Vector3d> force(s.sets.size(), Eigen::Vector3d::Zero());
  std::vector<Eigen::Vector3d> torque(s.sets.size(), Eigen::Vector3d::Zero());
  std::vector<std::size_t> contacts(s.sets.size(), 0);
  const double m = m_mass;
  const std::size_t n = s.x.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t begin = s.boundaryNbrs.begin[i], end = s.boundaryNbrs.end[i];
    for (std::uint32_t k = begin; k < end; ++k) {
      const std::uint32_t b = s.boundaryNbrs.indices[k];
      const std::uint32_t slot = s.bset[b];
      if (!s.sets[slot].reportLoad) continue;
      // The sample feels exactly minus what it does to the fluid particle.
      const Eigen::Vector3d f = -m * s.boundaryPairAccel[k].cast<double>();
      const Eigen::Vector3d arm = (s.bx[b] - s.sets[slot].state.translation).cast<double>();
      force[slot] += f;
      torque[slot] += arm.cross(f);
      ++contacts[slot];
    }
  }
  for (std::size_t slot = 0; slot < s.sets.size(); ++slot) {
    s.sets[slot].load.force = force[slot].cast<Real>();
    s.sets[slot].load.torque = torque[slot].cast<Real>();
    s.sets[slot].load.contacts = contacts[slot];
  }
}

void FluidWorld::diagnose(StepStats& stats, int threads) {
  State& s = *m_s;
  const std::size_t n = s.x.size();
  const double rho0 = m_def.restDensity;
  // Partial sums over fixed blocks of particles, added in block order: in
  // parallel, and the same bits whatever the thread count.
  constexpr std::size_t kBlock = 4096;
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  s.diagnosticBlocks.resize(blocks);
  const int nthreads = threads > 0 ? threads : 0;
#pragma omp parallel for schedule(static) num_threads(nthreads) if (nthreads != 1)
  for (std::size_t blk = 0; blk < blocks; ++blk) {
    State::DiagnosticBlock d;
    for (std::size_t i = blk * kBlock; i < std::min(n, (blk + 1) * kBlock); ++i) {
      const double err = std::max(0.0, (double(s.rho[i]) - rho0) / rho0);
      d.sumErr += err;
      d.maxErr = std::max(d.maxErr, err);
      const double q = s.v[i].cast<double>().squaredNorm();
      d.ke += q;
      d.v2max = std::max(d.v2max, q);
      if (!s.x[i].allFinite() || !s.v[i].allFinite()) d.finite = false;
      if (m_def.domain && !m_def.domain->contains(s.x[i])) ++d.escaped;
    }
    s.diagnosticBlocks[blk] = d;
  }
  double sumErr = 0, maxErr = 0, ke = 0, v2max = 0;
  bool finite = true;
  std::size_t escaped = 0;
  for (const State::DiagnosticBlock& d : s.diagnosticBlocks) {
    sumErr += d.sumErr;
    maxErr = std::max(maxErr, d.maxErr);
    ke += d.ke;
    v2max = std::max(v2max, d.v2max);
    finite = finite && d.finite;
    escaped += d.escaped;
  }
  stats.avgDensityError = n ? sumErr / double(n) : 0;
  stats.maxDensityError = maxErr;
  stats.kineticEnergy = 0.5 * double(m_mass) * ke;
  stats.maxSpeed = std::sqrt(v2max);
  stats.escapedParticles = escaped;
  stats.activeBoundaryParticles = s.bx.size();
  if (!finite || !std::isfinite(ke)) stats.flags |= kStepNonFinite;
  if (n && double(escaped) > double(m_def.escapeFraction) * double(n)) stats.flags |= kStepEscaped;
}

StepStats FluidWorld::step(const StepContext& ctx) {
  StepStats stats;
  if (m_steps == 0 && m_stiffness == 0) {
    m_stiffness = m_def.stiffness > 0 ? m_def.stiffness : deriveStiffness();
    m_solver->initialize(*this, *m_s);
  }
  prepareStep(ctx.threads, &stats.times);
  double dt = nextTimeStep();
  if (m_def.fixedDt <= 0 && dt < kCollapsedDtFraction * m_def.dtMax) stats.flags |= kStepDtCollapsed;
  m_s->naturalDt = dt;
  if (ctx.dtLimit > 0) dt = std::min(dt, ctx.dtLimit);
  auto t = Clock::now();
  computeNonPressure(dt, ctx.threads);
  auto next = Clock::now();
  stats.times.nonPressure = secondsBetween(t, next);
  t = next;
  stats.solverIterations = m_solver->solve(*this, *m_s, dt, ctx.threads);
  stats.divergenceIterations = m_solver->divergenceIterations();
  if (!m_solver->converged()) stats.flags |= kStepSolverNotConverged;
  next = Clock::now();
  stats.times.pressure = secondsBetween(t, next);
  t = next;
  integrate(dt, ctx.threads);
  stats.rescuedParticles = confine(ctx.threads);
  computeLoads();
  m_time += dt;
  ++m_steps;
  stats.dt = dt;
  diagnose(stats, ctx.threads);
  stats.times.integrate = secondsBetween(t, Clock::now());
  return stats;
}

std::uint64_t FluidWorld::stateHash() const {
  const State& s = *m_s;
  std::uint64_t h = 0xcbf29ce484222325ULL;
  h = fnv1a(h, s.x.data(), s.x.size() * sizeof(Vec3));
  h = fnv1a(h, s.v.data(), s.v.size() * sizeof(Vec3));
  return h;
}

}  // namespace flotsam
