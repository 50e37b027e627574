#include "body_guard.h"
#include "fluid_coupling_body.h"
#include "invariants.h"
#include "slot_pool.h"

#include <flotsam/coupling/body_watch.h>
#include <flotsam/coupling/bullet_math.h>
#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/shape_sampling.h>
#include <flotsam/coupling/world_watch.h>

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

namespace flotsam::coupling {

bool isLibraryDebugBuild() {
#ifdef NDEBUG
  return false;
#else
  return true;
#endif
}

const char* messageKindName(MessageKind kind) {
  switch (kind) {
    case MessageKind::BodyLeftWorld:
      return "body_left_world";
    case MessageKind::BodyReshaped:
      return "body_reshaped";
    case MessageKind::BodyJumped:
      return "body_jumped";
    case MessageKind::CallbackReplaced:
      return "callback_replaced";
    case MessageKind::MissedTick:
      return "missed_tick";
    case MessageKind::FluidDestroyed:
      return "fluid_destroyed";
    case MessageKind::BadGravity:
      return "bad_gravity";
    case MessageKind::FluidBlewUp:
      return "fluid_blew_up";
    case MessageKind::FluidBehind:
      return "fluid_behind";
    case MessageKind::WorldDestroyed:
      return "world_destroyed";
  }
  return "unknown";
}

namespace {

constexpr std::size_t kMessageKinds = std::size_t(MessageKind::WorldDestroyed) + 1;

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Bullet's tick callbacks are protected members without getters; a pointer
// to member named inside a derived class reads them from any world, legally.
struct CallbackPeek : btDynamicsWorld {
  static btInternalTickCallback pre(const btDynamicsWorld& w) {
    return w.*(&CallbackPeek::m_internalPreTickCallback);
  }
  static btInternalTickCallback post(const btDynamicsWorld& w) {
    return w.*(&CallbackPeek::m_internalTickCallback);
  }
};

// World → coupling, for the C callbacks. Keyed by world so that several
// worlds with their own fluids coexist in one process.
std::mutex& registryMutex() {
  static std::mutex m;
  return m;
}
std::map<const btDynamicsWorld*, FluidCoupling*>& registry() {
  static std::map<const btDynamicsWorld*, FluidCoupling*> r;
  return r;
}
FluidCoupling* find(const btDynamicsWorld* world) {
  std::lock_guard lock(registryMutex());
  const auto it = registry().find(world);
  return it == registry().end() ? nullptr : it->second;
}

void preTickCallback(btDynamicsWorld* world, btScalar dt) {
  if (FluidCoupling* c = find(world)) c->preTick(*world, double(dt));
}
void postTickCallback(btDynamicsWorld* world, btScalar dt) {
  if (FluidCoupling* c = find(world)) c->postTick(*world, double(dt));
}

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

// Static and kinematic objects the body at pose (x, q) overlaps, found by
// Bullet's own narrow phase (contactTest): each contact point's normal (out
// of the other object), the point on the body and the signed distance.
struct StaticContact {
  Vec3 normal, point;
  Real distance;
};
std::vector<StaticContact> staticContacts(btCollisionWorld& world, btRigidBody& body, const Vec3& x,
                                          const Quat& q) {
  struct Collect : btCollisionWorld::ContactResultCallback {
    const btCollisionObject* self = nullptr;
    std::vector<StaticContact> found;
    btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper* a, int, int,
                             const btCollisionObjectWrapper* b, int, int) override {
      const bool selfIsA = a->getCollisionObject() == self;
      const btCollisionObject* other = selfIsA ? b->getCollisionObject() : a->getCollisionObject();
      if (!other->isStaticOrKinematicObject() || cp.getDistance() >= 0) return 0;
      // m_normalWorldOnB points from B towards A.
      const btVector3 n = selfIsA ? cp.m_normalWorldOnB : -cp.m_normalWorldOnB;
      found.push_back({fromBullet(n),
                       fromBullet(selfIsA ? cp.getPositionWorldOnA() : cp.getPositionWorldOnB()),
                       Real(cp.getDistance())});
      return 0;
    }
  } collect;
  collect.self = &body;
  const btTransform saved = body.getWorldTransform();
  body.setWorldTransform(btTransform(toBullet(q), toBullet(x)));
  world.contactTest(&body, collect);
  body.setWorldTransform(saved);
  return collect.found;
}

// Bullet resolves contacts once per tick, from the poses at its start; a
// body sub-cycled through a 1/60 s tick would meanwhile sink up to v·Δt into
// the floor (25 mm, two particle radii, for a brick landing at 1.5 m/s),
// swallowing the water under it. So after each fluid step a body overlapping
// a static or kinematic object is moved out along the deepest contact's
// normal and loses its velocity into each contact (an inelastic impulse at
// the point, sequentially over the points); friction, restitution and
// body–body contacts stay Bullet's, at the tick.
void holdOffStaticContacts(btCollisionWorld& world, btRigidBody& body, Real invMass,
                           const Vec3& linearFactor, const Vec3& angularFactor, const Mat3& invI,
                           Vec3& x, const Quat& q, Vec3& v, Vec3& w) {
  const std::vector<StaticContact> contacts = staticContacts(world, body, x, q);
  if (contacts.empty()) return;
  const StaticContact* deepest = &contacts[0];
  for (const StaticContact& c : contacts)
    if (c.distance < deepest->distance) deepest = &c;
  const Vec3 push = -deepest->distance * deepest->normal;
  x += linearFactor.cwiseProduct(push);
  constexpr int kPasses =
      4;  // sequential impulses over a face's four corners settle in a few passes
  for (int pass = 0; pass < kPasses; ++pass)
    for (const StaticContact& c : contacts) {
      const Vec3 arm = c.point + push - x;
      const Vec3 vp = v + w.cross(arm);
      const Real vn = vp.dot(c.normal);
      if (vn >= 0) continue;
      const Vec3 rn = arm.cross(c.normal);
      const Real k = invMass * c.normal.dot(linearFactor.cwiseProduct(c.normal)) +
                     rn.dot(angularFactor.cwiseProduct(invI * rn));
      if (!(k > 0)) continue;
      const Real j = -vn / k;
      v += linearFactor.cwiseProduct(j * invMass * c.normal);
      w += angularFactor.cwiseProduct(invI * (j * rn));
    }
}

}  // namespace

