// FluidCoupling's public face (fluid_coupling.h): creation and its checks,
// the world → coupling registry behind Bullet's C callbacks, detaching when
// a world goes first, messages, the per-body queries and the report.
#include "fluid_coupling_body.h"
#include "fluid_coupling_registry.h"
#include "invariants.h"

#include <flotsam/coupling/bullet_math.h>
#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/world_watch.h>

#include <btBulletDynamicsCommon.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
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
    case MessageKind::TankWallsLeftWorld:
      return "tank_walls_left_world";
  }
  return "unknown";
}

namespace {

constexpr std::size_t kMessageKinds = std::size_t(MessageKind::TankWallsLeftWorld) + 1;

}  // namespace

std::mutex& registryMutex() {
  static std::mutex m;
  return m;
}
std::map<const btDynamicsWorld*, FluidCoupling*>& registry() {
  static std::map<const btDynamicsWorld*, FluidCoupling*> r;
  return r;
}

FluidCoupling* couplingOf(const btDynamicsWorld* world) {
  std::lock_guard lock(registryMutex());
  const auto it = registry().find(world);
  return it == registry().end() ? nullptr : it->second;
}

void preTickCallback(btDynamicsWorld* world, btScalar dt) {
  if (FluidCoupling* c = couplingOf(world)) c->preTick(*world, double(dt));
}
void postTickCallback(btDynamicsWorld* world, btScalar dt) {
  if (FluidCoupling* c = couplingOf(world)) c->postTick(*world, double(dt));
}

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
  if (!(def.addedMass >= 0 && def.addedMass <= kMaxAddedMass))
    return "CouplingDef::addedMass must be from 0 to " + std::to_string(int(kMaxAddedMass)) +
           ", got " + std::to_string(def.addedMass);
  return {};
}

Result<std::unique_ptr<FluidCoupling>> FluidCoupling::create(btDiscreteDynamicsWorld& world,
                                                             FluidWorld& fluid,
                                                             const CouplingDef& def) {
  {
    std::lock_guard lock(registryMutex());
    std::string why = refusal(world, fluid, def);
    if (!why.empty()) return fail(std::move(why));
  }
  return std::make_unique<FluidCoupling>(world, fluid, def);
}

Result<std::unique_ptr<FluidCoupling>> FluidCoupling::create(
    std::shared_ptr<btDiscreteDynamicsWorld> world, std::shared_ptr<FluidWorld> fluid,
    const CouplingDef& def) {
  if (!world || !fluid) return fail(world ? "the FluidWorld is null" : "the Bullet world is null");
  Result<std::unique_ptr<FluidCoupling>> coupling = create(*world, *fluid, def);
  if (coupling) {
    (*coupling)->m_sharedWorld = std::move(world);
    (*coupling)->m_sharedFluid = std::move(fluid);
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
  FLOTSAM_ASSERT(std::size_t(kind) < m_messages.size(), "one count per message kind");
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

void FluidCoupling::misuse(MessageKind kind, const std::string& text, const std::string& done) {
  if (m_def.abortOnMisuse) {
    std::fprintf(stderr, "flotsam: FluidCoupling: %s.\n", text.c_str());
    std::fflush(stderr);
    std::abort();
  }
  message(kind, text + ". " + done);
}

std::vector<WatchedTank>& tanksOf(FluidCoupling& coupling) { return coupling.m_tanks; }

std::uint64_t FluidCoupling::messageCount(MessageKind kind) const {
  FLOTSAM_ASSERT(std::size_t(kind) < m_messages.size(), "one count per message kind");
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

std::optional<AverageLoad> FluidCoupling::tickLoad(BodyHandle h) const {
  const Body* b = m_bodies->find(h);
  if (!b) return std::nullopt;
  AverageLoad load;
  // Over the time the fluid covered (less than the tick in slow motion).
  const double covered = m_tick.slowMotion ? m_tick.fluidAdvanced : m_tick.tick;
  FLOTSAM_ASSERT(!(covered < 0), "the time a tick covered");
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
  FLOTSAM_ASSERT(!(m_window < 0), "the averaging window is a time");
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

Result<void> FluidCoupling::setAdhesion(BodyHandle h, Real adhesion) {
  Body* b = m_bodies->find(h);
  if (!b) return fail("adhesion: stale body handle");
  if (!(std::isfinite(adhesion) && adhesion >= 0))
    return fail("adhesion = " + std::to_string(adhesion) + ": must be >= 0 m⁴/(kg·s²)");
  b->adhesion = adhesion;
  if (!b->set.isNull() && checkFluid()) (void)m_fluid->setAdhesion(b->set, adhesion);
  return {};
}

BoundaryId FluidCoupling::boundaryOf(BodyHandle h) const {
  const Body* b = m_bodies->find(h);
  return b ? b->set : BoundaryId{};
}

CouplingReport FluidCoupling::takeReport() {
  if (callbacksReplaced()) {
    // Both callbacks replaced: no hook of ours ran to notice it at the tick.
    misuse(MessageKind::CallbackReplaced,
           "the world's tick callbacks are no longer the coupling's (setInternalTickCallback was "
           "called after the coupling was made): the fluid did not advance since. Install your "
           "callbacks before creating the coupling; they are chained",
           "The coupling chained the new ones");
    if (CallbackPeek::pre(*m_world) != &preTickCallback) m_prevPre = CallbackPeek::pre(*m_world);
    if (CallbackPeek::post(*m_world) != &postTickCallback)
      m_prevPost = CallbackPeek::post(*m_world);
    installCallbacks();
    FLOTSAM_ASSERT(!callbacksReplaced(), "the coupling's callbacks are installed again");
  }
  CouplingReport r = m_report;
  m_report = CouplingReport{};
  m_report.flags = r.flags & (kStepNonFinite | kStepEscaped | kStepDtCollapsed);
  m_report.failedAt = r.failedAt;
  return r;
}

}  // namespace flotsam::coupling
