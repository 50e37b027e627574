// Divergence-free SPH (Bender & Koschier 2015, "Divergence-free smoothed
// particle hydrodynamics", SCA; and 2017, "Divergence-free SPH for
// incompressible and viscous fluids", IEEE TVCG 23(3), cited [BK17] below).
//
// Two pressure solves per step, both Jacobi iterations on the same operator:
//   (1) divergence: make Dρ/Dt = 0 for the velocities the step starts with
//       ([BK17] Alg. 2; the paper runs it at the end of the previous step on
//       the new positions, which are the positions this step starts from;
//       the non-pressure accelerations are computed before it here);
//   (2) constant density: make the predicted density ρ* = ρ0 for the
//       velocities after the non-pressure accelerations ([BK17] Alg. 3).
// Pressure acceleration, in the symmetric form that conserves momentum
// between fluid particles (as wcsph.cpp):
//   a_i = −Σ_j m (p_i/ρ_i² + p_j/ρ_j²) ∇W_ij − Σ_b Ψ_b (p_i + p_b)/ρ_i² ∇W_ib
// (the wall term is the boundary pressure force of Akinci et al. 2012,
// eq. 10, with the boundary volume V_b of eq. 4 in Ψ_b = ρ0 V_b)
// with the wall sample's pressure mirrored from the fluid particle exactly as
// wcsph.cpp does (for the density solve p_b = p_i + ρ_i g·(x_b − x_i), the
// hydrostatic extrapolation of Adami et al. 2012, which makes a submerged
// body feel the pressure at its face, the pair's p_i + p_b clipped at zero
// (wall_pressure.h); for the divergence solve p_b = p_i, since that
// pressure has no hydrostatic part). Both solvers thus push on a
// wall and on a body with the same law, and a body's load is exactly minus
// the wall terms on the fluid (WorldState::boundaryPairAccel).
//
// Factor ([BK17] eq. 11, in the form that yields a pressure rather than
// the SCA paper's κ_i = p_i/ρ_i):
//   α_i = ρ_i² / (|Σ_j m ∇W_ij + Σ_b Ψ_b ∇W_ib|² + Σ_j |m ∇W_ij|²).
// Density solve, source ρ*_i − ρ0 with
//   ρ*_i = ρ_i + dt Σ_j m (u_i − u_j)·∇W_ij + dt Σ_b Ψ_b (u_i − v_b)·∇W_ib,
//   u = v* + dt a(p),  update  p_i += α_i max(0, ρ*_i − ρ0) / dt²;
// divergence solve, source Dρ_i/Dt (the same sums for u = v + dt a(p^v)),
//   update  p^v_i += α_i max(0, Dρ_i/Dt) / dt.
// The α is the Jacobi diagonal of the mirrored force: with G = G_f + G_b
// (the fluid and wall gradient sums) the particle's own part is (G + G_b)·G
// rather than the paper's one-sided |G|². The two agree wherever fluid and
// wall samples together fill the kernel (G = 0); at a surge front's tip on
// the floor the one-sided α is about twice too long a step and bounces
// particles off the floor.
//
// The divergence solve acts only where the velocities would leave a
// particle compressed (ρ_i + dt Dρ_i/Dt > ρ0): a rarefied particle that is
// being compressed is filling up, not violating incompressibility (solving
// for it anyway threw a dam break's spray sheet apart).
//
// The clamp to compression only is the paper's: an update adds pressure
// where the particle is compressed and never takes it away, so no pressure
// is negative and a free surface (ρ < ρ0) does not pull. A projected update,
// p ← max(0, p + α·source), which could also lower a pressure, was rejected:
// it diverges on the checkerboard mode, and damped it carries errors from
// step to step (bench/results/2core-x86_64/NOTES.md).
//
// Strong coupling with free bodies (Gissler, Peer, Band, Bender, Teschner
// 2019, "Interlinked SPH pressure solvers for strong fluid-rigid coupling",
// ACM TOG 38(1), sec. 4): a rigid set whose RigidState gives an inverse mass
// or inertia is a body whose velocity is part of both solves. In every
// iteration its linear and angular velocity are those its pressure force and
// torque of the current iterate give it (V = V_base + dt W F(p), W the
// inverse mass matrix, F exactly minus its samples' terms on the fluid), and
// its samples' velocities v_b = v + ω × r_b enter the next density rate. The
// paper mirrors the fluid's pressure onto the samples, as here, in its
// Akinci-boundary variant; its separate pressure unknowns for the samples
// are not used: the body enters the linear system through its six velocity
// unknowns instead. The Jacobi diagonal alone does not see them: every
// particle under a light body would push it as if alone, and with n such
// particles the body's mode is overshot about 2 n m / M times (m a particle's,
// M the body's mass), which sent a 0.001 ρ0 cube off at 3 km/s. So the
// update is preconditioned with the diagonal plus the body's exact rank-6
// part, inverted by the Sherman–Morrison–Woodbury identity: with y = p/ρ²,
// the matrix D + 2m J W Jᵀ (D the fluid diagonal, J_i = [G_ib; T_ib] the
// particle's gradient and moment sums over the body's samples) gives
//   Δp_i = α_i s_i⁺ scale − α_i J_iᵀ λ,  λ = (W⁻¹/2m + Σ_i J_i J_iᵀ α_i/ρ_i²)⁻¹ Σ_i J_i α_i s_i⁺/ρ_i²,
// so a body's mode converges in one iteration whatever its mass, and a heavy
// body (W → 0) leaves the update as it was. A pressure the correction would
// take below zero is clipped at zero. Bodies are coupled one by one: each
// body's correction is exact for it alone, and a particle touching k
// bodies takes the mean of their k corrections, never more than the
// largest of them. Their sum took the share of the particle's pressure
// that each correction removes k times: in the Valley at a coarse radius,
// particles pressed between light and heavy bricks packed 5 mm apart blew
// the solve up within one step (100 iterations, fluid at 4·10⁵ m/s). A
// particle touching one body is unchanged. The mean costs a resting
// two-box stack: it walks 2.59 r in 5 s against 1.91 r with the sum (both
// far from the 0.25 r asked; README, "Known defects"). Taking the mean
// only once a solve's error had doubled over its least was tried: the
// switch within a solve threw a particle of the shipped Valley at 6.5 m/s.
// The viscous force of the step on the body (non-pressure pairs) and its
// external acceleration are in V_base of the density solve, so the body's
// velocity at the end of the solve is exactly the one its owner integrates
// from the reported load.
//
// Each iteration recomputes a(p) from the running pressures (not from their
// increments): the wall term is not linear in p (the max of the
// extrapolation), and the final velocity change is then a single symmetric
// sum, whose total momentum is zero to the rounding of one pass. Errors are
// summed in fixed point (deterministic whatever the thread count; see
// errorUnits), in the same pass that takes the next Jacobi update, so that an
// iteration is two parallel loops: the accelerations, and the density rates
// with the update.
#include "dfsph_jacobi.h"
#include "pressure_solver.h"