std::string FluidCoupling::refusal(const btDynamicsWorld& world, const FluidWorld& fluid,
                                   const CouplingDef& def) {
  // A coupling whose world went first holds the address of a world that is
  // no more: a new world there is another world.
  const auto it = registry().find(&world);
  if (it != registry().end() && it->second->m_watch->worldAlive())
    return "this Bullet world already has a FluidCoupling (one coupling per world: add the "
           "bodies to it)";
  for (const auto& [w, c] : registry())
    if (c->m_fluid == &fluid && !c->m_fluidAlive.expired())
      return "this FluidWorld is already coupled with another Bullet world (one coupling per "
             "fluid)";
  if (def.maxStepsPerTick < 0)
    return "CouplingDef::maxStepsPerTick must be >= 0, got " + std::to_string(def.maxStepsPerTick);
  if (!(def.tickBudgetSeconds >= 0) || !std::isfinite(def.tickBudgetSeconds))
    return "CouplingDef::tickBudgetSeconds must be finite and >= 0";
  if (!(def.budgetCfl > 0) || !std::isfinite(def.budgetCfl))
    return "CouplingDef::budgetCfl must be finite and > 0";
  if (def.budgetMaxIterations < 0)
    return "CouplingDef::budgetMaxIterations must be >= 0, got " +
           std::to_string(def.budgetMaxIterations);
  return {};
}

std::unique_ptr<FluidCoupling> FluidCoupling::create(btDiscreteDynamicsWorld& world,
                                                     FluidWorld& fluid, const CouplingDef& def,
                                                     std::string* error) {
  {
    std::lock_guard lock(registryMutex());
    const std::string why = refusal(world, fluid, def);
    if (!why.empty()) {
      if (error) *error = why;
      return nullptr;
    }
  }
  return std::make_unique<FluidCoupling>(world, fluid, def);
}

std::unique_ptr<FluidCoupling> FluidCoupling::create(std::shared_ptr<btDiscreteDynamicsWorld> world,
                                                     std::shared_ptr<FluidWorld> fluid,
                                                     const CouplingDef& def, std::string* error) {
  if (!world || !fluid) {
    if (error) *error = world ? "the FluidWorld is null" : "the Bullet world is null";
    return nullptr;
  }
  auto coupling = create(*world, *fluid, def, error);
  if (coupling) {
    coupling->m_sharedWorld = std::move(world);
    coupling->m_sharedFluid = std::move(fluid);
  }
  return coupling;
}

FluidCoupling::FluidCoupling(btDiscreteDynamicsWorld& world, FluidWorld& fluid,
                             const CouplingDef& def)
    : m_world(&world),
      m_fluid(&fluid),
      m_def(def),
      m_bodies(std::make_unique<Bodies>()),
      m_fluidAlive(fluid.lifetime()),
      m_messages(kMessageKinds, 0),
      m_threads(def.tasks         ? 0
                : def.threads > 0 ? def.threads
                                  : embeddedThreadCount()) {
  {
    std::lock_guard lock(registryMutex());
    const std::string why = refusal(world, fluid, def);
    if (!why.empty()) throw std::logic_error("FluidCoupling: " + why);
    // The watch first: refusal() reads the watches of the registry's couplings.
    m_watch = std::make_unique<WorldWatch>(world);
    registry()[&world] = this;
  }
  m_prevPre = CallbackPeek::pre(world);
  m_prevPost = CallbackPeek::post(world);
  installCallbacks();
  // The fluid follows the world's gravity from the start (see watchBodies).
  if (!m_fluid->setGravity(fromBullet(world.getGravity())))
    message(MessageKind::BadGravity,
            "the Bullet world's gravity is not finite: the fluid keeps FluidDef::gravity");
}

