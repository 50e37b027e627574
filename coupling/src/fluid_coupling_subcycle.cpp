// The sub-cycling of FluidCoupling's bodies (fluid_coupling.h, "Sub-cycling"):
// per tick, the registered bodies read from Bullet, posed for each fluid
// step, moved by the fluid's load at the fluid's steps (and held off static
// contacts meanwhile), the leak guard at their new poses, slow motion when
// the steps fell short, and the velocities that hand them back to Bullet.
#include "body_guard.h"
#include "fluid_coupling_body.h"
#include "invariants.h"

#include <flotsam/coupling/bullet_math.h>
#include <flotsam/coupling/fluid_coupling.h>

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

namespace flotsam::coupling {

namespace {

// Whether p lies inside box b, off its faces.
bool strictlyInside(const Aabb& b, const Vec3& p) {
  return (p.array() > b.lo.array()).all() && (p.array() < b.hi.array()).all();
}

// The leak guard bins the particles when this many bodies or more guard
// them (below, each body testing every particle is cheaper), in cells of
// this many particle radii.
constexpr std::size_t kGuardGridMinBodies = 16;
constexpr Real kGuardCellRadii = 4;

// Contacts closer than this many particle radii are held in the sub-cycle
// (holdOffContacts), the gap allowed to close within a step.
constexpr Real kContactReachRadii = Real(0.5);

// q advanced by angular velocity w over dt (exponential map, as Bullet's
// btTransformUtil::integrateTransform).
Quat integrateRotation(const Quat& q, const Vec3& w, Real dt) {
  const Real angle = w.norm() * dt;
  if (angle < Real(1e-12)) return q;
  const Quat dq(Eigen::AngleAxis<Real>(angle, w.normalized()));
  return (dq * q).normalized();
}

// The angular velocity that takes q0 to q1 in dt (the inverse of the above).
Vec3 angularVelocityBetween(const Quat& q0, const Quat& q1, Real dt) {
  Quat d = q1 * q0.conjugate();
  if (d.w() < 0) d.coeffs() = -d.coeffs();
  const Eigen::AngleAxis<Real> aa(d);
  return aa.axis() * (aa.angle() / dt);
}

// The volume V of CouplingDef::addedMass's C ρ0 V, m³: the least of the
// shape's bounding box (scaling included) and the box whose inertia the
// body has (Bullet's diagonal inertia I and mass m: a box of sides L has
// L_x² = 6 (I_y + I_z − I_x) / m); the box's own volume for a box, 0.89 of
// a sphere's, 1.9 times a thin rod's bounds' nothing. 0 when neither is
// known (no mass, a locked axis, an unbounded shape).
double addedMassVolume(const btRigidBody& rb) {
  double volume = std::numeric_limits<double>::infinity();
  btVector3 lo, hi;
  rb.getCollisionShape()->getAabb(btTransform::getIdentity(), lo, hi);
  const btVector3 size = hi - lo;
  const double bounds = double(size.x()) * double(size.y()) * double(size.z());
  if (std::isfinite(bounds) && bounds > 0) volume = bounds;
  const btVector3 inv = rb.getInvInertiaDiagLocal();
  const double invMass = double(rb.getInvMass());
  if (invMass > 0 && inv.x() > 0 && inv.y() > 0 && inv.z() > 0) {
    const double ix = 1 / double(inv.x()), iy = 1 / double(inv.y()), iz = 1 / double(inv.z());
    const double m = 1 / invMass;
    const double lx2 = 6 * (iy + iz - ix) / m, ly2 = 6 * (ix + iz - iy) / m,
                 lz2 = 6 * (ix + iy - iz) / m;
    if (lx2 > 0 && ly2 > 0 && lz2 > 0) volume = std::min(volume, std::sqrt(lx2 * ly2 * lz2));
  }
  return std::isfinite(volume) ? volume : 0;
}

// The share m / max(m, m_a) of its loads that a dynamic body takes
// (CouplingDef::addedMass): m_a = C ρ0 V (`cap`, kg), at most the mass of
// the water near it (`water`, kg); `invMass` the body's 1/m.
Real addedMassScale(Real cap, Real water, Real invMass) {
  if (!(cap > 0) || !(invMass > 0)) return 1;
  const Real inertia = std::min(cap, water) * invMass;  // m_a / m
  // A body of exactly C ρ0 (its volume and mass rounded) is left alone.
  constexpr Real kRounding = Real(1e-4);
  return inertia > 1 + kRounding ? 1 / inertia : Real(1);
}

// A body the sub-cycle moves (a dynamic body the fluid touched this tick),
// as the contact pass below reads and corrects it.
struct Mover {
  btRigidBody* body;
  Vec3* x;
  Quat* q;
  Vec3* v;
  Vec3* w;
  Real invMass;
  Vec3 linearFactor, angularFactor;
  Mat3 invI;  // world frame, at the step's pose
};

// A contact of the sub-cycle: mover a against a static or kinematic object
// (b < 0, moving at otherV + otherW × (point - otherX)) or against mover b.
// The normal points out of the other object into a; the point is on a.
struct SubContact {
  const btCollisionObject* other;
  std::size_t a;
  std::ptrdiff_t b;
  Vec3 normal, point;
  Real distance, friction;
  Vec3 otherV, otherW, otherX;
  Real jn = 0;             // accumulated normal impulse, N s
  Vec3 jt = Vec3::Zero();  // accumulated friction impulse, N s
};

// Bullet's combined friction of two objects (btManifoldResult's rule).
Real combinedFriction(const btCollisionObject& a, const btCollisionObject& b) {
  return Real(std::clamp(a.getFriction() * b.getFriction(), btScalar(-10), btScalar(10)));
}

// The contacts of mover `self` at the poses Bullet holds now: against
// static and kinematic objects, and against the movers of a higher index
// (each pair once). Other dynamic bodies stay Bullet's, at the tick.
using MoverIndex = std::unordered_map<const btCollisionObject*, std::size_t>;
void collectContacts(btCollisionWorld& world, const std::vector<Mover>& movers,
                     const MoverIndex& index, std::size_t self, btScalar reach,
                     std::vector<SubContact>& out) {
  struct Collect : btCollisionWorld::ContactResultCallback {
    const std::vector<Mover>* movers = nullptr;
    const MoverIndex* moverIndex = nullptr;
    std::size_t self = 0;
    std::vector<SubContact>* out = nullptr;
    btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper* a, int, int,
                             const btCollisionObjectWrapper* b, int, int) override {
      const btCollisionObject* me = (*movers)[self].body;
      const bool selfIsA = a->getCollisionObject() == me;
      const btCollisionObject* other = selfIsA ? b->getCollisionObject() : a->getCollisionObject();
      if (cp.getDistance() >= m_closestDistanceThreshold) return 0;
      std::ptrdiff_t index = -1;
      if (!other->isStaticOrKinematicObject()) {
        const auto it = moverIndex->find(other);
        if (it == moverIndex->end() || it->second <= self) return 0;
        index = std::ptrdiff_t(it->second);
      }
      // m_normalWorldOnB points from B towards A.
      const btVector3 n = selfIsA ? cp.m_normalWorldOnB : -cp.m_normalWorldOnB;
      SubContact c{other,
                   self,
                   index,
                   fromBullet(n),
                   fromBullet(selfIsA ? cp.getPositionWorldOnA() : cp.getPositionWorldOnB()),
                   Real(cp.getDistance()),
                   combinedFriction(*me, *other),
                   Vec3::Zero(),
                   Vec3::Zero(),
                   Vec3::Zero()};
      if (index < 0)
        if (const btRigidBody* rb = btRigidBody::upcast(other)) {
          c.otherV = fromBullet(rb->getLinearVelocity());
          c.otherW = fromBullet(rb->getAngularVelocity());
          c.otherX = fromBullet(rb->getCenterOfMassPosition());
        }
      out->push_back(c);
      return 0;
    }
  } collect;
  collect.movers = &movers;
  collect.moverIndex = &index;
  collect.self = self;
  collect.out = &out;
  collect.m_closestDistanceThreshold = reach;
  const std::size_t first = out.size();
  world.contactTest(movers[self].body, collect);
  // contactTest gives one closest point per object; a face resting on a
  // face needs its corners, or the one point's normal impulse and friction
  // turn the body about it. Bullet's contact algorithm (box-box: up to
  // four points) gives them instead, for every object within reach.
  btCollisionObject* me = movers[self].body;
  struct Points : btManifoldResult {
    Points(const btCollisionObjectWrapper* a, const btCollisionObjectWrapper* b)
        : btManifoldResult(a, b) {}
    std::vector<Vec3> onB, normal;
    std::vector<Real> depth;
    void addContactPoint(const btVector3& normalOnB, const btVector3& pointOnB,
                         btScalar d) override {
      if (!(d < 0)) return;
      onB.push_back(fromBullet(pointOnB));
      normal.push_back(fromBullet(normalOnB));
      depth.push_back(Real(d));
    }
  };
  const std::size_t found = out.size();
  std::vector<SubContact> replaced;
  std::vector<bool> drop(found - first, false);
  for (std::size_t k = first; k < found; ++k) {
    if (drop[k - first]) continue;
    const btCollisionObject* other = out[k].other;
    // Against a triangle mesh (or as one), Bullet's algorithm gives one
    // point per triangle, as contactTest already did.
    if (me->getCollisionShape()->isConcave() || other->getCollisionShape()->isConcave()) continue;
    // Bullet's contact algorithms give points where the objects overlap: the
    // mover is probed `reach` deeper along the contact's normal, and each
    // point found there is `reach` farther off at the true pose.
    const Real shift = Real(reach);
    btTransform probe = me->getWorldTransform();
    probe.setOrigin(probe.getOrigin() - toBullet(Vec3(shift * out[k].normal)));
    const btCollisionObjectWrapper meWrap(nullptr, me->getCollisionShape(), me, probe, -1, -1);
    const btCollisionObjectWrapper otherWrap(nullptr, other->getCollisionShape(), other,
                                             other->getWorldTransform(), -1, -1);
    btCollisionAlgorithm* algorithm = world.getDispatcher()->findAlgorithm(
        &meWrap, &otherWrap, nullptr, BT_CONTACT_POINT_ALGORITHMS);
    if (!algorithm) continue;
    // B is `other`: its normals point from it into the mover, as the contacts'.
    Points points(&meWrap, &otherWrap);
    algorithm->processCollision(&meWrap, &otherWrap, world.getDispatchInfo(), &points);
    algorithm->~btCollisionAlgorithm();
    world.getDispatcher()->freeCollisionAlgorithm(algorithm);
    if (points.onB.size() < 2) continue;
    for (std::size_t m = k; m < found; ++m)
      if (out[m].other == other) drop[m - first] = true;
    for (std::size_t m = 0; m < points.onB.size(); ++m) {
      SubContact c = out[k];
      const Vec3 back = shift * c.normal;
      c.normal = points.normal[m];
      // The point on the mover: B's point carried along the normal by the
      // depth, and back from the probe.
      c.point = points.onB[m] + points.depth[m] * c.normal + back;
      c.distance = points.depth[m] + shift;
      replaced.push_back(c);
    }
  }
  std::size_t keep = first;
  for (std::size_t k = first; k < found; ++k)
    if (!drop[k - first]) out[keep++] = out[k];
  out.resize(keep);
  out.insert(out.end(), replaced.begin(), replaced.end());
}

// Sequential impulses repeat their passes over the contacts while a pass
// changes the velocity of a contact point by more than would move it
// kSettledMove particle radii within the step, at most kMaxImpulsePasses
// times; after the first pass, a contact is visited only while one of its
// movers took such a change in the pass before, so that the bodies at rest
// cost little while a pile settles. A stack needs many: with four passes a
// box resting on a box kept 5 mm/s of its step's fall and the angular
// velocity of the unfinished impulses, and walked 1.3 r in 10 s; with 16
// it walks 0.06 r. A brick resting on the Valley's terrain mesh settles
// slowly on its many points: the cap keeps the Valley's 650 bricks at
// 16 passes of their 1,400 contacts a step.
constexpr int kMaxImpulsePasses = 16;
constexpr Real kSettledMove = Real(1e-4);
class ImpulsePasses {
 public:
  // `settled`: the velocity change, m/s, below which a contact has settled.
  ImpulsePasses(std::size_t movers, Real settled)
      : m_before(movers, 1), m_now(movers, 0), m_settled(settled) {}
  // Whether another pass is due; starts it.
  bool more() {
    if (m_done > 0) {
      m_before.swap(m_now);
      std::fill(m_now.begin(), m_now.end(), 0);
    }
    ++m_done;
    return m_done == 1 || (m_done <= kMaxImpulsePasses &&
                           std::find(m_before.begin(), m_before.end(), 1) != m_before.end());
  }
  // Whether the contact of movers a and b (b < 0: a static or kinematic
  // object) waits this pass: neither changed in the pass before.
  [[nodiscard]] bool settled(std::size_t a, std::ptrdiff_t b) const {
    return !m_before[a] && !(b >= 0 && m_before[std::size_t(b)]);
  }
  // A contact's impulse changed the velocity at its point by dv, m/s.
  void changed(Real dv, std::size_t a, std::ptrdiff_t b) {
    if (!(std::abs(dv) > m_settled)) return;
    m_now[a] = 1;
    if (b >= 0) m_now[std::size_t(b)] = 1;
  }

