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
// with the wall sample's pressure mirrored from the fluid particle exactly as
// wcsph.cpp does (for the density solve p_b = max(0, p_i + ρ_i g·(x_b − x_i)),
// the hydrostatic extrapolation of Adami et al. 2012, which makes a submerged
// body feel the pressure at its face; for the divergence solve p_b = p_i,
// since that pressure has no hydrostatic part). Both solvers thus push on a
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
// the floor the one-sided α is about twice too long a step, and a particle
// falling onto the floor at 0.75 m/s was sent back up at 1.4 m/s (measured
// in the Martin–Moyce dam break at r = 2.5 mm).
//
// The divergence solve acts only where the velocities would leave a
// particle compressed (ρ_i + dt Dρ_i/Dt > ρ0): a rarefied particle that is
// being compressed is filling up, not violating incompressibility. Solving
// for it anyway threw the spray sheet of that dam break apart at a 0.01%
// tolerance (divergence pressures of 0.1 MPa on particles at 0.72 ρ0,
// speeds of 9.5 m/s where the flow has 1.5).
//
// The clamp to compression only is the paper's: an update adds pressure
// where the particle is compressed and never takes it away, so no pressure
// is negative and a free surface (ρ < ρ0) does not pull. A projected update,
// p ← max(0, p + α·source), which could also lower a pressure, was tried and
// rejected: undamped it diverges on the checkerboard mode (the error grew
// 1.15× per two iterations from the first compressed step), and damped by
// 0.5 with a full warm start it carried errors from step to step until the
// settled tank's pressure slope swung between −0.1 and 2.6.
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
// take below zero is clipped at zero. Bodies are coupled one by one (a
// particle touching two bodies sees both corrections, each exact alone).
// The viscous force of the step on the body (non-pressure pairs) and its
// external acceleration are in V_base of the density solve, so the body's
// velocity at the end of the solve is exactly the one its owner integrates
// from the reported load.
//
// Each iteration recomputes a(p) from the running pressures (not from their
// increments): the wall term is not linear in p (the max of the
// extrapolation), and the final velocity change is then a single symmetric
// sum, whose total momentum is zero to the rounding of one pass. Errors are
// summed serially in index order (deterministic whatever the thread count).
#include "pressure_solver.h"

#include "../world_state.h"

#include <Eigen/LU>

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
// Warm starts. The density pressure is stored in Pa, which does not depend
// on dt: the paper's rescaling of κ by the ratio of step sizes is the
// identity in this form. The divergence pressure is stored as the impulse
// p^v dt, Pa·s, and divided by the new dt. Both are halved, as in
// SPlisHSPlasH's TimeStepDFSPH: the update only adds pressure, so a warm
// start that is too high cannot be taken back within the step. Measured on
// the settled tank of test_dfsph.cpp (r = 10 mm, η = 0.1%, fitted
// hydrostatic slope over the last of 2.5 s): 0.5 takes 9.6 iterations per
// step, slope 0.99 ± 0.004; 0.75 takes 4.8, slope 1.0 ± 0.32 (0.45–2.1);
// 1 lets the overshoot build up from step to step until the tank blows up
// (21 m/s). SPlisHSPlasH also drops the warm start where the velocities
// alone do not compress a particle; here that made the slope 40× noisier
// (± 0.2) and is not done.
constexpr Real kDensityWarmStart = Real(0.5);
constexpr Real kDivergenceWarmStart = Real(0.5);
// Least iterations per solve. [BK17] Alg. 3 runs the density solve at least
// twice ("l < 2"); without that a dam break, where most particles are at a
// free surface below ρ0, meets the average tolerance with a few particles
// compressed by 5% at a wall and lets them through it (185 r deep, measured).
// Alg. 2 runs the divergence solve at least once ("l < 1"); that is not
// copied: on the settled tank, forcing an update where the divergence is
// already within tolerance made the fitted hydrostatic slope swing by up to
// 30% (std over the last second 0.10–0.12, against 0.0015–0.0044 without, at
// r = 10 mm; at 12.5 mm both are noisy, 0.10 and 0.08), and the dam break
// stays inside its walls without it.
constexpr int kMinDensityIterations = 2;
constexpr int kMinDivergenceIterations = 0;
// α_i is set to zero where its denominator is below this fraction of one
// neighbour's (m |∇W|)² at half the support: a particle that has (almost) no
// neighbours has no density to correct, and ρ²/denominator would overflow.
constexpr Real kMinFactorDenominator = Real(1e-6);

// Push-out speed (see solveWith): that of a fall through one particle
// diameter, √(2 |g| 2r), at least kMinPushOutSpeed without gravity.
constexpr Real kMinPushOutSpeed = Real(0.1);  // m/s
Real pushOutSpeed(const FluidDef& def) {
  return std::max(kMinPushOutSpeed, std::sqrt(2 * def.gravity.norm() * 2 * def.particleRadius));
}