FluidCoupling::~FluidCoupling() {
  // The world's callbacks go back to what they were, when the world is
  // still there; the fluid, when it is still there, loses the bodies'
  // samples. Bodies are not read.
  if (checkWorld()) {
    void* userInfo = m_world->getWorldUserInfo();
    m_world->setInternalTickCallback(m_prevPre, userInfo, true);
    m_world->setInternalTickCallback(m_prevPost, userInfo, false);
  }
  if (checkFluid())
    for (Body& b : *m_bodies)
      if (b.alive && !b.set.isNull()) m_fluid->removeBoundary(b.set);
  m_watch.reset();  // before a shared world goes
  std::lock_guard lock(registryMutex());
  const auto it = registry().find(m_world);
  if (it != registry().end() && it->second == this) registry().erase(it);
}

bool FluidCoupling::attached() const {
  return m_fluid != nullptr && !m_fluidAlive.expired() && !m_worldGone && m_watch->worldAlive();
}

bool FluidCoupling::checkWorld() {
  if (m_worldGone) return false;
  if (m_watch->worldAlive()) return true;
  m_worldGone = true;
  message(MessageKind::WorldDestroyed,
          "the Bullet world was destroyed before its coupling (or the coupling's watch object "
          "was removed from it or deleted): the coupling detached itself, touches that world "
          "and its bodies no more, and the fluid no longer advances. Destroy the coupling first");
  return false;
}

void FluidCoupling::installCallbacks() {
  void* userInfo = m_world->getWorldUserInfo();
  m_world->setInternalTickCallback(preTickCallback, userInfo, true);
  m_world->setInternalTickCallback(postTickCallback, userInfo, false);
}

void FluidCoupling::message(MessageKind kind, const std::string& text) {
  const std::uint64_t n = ++m_messages[std::size_t(kind)];
  if (m_def.onMessage) {
    m_def.onMessage(kind, text);
  } else if (n == 1) {
    // One line per kind of problem, not one per tick.
    std::fprintf(stderr,
                 "flotsam: FluidCoupling: %s [%s; further messages of this kind are counted, not "
                 "printed: CouplingDef::onMessage receives them all]\n",
                 text.c_str(), messageKindName(kind));
    std::fflush(stderr);
  }
}

std::vector<std::pair<Aabb, BoundaryId>>& tanksOf(FluidCoupling& coupling) {
  return coupling.m_tanks;
}

std::uint64_t FluidCoupling::messageCount(MessageKind kind) const {
  return m_messages[std::size_t(kind)];
}

bool FluidCoupling::checkFluid() {
  if (!m_fluid) return false;
  if (!m_fluidAlive.expired()) return true;
  // The FluidWorld went first: its boundary sets went with it. Detach.
  m_fluid = nullptr;
  message(MessageKind::FluidDestroyed,
          "the FluidWorld was destroyed before its coupling: the coupling detached itself, the "
          "fluid no longer advances and the bodies are Bullet's alone. Destroy the coupling "
          "first");
  return false;
}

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
  b.samples = def.localPoints.size();
  b.set = m_fluid->addBoundary(def);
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
  return b.guard->pushOut(fromBullet(pose.getRotation()), fromBullet(pose.getOrigin()),
                          fromBullet(body.getLinearVelocity()) - b.jumpVelocity,
                          fromBullet(body.getAngularVelocity()), up, m_fluid->def().particleRadius,
                          m_fluid->correctablePositions(), m_fluid->correctableVelocities());
}

void FluidCoupling::drop(std::uint32_t slot, const std::string& why) {
  Body& b = (*m_bodies)[slot];
  if (!b.set.isNull()) m_fluid->removeBoundary(b.set);
  const BodyHandle h = m_bodies->handleOf<BodyTag>(slot);
  m_bodies->release(slot);
  message(MessageKind::BodyLeftWorld, "body " + std::to_string(h.index) + " (generation " +
                                          std::to_string(h.generation) + ") " + why +
                                          ": dropped, its samples removed from the fluid and its "
                                          "handle stale");
}

BodyHandle FluidCoupling::addBody(btRigidBody& body, std::string* error) {
  if (!checkFluid()) {
    if (error) *error = "the coupling is detached: its FluidWorld was destroyed";
    return {};
  }
  if (!checkWorld()) {
    if (error) *error = "the coupling is detached: its Bullet world was destroyed";
    return {};
  }
  const btCollisionShape* shape = body.getCollisionShape();
  if (!shape) {
    if (error) *error = "body has no collision shape";
    return {};
  }
  auto samples = sampleShape(*shape, m_fluid->def().particleRadius, error);
  if (!samples) return {};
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
  if (!b->set.isNull() && checkFluid()) m_fluid->removeBoundary(b->set);
  m_bodies->release(h.index - 1);
  return true;
}

