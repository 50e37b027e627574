#include <flotsam/coupling/body_watch.h>

#include <flotsam/coupling/bullet_math.h>

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>

namespace flotsam::coupling {

namespace {

bool finite(const btVector3& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

// |v| in double: a float velocity of 1e20 m/s has a square past float's range.
double length(const btVector3& v) {
  const double x = v.x(), y = v.y(), z = v.z();
  return std::sqrt(x * x + y * y + z * z);
}

}  // namespace

Real bodyReach(const btRigidBody& body) {
  const btCollisionShape* shape = body.getCollisionShape();
  if (!shape) return 0;
  btVector3 center;
  btScalar radius = 0;
  shape->getBoundingSphere(center, radius);
  return Real(length(center) + double(radius));
}

Aabb bodyBounds(const btRigidBody& body) {
  btVector3 lo = body.getCenterOfMassPosition(), hi = lo;
  if (const btCollisionShape* shape = body.getCollisionShape())
    shape->getAabb(body.getCenterOfMassTransform(), lo, hi);
  return {fromBullet(lo), fromBullet(hi)};
}

BodyCheck checkBody(const btRigidBody& body, Real reach, const BodyLimits& limits) {
  BodyCheck check;
  const btTransform& pose = body.getCenterOfMassTransform();
  const btVector3& x = pose.getOrigin();
  const btQuaternion q = pose.getRotation();
  const btVector3& v = body.getLinearVelocity();
  const btVector3& w = body.getAngularVelocity();
  check.position = fromBullet(x);
  check.speed = std::max(length(v), length(w) * double(reach));
  const bool rotationFinite =
      std::isfinite(q.x()) && std::isfinite(q.y()) && std::isfinite(q.z()) &&
      std::isfinite(q.w()) && finite(pose.getBasis().getRow(0)) &&
      finite(pose.getBasis().getRow(1)) && finite(pose.getBasis().getRow(2));
  if (!finite(x) || !rotationFinite || !finite(v) || !finite(w) || !std::isfinite(check.speed))
    check.fault = BodyFault::NotFinite;
  else if (!limits.domain.contains(check.position))
    check.fault = BodyFault::LeftDomain;
  else if (check.speed > limits.maxSpeed)
    check.fault = BodyFault::TooFast;
  return check;
}

}  // namespace flotsam::coupling
