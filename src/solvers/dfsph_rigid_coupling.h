#pragma once
// Private to the fluid core: DFSPH's strong coupling with free rigid bodies
// (Gissler et al. 2019, "Interlinked SPH pressure solvers for strong
// fluid-rigid coupling", ACM TOG 38(1), sec. 4; dfsph.cpp's file comment
// derives the Woodbury-preconditioned update used here).
#include "parallel.h"

#include <flotsam/real.h>

#include "../world_state.h"
#include "wall_pressure.h"

#include <algorithm>
#include <cstdint>
#include <vector>

namespace flotsam {

/// Which pressure a wall sample mirrors from the fluid particle (dfsph.cpp).
enum class DfsphMirror { Plain, Hydrostatic };

/// p_i + p_b of a fluid–sample pair (xib = x_i − x_b, p_i > 0): under the
/// hydrostatic mirror, twice the pressure at the pair's midpoint clipped at
/// zero (wall_pressure.h); under the plain one, 2 p_i.
inline Real dfsphPairPressure(const Vec3& g, DfsphMirror mirror, Real pi, Real rhoi,
                              const Vec3& xib) {
  return mirror == DfsphMirror::Hydrostatic ? hydrostaticPairPressure(g, pi, rhoi, xib) : 2 * pi;
}

/// The coupled bodies of a step and their contacts with the fluid. The
/// solver reads the arrays directly in its loops; the steps that are the
/// coupling's own are the member functions.
class DfsphRigidCoupling {
 public:
  /// The coupled bodies of this step: active rigid sets that respond to force.
  void gatherBodies(const WorldState& s);
  /// Per fluid particle, its contacts and their sums; each body's viscous
  /// load of the step and its Woodbury gain. `alpha` is DFSPH's factor α_i,
  /// `m` a fluid particle's mass, kg; `gravity` m/s².
  void gatherContacts(const WorldState& s, const std::vector<Real>& alpha, Real m,
                      const Vec3& gravity, const Parallel& par);
  /// Each body's pressure force and torque of the iterate and the velocity
  /// they give it over the step `dt`, s.
  void updateBodyVelocities(Real dt);
  /// λ of the Woodbury update per body from the solve's sources, and J_iᵀ λ
  /// per contact into contactLambda.
  void bodyCorrections(const WorldState& s, const std::vector<Real>& source,
                       const std::vector<Real>& alpha);

  [[nodiscard]] bool empty() const { return bodies.empty(); }

  // The force and torque on each coupled body that particle i's pressure
  // exerts, per contact: minus the wall terms of accelerations() for that
  // body's samples, in the same expressions (Newton's third law per iterate).
  // pr2i = P_i/ρ_i², wallReach = max_b g·x_ib over the particle's samples.
  void contactLoads(const WorldState& s, Real m, const Vec3& g, const std::vector<Real>& P,
                    DfsphMirror mirror, Real pr2i, Real wallReach, std::size_t i) {
    const std::uint32_t first = contactBegin[i], last = contactBegin[i + 1];
    if (first == last) return;
    const Real rhoi = s.rho[i];
    for (std::uint32_t e = first; e < last; ++e) {
      contactForce[e] = Vec3::Zero();
      contactTorque[e] = Vec3::Zero();
    }
    if (!(P[i] > 0)) return;
    if (mirror == DfsphMirror::Plain || noPairClipped(P[i], rhoi, wallReach)) {
      const Real head = mirror == DfsphMirror::Hydrostatic ? 1 / rhoi : 0;
      for (std::uint32_t e = first; e < last; ++e) {
        contactForce[e] = m * (2 * pr2i * contactG[e] - head * contactH[e]);
        contactTorque[e] = m * (2 * pr2i * contactT[e] - head * contactTH[e]);
      }
      return;
    }
    const Real invRho2 = 1 / (rhoi * rhoi);
    const Vec3 xi = s.x[i];
    forEachBodySample(s, i, [&](std::uint32_t k, std::uint32_t b, std::uint32_t e) {
      const Vec3 xib = xi - s.bx[b];
      const Real sum = dfsphPairPressure(g, mirror, P[i], rhoi, xib);
      const Vec3 f = m * s.bpsi[b] * (sum * invRho2) * (xib * s.boundaryGradScale[k]);
      contactForce[e] += f;
      contactTorque[e] += (s.bx[b] - bodies[contactBody[e]].centre).cross(f);
    });
  }

  // fn(k, b, e) for each boundary neighbour entry k of particle i whose
  // sample b belongs to a coupled body, with e that body's contact entry of i.
  template <class Fn>
  void forEachBodySample(const WorldState& s, std::size_t i, Fn&& fn) const {
    const std::uint32_t first = contactBegin[i];
    for (std::uint32_t k = s.boundaryNbrs.begin[i]; k < s.boundaryNbrs.end[i]; ++k) {
      const std::uint32_t b = s.boundaryNbrs.indices[k];
      const std::int32_t body = bodyOfSlot[s.bset[b]];
      if (body < 0) continue;
      std::uint32_t e = first;
      while (contactBody[e] != std::uint32_t(body)) ++e;
      fn(k, b, e);
    }
  }

  // Per coupled body of the step:
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  struct CoupledBody {
    Vec3 centre = Vec3::Zero();
    Vec3 invMass = Vec3::Zero();
    Mat3 invInertia = Mat3::Zero();
    Vec3 v0 = Vec3::Zero(), w0 = Vec3::Zero();  ///< at the start of the step
    Vec3 externalLinear = Vec3::Zero(), externalAngular = Vec3::Zero();
    Vec3 viscousForce = Vec3::Zero(), viscousTorque = Vec3::Zero();
    Vec3 baseV = Vec3::Zero(), baseW = Vec3::Zero();   ///< before the current solve's pressure
    Vec3 force = Vec3::Zero(), torque = Vec3::Zero();  ///< pressure load of the iterate
    Vec3 v = Vec3::Zero(), w = Vec3::Zero();           ///< velocity of the iterate
    Eigen::Vector3d forceSum = Eigen::Vector3d::Zero(), torqueSum = Eigen::Vector3d::Zero();
    Matrix6d gramian = Matrix6d::Zero();  ///< Σ_i J_i J_iᵀ α_i/ρ_i²
    Matrix6d gain = Matrix6d::Zero();     ///< (W⁻¹/2m + gramian)⁻¹
    Vector6d rhs = Vector6d::Zero(), lambda = Vector6d::Zero();
  };
  /// Heap bytes of the arrays below (FluidWorld::memory).
  [[nodiscard]] std::size_t memoryBytes() const {
    return capacityBytes(bodies) + capacityBytes(bodyOfSlot) + capacityBytes(contactBegin) +
           capacityBytes(contactBody) + capacityBytes(contactG) + capacityBytes(contactT) +
           capacityBytes(contactH) + capacityBytes(contactTH) + capacityBytes(contactForce) +
           capacityBytes(contactTorque) + capacityBytes(contactLambda);
  }
  std::vector<CoupledBody> bodies;
  std::vector<std::int32_t> bodyOfSlot;  ///< body of a boundary slot, −1 for none
  // Contacts: particle i's are [contactBegin[i], contactBegin[i + 1]).
  std::vector<std::uint32_t> contactBegin, contactBody;
  std::vector<Vec3> contactG, contactT, contactH, contactTH;
  std::vector<Vec3> contactForce, contactTorque;  ///< of the iterate, per contact
  std::vector<Real> contactLambda;                ///< J_iᵀ λ of the body
};

}  // namespace flotsam