std::optional<AverageLoad> FluidCoupling::tickLoad(BodyHandle h) const {
  const Body* b = m_bodies->find(h);
  if (!b) return std::nullopt;
  AverageLoad load;
  // Over the time the fluid covered (less than the tick in slow motion).
  const double covered = m_tick.slowMotion ? m_tick.fluidAdvanced : m_tick.tick;
  if (covered > 0 && m_tick.fluidSteps > 0) {
    load.force = (b->tickImpulse / covered).cast<Real>();
    load.torque = (b->tickAngularImpulse / covered).cast<Real>();
  }
  return load;
}

bool FluidCoupling::callbacksReplaced() const {
  if (m_worldGone || !m_watch->worldAlive()) return false;
  return CallbackPeek::pre(*m_world) != &preTickCallback ||
         CallbackPeek::post(*m_world) != &postTickCallback;
}

std::optional<AverageLoad> FluidCoupling::averageLoad(BodyHandle h) const {
  const Body* b = m_bodies->find(h);
  if (!b) return std::nullopt;
  AverageLoad load;
  if (m_window > 0) {
    load.force = (b->impulse / m_window).cast<Real>();
    load.torque = (b->angularImpulse / m_window).cast<Real>();
  }
  return load;
}

void FluidCoupling::resetAverages() {
  m_window = 0;
  for (Body& b : *m_bodies) {
    b.impulse.setZero();
    b.angularImpulse.setZero();
  }
}

std::vector<btRigidBody*> FluidCoupling::bodies() const {
  std::vector<btRigidBody*> out;
  for (const Body& b : *m_bodies)
    if (b.alive) out.push_back(b.body);
  return out;
}

std::size_t FluidCoupling::sampleCount(BodyHandle h) const {
  const Body* b = m_bodies->find(h);
  return b ? b->samples : 0;
}

BoundaryId FluidCoupling::boundaryOf(BodyHandle h) const {
  const Body* b = m_bodies->find(h);
  return b ? b->set : BoundaryId{};
}

