// saveBulletState / restoreBulletState (bullet_state.h).
#include <flotsam/coupling/bullet_state.h>

#include "bullet_state_fields.h"
#include "invariants.h"

#include <btBulletDynamicsCommon.h>

#include <cstring>
#include <vector>

namespace flotsam::coupling {

namespace {

using detail::getTransform;
using detail::getVector;
using detail::putTransform;
using detail::putVector;
using detail::readBroadphase;
using detail::restoreBroadphase;
using detail::saveBroadphase;
using detail::SavedBroadphase;

constexpr SnapshotKind kBulletKind = {'B', 'U', 'L', 'L'};

// The clock of stepSimulation is protected without a getter; a pointer to
// member named inside a derived class reads it legally (as CallbackPeek in
// fluid_coupling_registry.h).
struct ClockPeek : btDiscreteDynamicsWorld {
  static btScalar& localTime(btDiscreteDynamicsWorld& w) { return w.*(&ClockPeek::m_localTime); }
};

// A contact point's fields, one by one (its bytes hold padding), all but
// the user's pointer, which is restored as null.
template <class Fn>
void forEachPointField(btManifoldPoint& p, Fn&& fn) {
  fn(p.m_localPointA);
  fn(p.m_localPointB);
  fn(p.m_positionWorldOnB);
  fn(p.m_positionWorldOnA);
  fn(p.m_normalWorldOnB);
  fn(p.m_distance1);
  fn(p.m_combinedFriction);
  fn(p.m_combinedRollingFriction);
  fn(p.m_combinedSpinningFriction);
  fn(p.m_combinedRestitution);
  fn(p.m_partId0);
  fn(p.m_partId1);
  fn(p.m_index0);
  fn(p.m_index1);
  fn(p.m_contactPointFlags);
  fn(p.m_appliedImpulse);
  fn(p.m_prevRHS);
  fn(p.m_appliedImpulseLateral1);
  fn(p.m_appliedImpulseLateral2);
  fn(p.m_contactMotion1);
  fn(p.m_contactMotion2);
  fn(p.m_contactCFM);
  fn(p.m_contactERP);
  fn(p.m_frictionCFM);
  fn(p.m_lifeTime);
  fn(p.m_lateralFrictionDir1);
  fn(p.m_lateralFrictionDir2);
}
void putField(SnapshotWriter& w, const btVector3& v) { putVector(w, v); }
void getField(SnapshotReader& r, btVector3& v) { getVector(r, v, "contact point"); }
template <class T>
void putField(SnapshotWriter& w, const T& x) {
  w.put(x);
}
template <class T>
void getField(SnapshotReader& r, T& x) {
  r.get(x, "contact point");
}

// What a collision object must agree on to take a saved state.
struct Identity {
  std::int32_t rigid = 0;
  std::int32_t shapeType = 0;
  btScalar inverseMass = 0;
};
Identity identityOf(const btCollisionObject& o) {
  const btRigidBody* body = btRigidBody::upcast(&o);
  Identity id;
  id.rigid = body ? 1 : 0;
  id.shapeType = o.getCollisionShape() ? o.getCollisionShape()->getShapeType() : -1;
  id.inverseMass = body ? body->getInvMass() : btScalar(0);
  return id;
}

struct BodyState {
  Identity identity;
  btTransform world, interpolation, motion;
  btVector3 interpolationV, interpolationW, v, w;
  std::int32_t activation = 0;
  btScalar deactivationTime = 0, hitFraction = 0;
};

struct SavedManifold {
  std::int32_t body0 = 0, body1 = 0;
  std::vector<btManifoldPoint> points;
};

}  // namespace

SnapshotBytes saveBulletState(btDiscreteDynamicsWorld& world, bool contacts,
                              std::uint64_t fingerprint) {
  SnapshotWriter w;
  w.put(ClockPeek::localTime(world));
  const btCollisionObjectArray& objects = world.getCollisionObjectArray();
  w.put(std::int32_t(objects.size()));
  for (int i = 0; i < objects.size(); ++i) {
    const btCollisionObject& o = *objects[i];
    const Identity id = identityOf(o);
    w.put(id.rigid);
    w.put(id.shapeType);
    w.put(id.inverseMass);
    putTransform(w, o.getWorldTransform());
    putTransform(w, o.getInterpolationWorldTransform());
    putVector(w, o.getInterpolationLinearVelocity());
    putVector(w, o.getInterpolationAngularVelocity());
    w.put(std::int32_t(o.getActivationState()));
    w.put(o.getDeactivationTime());
    w.put(o.getHitFraction());
    const btRigidBody* body = btRigidBody::upcast(&o);
    btTransform motion = o.getWorldTransform();
    if (body && body->getMotionState()) body->getMotionState()->getWorldTransform(motion);
    putTransform(w, motion);
    putVector(w, body ? body->getLinearVelocity() : btVector3(0, 0, 0));
    putVector(w, body ? body->getAngularVelocity() : btVector3(0, 0, 0));
  }
  btDispatcher& dispatcher = *world.getDispatcher();
  const int manifolds = contacts ? dispatcher.getNumManifolds() : 0;
  w.put(std::uint8_t(contacts ? 1 : 0));
  w.put(std::int32_t(manifolds));
  for (int m = 0; m < manifolds; ++m) {
    const btPersistentManifold& pm = *dispatcher.getManifoldByIndexInternal(m);
    w.put(std::int32_t(pm.getBody0()->getWorldArrayIndex()));
    w.put(std::int32_t(pm.getBody1()->getWorldArrayIndex()));
    w.put(std::int32_t(pm.getNumContacts()));
    for (int k = 0; k < pm.getNumContacts(); ++k) {
      btManifoldPoint point = pm.getContactPoint(k);
      forEachPointField(point, [&](auto& field) { putField(w, field); });
    }
  }
  saveBroadphase(w, world, contacts);
  return w.seal(kBulletKind, fingerprint);
}

Result<void> restoreBulletState(btDiscreteDynamicsWorld& world, std::span<const std::byte> bytes,
                                std::uint64_t fingerprint) {
  auto refuse = [](const std::string& why) -> Result<void> { return fail(why); };
  const auto payload = openSnapshot(bytes, kBulletKind, fingerprint);
  if (!payload) return refuse(payload.error());
  SnapshotReader r(*payload);
  btScalar localTime = 0;
  std::int32_t count = 0;
  r.get(localTime, "clock");
  r.get(count, "objects");
  if (!r.ok()) return refuse(r.error());
  btCollisionObjectArray& objects = world.getCollisionObjectArray();
  if (count != objects.size())
    return refuse("bodies differ: saved with " + std::to_string(count) +
                  " collision objects, this world has " + std::to_string(objects.size()));
  std::vector<BodyState> states(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    BodyState& s = states[std::size_t(i)];
    r.get(s.identity.rigid, "object");
    r.get(s.identity.shapeType, "object");
    r.get(s.identity.inverseMass, "object");
    getTransform(r, s.world, "transform");
    getTransform(r, s.interpolation, "transform");
    getVector(r, s.interpolationV, "velocity");
    getVector(r, s.interpolationW, "velocity");
    r.get(s.activation, "activation");
    r.get(s.deactivationTime, "activation");
    r.get(s.hitFraction, "hit fraction");
    getTransform(r, s.motion, "motion state");
    getVector(r, s.v, "velocity");
    getVector(r, s.w, "velocity");
    if (!r.ok()) return refuse(r.error());
    const Identity mine = identityOf(*objects[i]);
    if (mine.rigid != s.identity.rigid || mine.shapeType != s.identity.shapeType ||
        std::memcmp(&mine.inverseMass, &s.identity.inverseMass, sizeof(btScalar)) != 0)
      return refuse("bodies differ: collision object " + std::to_string(i) +
                    " has another kind, shape type or mass than the saved one");
  }
  std::uint8_t contacts = 0;
  std::int32_t manifolds = 0;
  r.get(contacts, "contacts");
  r.get(manifolds, "contacts");
  std::vector<SavedManifold> saved(manifolds > 0 ? std::size_t(manifolds) : 0);
  for (SavedManifold& m : saved) {
    std::int32_t points = 0;
    r.get(m.body0, "manifold");
    r.get(m.body1, "manifold");
    r.get(points, "manifold");
    if (!r.ok()) return refuse(r.error());
    if (m.body0 < 0 || m.body0 >= count || m.body1 < 0 || m.body1 >= count || points < 0 ||
        points > MANIFOLD_CACHE_SIZE)
      return refuse("contacts: a manifold names no saved body or holds too many points");
    m.points.resize(std::size_t(points));
    for (btManifoldPoint& p : m.points) {
      forEachPointField(p, [&](auto& field) { getField(r, field); });
      p.m_userPersistentData = nullptr;
    }
  }
  SavedBroadphase broadphase;
  if (!readBroadphase(r, count, broadphase)) return refuse(r.error());
  if (!r.ok()) return refuse(r.error());
  if (!r.atEnd()) return refuse("unread bytes at the end of the Bullet state");
  if (broadphase.present && !dynamic_cast<btDbvtBroadphase*>(world.getBroadphase()))
    return refuse("saved with Bullet's btDbvtBroadphase, this world has another broadphase");
  for (int i = 0; broadphase.present && i < count; ++i)
    if (!objects[i]->getBroadphaseHandle())
      return refuse("bodies differ: collision object " + std::to_string(i) +
                    " is not in the world's broadphase");

  FLOTSAM_ASSERT(states.size() == std::size_t(objects.size()),
                 "one saved state per collision object, checked above");
  ClockPeek::localTime(world) = localTime;
  for (int i = 0; i < count; ++i) {
    const BodyState& s = states[std::size_t(i)];
    btCollisionObject& o = *objects[i];
    o.setWorldTransform(s.world);
    o.setInterpolationWorldTransform(s.interpolation);
    o.setInterpolationLinearVelocity(s.interpolationV);
    o.setInterpolationAngularVelocity(s.interpolationW);
    o.forceActivationState(s.activation);
    o.setDeactivationTime(s.deactivationTime);
    o.setHitFraction(s.hitFraction);
    if (btRigidBody* body = btRigidBody::upcast(&o)) {
      body->setLinearVelocity(s.v);
      body->setAngularVelocity(s.w);
      body->updateInertiaTensor();
      if (body->getMotionState()) body->getMotionState()->setWorldTransform(s.motion);
    }
  }
  if (!contacts) return {};

  // The pairs and manifolds (the saved broadphase, or where there is none,
  // those found at the restored poses), then the saved points in them, the
  // manifolds put in the saved order (the solver's order).
  if (broadphase.present)
    restoreBroadphase(world, broadphase);
  else
    world.performDiscreteCollisionDetection();
  btCollisionDispatcher* dispatcher = dynamic_cast<btCollisionDispatcher*>(world.getDispatcher());
  if (!dispatcher || dispatcher->getNumManifolds() == 0) return {};
  btPersistentManifold** array = dispatcher->getInternalManifoldPointer();
  const int n = dispatcher->getNumManifolds();
  std::vector<btPersistentManifold*> pool(array, array + n);
  std::vector<btPersistentManifold*> ordered;
  ordered.reserve(std::size_t(n));
  for (const SavedManifold& m : saved) {
    for (btPersistentManifold*& pm : pool) {
      if (!pm || pm->getBody0()->getWorldArrayIndex() != m.body0 ||
          pm->getBody1()->getWorldArrayIndex() != m.body1)
        continue;
      pm->clearManifold();
      FLOTSAM_ASSERT(m.points.size() <= std::size_t(MANIFOLD_CACHE_SIZE),
                     "a manifold's saved points were checked against the cache's size");
      pm->setNumContacts(int(m.points.size()));
      for (std::size_t k = 0; k < m.points.size(); ++k) pm->getContactPoint(int(k)) = m.points[k];
      ordered.push_back(pm);
      pm = nullptr;
      break;
    }
  }
  for (btPersistentManifold* pm : pool)
    if (pm) {
      pm->clearManifold();  // found only now: the world that never stopped had no points in it
      ordered.push_back(pm);
    }
  FLOTSAM_ASSERT(ordered.size() == std::size_t(n), "every manifold placed exactly once");
  for (int i = 0; i < n; ++i) {
    array[i] = ordered[std::size_t(i)];
    array[i]->m_index1a = i;
  }
  return {};
}

}  // namespace flotsam::coupling
