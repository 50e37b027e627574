#pragma once
/// @file body_watch.h
/// Tells a rigid body whose state has gone wrong (NaN, thrown out of the
/// scene, faster than the scene can make it) from one that is merely moving,
/// so that a run can stop as diverged before it writes nonsense. Bodies are
/// borrowed and only read.

#include <flotsam/real.h>

class btRigidBody;

namespace flotsam::coupling {

/// What is wrong with a body's state.
enum class BodyFault {
  None,        ///< finite, inside the domain, slower than the bound
  NotFinite,   ///< position, orientation or a velocity is NaN or infinite
  LeftDomain,  ///< the centre of mass is outside BodyLimits::domain
  TooFast,     ///< the centre of mass or the rim moves faster than BodyLimits::maxSpeed
};

/// Bounds that the state of every body of a scene keeps until the
/// simulation goes wrong (the caller derives them from the scene).
struct BodyLimits {
  /// World box, m, that holds every centre of mass.
  Aabb domain;
  /// Speed bound, m/s, > 0: for the centre of mass, |v|, and for the rim,
  /// |ω| · reach (the reach of the body, bodyReach()).
  double maxSpeed = 0;
};

/// The outcome of checkBody.
struct BodyCheck {
  BodyFault fault = BodyFault::None;
  /// m, world: the centre of mass as checked (may be non-finite).
  Vec3 position = Vec3::Zero();
  /// m/s: the larger of |v| and |ω| · reach (may be non-finite).
  double speed = 0;
};

/// Radius, m, about the body's centre of mass that holds all of its shape
/// (Bullet's bounding sphere of the collision shape, about its origin).
[[nodiscard]] Real bodyReach(const btRigidBody& body);

/// The body's world bounding box, m, at its current transform.
[[nodiscard]] Aabb bodyBounds(const btRigidBody& body);

/// Checks `body`'s transform and velocities against `limits`; `reach`, m, is
/// the body's bodyReach() (measured once: it does not change). A non-finite
/// state is reported before a position outside the domain, and that before
/// a speed over the bound.
[[nodiscard]] BodyCheck checkBody(const btRigidBody& body, Real reach, const BodyLimits& limits);

}  // namespace flotsam::coupling