class Dfsph final : public PressureSolver {
 public:
  void initialize(FluidWorld&, WorldState&) override {}

  int solve(FluidWorld& world, WorldState& s, double dt, int threads) override {
    m_converged = true;
    m_divergenceIterations = 0;
    if (s.x.empty() || !(dt > 0)) return 0;
    return visitKernel(world.def().kernel, world.supportRadius(),
                       [&](const auto& K) { return solveWith(K, world, s, Real(dt), threads); });
  }

  // No acoustic bound: the world's CFL, viscous and dt_max bounds apply.
  [[nodiscard]] double maxTimeStep(const FluidWorld&) const override {
    return std::numeric_limits<double>::infinity();
  }

  [[nodiscard]] bool converged() const override { return m_converged; }
  [[nodiscard]] int divergenceIterations() const override { return m_divergenceIterations; }

 private:
  // Which pressure a wall sample mirrors (see the file comment).
  enum class Mirror { Plain, Hydrostatic };

  struct Context {
    WorldState& s;
    Real m, rho0, dt;
    Vec3 g;
    int nthreads;
  };

  // One of the two solves: what its walls mirror, its warm start, and the
  // scales of its update and of its error.
  struct Solve {
    Mirror mirror;
    Real warmStart;
    Real stepScale;   ///< p_i += α_i max(0, source_i) stepScale
    Real errorScale;  ///< error_i = max(0, source_i) errorScale
    Real tolerance;
    int minIterations;
  };

  template <class Kernel>
  int solveWith(const Kernel& K, FluidWorld& world, WorldState& s, Real dt, int threads) {
    const FluidDef& def = world.def();
    const std::size_t n = s.x.size();
    const Context c{s, world.particleMass(), def.restDensity, dt, def.gravity, threads > 0 ? threads : 0};
    for (auto* v : {&m_alpha, &m_pr2, &m_source, &m_error, &m_pv, &m_wallVelocity, &m_wallReach})
      v->resize(n);
    for (auto* v : {&m_u, &m_base, &m_aDiv, &m_aDens, &m_wallGrad, &m_wallHead}) v->resize(n);
    gatherBodies(s);
    computeFactors(K, c);
    if (!m_bodies.empty()) gatherContacts(c);
    const int nt = c.nthreads;

    // (1) Divergence solve on the velocities the step starts with: source
    // Dρ/Dt ([BK17] eq. 9), error max(0, Dρ/Dt) dt/ρ0.
#pragma omp parallel for schedule(static) num_threads(nt) if (nt != 1)
    for (std::size_t i = 0; i < n; ++i) {
      m_base[i] = s.v[i];
      m_pv[i] = s.scratch1[i] / dt;
    }
    const Solve divergence{Mirror::Plain, kDivergenceWarmStart, 1 / dt, dt / c.rho0,
                            def.maxDivergenceError, kMinDivergenceIterations};
    auto divergenceSource = [&](std::size_t i) {
      const std::size_t count = s.fluidNbrs.of(i).size() + s.boundaryNbrs.of(i).size();
      if (count < kMinDivergenceNeighbors || s.rho[i] + dt * m_source[i] <= c.rho0) m_source[i] = 0;
    };
    const int divergenceIterations =
        iterate(c, divergence, def.maxIterations, m_pv, m_aDiv, divergenceSource);
    const bool divergenceConverged = m_lastConverged;
    m_divergenceIterations = divergenceIterations;
    // The bodies enter the density solve with the divergence solve's
    // pressure, the step's viscous load and their external accelerations
    // applied, as the fluid enters it with m_base below.
    for (CoupledBody& body : m_bodies) {
      body.baseV = body.v0 + dt * (body.invMass.cwiseProduct(body.force + body.viscousForce) + body.externalLinear);
      body.baseW = body.w0 + dt * (body.invInertia * (body.torque + body.viscousTorque) + body.externalAngular);
    }
#pragma omp parallel for schedule(static) num_threads(nt) if (nt != 1)
    for (std::size_t i = 0; i < n; ++i) s.scratch1[i] = m_pv[i] * dt;

    // (2) Constant-density solve on v* = v + Δv_divergence + dt a_nonpressure:
    // source ρ*_i − ρ0 ([BK17] sec. 3.3), error max(0, ρ* − ρ0)/ρ0.
#pragma omp parallel for schedule(static) num_threads(nt) if (nt != 1)
    for (std::size_t i = 0; i < n; ++i) m_base[i] = s.v[i] + dt * (m_aDiv[i] + s.a[i]);
    const Solve density{Mirror::Hydrostatic, kDensityWarmStart, 1 / (dt * dt), 1 / c.rho0,
                         def.maxDensityError, kMinDensityIterations};
    // The density error the step starts with is removed at the rate of a
    // full step: a step cut short (to land on a frame or a Bullet tick)
    // removes its share dt/naturalDt of it. Removing all of it within the
    // short step takes a pressure ∝ 1/dt² and a kick ∝ 1/dt: frames read
    // the settled tank's pressure at 3.6 times hydrostatic, and a step cut
    // to 0.2 ms sent a particle off at 45 m/s.
    const Real share = s.naturalDt > 0 ? Real(std::min(1.0, double(dt) / s.naturalDt)) : Real(1);
    // Next to a coupled body the compression is removed no faster than the
    // push-out speed (as Box2D's contact push-out limit): a particle squeezed
    // between a heavy body and the floor is compressed by 10% and more, and
    // removing that within a step moves body and particle apart at
    // 0.1 · 2r / dt, which threw a 20 ρ0 cube back up at twice its landing
    // speed (energy from nowhere). The velocity part (dt Dρ/Dt) is never
    // limited, so the body is still stopped within the step.
    const Real pushOut = c.rho0 * pushOutSpeed(def) * dt / (2 * def.particleRadius);
    auto densitySource = [&](std::size_t i) {
      Real error = share * (s.rho[i] - c.rho0);
      if (!m_bodies.empty() && m_contactBegin[i] < m_contactBegin[i + 1]) error = std::min(error, pushOut);
      m_source[i] = error + dt * m_source[i];
    };
    const int densityIterations =
        iterate(c, density, def.maxIterations, s.scratch0, m_aDens, densitySource);
    m_converged = divergenceConverged && m_lastConverged;

    // The pressure reported (WorldState::p) is what acted over the step: both
    // solves' pressure accelerations are applied for the same dt, so it is
    // their sum, Pa (in the settled tank the divergence part adds 0.1%).
#pragma omp parallel for schedule(static) num_threads(nt) if (nt != 1)
    for (std::size_t i = 0; i < n; ++i) {
      s.a[i] += m_aDiv[i] + m_aDens[i];
      s.p[i] = s.scratch0[i] + m_pv[i];
    }
    if (s.anyLoadReported) {
      recordWallPairs(c, m_pv, Mirror::Plain);
      recordWallPairs(c, s.scratch0, Mirror::Hydrostatic);
    }
    return divergenceIterations + densityIterations;
  }

