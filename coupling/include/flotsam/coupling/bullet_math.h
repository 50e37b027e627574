#pragma once
/// @file bullet_math.h
/// Conversions between Flotsam's Eigen types and Bullet's. The only place
/// where flotsam::Real and btScalar meet: the static_assert makes a build
/// that mixes float Flotsam with double Bullet (or the reverse) fail to
/// compile instead of corrupting every transform at run time.

#include <flotsam/real.h>

#include <LinearMath/btQuaternion.h>
#include <LinearMath/btTransform.h>
#include <LinearMath/btVector3.h>

#include <type_traits>

namespace flotsam::coupling {

static_assert(std::is_same_v<Real, btScalar>,
              "flotsam::Real and btScalar differ: build Flotsam with FLOTSAM_DOUBLE=ON "
              "exactly when linking Bullet's -float64 libraries");

/// Eigen vector to Bullet vector.
[[nodiscard]] inline btVector3 toBullet(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
/// Bullet vector to Eigen vector.
[[nodiscard]] inline Vec3 fromBullet(const btVector3& v) { return {v.x(), v.y(), v.z()}; }
/// Eigen quaternion to Bullet quaternion (both x, y, z, w).
[[nodiscard]] inline btQuaternion toBullet(const Quat& q) { return {q.x(), q.y(), q.z(), q.w()}; }
/// Bullet quaternion to Eigen quaternion (Eigen's constructor takes w first).
[[nodiscard]] inline Quat fromBullet(const btQuaternion& q) { return {q.w(), q.x(), q.y(), q.z()}; }

}  // namespace flotsam::coupling