#include "../kernels/sph_kernels.h"
#include "../sleep.h"
#include "../world_state.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace flotsam {

namespace {

// Particles with fewer fluid and wall neighbours than this sit at a free
// surface; the divergence solve leaves them alone (their Dρ/Dt describes a
// surface moving, not fluid compressing), as SPlisHSPlasH's
// TimeStepDFSPH::divergenceSolve does. A full neighbourhood on the rest
// lattice at support 4r has 26.
constexpr std::size_t kMinDivergenceNeighbors = 20;
// Warm starts: the density pressure in Pa (independent of dt), the
// divergence pressure as the impulse p^v dt, Pa·s. Both halved, as in
// SPlisHSPlasH's TimeStepDFSPH: the update only adds pressure, so a warm
// start too high cannot be taken back within the step; more, and the
// settled tank's pressure grows noisy and then blows up (bench/results/
// 2core-x86_64/NOTES.md).
constexpr Real kDensityWarmStart = Real(0.5);
constexpr Real kDivergenceWarmStart = Real(0.5);
// Least iterations per solve: the density solve at least twice, as [BK17]
// Alg. 3 (a dam break's few compressed particles at a wall otherwise pass
// the average tolerance and go through the wall); the divergence solve's
// "at least once" of Alg. 2 is not copied (it makes the settled tank's
// pressure noisy). Both measured in bench/results/2core-x86_64/NOTES.md.
constexpr int kMinDensityIterations = 2;
constexpr int kMinDivergenceIterations = 0;
// A step cut to less than this share of its natural length (to land on a
// frame, a tick or a dtLimit) is cut short (see solveWith): it removes less
// of the density error the step starts with, and the next step's warm start
// keeps less of its pressure. The coupling's ticks, split evenly into
// steps, stay above it whenever a tick holds two steps or more, and so do
// the budget's shortened steps.
constexpr Real kCutShare = Real(0.5);

// The longest step the density solve carries: over a step the water falls
// g dt² before its pressure acts, which compresses it against a floor by
// g dt² / 2r, and the Jacobi iterations that remove that grow faster than
// the step (a settled 0.6 m lake at r = 18 mm: 8, 16, 25 and 31 iterations
// a step at 0.7%, 1.5%, 2.7% and 3.9%; bench/results/2core-x86_64/NOTES.md).
// Past a few percent the solves stop at their caps and still water blows
// up: a first step of 1/60 s at r = 18 mm (7.6%) threw water 2.3 m up, and a
// 0.1 m tank at rest at r = 2.5 mm reached 1.4 m/s within 0.1 s at 3% (the
// ViscousFlows test), 0.14 m/s at 2% and 0.12 m/s at 1.5% and 1%. The
// bound, √(0.02 · 2r / |g|), is 5 ms at r = 6.1 mm and 8.6 ms at 18 mm, so
// dt_max's 5 ms still sets the step of still water above r = 6.1 mm.
constexpr double kMaxFallCompression = 0.02;

// Push-out speed (see solveWith): that of a fall through one particle
// diameter, √(2 |g| 2r), at least kMinPushOutSpeed without gravity.
constexpr Real kMinPushOutSpeed = Real(0.1);  // m/s
Real pushOutSpeed(const FluidDef& def) {
  return std::max(kMinPushOutSpeed, std::sqrt(2 * def.gravity.norm() * 2 * def.particleRadius));
}

class Dfsph final : public PressureSolver, private dfsph::Jacobi {
 public:
  void initialize(FluidWorld&, WorldState&) override {}