 private:
  std::vector<char> m_before, m_now;  // per mover: changed in the pass before, in this one
  Real m_settled;
  int m_done = 0;
};

// Bullet resolves contacts once per tick, from the poses at its start; a
// body sub-cycled through a 1/60 s tick would meanwhile sink up to v·Δt into
// the floor (25 mm, two particle radii, for a brick landing at 1.5 m/s),
// swallowing the water under it, and slide and rock on another body with
// nothing but the fluid acting on it (a box resting on a box walks off it
// on the fluid's pressure noise). So within each fluid step, after the
// movers' velocities have taken the step's loads and before their poses
// advance, with every mover at its pose:
//   - overlaps with static and kinematic objects are taken out by a
//     translation (pseudo-velocities solved over the overlapping points,
//     accumulated per point, that move the mover over the step without
//     entering its velocity; movers overlapping each other are not moved:
//     Bullet separates them at the tick). Not a turn: with split impulses
//     that also turned the body, the crates landing in a tank at 6.3 ms
//     steps carried two of its 9,408 particles through the floor, where
//     they fell for ever (the neighbour grid spanned them, and frames grew
//     from 25 to 150 ms); the velocities' impulses below still turn a body
//     that lands on an edge;
//   - sequential impulses over all contact points, accumulated per point,
//     take out each point's approach velocity (inelastic; a gap may close
//     within the step, no more) and its sliding velocity up to Coulomb's μ
//     times the point's normal impulse, μ as Bullet combines the two
//     objects' friction.
// The poses then advance with the corrected velocities, so that a push the
// friction holds moves nothing (advanced first, a box pushed at half its
// friction limit crept 14 mm in 2 s). Restitution stays Bullet's, at the
// tick.
void holdOffContacts(btCollisionWorld& world, std::vector<Mover>& movers, Real h, Real radius,
                     Real reach) {
  if (movers.empty() || !(h > 0)) return;
  std::vector<btTransform> saved;
  saved.reserve(movers.size());
  for (const Mover& m : movers) {
    saved.push_back(m.body->getWorldTransform());
    m.body->setWorldTransform(btTransform(toBullet(*m.q), toBullet(*m.x)));
  }
  MoverIndex index;
  for (std::size_t i = 0; i < movers.size(); ++i) index.emplace(movers[i].body, i);
  std::vector<SubContact> contacts;
  for (std::size_t i = 0; i < movers.size(); ++i)
    collectContacts(world, movers, index, i, btScalar(reach), contacts);
  for (std::size_t i = 0; i < movers.size(); ++i) movers[i].body->setWorldTransform(saved[i]);
  if (contacts.empty()) return;
  // The velocity change of mover m per unit impulse along d at arm r.
  auto response = [&](const Mover& m, const Vec3& r, const Vec3& d) {
    const Vec3 rd = r.cross(d);
    return m.invMass * d.dot(m.linearFactor.cwiseProduct(d)) +
           rd.dot(m.angularFactor.cwiseProduct(m.invI * rd));
  };
  // Impulse j at arm r into a mover's velocity (v, w).
  auto apply = [&](const Mover& m, const Vec3& r, const Vec3& j, Vec3& v, Vec3& w) {
    v += m.linearFactor.cwiseProduct(j * m.invMass);
    w += m.angularFactor.cwiseProduct(m.invI * r.cross(j));
  };
  // The overlaps, by a translation: pseudo-velocities at no arm.
  std::vector<Vec3> pv(movers.size(), Vec3::Zero());
  std::vector<Real> pj(contacts.size(), 0);
  const Real settledSpeed = kSettledMove * radius / h;
  ImpulsePasses overlapPasses(movers.size(), settledSpeed);
  while (overlapPasses.more()) {
    for (std::size_t k = 0; k < contacts.size(); ++k) {
      const SubContact& c = contacts[k];
      if (c.b >= 0 || !(c.distance < 0) || overlapPasses.settled(c.a, -1)) continue;
      const Mover& a = movers[c.a];
      const Real kn = a.invMass * c.normal.dot(a.linearFactor.cwiseProduct(c.normal));
      if (!(kn > 0)) continue;
      const Real j = std::max(Real(0), pj[k] + (-c.distance / h - pv[c.a].dot(c.normal)) / kn);
      pv[c.a] += a.linearFactor.cwiseProduct(((j - pj[k]) * a.invMass) * c.normal);
      overlapPasses.changed((j - pj[k]) * kn, c.a, -1);
      pj[k] = j;
    }
  }
  for (SubContact& c : contacts) c.point += h * pv[c.a];
  for (std::size_t i = 0; i < movers.size(); ++i) *movers[i].x += h * pv[i];
  // Approach and sliding, by impulses.
  ImpulsePasses passes(movers.size(), settledSpeed);
  while (passes.more()) {
    for (SubContact& c : contacts) {
      if (passes.settled(c.a, c.b)) continue;
      Mover& a = movers[c.a];
      Mover* b = c.b >= 0 ? &movers[std::size_t(c.b)] : nullptr;
      const Vec3 ra = c.point - *a.x;
      const Vec3 rb = b ? Vec3(c.point - *b->x) : Vec3(c.point - c.otherX);
      auto relative = [&] {
        const Vec3 va = *a.v + a.w->cross(ra);
        const Vec3 vb = b ? Vec3(*b->v + b->w->cross(rb)) : Vec3(c.otherV + c.otherW.cross(rb));
        return Vec3(va - vb);
      };
      auto impulse = [&](const Vec3& j) {
        apply(a, ra, j, *a.v, *a.w);
        if (b) apply(*b, rb, -j, *b->v, *b->w);
      };
      const Vec3& n = c.normal;
      const Real kn = response(a, ra, n) + (b ? response(*b, rb, n) : Real(0));
      if (!(kn > 0)) continue;
      // A gap may close within the step (speculative contact), no more.
      const Real allowed = c.distance > 0 ? -c.distance / h : Real(0);
      const Real jn = std::max(Real(0), c.jn + (allowed - relative().dot(n)) / kn);
      impulse((jn - c.jn) * n);
      passes.changed((jn - c.jn) * kn, c.a, c.b);
      c.jn = jn;
      // Friction against the sliding velocity, within the cone μ jn.
      const Vec3 vr = relative();
      const Vec3 vt = vr - vr.dot(n) * n;
      const Real slide = vt.norm();
      if (!(slide > 0) || !(c.friction > 0)) continue;
      const Vec3 t = vt / slide;
      const Real kt = response(a, ra, t) + (b ? response(*b, rb, t) : Real(0));
      if (!(kt > 0)) continue;
      Vec3 jt = c.jt - (slide / kt) * t;
      const Real limit = c.friction * c.jn;
      if (jt.norm() > limit) jt *= limit / jt.norm();
      impulse(jt - c.jt);
      passes.changed((jt - c.jt).norm() * kt, c.a, c.b);
      c.jt = jt;
    }
  }
}

}  // namespace

