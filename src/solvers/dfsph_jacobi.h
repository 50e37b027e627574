#pragma once
// Private to the fluid core: the Jacobi iterations of DFSPH (dfsph.cpp,
// whose file comment gives the equations): the factor α_i, the pressure
// accelerations with the walls' mirrored pressure, the density rates and the
// fused update, the deterministic error sums, and the per-particle scratch
// they share. Dfsph, the solver, runs its two solves with them.
#include "dfsph_rigid_coupling.h"

#include "../kernels/sph_kernels.h"
#include "../sleep.h"
#include "../world_state.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace flotsam::dfsph {

// α_i is set to zero where its denominator is below this fraction of one
// neighbour's (m |∇W|)² at half the support: a particle that has (almost) no
// neighbours has no density to correct, and ρ²/denominator would overflow.
constexpr Real kMinFactorDenominator = Real(1e-6);

// The most fluid pairs whose ∇W a step keeps (Jacobi::m_grad): 12 bytes a
// pair, 192 MiB at most, about 370,000 particles at the rest lattice's 45
// pairs each. Larger fluids recompute ∇W in each iteration, as smaller ones
// did before, so that memory per particle does not grow with the cache.
constexpr std::size_t kMaxCachedGradients = std::size_t(1) << 24;
// The limit in force; tests lower it to compare the two paths, whose
// results are the same to the bit.
inline std::atomic<std::size_t> g_maxCachedGradients{kMaxCachedGradients};
inline void limitCachedGradients(std::size_t pairs) { g_maxCachedGradients.store(pairs); }

class Jacobi {
 protected:
  // Which pressure a wall sample mirrors (see the file comment).
  using Mirror = DfsphMirror;

  struct Context {
    WorldState& s;
    Real m, rho0, dt;
    Vec3 g;
    Parallel par;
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

