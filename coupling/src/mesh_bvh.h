#pragma once
// The triangle bounding volume hierarchy behind MeshQuery and the mesh
// sampler (internal to the coupling). Everything in double: the sampler's
// projections and the inside test meet edges and vertices exactly, where
// float's 1e-7 relative error is a sizeable fraction of a particle radius
// for a body metres across.

#include <flotsam/coupling/mesh.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

namespace flotsam::coupling::detail {

using Vec3d = Eigen::Vector3d;

// Which part of a triangle a closest point lies on: its interior, an edge
// (k: from corner k to corner k+1) or a corner.
enum class Feature : std::uint8_t { Face, Edge0, Edge1, Edge2, Vertex0, Vertex1, Vertex2 };

struct ClosestHit {
  Vec3d point = Vec3d::Zero();
  double distance2 = std::numeric_limits<double>::infinity();
  std::uint32_t triangle = 0;
  Feature feature = Feature::Face;
};

class MeshBvh {
 public:
  // The mesh is copied. Triangles are put into a canonical order first
  // (corners rotated to start at the lexicographically smallest position,
  // then sorted by position), so the hierarchy and every answer depend on
  // the geometry only, not on the order a file format lists it in.
  explicit MeshBvh(const TriangleMesh& mesh);

  [[nodiscard]] std::size_t triangleCount() const { return m_tris.size(); }
  [[nodiscard]] const std::vector<Vec3d>& vertices() const { return m_verts; }
  [[nodiscard]] const std::vector<std::array<std::uint32_t, 3>>& triangles() const {
    return m_tris;
  }
  [[nodiscard]] const Vec3d& faceNormal(std::uint32_t t) const { return m_faceNormal[t]; }
  [[nodiscard]] const Vec3d& vertexNormal(std::uint32_t v) const { return m_vertexNormal[v]; }
  // Triangles around each vertex, in canonical triangle order.
  [[nodiscard]] const std::vector<std::uint32_t>& trianglesOf(std::uint32_t v) const {
    return m_vertexTris[v];
  }
  [[nodiscard]] const Eigen::AlignedBox3d& bounds() const { return m_bounds; }

  // Closest point of the surface to p.
  [[nodiscard]] ClosestHit closest(const Vec3d& p) const;
  // Outward angle-weighted pseudonormal at a closest hit (Bærentzen and
  // Aanæs 2005, "Signed distance computation using the angle weighted
  // pseudonormal", IEEE TVCG 11(3)): (p − q)·n > 0 exactly when p is
  // outside a closed, consistently oriented mesh. Not normalised.
  [[nodiscard]] Vec3d pseudonormal(const ClosestHit& hit) const;
  // Signed distance, negative inside (pseudonormal sign).
  [[nodiscard]] double signedDistance(const Vec3d& p) const;
  // First hit of the ray origin + t·dir (dir unit) with t in (tMin, tMax],
  // either side of a triangle; +inf if none.
  [[nodiscard]] double castRay(const Vec3d& origin, const Vec3d& dir, double tMin,
                               double tMax) const;
  // Inside test by ray parity: three rays in fixed, unrelated directions;
  // a ray that passes within 1e-9 (relative) of an edge or vertex abstains,
  // the others vote. Falls back to the pseudonormal sign if all abstain.
  [[nodiscard]] bool contains(const Vec3d& p) const;

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    std::uint32_t first = 0;  // first triangle (leaf) or right child (inner)
    std::uint32_t count = 0;  // triangles in a leaf; 0 for an inner node
  };
  std::uint32_t build(std::uint32_t begin, std::uint32_t end, std::vector<Vec3d>& centroids);
  // Counts the triangles the ray crosses (t > 0); false if it came too
  // close to an edge or a vertex to be sure.
  bool crossings(const Vec3d& origin, const Vec3d& dir, int& count) const;

  std::vector<Vec3d> m_verts;
  std::vector<std::array<std::uint32_t, 3>> m_tris;
  std::vector<Vec3d> m_faceNormal;                 // unit (zero for a zero-area triangle)
  std::vector<Vec3d> m_vertexNormal;               // angle weighted, not normalised
  std::vector<std::array<Vec3d, 3>> m_edgeNormal;  // per triangle edge: sum of both faces' normals
  std::vector<std::vector<std::uint32_t>> m_vertexTris;
  std::vector<Node> m_nodes;
  Eigen::AlignedBox3d m_bounds;
};

}  // namespace flotsam::coupling::detail