std::vector<FluidCoupling::LiveBody> FluidCoupling::gatherLiveBodies(double tick,
                                                                     double& bodySpeed) {
  std::vector<LiveBody> live;
  for (Body& b : *m_bodies) {
    if (!b.alive || !b.seen) continue;
    btRigidBody& rb = *b.body;
    // The body's own transform, not the motion state's interpolated one.
    const btTransform& pose = rb.getCenterOfMassTransform();
    FLOTSAM_ASSERT(!b.set.isNull(), "a body seen in the world has its samples in the fluid");
    LiveBody l{};
    l.b = &b;
    l.dynamic = !rb.isStaticOrKinematicObject() && rb.getInvMass() > 0;
    l.invMass = rb.getInvMass();
    FLOTSAM_ASSERT(!(l.invMass < 0), "Bullet's inverse mass is never negative");
    l.linearFactor = fromBullet(rb.getLinearFactor());
    l.angularFactor = fromBullet(rb.getAngularFactor());
    l.invInertiaLocal = fromBullet(rb.getInvInertiaDiagLocal());
    // Bullet holds gravity and the user's forces for the whole
    // stepSimulation; they act on the sub-cycled body as they would in Bullet.
    l.externalAccel = fromBullet(rb.getTotalForce()) * l.invMass;
    l.externalTorque = fromBullet(rb.getTotalTorque());
    l.x = fromBullet(pose.getOrigin());
    l.q = fromBullet(pose.getRotation());
    l.v = fromBullet(rb.getLinearVelocity()) - b.jumpVelocity;
    l.w = fromBullet(rb.getAngularVelocity());
    b.jumpVelocity.setZero();
    b.x0 = l.x;
    b.q0 = l.q;
    b.touched = false;
    // A bounce reverses the velocity within the tick: 2 |v| Δt off the
    // prediction without any jump.
    b.expectSlack = b.reach + Real(2 * tick) * (l.v.norm() + l.w.norm() * b.reach);
    if (l.dynamic && m_def.addedMass > 0)
      l.addedMassCap =
          Real(m_def.addedMass * double(m_fluid->def().restDensity) * addedMassVolume(rb));
    bodySpeed = std::max(bodySpeed, licensedSpeed(l));
    live.push_back(l);
  }
  return live;
}