CouplingReport FluidCoupling::takeReport() {
  if (callbacksReplaced()) {
    // Both callbacks replaced: no hook of ours ran to notice it at the tick.
    const std::string text =
        "the world's tick callbacks are no longer the coupling's (setInternalTickCallback was "
        "called after the coupling was made): the fluid did not advance since. Install your "
        "callbacks before creating the coupling; they are chained. The coupling chained the "
        "new ones";
    if (m_def.abortOnMisuse) {
      std::fprintf(stderr, "flotsam: FluidCoupling: %s\n", text.c_str());
      std::fflush(stderr);
      std::abort();
    }
    message(MessageKind::CallbackReplaced, text);
    if (CallbackPeek::pre(*m_world) != &preTickCallback) m_prevPre = CallbackPeek::pre(*m_world);
    if (CallbackPeek::post(*m_world) != &postTickCallback)
      m_prevPost = CallbackPeek::post(*m_world);
    installCallbacks();
  }
  CouplingReport r = m_report;
  m_report = CouplingReport{};
  m_report.flags = r.flags & (kStepNonFinite | kStepEscaped | kStepDtCollapsed);
  m_report.failedAt = r.failedAt;
  return r;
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
      std::string error;
      auto samples = sampleShape(*shape, r, &error);
      if (!samples) {
        drop(slot, "has a new collision shape that cannot be sampled (" + error + ")");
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

double FluidCoupling::blowUpSpeed(double bodySpeed) {
  if (m_fluid->def().domain || m_fluid->particleCount() == 0) return 0;
  const Vec3 g = m_fluid->def().gravity;
  const Vec3 up = g.squaredNorm() > 0 ? Vec3(-g.normalized()) : Vec3::UnitY();
  double low = std::numeric_limits<double>::max(), high = std::numeric_limits<double>::lowest();
  double v0 = 0;
  for (const Vec3& x : m_fluid->positions()) {
    const double u = double(up.dot(x));
    low = std::min(low, u);
    high = std::max(high, u);
  }
  if (m_fluidStart < 0) {
    // The energy the fluid starts with: its height and its speed.
    for (const Vec3& v : m_fluid->velocities()) v0 = std::max(v0, double(v.norm()));
    m_fluidStart = v0;
  }
  // The highest point counts where the fluid started and where particles
  // were added (emitters, the game's own), never where the fluid has since
  // been thrown: a blow-up throws water up as fast as it speeds it up, and a
  // bound that followed the highest water ever held (20 √(2 g h) for water
  // at v reaching h = v²/2g: 20 v) never caught one once it had begun.
  const std::size_t count = m_fluid->particleCount();
  if (count > m_fluidCounted || m_highest < -1e299) m_highest = std::max(m_highest, high);
  m_fluidCounted = count;
  if (!std::isfinite(low) || !std::isfinite(m_highest)) return 0;  // the step's own flags say so
  // Energy: no particle gets faster than a fall from the highest point the
  // fluid started or was added at to the lowest held now, its start speed,
  // an emitter's or a body's give.
  const double fall = 2 * double(g.norm()) * std::max(0.0, m_highest - low);
  double start = m_fluidStart;  // with the emitters' jets, which start fast
  for (const EmitterDef& e : m_fluid->def().emitters) start = std::max(start, double(e.speed));
  const double v = std::sqrt(fall + start * start + bodySpeed * bodySpeed);
  return kBlowUpFactor * std::max(v, kMinExpectedSpeed);
}

void FluidCoupling::adaptBudgetStep(const StepStats& stats, bool budgeted) {
  // The compression measured at the step's start is what the step before
  // left: DFSPH's solves predict the density linearly in dt and call 2
  // iterations converged on a step that leaves 1% (a 16.7 ms step of water
  // at rest), so the measure, not the solver's verdict, sets the length.
  const double allowed = kBudgetErrorFactor * double(m_fluid->def().maxDensityError);
  if (budgeted && stats.avgDensityError > allowed) {
    const double shorten = std::min(0.5, std::sqrt(allowed / stats.avgDensityError));
    m_budgetStepScale = std::max(kMinBudgetStepScale, m_budgetStepScale * shorten);
  } else if (stats.avgDensityError < allowed / 2) {
    m_budgetStepScale = std::min(1.0, m_budgetStepScale * kBudgetStepRecovery);
  }
}

// A registered body as one tick's fluid steps see it: read from Bullet at
// the tick's start (gatherLiveBodies), sub-cycled at the fluid's steps
// (applyFluidLoads), handed back to Bullet at its end (handBodiesToBullet).
struct FluidCoupling::LiveBody {
  Body* b;
  bool dynamic;
  Real invMass;
  Vec3 linearFactor, angularFactor, invInertiaLocal;
  Vec3 externalAccel, externalTorque;
  Vec3 x, v, w;
  Quat q;
};

std::vector<FluidCoupling::LiveBody> FluidCoupling::gatherLiveBodies(double tick,
                                                                     double& bodySpeed) {
  std::vector<LiveBody> live;
  for (Body& b : *m_bodies) {
    if (!b.alive || !b.seen) continue;
    btRigidBody& rb = *b.body;
    // The body's own transform, not the motion state's interpolated one.
    const btTransform& pose = rb.getCenterOfMassTransform();
    LiveBody l{};
    l.b = &b;
    l.dynamic = !rb.isStaticOrKinematicObject() && rb.getInvMass() > 0;
    l.invMass = rb.getInvMass();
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
    bodySpeed = std::max(bodySpeed, double(l.v.norm() + l.w.norm() * b.reach));
    live.push_back(l);
  }
  return live;
}

void FluidCoupling::poseBodiesForStep(const std::vector<LiveBody>& live) {
  for (const LiveBody& l : live) {
    RigidState state{l.q, l.x, l.v, l.w};
    if (l.dynamic && m_def.strongCoupling) {
      // How the body responds to the fluid within the pressure solve
      // (boundary.h): the same mass properties and external loads as
      // the sub-cycled integration below, so the solver's end velocity
      // is the one that integration gives from the reported load.
      const Mat3 R = l.q.toRotationMatrix();
      const Mat3 invI = R * l.invInertiaLocal.asDiagonal() * R.transpose();
      state.inverseMass = l.linearFactor * l.invMass;
      state.inverseInertia = l.angularFactor.asDiagonal() * invI;
      state.externalAcceleration = l.linearFactor.cwiseProduct(l.externalAccel);
      state.externalAngularAcceleration = l.angularFactor.cwiseProduct(invI * l.externalTorque);
    }
    m_fluid->setRigidState(l.b->set, state);
  }
}

void FluidCoupling::applyFluidLoads(std::vector<LiveBody>& live, Real h) {
  // The fluid's force and torque over the step reach each body here: into
  // its impulses, and, for a dynamic body, into its sub-cycled motion.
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
      // Symplectic Euler for the body, at the fluid's step.
      const Mat3 R = l.q.toRotationMatrix();
      const Mat3 invI = R * l.invInertiaLocal.asDiagonal() * R.transpose();
      l.v += h * l.linearFactor.cwiseProduct(load.force * l.invMass + l.externalAccel);
      l.w += h * l.angularFactor.cwiseProduct(invI * (load.torque + l.externalTorque));
      l.x += h * l.v;
      l.q = integrateRotation(l.q, l.w, h);
      if (l.b->touched)
        holdOffStaticContacts(*m_world, *l.b->body, l.invMass, l.linearFactor, l.angularFactor,
                              invI, l.x, l.q, l.v, l.w);
    } else {
      // Static and kinematic bodies move as Bullet moves them.
      l.x += h * l.v;
      l.q = integrateRotation(l.q, l.w, h);
    }
  }
}

