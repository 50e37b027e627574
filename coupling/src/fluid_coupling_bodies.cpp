// FluidCoupling's bodies (fluid_coupling.h, "The game's side"): registering
// and removing them, their samples joining and leaving the fluid, and the
// watch at the start of every tick (bodies gone, reshaped or jumped, the
// world's gravity), before any body is read.
#include "body_guard.h"
#include "fluid_coupling_body.h"
#include "invariants.h"
#include "text.h"

#include <flotsam/coupling/body_watch.h>
#include <flotsam/coupling/bullet_math.h>
#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/shape_sampling.h>
#include <flotsam/coupling/static_walls.h>

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace flotsam::coupling {

bool FluidCoupling::inWorld(Body& b) {
  const btCollisionObjectArray& objects = m_world->getCollisionObjectArray();
  const int i = b.worldIndex;
  if (i >= 0 && i < objects.size() && objects[i] == b.object) return true;
  // Not where it was: the world removed another object (Bullet fills the
  // hole with its last object), or this one is gone. One scan a tick at most.
  if (!m_bodies->whereFresh) {
    m_bodies->where.clear();
    for (int k = 0; k < objects.size(); ++k) m_bodies->where[objects[k]] = k;
    m_bodies->whereFresh = true;
  }
  const auto it = m_bodies->where.find(b.object);
  if (it == m_bodies->where.end()) return false;
  b.worldIndex = it->second;
  FLOTSAM_ASSERT(
      b.worldIndex >= 0 && b.worldIndex < objects.size() && objects[b.worldIndex] == b.object,
      "the scan of the world's objects is of this tick");
  return true;
}

void FluidCoupling::activate(Body& b, std::vector<Vec3> samples) {
  btRigidBody& body = *b.body;
  const btTransform& pose = body.getCenterOfMassTransform();
  BoundaryDef def;
  def.localPoints = std::move(samples);
  def.motion = BoundaryMotion::Rigid;
  def.rotation = fromBullet(pose.getRotation());
  def.translation = fromBullet(pose.getOrigin());
  def.reportLoad = true;
  def.adhesion = b.adhesion;
  b.samples = def.localPoints.size();
  b.set = m_fluid->addBoundary(def);
  FLOTSAM_ASSERT(!b.set.isNull(), "the fluid takes every boundary set");
  RigidState state;
  state.rotation = def.rotation;
  state.translation = def.translation;
  state.linearVelocity = fromBullet(body.getLinearVelocity());
  state.angularVelocity = fromBullet(body.getAngularVelocity());
  m_fluid->setRigidState(b.set, state);
  b.expectValid = false;
}

std::size_t FluidCoupling::pushFluidOut(const Body& b) {
  if (!b.guard) return 0;
  const btRigidBody& body = *b.body;
  const btTransform& pose = body.getCenterOfMassTransform();
  const Vec3 g = m_fluid->def().gravity;
  const Vec3 up = g.squaredNorm() > 0 ? Vec3(-g.normalized()) : Vec3::Zero();
  // Every other boundary's samples: the way up goes through none of them.
  const auto obstacles = [&] {
    BodyGuard::Obstacles out;
    for (const BoundaryId id : m_fluid->boundarySets())
      if (id != b.set) out.push_back(m_fluid->boundaryPositions(id));
    return out;
  };
  return b.guard->pushOut(fromBullet(pose.getRotation()), fromBullet(pose.getOrigin()),
                          fromBullet(body.getLinearVelocity()) - b.jumpVelocity,
                          fromBullet(body.getAngularVelocity()), up, m_fluid->def().particleRadius,
                          m_fluid->correctablePositions(), m_fluid->correctableVelocities(),
                          obstacles);
}

void FluidCoupling::drop(std::uint32_t slot, const std::string& why) {
  FLOTSAM_ASSERT(slot < m_bodies->size() && (*m_bodies)[slot].alive, "only a live body is dropped");
  Body& b = (*m_bodies)[slot];
  if (!b.set.isNull()) m_fluid->removeBoundary(b.set);
  const BodyHandle h = m_bodies->handleOf<BodyTag>(slot);
  m_bodies->release(slot);
  message(MessageKind::BodyLeftWorld, "body " + std::to_string(h.index) + " (generation " +
                                          std::to_string(h.generation) + ") " + why +
                                          ": dropped, its samples removed from the fluid and its "
                                          "handle stale");
}

Result<BodyHandle> FluidCoupling::addBody(btRigidBody& body) {
  if (!checkFluid()) return fail("the coupling is detached: its FluidWorld was destroyed");
  if (!checkWorld()) return fail("the coupling is detached: its Bullet world was destroyed");
  const btCollisionShape* shape = body.getCollisionShape();
  if (!shape) return fail("body has no collision shape");
  Result<std::vector<Vec3>> samples = sampleShape(*shape, m_fluid->def().particleRadius);
  if (!samples) return fail(samples.error());
  const std::uint32_t slot = m_bodies->acquire();
  Body& b = (*m_bodies)[slot];
  b.body = &body;
  b.object = &body;
  b.worldIndex = body.getWorldArrayIndex();
  b.shape = shape;
  b.scaling = fromBullet(shape->getLocalScaling());
  b.reach = bodyReach(body);
  b.guard = BodyGuard::forShape(*shape);
  b.samples = samples->size();
  // The handle is ours now; the body may be in another world or none.
  m_bodies->whereFresh = false;  // the world may have changed since the last tick
  if (inWorld(b)) {
    b.seen = true;
    const FluidWorld::QueryHold hold = m_fluid->holdQueriesOff();
    activate(b, std::move(*samples));
    pushFluidOut(b);
  } else {
    b.heldSamples = std::move(*samples);
  }
  return m_bodies->handleOf<BodyTag>(slot);
}

bool FluidCoupling::removeBody(BodyHandle h) {
  Body* b = m_bodies->find(h);
  if (!b) return false;
  FLOTSAM_ASSERT(h.index >= 1 && h.index <= m_bodies->size(), "a live handle names a slot");
  if (!b->set.isNull() && checkFluid()) m_fluid->removeBoundary(b->set);
  m_bodies->release(h.index - 1);
  return true;
}

void FluidCoupling::watchTanks() {
  // A game that lets the Tank makeTank returned go (a temporary, a local of
  // its set-up) removes its Bullet walls with it: the water stays in its
  // fluid walls, but bodies heavier than water sink through the floor
  // without a word. Each tick looks at one slot of the world's object array
  // per tank, where one of its walls stood at the last look: Bullet removes
  // an object by moving the last one into its slot, so a wall that left (or
  // moved) is noticed at the next tick, whatever else was added meanwhile,
  // and only then is the world searched. A game with thousands of objects
  // pays a few loads a tick for it.
  if (m_tanksWithoutWalls == m_tanks.size()) return;
  static constexpr const char* kFaceNames[6] = {"-x", "+x", "-y", "+y", "-z", "+z"};
  for (WatchedTank& tank : m_tanks) {
    if (tank.reported || !m_fluid->load(tank.walls)) continue;  // reported, or taken down
    std::uint32_t gone = 0;
    for (int face = 0; face < 6; ++face) {
      if (!(tank.faces & (1u << face))) continue;
      int& at = tank.wallAt[std::size_t(face)];
      if (StaticWalls::isWallAt(*m_world, at, tank.box, face)) continue;
      at = StaticWalls::indexOfWall(*m_world, tank.box, face);
      if (at < 0) gone |= 1u << face;
    }
    if (!gone) continue;
    tank.reported = true;
    ++m_tanksWithoutWalls;
    if (gone == tank.faces) {
      message(MessageKind::TankWallsLeftWorld,
              "the Bullet walls of the tank " + boxText(tank.box) +
                  " left the world (removed, or destroyed with the Tank makeTank returned, which "
                  "owns them) while the fluid keeps its walls: bodies are no longer held by them "
                  "and fall through. Keep the Tank as long as the coupling, or remove its "
                  "boundary set too");
      continue;
    }
    std::string names;
    for (int face = 0; face < 6; ++face)
      if (gone & (1u << face)) names += std::string(names.empty() ? "" : ", ") + kFaceNames[face];
    message(MessageKind::TankWallsLeftWorld,
            "the Bullet wall on the " + names + " face of the tank " + boxText(tank.box) +
                " left the world (removed by the game) while the fluid keeps its wall there: "
                "bodies are no longer held on that face and pass through it. Leave the Tank's "
                "walls in the world as long as the coupling, or remove its boundary set too "
                "(said once per tank)");
  }
}

void FluidCoupling::watchBodies(double tick) {
  const Vec3 g = fromBullet(m_world->getGravity());
  if (g != m_fluid->def().gravity && !m_fluid->setGravity(g))
    message(MessageKind::BadGravity,
            "the Bullet world's gravity is not finite: the fluid keeps its last gravity");
  m_bodies->whereFresh = false;
  const Real r = m_fluid->def().particleRadius;
  for (std::uint32_t slot = 0; slot < m_bodies->size(); ++slot) {
    Body& b = (*m_bodies)[slot];
    if (!b.alive) continue;
    FLOTSAM_ASSERT(b.body != nullptr && b.object == b.body, "a live body's record names it");
    // Whether the body is still in the world, before anything reads it: a
    // body removed from the world may have been deleted as well.
    if (!inWorld(b)) {
      if (b.seen) drop(slot, "left the Bullet world (removeRigidBody without removeBody)");
      continue;
    }
    btRigidBody& rb = *b.body;
    if (!b.seen) {
      // Registered before it was added: it joins the fluid now.
      b.seen = true;
      activate(b, std::move(b.heldSamples));
      b.heldSamples = {};
      pushFluidOut(b);
      continue;
    }
    const btCollisionShape* shape = rb.getCollisionShape();
    if (!shape) {
      drop(slot, "lost its collision shape");
      continue;
    }
    const Vec3 scaling = fromBullet(shape->getLocalScaling());
    if (shape != b.shape || scaling != b.scaling) {
      Result<std::vector<Vec3>> samples = sampleShape(*shape, r);
      if (!samples) {
        drop(slot, "has a new collision shape that cannot be sampled (" + samples.error() + ")");
        continue;
      }
      m_fluid->removeBoundary(b.set);
      b.shape = shape;
      b.scaling = scaling;
      b.reach = bodyReach(rb);
      b.guard = BodyGuard::forShape(*shape);
      activate(b, std::move(*samples));
      const std::size_t moved = pushFluidOut(b);
      message(MessageKind::BodyReshaped,
              "body " + std::to_string(slot + 1) + " has a new collision shape or local scaling: " +
                  std::to_string(b.samples) + " samples made anew, " + std::to_string(moved) +
                  " fluid particles pushed out of its new volume");
      continue;
    }
    // A diverged fluid has stopped and no longer moves the bodies: where the
    // last tick left one says nothing of where Bullet has taken it since.
    if (b.expectValid && !m_diverged) {
      // Moved further than its own size beyond where the last tick should
      // have left it (a teleport, a kinematic setWorldTransform): the fluid
      // it lands on is put out of it, as at registration, never left inside.
      const btTransform& pose = rb.getCenterOfMassTransform();
      const Vec3 x = fromBullet(pose.getOrigin());
      const Quat q = fromBullet(pose.getRotation());
      const Real off = (x - b.expectX).norm();
      const Real turn = Real(2) * std::acos(std::min(Real(1), std::abs(q.dot(b.expectQ))));
      if (off + turn * b.reach > b.expectSlack) {
        if (rb.isKinematicObject() && tick > 0) b.jumpVelocity = (x - b.expectX) / Real(tick);
        const std::size_t moved = pushFluidOut(b);
        message(MessageKind::BodyJumped,
                "body " + std::to_string(slot + 1) + " moved " + std::to_string(off) +
                    " m in one tick beyond its own motion (its size is " + std::to_string(b.reach) +
                    " m): " + std::to_string(moved) + " fluid particles pushed out of it");
      }
    }
  }
}

}  // namespace flotsam::coupling