void FluidCoupling::poseBodiesForStep(std::vector<LiveBody>& live) {
  const Real particleMass = m_fluid->particleMass();
  for (LiveBody& l : live) {
    RigidState state{l.q, l.x, l.v, l.w};
    // The inertia the pressure solve lets the body meet the fluid with: the
    // water near it in the last step bounds its added mass, the whole
    // C ρ0 V when none was (a body just added or in air, where no fluid the
    // solve moves touches it); applyFluidLoads applies the step's own.
    if (l.dynamic) {
      const std::optional<BoundaryLoad> last = m_fluid->load(l.b->set);
      const std::size_t near = last ? last->particles : 0;
      const Real water = near > 0 ? Real(near) * particleMass : l.addedMassCap;
      l.responseScale = addedMassScale(l.addedMassCap, water, l.invMass);
    }
    if (l.dynamic && m_def.strongCoupling) {
      // How the body responds to the fluid within the pressure solve
      // (boundary.h): the same mass properties and external loads as
      // the sub-cycled integration below, so the solver's end velocity
      // is the one that integration gives from the reported load.
      // A body lighter than its added mass meets them with max(m, m_a).
      const Mat3 R = l.q.toRotationMatrix();
      const Mat3 invI = R * l.invInertiaLocal.asDiagonal() * R.transpose();
      const Real k = l.responseScale;
      state.inverseMass = k * l.linearFactor * l.invMass;
      state.inverseInertia = k * (l.angularFactor.asDiagonal() * invI);
      state.externalAcceleration = k * l.linearFactor.cwiseProduct(l.externalAccel);
      state.externalAngularAcceleration = k * l.angularFactor.cwiseProduct(invI * l.externalTorque);
    }
    m_fluid->setRigidState(l.b->set, state);
  }
}

