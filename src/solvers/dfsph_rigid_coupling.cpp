// Strong coupling of DFSPH with free rigid bodies (Gissler, Peer, Band,
// Bender, Teschner 2019, "Interlinked SPH pressure solvers for strong
// fluid-rigid coupling", ACM TOG 38(1), sec. 4), the Woodbury-preconditioned
// form that dfsph.cpp's file comment derives: the coupled bodies of a step,
// each fluid particle's contacts with them and their sums, the bodies'
// rank-6 gains, and the bodies' velocities of each iterate.
#include "dfsph_rigid_coupling.h"

#include "../world_state.h"

#include <Eigen/LU>

#include <algorithm>

namespace flotsam {

// Each body's pressure force and torque of the iterate, summed over its
// contacts in index order, and the velocity they give it over the step.
void DfsphRigidCoupling::updateBodyVelocities(Real dt) {
  for (CoupledBody& body : bodies) {
    body.forceSum.setZero();
    body.torqueSum.setZero();
  }
  const std::size_t contacts = contactBody.size();
  for (std::size_t e = 0; e < contacts; ++e) {
    CoupledBody& body = bodies[contactBody[e]];
    body.forceSum += contactForce[e].cast<double>();
    body.torqueSum += contactTorque[e].cast<double>();
  }
  for (CoupledBody& body : bodies) {
    body.force = body.forceSum.cast<Real>();
    body.torque = body.torqueSum.cast<Real>();
    body.v = body.baseV + dt * body.invMass.cwiseProduct(body.force);
    body.w = body.baseW + dt * (body.invInertia * body.torque);
  }
}

// The coupled bodies of this step: active rigid sets that respond to force.
void DfsphRigidCoupling::gatherBodies(const WorldState& s) {
  bodies.clear();
  bodyOfSlot.assign(s.sets.size(), -1);
  for (std::size_t slot = 0; slot < s.sets.size(); ++slot) {
    const BoundarySlot& set = s.sets[slot];
    if (!set.alive || !set.active || set.motion != BoundaryMotion::Rigid || !set.state.responds())
      continue;
    bodyOfSlot[slot] = std::int32_t(bodies.size());
    CoupledBody body;
    body.centre = set.state.translation;
    body.invMass = set.state.inverseMass;
    body.invInertia = set.state.inverseInertia;
    body.v0 = body.baseV = body.v = set.state.linearVelocity;
    body.w0 = body.baseW = body.w = set.state.angularVelocity;
    body.externalLinear = set.state.externalAcceleration;
    body.externalAngular = set.state.externalAngularAcceleration;
    bodies.push_back(body);
  }
}

// Per fluid particle, one contact per coupled body among its boundary
// neighbours (in order of first appearance), with the step's sums over
// that body's samples b (r_b = x_b − centre, g_b = Ψ_b ∇W_ib, h_b = g·x_ib):
// G = Σ g_b, T = Σ r_b × g_b, H = Σ h_b g_b, TH = Σ h_b r_b × g_b. Then
// each body's viscous load of the step and its Woodbury gain.
void DfsphRigidCoupling::gatherContacts(const WorldState& s, const std::vector<Real>& alpha, Real m,
                                        const Vec3& gravity, const Parallel& par) {
  const std::size_t n = s.x.size();
  contactBegin.resize(n + 1);
  // The coupled bodies among particle i's boundary neighbours, each once,
  // in the order first met, into `out`, which has room for `room`; returns
  // how many, or kTooMany once they would not fit. Every body a particle
  // touches has its entry: forEachBodySample finds each sample's body among
  // them. A fixed cap of 16 let a particle of a coarse Valley (support
  // 0.2 m over packed 5 cm bricks) touch a 17th body, whose samples then
  // wrote past the particle's entries and corrupted the heap.
  constexpr std::size_t kTooMany = ~std::size_t(0);
  auto distinctBodies = [&](std::size_t i, std::uint32_t* out, std::size_t room) {
    std::size_t count = 0;
    for (std::uint32_t k = s.boundaryNbrs.begin[i]; k < s.boundaryNbrs.end[i]; ++k) {
      const std::int32_t body = bodyOfSlot[s.bset[s.boundaryNbrs.indices[k]]];
      if (body < 0) continue;
      bool seen = false;
      for (std::size_t q = 0; q < count && !seen; ++q) seen = out[q] == std::uint32_t(body);
      if (seen) continue;
      if (count == room) return kTooMany;
      out[count++] = std::uint32_t(body);
    }
    return count;
  };
  // How many: in a buffer for the usual few, else in one as long as the
  // particle's boundary neighbours (which bounds the count).
  constexpr std::size_t kFewBodies = 16;
  auto countBodies = [&](std::size_t i) {
    std::uint32_t few[kFewBodies];
    const std::size_t count = distinctBodies(i, few, kFewBodies);
    if (count != kTooMany) return count;
    std::vector<std::uint32_t> many(s.boundaryNbrs.end[i] - s.boundaryNbrs.begin[i]);
    return distinctBodies(i, many.data(), many.size());
  };
  par.forEach(n, [&](std::size_t i) { contactBegin[i + 1] = std::uint32_t(countBodies(i)); });
  contactBegin[0] = 0;
  for (std::size_t i = 0; i < n; ++i) contactBegin[i + 1] += contactBegin[i];
  const std::size_t contacts = contactBegin[n];
  contactBody.resize(contacts);
  for (auto* v : {&contactG, &contactT, &contactH, &contactTH, &contactForce, &contactTorque})
    v->assign(contacts, Vec3::Zero());
  par.forEach(n, [&](std::size_t i) {
    const std::uint32_t first = contactBegin[i];
    if (first == contactBegin[i + 1]) return;
    (void)distinctBodies(i, &contactBody[first], contactBegin[i + 1] - first);
    const Vec3 xi = s.x[i];
    forEachBodySample(s, i, [&](std::uint32_t k, std::uint32_t b, std::uint32_t e) {
      const Vec3 xib = xi - s.bx[b];
      const Vec3 g = s.bpsi[b] * (xib * s.boundaryGradScale[k]);
      const Vec3 t = (s.bx[b] - bodies[contactBody[e]].centre).cross(g);
      const Real head = gravity.dot(xib);
      contactG[e] += g;
      contactT[e] += t;
      contactH[e] += head * g;
      contactTH[e] += head * t;
    });
  });
  // The viscous load of the step (non-pressure pairs, recorded when a set
  // reports its load: a coupled body always does), in index order.
  const bool viscous =
      s.anyLoadReported && s.boundaryPairAccel.size() == s.boundaryNbrs.indices.size();
  for (CoupledBody& body : bodies) {
    body.forceSum.setZero();
    body.torqueSum.setZero();
    body.gramian.setZero();
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t first = contactBegin[i], last = contactBegin[i + 1];
    if (first == last) continue;
    if (viscous)
      for (std::uint32_t k = s.boundaryNbrs.begin[i]; k < s.boundaryNbrs.end[i]; ++k) {
        const std::uint32_t b = s.boundaryNbrs.indices[k];
        const std::int32_t body = bodyOfSlot[s.bset[b]];
        if (body < 0) continue;
        CoupledBody& cb = bodies[std::size_t(body)];
        const Eigen::Vector3d f = -double(m) * s.boundaryPairAccel[k].cast<double>();
        cb.forceSum += f;
        cb.torqueSum += (s.bx[b] - cb.centre).cast<double>().cross(f);
      }
    const double weight = double(alpha[i]) / (double(s.rho[i]) * double(s.rho[i]));
    for (std::uint32_t e = first; e < last; ++e) {
      Vector6d J;
      J << contactG[e].cast<double>(), contactT[e].cast<double>();
      bodies[contactBody[e]].gramian += weight * J * J.transpose();
    }
  }
  const double twoM = 2 * double(m);
  for (CoupledBody& body : bodies) {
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

// λ of the Woodbury update (see the file comment) per body, from the
// sources in `source`, and J_iᵀ λ per contact into contactLambda.
void DfsphRigidCoupling::bodyCorrections(const WorldState& s, const std::vector<Real>& source,
                                         const std::vector<Real>& alpha) {
  for (CoupledBody& body : bodies) body.rhs.setZero();
  const std::size_t n = s.x.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t first = contactBegin[i], last = contactBegin[i + 1];
    if (first == last) continue;
    const double positive = std::max(0.0, double(source[i]));
    if (positive == 0) continue;
    const double weight = positive * double(alpha[i]) / (double(s.rho[i]) * double(s.rho[i]));
    for (std::uint32_t e = first; e < last; ++e) {
      Vector6d J;
      J << contactG[e].cast<double>(), contactT[e].cast<double>();
      bodies[contactBody[e]].rhs += weight * J;
    }
  }
  for (CoupledBody& body : bodies) body.lambda = body.gain * body.rhs;
  contactLambda.resize(contactBody.size());
  for (std::size_t e = 0; e < contactBody.size(); ++e) {
    const Vector6d& lambda = bodies[contactBody[e]].lambda;
    contactLambda[e] = Real(contactG[e].cast<double>().dot(lambda.head<3>()) +
                            contactT[e].cast<double>().dot(lambda.tail<3>()));
  }
}

}  // namespace flotsam