void FluidCoupling::guardLeaks(const std::vector<LiveBody>& live, StepStats& stats) {
  // The leak guard, at the bodies' poses at the end of the step.
  for (const LiveBody& l : live)
    if (m_def.leakGuard && l.b->guard && l.b->touched)
      stats.rescuedParticles += l.b->guard->apply(
          l.q, l.x, l.v, l.w, m_fluid->correctablePositions(), m_fluid->correctableVelocities());
}

void FluidCoupling::fallBehind(std::vector<LiveBody>& live, double tick, double elapsed, int cap,
                               bool wasSlow) {
  // Slow motion (fluid_coupling.h): the fluid and the dynamic bodies it
  // touched (sub-cycled over `elapsed` only) fall behind; the lost time
  // is not made up. Bullet moves every other body over the whole tick.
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
  }
}

void FluidCoupling::measureStepCost(double stepSeconds, long long iterations) {
  if (m_tick.fluidSteps == 0) return;
  // The cost per step and per solver iteration (a step's whole cost over
  // its iterations: an overestimate, on the safe side), smoothed over
  // ticks (a quarter weight for the newest), on the budget's clock.
  const double perStep = stepSeconds / m_tick.fluidSteps;
  m_secondsPerStep = m_secondsPerStep > 0 ? 0.75 * m_secondsPerStep + 0.25 * perStep : perStep;
  if (iterations > 0) {
    const double perIteration = stepSeconds / double(iterations);
    m_secondsPerIteration = m_secondsPerIteration > 0
                                ? 0.75 * m_secondsPerIteration + 0.25 * perIteration
                                : perIteration;
  }
}