void FluidCoupling::applyFluidLoads(std::vector<LiveBody>& live, Real h) {
  // The fluid's force and torque over the step reach each body here: into
  // its impulses, and, for a dynamic body, into its sub-cycled motion.
  FLOTSAM_ASSERT(h >= 0 && std::isfinite(h), "a step that did not diverge has a length");
  const Real particleMass = m_fluid->particleMass();
  for (LiveBody& l : live) {
    const std::optional<BoundaryLoad> setLoad = m_fluid->load(l.b->set);
    FLOTSAM_ASSERT(setLoad.has_value(),
                   "a registered body's boundary set was removed behind the coupling");
    const BoundaryLoad load = setLoad.value_or(BoundaryLoad{});
    l.b->impulse += (load.force * h).cast<double>();
    l.b->angularImpulse += (load.torque * h).cast<double>();
    l.b->tickImpulse += (load.force * h).cast<double>();
    l.b->tickAngularImpulse += (load.torque * h).cast<double>();
    if (load.contacts > 0) l.b->touched = true;
    if (l.dynamic) {
      // Symplectic Euler for the body, at the fluid's step: the velocity
      // here, the pose below, after the contacts. Its inertia is at least
      // that of the water it moves (CouplingDef::addedMass).
      l.responseScale =
          addedMassScale(l.addedMassCap, Real(load.particles) * particleMass, l.invMass);
      const Mat3 R = l.q.toRotationMatrix();
      const Mat3 invI = R * l.invInertiaLocal.asDiagonal() * R.transpose();
      const Real k = h * l.responseScale;
      l.v += k * l.linearFactor.cwiseProduct(load.force * l.invMass + l.externalAccel);
      l.w += k * l.angularFactor.cwiseProduct(invI * (load.torque + l.externalTorque));
    } else {
      // Static and kinematic bodies move as Bullet moves them.
      l.x += h * l.v;
      l.q = integrateRotation(l.q, l.w, h);
    }
  }
  // The movers' contacts, at their poses before the step (holdOffContacts),
  // with the inertia the loads met.
  std::vector<Mover> movers;
  for (LiveBody& l : live) {
    if (!l.dynamic || !l.b->touched) continue;
    const Mat3 R = l.q.toRotationMatrix();
    const Real k = l.responseScale;
    movers.push_back({l.b->body, &l.x, &l.q, &l.v, &l.w, k * l.invMass, l.linearFactor,
                      l.angularFactor, k * (R * l.invInertiaLocal.asDiagonal() * R.transpose())});
  }
  const Real radius = m_fluid->def().particleRadius;
  holdOffContacts(*m_world, movers, h, radius, kContactReachRadii * radius);
  for (LiveBody& l : live) {
    if (!l.dynamic) continue;
    l.x += h * l.v;
    l.q = integrateRotation(l.q, l.w, h);
  }
}

