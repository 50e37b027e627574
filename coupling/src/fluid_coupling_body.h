#pragma once
// Private to the coupling: a registered body's record (FluidCoupling::Body),
// the pool of them, and a body as one tick's fluid steps see it
// (FluidCoupling::LiveBody), shared by the coupling's files: its public face
// (fluid_coupling.cpp), the bodies and their watch (fluid_coupling_bodies.cpp),
// the tick (fluid_coupling_tick.cpp), the sub-cycling
// (fluid_coupling_subcycle.cpp) and the snapshot (fluid_coupling_snapshot.cpp).
#include "body_guard.h"
#include "slot_pool.h"

#include <flotsam/coupling/fluid_coupling.h>

#include <btBulletDynamicsCommon.h>

#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

namespace flotsam::coupling {

struct FluidCoupling::Body {
  bool alive = false;
  std::uint32_t generation = 0;
  btRigidBody* body = nullptr;
  BoundaryId set;  // null while the body is held back (not yet seen in the world)
  std::size_t samples = 0;
  Real adhesion = 0;  // BoundaryDef::adhesion of its set (setAdhesion)
  // For push-out always; for the leak guard after each step with leakGuard.
  // Null: nothing to guard (an open mesh, a plane).
  std::shared_ptr<const BodyGuard> guard;
  // The watch. `object` is the body as the world's array holds it, compared
  // with the array's entries and never read: the body may be freed.
  const btCollisionObject* object = nullptr;
  int worldIndex = -1;                      // where the world's array held it last
  bool seen = false;                        // found in the world, at addBody or at a tick
  std::vector<Vec3> heldSamples;            // the samples of a body not yet seen
  const btCollisionShape* shape = nullptr;  // as sampled
  Vec3 scaling = Vec3::Ones();              // the shape's local scaling as sampled
  Real reach = 0;                           // m, bodyReach as sampled
  bool expectValid = false;                 // where the last tick should have left the body:
  Vec3 expectX = Vec3::Zero();
  Quat expectQ = Quat::Identity();
  Real expectSlack = 0;  // m: how far off that a body may be without a jump
  // m/s: the share of a kinematic body's velocity that Bullet derived from a
  // jump this tick (its motion state moved it), not a motion of its surface.
  Vec3 jumpVelocity = Vec3::Zero();
  // Impulse of the fluid over the averaging window, N·s and N·m·s.
  Eigen::Vector3d impulse = Eigen::Vector3d::Zero();
  Eigen::Vector3d angularImpulse = Eigen::Vector3d::Zero();
  // The same over the last tick.
  Eigen::Vector3d tickImpulse = Eigen::Vector3d::Zero();
  Eigen::Vector3d tickAngularImpulse = Eigen::Vector3d::Zero();
  // Sub-cycled state of the current tick.
  bool touched = false;
  Vec3 x0 = Vec3::Zero(), x1 = Vec3::Zero(), v1 = Vec3::Zero(), w1 = Vec3::Zero();
  Vec3 vTick = Vec3::Zero(), wTick = Vec3::Zero();
  Quat q0 = Quat::Identity(), q1 = Quat::Identity();
  // The blow-up bound's share of a dynamic body (FluidCoupling::blowUpSpeed),
  // J/kg: the mechanical energy ½v² + ½(ω reach)² + g h that its start, the
  // game and Bullet gave it, never the fluid (a light body the fluid throws
  // must not license the fluid to move faster); and its energy when the
  // coupling last saw it (handed it to Bullet, or found it untouched), so
  // that what arrives between two ticks is told apart; both unset until
  // energyKnown.
  double licensedEnergy = 0;
  double seenEnergy = 0;
  bool energyKnown = false;
};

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
  // CouplingDef::addedMass: C ρ0 V, kg (before the water near bounds it),
  // and the share m / max(m, m_a) of its loads the body takes this step.
  Real addedMassCap = 0;
  Real responseScale = 1;
};

struct FluidCoupling::Bodies : SlotPool<FluidCoupling::Body> {
  // The world's collision objects by address, built at most once a tick,
  // when a body is not at the index it had (another object was removed).
  std::unordered_map<const btCollisionObject*, int> where;
  bool whereFresh = false;
};

}  // namespace flotsam::coupling