void FluidCoupling::preTick(btDynamicsWorld& world, double tick) {
  if (!checkFluid() || !checkWorld()) {
    if (m_prevPre) m_prevPre(&world, btScalar(tick));
    return;
  }
  const auto tickStart = Clock::now();
  // The budget's clock: the game's (CouplingDef::clock) or the steady one.
  const auto now = [this] {
    return m_def.clock ? m_def.clock()
                       : std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
  };
  const double budgetStart = now();
  double fluidSeconds = 0;
  m_preTickRan = true;
  const std::uint64_t missed = m_tick.missedTicks;
  const double behind = m_tick.fluidBehind;
  const bool wasSlow = m_tick.slowMotion;
  m_tick = TickStats{};
  m_tick.tick = tick;
  m_tick.missedTicks = missed;
  m_tick.fluidBehind = behind;
  if (CallbackPeek::post(world) != &postTickCallback) {
    // A post-tick callback (a game's contact hook) installed after the
    // coupling: chained again now, so this tick's post-tick is still ours.
    m_prevPost = CallbackPeek::post(world);
    installCallbacks();
    message(MessageKind::CallbackReplaced,
            "a post-tick callback was installed after the coupling: the coupling chained it "
            "after its own (install your callbacks before creating the coupling)");
  }
  // A FluidQuery made on another thread during the tick is refused, not
  // answered from particles the watch or the leak guard is moving.
  std::optional<FluidWorld::QueryHold> hold;
  hold.emplace(m_fluid->holdQueriesOff());
  watchBodies(tick);
  m_times.watchSeconds += secondsSince(tickStart);
  for (Body& b : *m_bodies) {
    b.tickImpulse.setZero();
    b.tickAngularImpulse.setZero();
  }
  double stepSeconds = 0;    // s on the budget clock, the tick's steps
  long long iterations = 0;  // solver iterations of the tick's steps
  if (!m_diverged && tick > 0) {
    double bodySpeed = 0;  // m/s: the fastest point of any body
    std::vector<LiveBody> live = gatherLiveBodies(tick, bodySpeed);

    // The frame budget: a cap on this tick's steps, from maxStepsPerTick
    // and from the wall budget at the cost per step measured so far.
    int cap = m_def.maxStepsPerTick;
    if (m_def.tickBudgetSeconds > 0 && m_secondsPerStep > 0) {
      const double affordable = std::floor(m_def.tickBudgetSeconds / m_secondsPerStep);
      const int byTime = int(std::clamp(affordable, 1.0, 1e6));
      cap = cap > 0 ? std::min(cap, byTime) : byTime;
    }
    StepContext ctx;
    ctx.tasks = m_def.tasks;
    ctx.threads = m_threads;
    {
      const double own = m_fluid->nextTimeStep();
      m_tick.stepsWanted = own > 0 ? int(std::min(1e9, std::ceil(tick / own - 1e-9))) : 0;
      if (cap > 0 && m_tick.stepsWanted > cap) {
        m_tick.budgetBound = true;
        ctx.stretchCfl = m_def.budgetCfl;
        ctx.maxIterations = m_def.budgetMaxIterations;
      }
    }
    const double budgetDt = cap > 0 ? tick / cap : 0;
    const double blowUp = blowUpSpeed(bodySpeed);
    // The wall budget: no step is started that would end past this, s after
    // budgetStart (the tick's first step aside: the fluid must advance).
    const double wallLimit = kTickBudgetSlack * m_def.tickBudgetSeconds;
    double lastStepSeconds = 0;  // s on the budget clock, the tick's last step

    double elapsed = 0;
    while (elapsed < tick * (1 - 1e-9)) {
      // The cap's steps did not cover the tick: the rest is dropped.
      if (cap > 0 && m_tick.fluidSteps >= cap) break;
      const double stepStartBudget = now();
      const double used = stepStartBudget - budgetStart;
      if (wallLimit > 0 && m_tick.fluidSteps > 0 &&
          used + std::max(lastStepSeconds, m_secondsPerStep) > wallLimit) {
        m_tick.wallBound = true;
        break;
      }
      poseBodiesForStep(live);
      // Split what is left of the tick evenly rather than leaving a sliver.
      // Under the budget the steps are stretched to budgetDt at most.
      const double remaining = tick - elapsed;
      StepContext free = ctx;
      free.dtLimit = 0;
      double next = m_fluid->nextTimeStep(free);
      if (m_tick.budgetBound) next = std::min(next, budgetDt);
      const double split = std::ceil(remaining / next - 1e-9);
      const int left = cap - m_tick.fluidSteps;
      if (cap > 0 && split > left) {
        // More steps than the cap leaves (the budget's stretched step is
        // short of tick / cap, or the fluid sped up within the tick):
        // stretched at budgetCfl, each step the CFL-safe one at most, never
        // longer; what the cap's steps do not cover is dropped (slow motion).
        if (!m_tick.budgetBound) {
          m_tick.budgetBound = true;
          ctx.stretchCfl = m_def.budgetCfl;
          ctx.maxIterations = m_def.budgetMaxIterations;
          free = ctx;
          free.dtLimit = 0;
        }
        ctx.dtLimit = std::min(m_fluid->nextTimeStep(free), remaining / left);
      } else {
        ctx.dtLimit = remaining / split;
      }
      StepContext run = ctx;
      // A budget's cut solves left too much compression: a shorter step.
      // Never shorter than the fluid's own step, which its solves hold.
      if (m_budgetStepScale < 1) {
        const double own = std::min(next, m_fluid->nextTimeStep());
        run.dtLimit = std::min(run.dtLimit, std::max(own, m_budgetStepScale * next));
      }
      if (wallLimit > 0 && m_secondsPerIteration > 0) {
        // One step within the wall budget too: its solves capped at the
        // iterations the time left affords (two solves a DFSPH step, and the
        // implicit viscosity's).
        const double solves = m_fluid->def().viscositySolver == "implicit" ? 3 : 2;
        const double afford = std::floor((wallLimit - used) / m_secondsPerIteration / solves);
        const int byWall = int(std::clamp(afford, double(kMinBudgetIterations), 1e6));
        if (byWall < m_fluid->def().maxIterations)
          run.maxIterations = run.maxIterations > 0 ? std::min(run.maxIterations, byWall) : byWall;
      }
      const auto stepStart = Clock::now();
      StepStats stats = m_fluid->step(run);
      fluidSeconds += secondsSince(stepStart);
      elapsed += stats.dt;
      ++m_report.fluidSteps;
      ++m_tick.fluidSteps;
      m_tick.solverIterations += stats.solverIterations;
      m_tick.awakeParticles = stats.awakeParticles;
      adaptBudgetStep(stats, m_tick.budgetBound || run.maxIterations > 0);
      m_report.flags |= stats.flags;
      if (!(stats.dt > 0)) m_report.flags |= kStepDtCollapsed;  // no progress: never loop forever
      if (blowUp > 0 && stats.maxSpeed > blowUp) {
        // No domain to escape from: speeds no drop, jet or body can give.
        m_tick.blewUp = true;
        message(MessageKind::FluidBlewUp,
                "fluid at " + std::to_string(stats.maxSpeed) + " m/s, beyond " +
                    std::to_string(blowUp) + " m/s (" + std::to_string(int(kBlowUpFactor)) +
                    " times what its fall and its bodies can give): flagged diverged, the fluid "
                    "stops. Lower cfl or dt_max; FluidDef::domain also catches escapes");
      }
      if (m_tick.blewUp ||
          ((stats.flags | m_report.flags) & (kStepNonFinite | kStepEscaped | kStepDtCollapsed))) {
        m_report.last = stats;
        if (m_def.onFluidStep) m_def.onFluidStep(stats);
        m_diverged = true;
        if (m_report.failedAt < 0) m_report.failedAt = m_fluid->time();
        break;
      }
      applyFluidLoads(live, Real(stats.dt));
      guardLeaks(live, stats);
      m_report.last = stats;
      if (m_def.onFluidStep) m_def.onFluidStep(stats);
      lastStepSeconds = now() - stepStartBudget;
      stepSeconds += lastStepSeconds;
      iterations += stats.solverIterations + stats.viscosityIterations;
    }
    m_window += elapsed;
    m_tick.fluidAdvanced = elapsed;
    if (!m_diverged && elapsed < tick * (1 - 1e-9)) fallBehind(live, tick, elapsed, cap, wasSlow);

    handBodiesToBullet(live, tick);
  }
  m_times.fluidSeconds += fluidSeconds;
  m_times.couplingSeconds += secondsSince(tickStart) - fluidSeconds;
  measureStepCost(stepSeconds, iterations);
  m_tick.wallSeconds = now() - budgetStart;
  hold.reset();
  if (m_prevPre) m_prevPre(&world, btScalar(tick));
}