  // α_i of [BK17] eq. 11 (see the file comment).
  template <class Kernel>
  void computeFactors(const Kernel& K, const Context& c) {
    WorldState& s = c.s;
    const std::size_t n = s.x.size();
    const Real half = K.support / 2;
    const Real gradRef = c.m * std::abs(K.dWdrOverR(half)) * half;
    const Real minDenominator = kMinFactorDenominator * gradRef * gradRef;
    const int nt = c.nthreads;
#pragma omp parallel for schedule(static) num_threads(nt) if (nt != 1)
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 xi = s.x[i];
      Vec3 sumGrad = Vec3::Zero();
      Real sumSquares = 0;
      for (std::uint32_t k = s.fluidNbrs.begin[i]; k < s.fluidNbrs.end[i]; ++k) {
        const Vec3 xij = xi - s.x[s.fluidNbrs.indices[k]];
        const Vec3 g = c.m * (xij * s.fluidGradScale[k]);
        sumGrad += g;
        sumSquares += g.squaredNorm();
      }
      Vec3 wallGrad = Vec3::Zero(), wallHead = Vec3::Zero();
      Real wallVelocity = 0, reach = -std::numeric_limits<Real>::infinity();
      Real wallSquares = 0;
      bool touchesBody = false;
      for (std::uint32_t k = s.boundaryNbrs.begin[i]; k < s.boundaryNbrs.end[i]; ++k) {
        const std::uint32_t b = s.boundaryNbrs.indices[k];
        const Vec3 xib = xi - s.bx[b];
        const Vec3 g = s.bpsi[b] * (xib * s.boundaryGradScale[k]);
        const Real head = c.g.dot(xib);
        wallGrad += g;
        wallHead += head * g;
        // A coupled body's samples move with the iterate (densityRate).
        if (m_bodies.empty() || m_bodyOfSlot[s.bset[b]] < 0)
          wallVelocity += s.bv[b].dot(g);
        else
          touchesBody = true;
        wallSquares += g.squaredNorm();
        reach = std::max(reach, head);
      }
      m_wallGrad[i] = wallGrad;
      m_wallHead[i] = wallHead;
      m_wallVelocity[i] = wallVelocity;
      m_wallReach[i] = reach;
      sumGrad += wallGrad;
      // The wall term acts with the mirrored pressure, twice p_i (see the
      // file comment): the diagonal's own part is (G + G_b)·G, G = G_f + G_b.
      // Never below the one-sided |G|², so the step is never longer.
      const Real own = std::max(sumGrad.squaredNorm(), (sumGrad + wallGrad).dot(sumGrad));
      // Next to a coupled body the samples count in the sum of squares as
      // fluid neighbours do. A particle caught between a body and the floor
      // has its gradient sum cancelled from both sides and few fluid
      // neighbours, so the plain factor is a step many times too long:
      // its pressure went to megapascals within an iteration and threw it
      // out of the tank at 445 m/s under a landing 100 ρ0 cube. Counted, the
      // factor stays that of a particle in a full kernel.
      const Real denominator = own + sumSquares + (touchesBody ? wallSquares : 0);
      m_alpha[i] = denominator > minDenominator ? s.rho[i] * s.rho[i] / denominator : 0;
    }
  }

  // Pressure of wall sample b as seen from fluid particle i (p_i > 0).
  static Real wallPressure(const Context& c, Mirror mirror, Real pi, Real rhoi, const Vec3& xib) {
    // x_b − x_i = −xib.
    return mirror == Mirror::Hydrostatic ? std::max(Real(0), pi - rhoi * c.g.dot(xib)) : pi;
  }

  // a = a(P) for pressures P (Pa), into `out`, given m_pr2 = P/ρ²; and the
  // velocities u = m_base + dt a into m_u.
  void accelerations(const Context& c, const std::vector<Real>& P, Mirror mirror,
                     std::vector<Vec3>& out) {
    WorldState& s = c.s;
    const std::size_t n = s.x.size();
    const int nt = c.nthreads;
#pragma omp parallel for schedule(static) num_threads(nt) if (nt != 1)
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 xi = s.x[i];
      const Real pr2i = m_pr2[i];
      Vec3 a = Vec3::Zero();
      for (std::uint32_t k = s.fluidNbrs.begin[i]; k < s.fluidNbrs.end[i]; ++k) {
        const std::uint32_t j = s.fluidNbrs.indices[k];
        const Vec3 xij = xi - s.x[j];
        a -= c.m * (pr2i + m_pr2[j]) * (xij * s.fluidGradScale[k]);
      }
      const Real rhoi = s.rho[i];
      if (!(P[i] > 0)) {
        // No wall term.
      } else if (mirror == Mirror::Plain) {
        // p_b = p_i: Σ_b Ψ_b 2 p_i/ρ_i² ∇W_ib.
        a -= 2 * pr2i * m_wallGrad[i];
      } else if (P[i] >= rhoi * m_wallReach[i]) {
        // No sample's extrapolated pressure is clipped at zero, so the sum
        // is linear in p_i: Σ_b Ψ_b (2 p_i − ρ_i g·x_ib)/ρ_i² ∇W_ib.
        a -= 2 * pr2i * m_wallGrad[i] - m_wallHead[i] / rhoi;
      } else {
        const Real invRho2 = 1 / (rhoi * rhoi);
        for (std::uint32_t k = s.boundaryNbrs.begin[i]; k < s.boundaryNbrs.end[i]; ++k) {
          const std::uint32_t b = s.boundaryNbrs.indices[k];
          const Vec3 xib = xi - s.bx[b];
          const Real pb = wallPressure(c, mirror, P[i], rhoi, xib);
          a -= s.bpsi[b] * (pr2i + pb * invRho2) * (xib * s.boundaryGradScale[k]);
        }
      }
      out[i] = a;
      m_u[i] = m_base[i] + c.dt * a;
      if (!m_bodies.empty()) contactLoads(c, P, mirror, i);
    }
    if (!m_bodies.empty()) updateBodyVelocities(c);
  }

  // The force and torque on each coupled body that particle i's pressure
  // exerts, per contact: minus the wall terms of accelerations() for that
  // body's samples, in the same expressions (Newton's third law per iterate).
  void contactLoads(const Context& c, const std::vector<Real>& P, Mirror mirror, std::size_t i) {
    WorldState& s = c.s;
    const std::uint32_t first = m_contactBegin[i], last = m_contactBegin[i + 1];
    if (first == last) return;
    const Real rhoi = s.rho[i];
    const Real pr2i = m_pr2[i];
    for (std::uint32_t e = first; e < last; ++e) {
      m_contactForce[e] = Vec3::Zero();
      m_contactTorque[e] = Vec3::Zero();
    }
    if (!(P[i] > 0)) return;
    if (mirror == Mirror::Plain || P[i] >= rhoi * m_wallReach[i]) {
      const Real head = mirror == Mirror::Hydrostatic ? 1 / rhoi : 0;
      for (std::uint32_t e = first; e < last; ++e) {
        m_contactForce[e] = c.m * (2 * pr2i * m_contactG[e] - head * m_contactH[e]);
        m_contactTorque[e] = c.m * (2 * pr2i * m_contactT[e] - head * m_contactTH[e]);
      }
      return;
    }
    const Real invRho2 = 1 / (rhoi * rhoi);
    const Vec3 xi = s.x[i];
    forEachBodySample(s, i, [&](std::uint32_t k, std::uint32_t b, std::uint32_t e) {
      const Vec3 xib = xi - s.bx[b];
      const Real pb = wallPressure(c, mirror, P[i], rhoi, xib);
      const Vec3 f = c.m * s.bpsi[b] * (pr2i + pb * invRho2) * (xib * s.boundaryGradScale[k]);
      m_contactForce[e] += f;
      m_contactTorque[e] += (s.bx[b] - m_bodies[m_contactBody[e]].centre).cross(f);
    });
  }

  // fn(k, b, e) for each boundary neighbour entry k of particle i whose
  // sample b belongs to a coupled body, with e that body's contact entry of i.
  template <class Fn>
  void forEachBodySample(const WorldState& s, std::size_t i, Fn&& fn) const {
    const std::uint32_t first = m_contactBegin[i];
    for (std::uint32_t k = s.boundaryNbrs.begin[i]; k < s.boundaryNbrs.end[i]; ++k) {
      const std::uint32_t b = s.boundaryNbrs.indices[k];
      const std::int32_t body = m_bodyOfSlot[s.bset[b]];
      if (body < 0) continue;
      std::uint32_t e = first;
      while (m_contactBody[e] != std::uint32_t(body)) ++e;
      fn(k, b, e);
    }
  }

  // Each body's pressure force and torque of the iterate, summed over its
  // contacts in index order, and the velocity they give it over the step.
  void updateBodyVelocities(const Context& c) {
    for (CoupledBody& body : m_bodies) {
      body.forceSum.setZero();
      body.torqueSum.setZero();
    }
    const std::size_t contacts = m_contactBody.size();
    for (std::size_t e = 0; e < contacts; ++e) {
      CoupledBody& body = m_bodies[m_contactBody[e]];
      body.forceSum += m_contactForce[e].cast<double>();
      body.torqueSum += m_contactTorque[e].cast<double>();
    }
    for (CoupledBody& body : m_bodies) {
      body.force = body.forceSum.cast<Real>();
      body.torque = body.torqueSum.cast<Real>();
      body.v = body.baseV + c.dt * body.invMass.cwiseProduct(body.force);
      body.w = body.baseW + c.dt * (body.invInertia * body.torque);
    }
  }

  // The coupled bodies of this step: active rigid sets that respond to force.
  void gatherBodies(const WorldState& s) {
    m_bodies.clear();
    m_bodyOfSlot.assign(s.sets.size(), -1);
    for (std::size_t slot = 0; slot < s.sets.size(); ++slot) {
      const BoundarySlot& set = s.sets[slot];
      if (!set.alive || !set.active || set.motion != BoundaryMotion::Rigid || !set.state.responds()) continue;
      m_bodyOfSlot[slot] = std::int32_t(m_bodies.size());
      CoupledBody body;
      body.centre = set.state.translation;
      body.invMass = set.state.inverseMass;
      body.invInertia = set.state.inverseInertia;
      body.v0 = body.baseV = body.v = set.state.linearVelocity;
      body.w0 = body.baseW = body.w = set.state.angularVelocity;
      body.externalLinear = set.state.externalAcceleration;
      body.externalAngular = set.state.externalAngularAcceleration;
      m_bodies.push_back(body);
    }
  }

  // Per fluid particle, one contact per coupled body among its boundary
  // neighbours (in order of first appearance), with the step's sums over
  // that body's samples b (r_b = x_b − centre, g_b = Ψ_b ∇W_ib, h_b = g·x_ib):
  // G = Σ g_b, T = Σ r_b × g_b, H = Σ h_b g_b, TH = Σ h_b r_b × g_b. Then
  // each body's viscous load of the step and its Woodbury gain.
  void gatherContacts(const Context& c) {
    WorldState& s = c.s;
    const std::size_t n = s.x.size();
    const int nt = c.nthreads;
    m_contactBegin.resize(n + 1);
    constexpr std::size_t kMaxBodiesPerParticle = 16;
    auto distinctBodies = [&](std::size_t i, std::uint32_t* out) {
      std::size_t count = 0;
      for (std::uint32_t k = s.boundaryNbrs.begin[i]; k < s.boundaryNbrs.end[i]; ++k) {
        const std::int32_t body = m_bodyOfSlot[s.bset[s.boundaryNbrs.indices[k]]];
        if (body < 0) continue;
        bool seen = false;
        for (std::size_t q = 0; q < count && !seen; ++q) seen = out[q] == std::uint32_t(body);
        if (!seen && count < kMaxBodiesPerParticle) out[count++] = std::uint32_t(body);
      }
      return count;
    };
#pragma omp parallel for schedule(static) num_threads(nt) if (nt != 1)
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t ids[kMaxBodiesPerParticle];
      m_contactBegin[i + 1] = std::uint32_t(distinctBodies(i, ids));
    }
    m_contactBegin[0] = 0;
    for (std::size_t i = 0; i < n; ++i) m_contactBegin[i + 1] += m_contactBegin[i];
    const std::size_t contacts = m_contactBegin[n];
    m_contactBody.resize(contacts);
    for (auto* v : {&m_contactG, &m_contactT, &m_contactH, &m_contactTH, &m_contactForce, &m_contactTorque})
      v->assign(contacts, Vec3::Zero());