void FluidCoupling::guardLeaks(const std::vector<LiveBody>& live, StepStats& stats) {
  // The leak guard, at the bodies' poses at the end of the step, body after
  // body in their order.
  if (!m_def.leakGuard) return;
  std::vector<const LiveBody*> guarded;
  for (const LiveBody& l : live)
    if (l.b->guard && l.b->touched) guarded.push_back(&l);
  if (guarded.empty()) return;
  const std::span<Vec3> x = m_fluid->correctablePositions();
  const std::span<Vec3> v = m_fluid->correctableVelocities();
  const std::size_t n = x.size();
  // Each body testing every particle against its reach.
  auto everyParticle = [&] {
    for (const LiveBody* l : guarded)
      stats.rescuedParticles += l->b->guard->apply(l->q, l->x, l->v, l->w, x, v);
  };
  // Few bodies: that is cheaper than binning.
  if (guarded.size() < kGuardGridMinBodies || n == 0) return everyParticle();
  // Many bodies (650 bricks in a flood): the particles binned once, each
  // body tests those in the cells its reach covers, and every particle an
  // earlier body moved (the bins hold the positions before the guard). A
  // body's rescue of a particle depends on that particle alone, so this
  // moves exactly what the loop above moves.
  // The bins span the finite positions (a step that made any non-finite is
  // flagged diverged before the guard; a game may still write one).
  Aabb box{Vec3::Constant(std::numeric_limits<Real>::max()),
           Vec3::Constant(std::numeric_limits<Real>::lowest())};
  for (const Vec3& p : x)
    if (p.allFinite()) box = Aabb{box.lo.cwiseMin(p), box.hi.cwiseMax(p)};
  if (!(box.lo.array() <= box.hi.array()).all()) return everyParticle();
  // Cells of kGuardCellRadii r, coarser while there would be more than
  // about four per particle (a droplet thrown far off).
  double cell = double(kGuardCellRadii * m_fluid->def().particleRadius);
  int dims[3];
  for (;;) {
    double cells = 1;
    for (int k = 0; k < 3; ++k) {
      dims[k] = int(std::min(1e6, std::floor(double(box.hi[k] - box.lo[k]) / cell)) + 1);
      cells *= dims[k];
    }
    if (cells <= 4.0 * double(n) + 1024) break;
    cell *= 2;
  }
  // A cell index along axis k, clamped into the bins (NaN to the first).
  auto coord = [&](Real u, int k) {
    const double t = (double(u) - double(box.lo[k])) / cell;
    if (!(t >= 0)) return 0;
    return t >= double(dims[k] - 1) ? dims[k] - 1 : int(t);
  };
  auto key = [&](int cx, int cy, int cz) {
    return (std::size_t(cz) * std::size_t(dims[1]) + std::size_t(cy)) * std::size_t(dims[0]) +
           std::size_t(cx);
  };
  const std::size_t cells = std::size_t(dims[0]) * std::size_t(dims[1]) * std::size_t(dims[2]);
  std::vector<std::uint32_t> start(cells + 1, 0), order(n);
  for (const Vec3& p : x) ++start[key(coord(p.x(), 0), coord(p.y(), 1), coord(p.z(), 2)) + 1];
  for (std::size_t c = 0; c < cells; ++c) start[c + 1] += start[c];
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      order[fill[key(coord(x[i].x(), 0), coord(x[i].y(), 1), coord(x[i].z(), 2))]++] =
          std::uint32_t(i);
  }
  std::vector<std::uint32_t> moved, candidates;
  for (const LiveBody* l : guarded) {
    const Real reach = l->b->guard->reach();
    candidates.assign(moved.begin(), moved.end());
    int lo[3], hi[3];
    bool none = false;
    for (int k = 0; k < 3; ++k) {
      none = none || l->x[k] + reach < box.lo[k] || l->x[k] - reach > box.hi[k];
      lo[k] = coord(l->x[k] - reach, k);
      hi[k] = coord(l->x[k] + reach, k);
    }
    if (!none)
      for (int cz = lo[2]; cz <= hi[2]; ++cz)
        for (int cy = lo[1]; cy <= hi[1]; ++cy) {
          const std::size_t row = key(0, cy, cz);
          candidates.insert(candidates.end(), order.begin() + start[row + std::size_t(lo[0])],
                            order.begin() + start[row + std::size_t(hi[0]) + 1]);
        }
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    stats.rescuedParticles +=
        l->b->guard->applyTo(l->q, l->x, l->v, l->w, x, v, candidates, &moved);
  }
}