void FluidCoupling::postTick(btDynamicsWorld& world, double tick) {
  if (!checkFluid() || !checkWorld()) {
    if (m_prevPost) m_prevPost(&world, btScalar(tick));
    return;
  }
  const auto tickStart = Clock::now();
  if (!m_preTickRan) {
    // Bullet ticked without our pre-tick hook: it was replaced, and the
    // fluid stood still while the bodies moved on.
    ++m_tick.missedTicks;
    ++m_report.missedTicks;
    const std::string text =
        "Bullet ticked without the coupling's pre-tick callback (setInternalTickCallback was "
        "called after the coupling was made, replacing it): the fluid did not advance this "
        "tick. Install your callbacks before creating the coupling; they are chained";
    if (m_def.abortOnMisuse) {
      std::fprintf(stderr, "flotsam: FluidCoupling: %s.\n", text.c_str());
      std::fflush(stderr);
      std::abort();
    }
    message(MessageKind::MissedTick,
            text + ". The coupling chained the new callback after its own");
    if (CallbackPeek::pre(world) != &preTickCallback) {
      m_prevPre = CallbackPeek::pre(world);
      installCallbacks();
    }
  }
  m_bodies->whereFresh = false;  // a callback of the game's may have removed objects
  m_preTickRan = false;
  for (Body& b : *m_bodies) {
    if (!b.alive || !b.touched) continue;
    b.touched = false;
    // A callback of the game's chained after ours may have removed it.
    if (!inWorld(b)) continue;
    btRigidBody& rb = *b.body;
    if (rb.isStaticOrKinematicObject() || rb.getInvMass() <= 0) continue;
    // Bullet's solver changed the tick velocity by contacts and constraints.
    // The end velocity is Bullet's result plus what the sub-cycle added on
    // top of the tick's average velocity, less any part of that addition
    // that pushes against the solver's correction: a body resting on the
    // floor would otherwise keep the a·T/2 by which its end velocity exceeds
    // the average, pointing into the floor, tick after tick.
    // In slow motion the sub-cycle covered part of the tick, so its end
    // velocity differs from the tick's average by up to the whole velocity,
    // and a correction at the rounding of Bullet's integration (a relative
    // 1e-7 in float) is no contact: projecting on its arbitrary direction
    // would take a random part of the velocity away.
    const bool slow = m_tick.slowMotion;
    const auto carry = [slow](const Vec3& after, const Vec3& tickVelocity, const Vec3& end) {
      const Vec3 correction = after - tickVelocity;
      Vec3 extra = end - tickVelocity;
      const Real c2 = correction.squaredNorm();
      const Real noise = slow ? Real(1e-4) * (after.norm() + end.norm()) : Real(0);
      if (c2 > noise * noise) {
        const Real against = extra.dot(correction);
        if (against < 0) extra -= (against / c2) * correction;
      }
      return Vec3(after + extra);
    };
    rb.setLinearVelocity(toBullet(carry(fromBullet(rb.getLinearVelocity()), b.vTick, b.v1)));
    // Angular: Bullet's change also holds its implicit gyroscopic term, which
    // acts without any contact; it is carried over whole, as before, which
    // keeps the angular momentum of fluid and body conserved.
    rb.setAngularVelocity(toBullet(b.w1 + (fromBullet(rb.getAngularVelocity()) - b.wTick)));
  }
  m_times.couplingSeconds += secondsSince(tickStart);
  if (m_prevPost) m_prevPost(&world, btScalar(tick));
}

}  // namespace flotsam::coupling