  // α_i of [BK17] eq. 11 (see the file comment).
  template <class Kernel>
  void computeFactors(const Kernel& K, const Context& c) {
    WorldState& s = c.s;
    const std::size_t n = s.x.size();
    const Real half = K.support / 2;
    const Real gradRef = c.m * std::abs(K.dWdrOverR(half)) * half;
    const Real minDenominator = kMinFactorDenominator * gradRef * gradRef;
    m_cacheGradients = s.fluidNbrs.indices.size() <= g_maxCachedGradients.load();
    if (m_cacheGradients)
      m_grad.resize(s.fluidNbrs.indices.size());
    else
      std::vector<Vec3>().swap(m_grad);  // its memory back too
    c.par.forEach(n, [&](std::size_t i) {
      if (isAsleep(s.asleep, i)) {
        // Not solved: frozen at its pressure (sleep.h).
        m_alpha[i] = 0;
        return;
      }
      const Vec3 xi = s.x[i];
      Vec3 sumGrad = Vec3::Zero();
      Real sumSquares = 0;
      for (std::uint32_t k = s.fluidNbrs.begin[i]; k < s.fluidNbrs.end[i]; ++k) {
        const Vec3 gradW = (xi - s.x[s.fluidNbrs.indices[k]]) * s.fluidGradScale[k];
        if (m_cacheGradients) m_grad[k] = gradW;
        const Vec3 g = c.m * gradW;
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
        if (m_rigid.empty() || m_rigid.bodyOfSlot[s.bset[b]] < 0)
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
    });
  }

  // ∇W_ij of fluid pair k (j its neighbour of i at xi): the step's cached
  // value where there is one, else computed as computeFactors computed it
  // (the same operations, so the same bits either way).
  [[nodiscard]] Vec3 fluidGradient(const WorldState& s, const Vec3& xi, std::uint32_t j,
                                   std::uint32_t k) const {
    if (m_cacheGradients) return m_grad[k];
    return (xi - s.x[j]) * s.fluidGradScale[k];
  }

  // p_i + p_b of fluid particle i and wall sample b (p_i > 0; wall_pressure.h).
  static Real pairPressure(const Context& c, Mirror mirror, Real pi, Real rhoi, const Vec3& xib) {
    return dfsphPairPressure(c.g, mirror, pi, rhoi, xib);
  }

  // a = a(P) for pressures P (Pa), into `out`, given m_pr2 = P/ρ²; and the
  // velocities u = m_base + dt a into m_u.
  void accelerations(const Context& c, const std::vector<Real>& P, Mirror mirror,
                     std::vector<Vec3>& out) {
    WorldState& s = c.s;
    const std::size_t n = s.x.size();
    c.par.forEach(n, [&](std::size_t i) {
      if (isAsleep(s.asleep, i)) {
        out[i] = Vec3::Zero();
        m_u[i] = Vec3::Zero();
        return;
      }
      const Vec3 xi = s.x[i];
      const Real pr2i = m_pr2[i];
      Vec3 a = Vec3::Zero();
      for (std::uint32_t k = s.fluidNbrs.begin[i]; k < s.fluidNbrs.end[i]; ++k) {
        const std::uint32_t j = s.fluidNbrs.indices[k];
        a -= c.m * (pr2i + m_pr2[j]) * fluidGradient(s, xi, j, k);
      }
      const Real rhoi = s.rho[i];
      if (!(P[i] > 0)) {
        // No wall term.
      } else if (mirror == Mirror::Plain) {
        // p_b = p_i: Σ_b Ψ_b 2 p_i/ρ_i² ∇W_ib.
        a -= 2 * pr2i * m_wallGrad[i];
      } else if (noPairClipped(P[i], rhoi, m_wallReach[i])) {
        // No pair's midpoint pressure is clipped at zero (wall_pressure.h),
        // so the sum is linear in p_i: Σ_b Ψ_b (2 p_i − ρ_i g·x_ib)/ρ_i² ∇W_ib.
        a -= 2 * pr2i * m_wallGrad[i] - m_wallHead[i] / rhoi;
      } else {
        const Real invRho2 = 1 / (rhoi * rhoi);
        for (std::uint32_t k = s.boundaryNbrs.begin[i]; k < s.boundaryNbrs.end[i]; ++k) {
          const std::uint32_t b = s.boundaryNbrs.indices[k];
          const Vec3 xib = xi - s.bx[b];
          const Real sum = pairPressure(c, mirror, P[i], rhoi, xib);
          a -= s.bpsi[b] * (sum * invRho2) * (xib * s.boundaryGradScale[k]);
        }
      }
      out[i] = a;
      m_u[i] = m_base[i] + c.dt * a;
      if (!m_rigid.empty()) m_rigid.contactLoads(c.s, c.m, c.g, P, mirror, pr2i, m_wallReach[i], i);
    });
    if (!m_rigid.empty()) m_rigid.updateBodyVelocities(c.dt);
  }

  // The wall terms of accelerations(), added per fluid–sample pair; the same
  // expressions, so a body's load is minus what its samples did to the fluid.
  void recordWallPairs(const Context& c, const std::vector<Real>& P, Mirror mirror) {
    WorldState& s = c.s;
    const std::size_t n = s.x.size();
    c.par.forEach(n, [&](std::size_t i) {
      if (!(P[i] > 0)) return;
      const Vec3 xi = s.x[i];
      const Real rhoi = s.rho[i];
      const Real invRho2 = 1 / (rhoi * rhoi);
      const std::uint32_t begin = s.boundaryNbrs.begin[i];
      const auto list = s.boundaryNbrs.of(i);
      for (std::size_t k = 0; k < list.size(); ++k) {
        const std::uint32_t b = list[k];
        const Vec3 xib = xi - s.bx[b];
        const Real sum = pairPressure(c, mirror, P[i], rhoi, xib);
        s.boundaryPairAccel[begin + k] -=
            s.bpsi[b] * (sum * invRho2) * (xib * s.boundaryGradScale[begin + k]);
      }
    });
  }

  // Sums of per-particle errors over the particles, the same whatever the
  // task system: each error is rounded to a multiple of 2^-32 and the
  // multiples are added as integers, whose sum does not depend on the order
  // (the chunks of a parallel loop finish in any order). An error is capped
  // at kMaxSummedError first, so that 2^23 particles cannot overflow; an
  // average that large (a compression of 2^8 ρ0) is far beyond any
  // tolerance, and the solve goes on iterating exactly as it would with the
  // true figure.
  static constexpr double kErrorUnit = 4294967296.0;  // 2^32
  static constexpr double kMaxSummedError = 256;
  static std::int64_t errorUnits(Real error) {
    // A NaN or infinite error counts as the cap (a NaN never converts).
    const double e = double(error) < kMaxSummedError ? double(error) : kMaxSummedError;
    return std::int64_t(e * kErrorUnit + 0.5);
  }
  struct ErrorSums {
    std::atomic<std::int64_t> all{0}, contact{0};
    std::atomic<std::size_t> contacts{0};
  };

  // m_source[i] = Σ_j m (u_i − u_j)·∇W_ij + Σ_b Ψ_b (u_i − v_b)·∇W_ib, the
  // rate Dρ_i/Dt for the velocities u in m_u, turned into the solve's source
  // by toSource(i); its error summed into `sums`. With `next`,
  // the pass also takes the Jacobi update the source asks for into
  // next = P + α max(0, source) stepScale and m_pr2Next (used when the solve
  // goes on: one pass and one wait less per iteration than a separate
  // update; without free bodies only, whose correction needs every source).
  template <class ToSource>
  void densityRate(const Context& c, const Solve& solve, ToSource& toSource, ErrorSums& sums,
                   const std::vector<Real>* P, std::vector<Real>* next) {
    WorldState& s = c.s;
    const std::size_t n = s.x.size();
    const bool rigid = !m_rigid.empty();
    c.par.forRange(n, [&](std::size_t i0, std::size_t i1, std::uint32_t) {
      std::int64_t all = 0, contact = 0;
      std::size_t contacts = 0;
      for (std::size_t i = i0; i < i1; ++i) {
        if (isAsleep(s.asleep, i)) {
          // Frozen: no source, no error, its pressure kept.
          m_source[i] = 0;
          if (next) {
            (*next)[i] = (*P)[i];
            m_pr2Next[i] = m_pr2[i];
          }
          continue;
        }
        const Vec3 xi = s.x[i];
        const Vec3 ui = m_u[i];
        Real fluid = 0;
        for (std::uint32_t k = s.fluidNbrs.begin[i]; k < s.fluidNbrs.end[i]; ++k) {
          const std::uint32_t j = s.fluidNbrs.indices[k];
          fluid += (ui - m_u[j]).dot(fluidGradient(s, xi, j, k));
        }
        // Σ_b Ψ_b (u_i − v_b)·∇W_ib from the step's wall sums; the samples of
        // a coupled body move with the body's velocity of this iterate.
        Real solid = ui.dot(m_wallGrad[i]) - m_wallVelocity[i];
        bool touches = false;
        if (rigid)
          for (std::uint32_t e = m_rigid.contactBegin[i]; e < m_rigid.contactBegin[i + 1]; ++e) {
            const DfsphRigidCoupling::CoupledBody& body = m_rigid.bodies[m_rigid.contactBody[e]];
            solid -= body.v.dot(m_rigid.contactG[e]) + body.w.dot(m_rigid.contactT[e]);
            touches = true;
          }
        m_source[i] = c.m * fluid + solid;
        toSource(i);
        const Real error = std::max(Real(0), m_source[i]) * solve.errorScale;
        const std::int64_t units = errorUnits(error);
        all += units;
        if (touches) {
          contact += units;
          ++contacts;
        }
        if (next) {
          const Real p = (*P)[i] + m_alpha[i] * std::max(Real(0), m_source[i]) * solve.stepScale;
          (*next)[i] = p;
          m_pr2Next[i] = p / (s.rho[i] * s.rho[i]);
        }
      }
      sums.all.fetch_add(all, std::memory_order_relaxed);
      if (contacts) {
        sums.contact.fetch_add(contact, std::memory_order_relaxed);
        sums.contacts.fetch_add(contacts, std::memory_order_relaxed);
      }
    });
  }

  // Jacobi iterations of one solve ([BK17] Alg. 2 and 3). `toSource(i)`
  // turns the density rate in m_source[i] into the solve's source. P comes
  // in holding the previous step's pressures and leaves with this step's;
  // `a` leaves with their accelerations. Returns the updates taken, at most
  // `maxIterations`, and sets m_lastConverged.
  template <class ToSource>
  int iterate(const Context& c, const Solve& solve, int maxIterations, std::vector<Real>& P,
              std::vector<Vec3>& a, ToSource&& toSource) {
    const std::size_t n = c.s.x.size();
    // Warm start (see kDensityWarmStart); P ≥ 0 holds already, max() only
    // guards against a state written by another solver.
    const std::vector<Real>& rho = c.s.rho;
    const std::vector<std::uint8_t>& asleep = c.s.asleep;
    c.par.forEach(n, [&](std::size_t i) {
      // A sleeper's pressure is frozen, not warm-started (sleep.h).
      if (!isAsleep(asleep, i)) P[i] = solve.warmStart * std::max(Real(0), P[i]);
      m_pr2[i] = P[i] / (rho[i] * rho[i]);
    });
    const bool fused = m_rigid.empty();
    if (fused) {
      m_next.resize(n);
      m_pr2Next.resize(n);
    }
    auto averageError = [&] {
      accelerations(c, P, solve.mirror, a);
      ErrorSums sums;
      densityRate(c, solve, toSource, sums, fused ? &P : nullptr, fused ? &m_next : nullptr);
      // The mean over the particles solved: sleepers, whose error is not
      // solved, would dilute it.
      const double average =
          double(sums.all.load()) / kErrorUnit / double(std::max<std::size_t>(1, c.s.awakeCount));
      if (m_rigid.empty()) return average;
      // The particles touching a coupled body meet the tolerance on their
      // own too: a body's load comes from them alone, and the few squeezed
      // under a heavy body landing on the floor hardly move the average
      // (a 100 ρ0 cube met it in two iterations and overran the last layer).
      const std::size_t contacts = sums.contacts.load();
      const double contact =
          contacts ? double(sums.contact.load()) / kErrorUnit / double(contacts) : 0.0;
      return std::max(average, contact);
    };
    double err = averageError();
    int it = 0;
    while ((err > double(solve.tolerance) || it < solve.minIterations) && it < maxIterations) {
      if (fused) {
        // The update densityRate took with the sources of this iterate.
        P.swap(m_next);
        m_pr2.swap(m_pr2Next);
      } else {
        m_rigid.bodyCorrections(c.s, m_source, m_alpha);
        c.par.forEach(n, [&](std::size_t i) {
          if (isAsleep(asleep, i)) return;
          Real source = std::max(Real(0), m_source[i]);
          // The bodies' corrections, their mean where the particle touches
          // more than one (dfsph.cpp's file comment).
          const std::uint32_t e0 = m_rigid.contactBegin[i], e1 = m_rigid.contactBegin[i + 1];
          Real correction = 0;
          for (std::uint32_t e = e0; e < e1; ++e) correction += m_rigid.contactLambda[e];
          if (e1 > e0 + 1) correction /= Real(e1 - e0);
          source -= correction;
          P[i] = std::max(Real(0), P[i] + m_alpha[i] * source * solve.stepScale);
          m_pr2[i] = P[i] / (rho[i] * rho[i]);
        });
      }
      err = averageError();
      ++it;
    }
    m_lastConverged = err <= double(solve.tolerance);
    return it;
  }

  // The arrays below (FluidWorld::memory).
  void addJacobiMemory(std::vector<MemoryItem>& out) const {
    std::size_t perParticle = 0;
    for (const std::vector<Real>* v :
         {&m_alpha, &m_pr2, &m_source, &m_pv, &m_next, &m_pr2Next, &m_wallVelocity, &m_wallReach})
      perParticle += capacityBytes(*v);
    for (const std::vector<Vec3>* v : {&m_u, &m_base, &m_aDiv, &m_aDens, &m_wallGrad, &m_wallHead})
      perParticle += capacityBytes(*v);
    out.push_back({"DFSPH scratch", MemoryScale::Particle, perParticle});
    out.push_back({"DFSPH fluid pairs: gradients", MemoryScale::FluidPair, capacityBytes(m_grad)});
    out.push_back(
        {"DFSPH coupled bodies' contacts", MemoryScale::BoundaryPair, m_rigid.memoryBytes()});
  }

  // Per particle, rebuilt each step (particles are reordered between steps;
  // what must survive a step lives in State, permuted with the particles: the
  // density pressure in scratch0, Pa, the divergence impulse p^v dt in
  // scratch1, Pa·s).
  std::vector<Real> m_alpha, m_pr2, m_source, m_pv;
  // The fused update's next pressures and their P/ρ² (densityRate).
  std::vector<Real> m_next, m_pr2Next;
  std::vector<Vec3> m_u, m_base, m_aDiv, m_aDens;
  // ∇W_ij of every fluid pair of the step, in the order of s.fluidNbrs, when
  // there are at most g_maxCachedGradients pairs (m_cacheGradients); empty
  // otherwise. Each iteration's two pair loops read it instead of gathering
  // the neighbour's position (bench/results/2core-x86_64/NOTES.md, "The
  // pressure solve's pairs").
  std::vector<Vec3> m_grad;
  bool m_cacheGradients = false;
  // Per particle, the step's sums over its wall samples b, which the
  // iterations use instead of visiting the samples (the samples' positions,
  // velocities and volumes do not change within a step): Σ Ψ_b ∇W_ib,
  // Σ Ψ_b (g·x_ib) ∇W_ib, Σ Ψ_b v_b·∇W_ib, and max g·x_ib (−∞ with no
  // samples): p_i ≥ ρ_i reach / 2 clips no pair at zero (wall_pressure.h).
  std::vector<Vec3> m_wallGrad, m_wallHead;
  std::vector<Real> m_wallVelocity, m_wallReach;
  DfsphRigidCoupling m_rigid;  // strong coupling with free bodies (dfsph_rigid_coupling.h)
  bool m_lastConverged = true;
};

}  // namespace flotsam::dfsph
