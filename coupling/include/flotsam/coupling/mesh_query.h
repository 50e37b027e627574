#pragma once
/// @file mesh_query.h
/// Closest points, signed distances, ray casts and the inside test against
/// a triangle mesh, for start-up fluid exclusion and the leak guard of
/// static meshes. A bounding volume hierarchy over the triangles makes each
/// query logarithmic in the triangle count (1–2 µs for 100k triangles).

#include <flotsam/coupling/mesh.h>

#include <cstdint>
#include <memory>
#include <optional>

namespace flotsam::coupling {

namespace detail {
class MeshBvh;
}

/// Queries against one mesh, in the mesh's frame. Immutable after
/// construction; the const queries may run on several threads at once.
class MeshQuery {
 public:
  /// Builds the hierarchy over a copy of `mesh` (O(n log n)). The answers
  /// depend on the geometry only, not on the order of vertices or
  /// triangles, so one obstacle loaded from OBJ, STL or glTF answers alike.
  explicit MeshQuery(const TriangleMesh& mesh);
  ~MeshQuery();
  MeshQuery(MeshQuery&&) noexcept;
  MeshQuery& operator=(MeshQuery&&) noexcept;

  /// The closest point of the surface to a query point.
  struct Closest {
    Vec3 point = Vec3::Zero();   ///< on the surface, m
    Vec3 normal = Vec3::Zero();  ///< outward unit pseudonormal there (see signedDistance)
    Real distance = 0;           ///< signed distance of the query point, m: negative inside
  };
  /// Closest surface point to `p` (m). For an empty mesh: the query point,
  /// a zero normal and distance +∞.
  [[nodiscard]] Closest closest(const Vec3& p) const;

  /// Signed distance from `p` (m) to the surface, m: negative inside. The
  /// size is exact; the sign comes from the angle-weighted pseudonormal at
  /// the closest point (Bærentzen and Aanæs 2005), exact for a closed,
  /// consistently oriented mesh. For an open mesh the sign only says which
  /// side of the nearest triangle `p` is on.
  [[nodiscard]] Real signedDistance(const Vec3& p) const;

  /// True when `p` lies inside the closed mesh, by ray parity: three rays in
  /// fixed directions count their crossings and vote; a ray that passes
  /// within rounding of an edge or corner abstains. Meant for closed meshes;
  /// for an open one the answer has no meaning.
  [[nodiscard]] bool contains(const Vec3& p) const;

  /// Distance along the ray origin + t·direction (direction need not be
  /// unit; t measured in metres along it) to the first triangle hit with
  /// t in (0, maxDistance], either side; nullopt when there is none.
  [[nodiscard]] std::optional<Real> castRay(const Vec3& origin, const Vec3& direction,
                                            Real maxDistance) const;

  /// Bounds of the vertices, m.
  [[nodiscard]] Aabb bounds() const;
  /// Number of triangles.
  [[nodiscard]] std::size_t triangleCount() const;

 private:
  std::unique_ptr<detail::MeshBvh> m_bvh;
};

}  // namespace flotsam::coupling