  int solve(FluidWorld& world, WorldState& s, double dt, int maxIterations,
            const Parallel& par) override {
    m_converged = true;
    m_divergenceIterations = 0;
    if (s.x.empty() || !(dt > 0)) return 0;
    return visitKernel(world.def().kernel, world.supportRadius(), [&](const auto& K) {
      return solveWith(K, world, s, Real(dt), maxIterations, par);
    });
  }

  // No acoustic bound, but one of gravity's (see kMaxFallCompression); the
  // world's CFL, viscous and dt_max bounds apply as well.
  [[nodiscard]] double maxTimeStep(const FluidWorld& world) const override {
    const FluidDef& def = world.def();
    const double g = double(def.gravity.norm());
    if (!(g > 0)) return std::numeric_limits<double>::infinity();
    return std::sqrt(kMaxFallCompression * 2.0 * double(def.particleRadius) / g);
  }

  void addMemory(std::vector<MemoryItem>& out) const override {
    addJacobiMemory(out);
    out.push_back(
        {"DFSPH last density pressure", MemoryScale::Particle, capacityBytes(m_lastPressure)});
  }
  [[nodiscard]] bool converged() const override { return m_converged; }
  [[nodiscard]] int divergenceIterations() const override { return m_divergenceIterations; }

 private:
  template <class Kernel>
  int solveWith(const Kernel& K, FluidWorld& world, WorldState& s, Real dt, int maxIterations,
                const Parallel& par) {
    const FluidDef& def = world.def();
    const std::size_t n = s.x.size();
    const Context c{s, world.particleMass(), def.restDensity, dt, def.gravity, par};
    for (auto* v : {&m_alpha, &m_pr2, &m_source, &m_pv, &m_wallVelocity, &m_wallReach})
      v->resize(n);
    for (auto* v : {&m_u, &m_base, &m_aDiv, &m_aDens, &m_wallGrad, &m_wallHead}) v->resize(n);
    m_rigid.gatherBodies(s);
    computeFactors(K, c);
    if (!m_rigid.empty()) m_rigid.gatherContacts(s, m_alpha, c.m, c.g, c.par);

    // (1) Divergence solve on the velocities the step starts with: source
    // Dρ/Dt ([BK17] eq. 9), error max(0, Dρ/Dt) dt/ρ0.
    c.par.forEach(n, [&](std::size_t i) {
      m_base[i] = s.v[i];
      m_pv[i] = s.scratch1[i] / dt;
    });
    const Solve divergence{Mirror::Plain, kDivergenceWarmStart,   1 / dt,
                           dt / c.rho0,   def.maxDivergenceError, kMinDivergenceIterations};
    auto divergenceSource = [&](std::size_t i) {
      const std::size_t count = s.fluidNbrs.of(i).size() + s.boundaryNbrs.of(i).size();
      if (count < kMinDivergenceNeighbors || s.rho[i] + dt * m_source[i] <= c.rho0) m_source[i] = 0;
    };
    const int divergenceIterations =
        iterate(c, divergence, maxIterations, m_pv, m_aDiv, divergenceSource);
    const bool divergenceConverged = m_lastConverged;
    m_divergenceIterations = divergenceIterations;
    // The bodies enter the density solve with the divergence solve's
    // pressure, the step's viscous load and their external accelerations
    // applied, as the fluid enters it with m_base below.
    for (DfsphRigidCoupling::CoupledBody& body : m_rigid.bodies) {
      body.baseV = body.v0 + dt * (body.invMass.cwiseProduct(body.force + body.viscousForce) +
                                   body.externalLinear);
      body.baseW = body.w0 + dt * (body.invInertia * (body.torque + body.viscousTorque) +
                                   body.externalAngular);
    }
    c.par.forEach(n, [&](std::size_t i) { s.scratch1[i] = m_pv[i] * dt; });

    // (2) Constant-density solve on v* = v + Δv_divergence + dt a_nonpressure:
    // source ρ*_i − ρ0 ([BK17] sec. 3.3), error max(0, ρ* − ρ0)/ρ0.
    c.par.forEach(n, [&](std::size_t i) { m_base[i] = s.v[i] + dt * (m_aDiv[i] + s.a[i]); });
    const Solve density{Mirror::Hydrostatic, kDensityWarmStart,   1 / (dt * dt),
                        1 / c.rho0,          def.maxDensityError, kMinDensityIterations};
    // A step cut short (to land on a frame, a Bullet tick or a game's
    // dtLimit) removes its share dt/naturalDt of the density error the step
    // starts with, at most with twice a full step's pressure: a full step
    // removes the error within naturalDt, and under the same pressure the
    // first dt of it removes share² of it; removing share of it takes
    // 1/share times that pressure, and all of it 1/share² times. So a step
    // cut below kCutShare of its length removes share² / kCutShare of the
    // error. Without the cap a 10 µs step took hundreds of times a full
    // step's pressure, which kicked the water and entered the next step's
    // warm start (bench/results/2core-x86_64/NOTES.md, "A step cut short").
    const Real share = s.naturalDt > 0 ? Real(std::min(1.0, double(dt) / s.naturalDt)) : Real(1);
    const Real errorShare = share >= kCutShare ? share : share * share / kCutShare;
    // Next to a coupled body the compression is removed no faster than the
    // push-out speed (as Box2D's contact push-out limit): a particle squeezed
    // between a heavy body and the floor is compressed by 10% and more, and
    // removing that within a step moves body and particle apart at
    // 0.1 · 2r / dt, which threw a 20 ρ0 cube back up at twice its landing
    // speed (energy from nowhere). The velocity part (dt Dρ/Dt) is never
    // limited, so the body is still stopped within the step.
    const Real pushOut = c.rho0 * pushOutSpeed(def) * dt / (2 * def.particleRadius);
    auto densitySource = [&](std::size_t i) {
      Real error = errorShare * (s.rho[i] - c.rho0);
      if (!m_rigid.empty() && m_rigid.contactBegin[i] < m_rigid.contactBegin[i + 1])
        error = std::min(error, pushOut);
      m_source[i] = error + dt * m_source[i];
    };
    // The density pressure the last step ended with (its warm start's base),
    // for the pressure reported below and for a step cut short.
    m_lastPressure.resize(n);
    c.par.forEach(n, [&](std::size_t i) { m_lastPressure[i] = s.scratch0[i]; });
    const int densityIterations =
        iterate(c, density, maxIterations, s.scratch0, m_aDens, densitySource);
    m_converged = divergenceConverged && m_lastConverged;

    // The pressure reported (WorldState::p) is what acted over the last two
    // steps. A step's is the two solves' sum, Pa: both accelerations act for
    // the same dt (in the settled tank the divergence part adds 0.1%). But
    // in still water the density solve's alternates from step to step, as
    // each step ends where its warm start lets the iterations stop, so a
    // reading every other step (a probe at half the step rate) saw one phase
    // of it (bench/results/2core-x86_64/NOTES.md, "The pressure's swing").
    // The mean of two steps' density pressure takes the swing out and lags
    // half a step.
    c.par.forEach(n, [&](std::size_t i) {
      s.a[i] += m_aDiv[i] + m_aDens[i];
      s.p[i] = (s.scratch0[i] + m_lastPressure[i]) / 2 + m_pv[i];
    });
    if (s.anyLoadReported) {
      recordWallPairs(c, m_pv, Mirror::Plain);
      recordWallPairs(c, s.scratch0, Mirror::Hydrostatic);
    }
    // The warm start after a step cut below kCutShare. Its pressure still
    // holds an impulse (correcting the velocities' dt Dρ/Dt within dt takes
    // a pressure ∝ 1/dt); the next full step would apply it over its whole
    // dt, and a DFSPH update only adds pressure, so nothing would take it
    // back. The next step starts from the pressure before the cut step plus
    // share / kCutShare of the change the cut step made: a contact the cut
    // step found still enters the warm start, an impulse hardly does.
    if (share < kCutShare) {
      const Real kept = share / kCutShare;
      c.par.forEach(n, [&](std::size_t i) {
        s.scratch0[i] = m_lastPressure[i] + kept * (s.scratch0[i] - m_lastPressure[i]);
      });
    }
    return divergenceIterations + densityIterations;
  }

  bool m_converged = true;
  int m_divergenceIterations = 0;
  std::vector<Real> m_lastPressure;  // the density pressure the last step ended with
};

}  // namespace

std::unique_ptr<PressureSolver> makeDfsph() { return std::make_unique<Dfsph>(); }

}  // namespace flotsam