#pragma omp parallel for schedule(static) num_threads(nt) if (nt != 1)
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t first = m_contactBegin[i];
      if (first == m_contactBegin[i + 1]) continue;
      distinctBodies(i, &m_contactBody[first]);
      const Vec3 xi = s.x[i];
      forEachBodySample(s, i, [&](std::uint32_t k, std::uint32_t b, std::uint32_t e) {
        const Vec3 xib = xi - s.bx[b];
        const Vec3 g = s.bpsi[b] * (xib * s.boundaryGradScale[k]);
        const Vec3 t = (s.bx[b] - m_bodies[m_contactBody[e]].centre).cross(g);
        const Real head = c.g.dot(xib);
        m_contactG[e] += g;
        m_contactT[e] += t;
        m_contactH[e] += head * g;
        m_contactTH[e] += head * t;
      });
    }
    // The viscous load of the step (non-pressure pairs, recorded when a set
    // reports its load: a coupled body always does), in index order.
    const bool viscous = s.anyLoadReported && s.boundaryPairAccel.size() == s.boundaryNbrs.indices.size();
    for (CoupledBody& body : m_bodies) {
      body.forceSum.setZero();
      body.torqueSum.setZero();
      body.gramian.setZero();
    }
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t first = m_contactBegin[i], last = m_contactBegin[i + 1];
      if (first == last) continue;
      if (viscous)
        for (std::uint32_t k = s.boundaryNbrs.begin[i]; k < s.boundaryNbrs.end[i]; ++k) {
          const std::uint32_t b = s.boundaryNbrs.indices[k];
          const std::int32_t body = m_bodyOfSlot[s.bset[b]];
          if (body < 0) continue;
          CoupledBody& cb = m_bodies[std::size_t(body)];
          const Eigen::Vector3d f = -double(c.m) * s.boundaryPairAccel[k].cast<double>();
          cb.forceSum += f;
          cb.torqueSum += (s.bx[b] - cb.centre).cast<double>().cross(f);
        }
      const double weight = double(m_alpha[i]) / (double(s.rho[i]) * double(s.rho[i]));
      for (std::uint32_t e = first; e < last; ++e) {
        Vector6d J;
        J << m_contactG[e].cast<double>(), m_contactT[e].cast<double>();
        m_bodies[m_contactBody[e]].gramian += weight * J * J.transpose();
      }
    }
    const double twoM = 2 * double(c.m);
    for (CoupledBody& body : m_bodies) {
      body.viscousForce = body.forceSum.cast<Real>();
      body.viscousTorque = body.torqueSum.cast<Real>();
      Matrix6d W = Matrix6d::Zero();
      W.topLeftCorner<3, 3>() = body.invMass.cast<double>().asDiagonal();
      W.bottomRightCorner<3, 3>() = body.invInertia.cast<double>();
      // (W⁻¹/2m + B)⁻¹ = 2m (I + 2m W B)⁻¹ W, which needs no W⁻¹ (a linear
      // or angular factor of zero makes W singular).
      const Matrix6d A = Matrix6d::Identity() + twoM * W * body.gramian;
      body.gain = twoM * Eigen::FullPivLU<Matrix6d>(A).solve(W);
      if (!body.gain.allFinite()) body.gain.setZero();
    }
  }

  // The wall terms of accelerations(), added per fluid–sample pair; the same
  // expressions, so a body's load is minus what its samples did to the fluid.
  void recordWallPairs(const Context& c, const std::vector<Real>& P, Mirror mirror) {
    WorldState& s = c.s;
    const std::size_t n = s.x.size();
    const int nt = c.nthreads;
#pragma omp parallel for schedule(static) num_threads(nt) if (nt != 1)
    for (std::size_t i = 0; i < n; ++i) {
      if (!(P[i] > 0)) continue;
      const Vec3 xi = s.x[i];
      const Real rhoi = s.rho[i];
      const Real invRho2 = 1 / (rhoi * rhoi);
      const Real pr2i = P[i] / (rhoi * rhoi);
      const std::uint32_t begin = s.boundaryNbrs.begin[i];
      const auto list = s.boundaryNbrs.of(i);
      for (std::size_t k = 0; k < list.size(); ++k) {
        const std::uint32_t b = list[k];
        const Vec3 xib = xi - s.bx[b];
        const Real pb = wallPressure(c, mirror, P[i], rhoi, xib);
        s.boundaryPairAccel[begin + k] -=
            s.bpsi[b] * (pr2i + pb * invRho2) * (xib * s.boundaryGradScale[begin + k]);
      }
    }
  }

  // m_source[i] = Σ_j m (u_i − u_j)·∇W_ij + Σ_b Ψ_b (u_i − v_b)·∇W_ib, the
  // rate Dρ_i/Dt for the velocities u in m_u, turned into the solve's source
  // by toSource(i); m_error[i] from it.
  template <class ToSource>
  void densityRate(const Context& c, const Solve& solve, ToSource& toSource) {
    WorldState& s = c.s;
    const std::size_t n = s.x.size();
    const int nt = c.nthreads;
#pragma omp parallel for schedule(static) num_threads(nt) if (nt != 1)
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 xi = s.x[i];
      const Vec3 ui = m_u[i];
      Real fluid = 0;
      for (std::uint32_t k = s.fluidNbrs.begin[i]; k < s.fluidNbrs.end[i]; ++k) {
        const std::uint32_t j = s.fluidNbrs.indices[k];
        const Vec3 xij = xi - s.x[j];
        fluid += (ui - m_u[j]).dot(xij * s.fluidGradScale[k]);
      }
      // Σ_b Ψ_b (u_i − v_b)·∇W_ib from the step's wall sums; the samples of
      // a coupled body move with the body's velocity of this iterate.
      Real solid = ui.dot(m_wallGrad[i]) - m_wallVelocity[i];
      if (!m_bodies.empty())
        for (std::uint32_t e = m_contactBegin[i]; e < m_contactBegin[i + 1]; ++e) {
          const CoupledBody& body = m_bodies[m_contactBody[e]];
          solid -= body.v.dot(m_contactG[e]) + body.w.dot(m_contactT[e]);
        }
      m_source[i] = c.m * fluid + solid;
      toSource(i);
      m_error[i] = std::max(Real(0), m_source[i]) * solve.errorScale;
    }
  }

  // Jacobi iterations of one solve ([BK17] Alg. 2 and 3). `toSource(i)`
  // turns the density rate in m_source[i] into the solve's source. P comes
  // in holding the previous step's pressures and leaves with this step's;
  // `a` leaves with their accelerations. Returns the updates taken, at most
  // `maxIterations`, and sets m_lastConverged.
  template <class ToSource>
  int iterate(const Context& c, const Solve& solve, int maxIterations,
              std::vector<Real>& P, std::vector<Vec3>& a, ToSource&& toSource) {
    const std::size_t n = c.s.x.size();
    const int nt = c.nthreads;
    // Warm start (see kDensityWarmStart); P ≥ 0 holds already, max() only
    // guards against a state written by another solver.
    const std::vector<Real>& rho = c.s.rho;
#pragma omp parallel for schedule(static) num_threads(nt) if (nt != 1)
    for (std::size_t i = 0; i < n; ++i) {
      P[i] = solve.warmStart * std::max(Real(0), P[i]);
      m_pr2[i] = P[i] / (rho[i] * rho[i]);
    }
    auto averageError = [&] {
      accelerations(c, P, solve.mirror, a);
      densityRate(c, solve, toSource);
      double sum = 0;  // in index order: the same whatever the thread count
      for (std::size_t i = 0; i < n; ++i) sum += double(m_error[i]);
      if (m_bodies.empty()) return sum / double(n);
      // The particles touching a coupled body meet the tolerance on their
      // own too: a body's load comes from them alone, and the few squeezed
      // under a heavy body landing on the floor hardly move the average
      // (a 100 ρ0 cube met it in two iterations and overran the last layer).
      double contactSum = 0;
      std::size_t contacts = 0;
      for (std::size_t i = 0; i < n; ++i)
        if (m_contactBegin[i] < m_contactBegin[i + 1]) {
          contactSum += double(m_error[i]);
          ++contacts;
        }
      return std::max(sum / double(n), contacts ? contactSum / double(contacts) : 0.0);
    };
    double err = averageError();
    int it = 0;
    while ((err > double(solve.tolerance) || it < solve.minIterations) && it < maxIterations) {
      if (m_bodies.empty()) {
#pragma omp parallel for schedule(static) num_threads(nt) if (nt != 1)
        for (std::size_t i = 0; i < n; ++i) {
          P[i] += m_alpha[i] * std::max(Real(0), m_source[i]) * solve.stepScale;
          m_pr2[i] = P[i] / (rho[i] * rho[i]);
        }
      } else {
        bodyCorrections(c);
#pragma omp parallel for schedule(static) num_threads(nt) if (nt != 1)
        for (std::size_t i = 0; i < n; ++i) {
          Real source = std::max(Real(0), m_source[i]);
          for (std::uint32_t e = m_contactBegin[i]; e < m_contactBegin[i + 1]; ++e)
            source -= m_contactLambda[e];
          P[i] = std::max(Real(0), P[i] + m_alpha[i] * source * solve.stepScale);
          m_pr2[i] = P[i] / (rho[i] * rho[i]);
        }
      }
      err = averageError();
      ++it;
    }
    m_lastConverged = err <= double(solve.tolerance);
    return it;
  }

  // λ of the Woodbury update (see the file comment) per body, from the
  // sources in m_source, and J_iᵀ λ per contact into m_contactLambda.
  void bodyCorrections(const Context& c) {
    const WorldState& s = c.s;
    for (CoupledBody& body : m_bodies) body.rhs.setZero();
    const std::size_t n = s.x.size();
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t first = m_contactBegin[i], last = m_contactBegin[i + 1];
      if (first == last) continue;
      const double source = std::max(0.0, double(m_source[i]));
      if (source == 0) continue;
      const double weight = source * double(m_alpha[i]) / (double(s.rho[i]) * double(s.rho[i]));
      for (std::uint32_t e = first; e < last; ++e) {
        Vector6d J;
        J << m_contactG[e].cast<double>(), m_contactT[e].cast<double>();
        m_bodies[m_contactBody[e]].rhs += weight * J;
      }
    }
    for (CoupledBody& body : m_bodies) body.lambda = body.gain * body.rhs;
    m_contactLambda.resize(m_contactBody.size());
    for (std::size_t e = 0; e < m_contactBody.size(); ++e) {
      const Vector6d& lambda = m_bodies[m_contactBody[e]].lambda;
      m_contactLambda[e] = Real(m_contactG[e].cast<double>().dot(lambda.head<3>()) +
                                m_contactT[e].cast<double>().dot(lambda.tail<3>()));
    }
  }

  // Per particle, rebuilt each step (particles are reordered between steps;
  // what must survive a step lives in State, permuted with the particles: the
  // density pressure in scratch0, Pa, the divergence impulse p^v dt in
  // scratch1, Pa·s).
  std::vector<Real> m_alpha, m_pr2, m_source, m_error, m_pv;
  std::vector<Vec3> m_u, m_base, m_aDiv, m_aDens;
  // Per particle, the step's sums over its wall samples b, which the
  // iterations use instead of visiting the samples (the samples' positions,
  // velocities and volumes do not change within a step): Σ Ψ_b ∇W_ib,
  // Σ Ψ_b (g·x_ib) ∇W_ib, Σ Ψ_b v_b·∇W_ib, and max g·x_ib (−∞ with no
  // samples), beyond which the hydrostatic mirror clips no sample at zero.
  std::vector<Vec3> m_wallGrad, m_wallHead;
  std::vector<Real> m_wallVelocity, m_wallReach;
  // Strong coupling (see the file comment). Per coupled body of the step:
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  struct CoupledBody {
    Vec3 centre = Vec3::Zero();
    Vec3 invMass = Vec3::Zero();
    Mat3 invInertia = Mat3::Zero();
    Vec3 v0 = Vec3::Zero(), w0 = Vec3::Zero();          ///< at the start of the step
    Vec3 externalLinear = Vec3::Zero(), externalAngular = Vec3::Zero();
    Vec3 viscousForce = Vec3::Zero(), viscousTorque = Vec3::Zero();
    Vec3 baseV = Vec3::Zero(), baseW = Vec3::Zero();    ///< before the current solve's pressure
    Vec3 force = Vec3::Zero(), torque = Vec3::Zero();   ///< pressure load of the iterate
    Vec3 v = Vec3::Zero(), w = Vec3::Zero();            ///< velocity of the iterate
    Eigen::Vector3d forceSum = Eigen::Vector3d::Zero(), torqueSum = Eigen::Vector3d::Zero();
    Matrix6d gramian = Matrix6d::Zero();  ///< Σ_i J_i J_iᵀ α_i/ρ_i²
    Matrix6d gain = Matrix6d::Zero();     ///< (W⁻¹/2m + gramian)⁻¹
    Vector6d rhs = Vector6d::Zero(), lambda = Vector6d::Zero();
  };
  std::vector<CoupledBody> m_bodies;
  std::vector<std::int32_t> m_bodyOfSlot;  ///< body of a boundary slot, −1 for none
  // Contacts: particle i's are [m_contactBegin[i], m_contactBegin[i + 1]).
  std::vector<std::uint32_t> m_contactBegin, m_contactBody;
  std::vector<Vec3> m_contactG, m_contactT, m_contactH, m_contactTH;
  std::vector<Vec3> m_contactForce, m_contactTorque;  ///< of the iterate, per contact
  std::vector<Real> m_contactLambda;                  ///< J_iᵀ λ of the body
  bool m_converged = true;
  bool m_lastConverged = true;
  int m_divergenceIterations = 0;
};

}  // namespace

std::unique_ptr<PressureSolver> makeDfsph() { return std::make_unique<Dfsph>(); }

}  // namespace flotsam