void FluidCoupling::guardTankWalls(StepStats& stats) {
  // The walls of a tank are solid (its Bullet slabs; in the fluid two layers
  // of samples, 3r of wall), but the samples push a particle back only while
  // it is compressed:
  // one squeezed under a heavy crate that came to rest on the floor was
  // driven through the floor's two layers of samples at 2 m/s and fell for
  // ever (bench_realtime's crate tank under a 2-step budget). As the
  // program's container does with its confinement, a particle centre found
  // inside a wall (WatchedTank::slabs) after a step goes back to its nearer face along
  // its thickness, and its velocity into the slab is removed. Water that
  // spilled over a rim lies outside every slab and is left alone, and so is
  // water inside another tank's box.
  if (!m_def.leakGuard || m_tanks.empty()) return;
  const std::span<Vec3> x = m_fluid->correctablePositions();
  const std::span<Vec3> v = m_fluid->correctableVelocities();
  std::vector<const Aabb*> neighbours;
  for (const WatchedTank& tank : m_tanks) {
    if (tank.slabs.empty() || !m_fluid->load(tank.walls)) continue;  // its fluid walls taken down
    // A tank set against another may reach into it with its walls: the
    // other's water is left alone there. A tank that holds this one (a tank
    // standing in a pool) is not such another.
    neighbours.clear();
    for (const WatchedTank& other : m_tanks)
      if (&other != &tank && !(other.box.contains(tank.box.lo) && other.box.contains(tank.box.hi)))
        neighbours.push_back(&other.box);
    for (std::size_t i = 0; i < x.size(); ++i) {
      Vec3& p = x[i];
      // Most particles are inside the tank's box, or far from it.
      if (!tank.outer.contains(p) || strictlyInside(tank.box, p)) continue;
      if (std::any_of(neighbours.begin(), neighbours.end(),
                      [&](const Aabb* box) { return strictlyInside(*box, p); }))
        continue;
      bool moved = false;
      std::size_t slab = 0;
      for (int face = 0; face < 6; ++face) {
        if (!(tank.faces & (1u << face))) continue;
        const Aabb& b = tank.slabs[slab++];
        if (!strictlyInside(b, p)) continue;
        const int axis = face / 2;
        // The nearer of the slab's two faces across its thickness.
        const bool toHi = b.hi[axis] - p[axis] < p[axis] - b.lo[axis];
        p[axis] = toHi ? b.hi[axis] : b.lo[axis];
        v[i][axis] = toHi ? std::max(v[i][axis], Real(0)) : std::min(v[i][axis], Real(0));
        moved = true;
      }
      stats.rescuedParticles += moved ? 1 : 0;
    }
  }
}

