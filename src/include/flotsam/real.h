#pragma once
/// @file real.h
/// The one scalar type of the fluid core and the vector types built on it.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace flotsam {

#ifdef FLOTSAM_DOUBLE
/// Scalar of every fluid quantity. Double when built with FLOTSAM_DOUBLE=ON.
using Real = double;
inline constexpr const char* kPrecisionName = "double";
#else
/// Scalar of every fluid quantity. Float by default: the hot loops are
/// bandwidth bound and float halves the bytes moved per neighbour.
using Real = float;
inline constexpr const char* kPrecisionName = "float";
#endif

using Vec3 = Eigen::Matrix<Real, 3, 1>;
using Quat = Eigen::Quaternion<Real>;
using Mat3 = Eigen::Matrix<Real, 3, 3>;

/// Axis-aligned box, [lo, hi] inclusive.
struct Aabb {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Zero();

  [[nodiscard]] bool contains(const Vec3& p) const {
    return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
  }
  [[nodiscard]] Aabb inflated(Real margin) const {
    return {lo - Vec3::Constant(margin), hi + Vec3::Constant(margin)};
  }
};

}  // namespace flotsam