void FluidCoupling::fallBehind(std::vector<LiveBody>& live, double tick, double elapsed, int cap,
                               bool wasSlow) {
  // Slow motion (fluid_coupling.h): the fluid and the dynamic bodies it
  // touched (sub-cycled over `elapsed` only) fall behind; the lost time
  // is not made up. Bullet moves every other body over the whole tick.
  FLOTSAM_ASSERT(elapsed >= 0 && elapsed < tick, "slow motion: the steps covered part of the tick");
  m_tick.slowMotion = true;
  m_tick.overBudget = !m_tick.wallBound;
  m_tick.shortfall = tick - elapsed;
  m_tick.fluidBehind += m_tick.shortfall;
  const Real rest = Real(tick - elapsed);
  for (LiveBody& l : live) {
    if (l.dynamic && l.b->touched) continue;
    l.x += rest * l.v;
    l.q = integrateRotation(l.q, l.w, rest);
  }
  if (!wasSlow) {
    const std::string by =
        m_tick.wallBound
            ? "the wall budget (" + std::to_string(1e3 * m_def.tickBudgetSeconds) +
                  " ms, a step not started past " + std::to_string(kTickBudgetSlack) + " times it)"
            : "the step cap (" + std::to_string(cap) + " steps, each at most the fluid's " +
                  "CFL-safe step at budgetCfl " + std::to_string(m_def.budgetCfl) + ")";
    message(MessageKind::FluidBehind,
            "the fluid fell behind Bullet's time: " + std::to_string(m_tick.fluidSteps) +
                " steps under " + by + " covered " + std::to_string(1e3 * elapsed) + " ms of the " +
                std::to_string(1e3 * tick) +
                " ms tick; it runs in slow motion until its steps cover a tick again, "
                "the lost time not made up (TickStats::slowMotion, fluidBehind). Raise "
                "CouplingDef::maxStepsPerTick or tickBudgetSeconds to keep real time");
  }
}

void FluidCoupling::handBodiesToBullet(std::vector<LiveBody>& live, double tick) {
  FLOTSAM_ASSERT(tick > 0, "bodies are handed back after a tick of some length");
  for (LiveBody& l : live) {
    Body& b = *l.b;
    // Where Bullet should leave the body (the sub-cycled pose, or its own
    // motion over the tick): the next tick's watch compares.
    b.expectX = l.x;
    b.expectQ = l.q;
    b.expectValid = true;
    if (!b.touched) continue;
    b.body->activate(true);
    if (!l.dynamic) continue;
    b.x1 = l.x;
    b.q1 = l.q;
    b.v1 = l.v;
    b.w1 = l.w;
    // The velocity over the tick that takes Bullet's integration from
    // (x0, q0) to the sub-cycled pose, less what Bullet will add for
    // gravity and user forces in integrateVelocities.
    const Real T = Real(tick);
    b.vTick = (b.x1 - b.x0) / T;
    b.wTick = angularVelocityBetween(b.q0, b.q1, T);
    const Mat3 R = b.q0.toRotationMatrix();
    const Mat3 invI = R * l.invInertiaLocal.asDiagonal() * R.transpose();
    const Vec3 vSet = b.vTick - T * l.linearFactor.cwiseProduct(l.externalAccel);
    const Vec3 wSet = b.wTick - T * l.angularFactor.cwiseProduct(invI * l.externalTorque);
    b.body->setLinearVelocity(toBullet(vSet));
    b.body->setAngularVelocity(toBullet(wSet));
    // What the fluid gave it in the tick is its own, not licensed.
    b.seenEnergy = mechanicalEnergy(l.x, l.v, l.w, b.reach);
  }
}

double FluidCoupling::mechanicalEnergy(const Vec3& x, const Vec3& v, const Vec3& w,
                                       Real reach) const {
  const double spin = double(w.norm()) * double(reach);
  return 0.5 * (double(v.squaredNorm()) + spin * spin) - double(m_fluid->def().gravity.dot(x));
}

double FluidCoupling::licensedSpeed(const LiveBody& l) {
  Body& b = *l.b;
  const double moving = double(l.v.norm() + l.w.norm() * b.reach);
  // Static and kinematic bodies move as the game moves them: their speed
  // is the game's.
  if (!l.dynamic) return moving;
  const double e = mechanicalEnergy(l.x, l.v, l.w, b.reach);
  if (!b.energyKnown) {
    b.energyKnown = true;
    b.licensedEnergy = e;
  } else if (e > b.seenEnergy) {
    // Energy that came between the ticks: the game's velocity or forces, a
    // kinematic body's push, a motor (Bullet's gravity keeps the energy).
    b.licensedEnergy += e - b.seenEnergy;
  }
  b.seenEnergy = e;
  // As fast as the licensed energy makes it at its height now.
  const double potential = -double(m_fluid->def().gravity.dot(l.x));
  return std::sqrt(2 * std::max(0.0, b.licensedEnergy - potential));
}

}  // namespace flotsam::coupling
