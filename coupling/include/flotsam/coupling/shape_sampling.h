#pragma once
/// @file shape_sampling.h
/// Boundary samples and signed distances for Bullet collision shapes, in the
/// shape's own frame (a rigid body's centre-of-mass frame).

#include <flotsam/real.h>

#include <optional>
#include <string>
#include <vector>

class btCollisionShape;

namespace flotsam::coupling {

/// Samples for `shape` and fluid particles of radius `particleRadius` (m):
/// two layers inside the surface, at r and 2r below it, spaced at most 2r
/// apart, like the container walls (flotsam::sampleContainerWalls explains
/// why the samples sit inside: a fluid particle at rest r outside the surface
/// then sees ρ0). Layers that would pass the shape's centre collapse onto it.
/// Box, sphere, capsule (y), cylinder (y), convex hull, triangle meshes
/// (btBvhTriangleMeshShape, btGImpactMeshShape: sampleMesh in
/// mesh_sampling.h, inside a closed mesh, on the surface of an open one) and
/// compounds of these are sampled; nullopt and a message in `error` for any
/// other shape. A compound is sampled as its union: faces of a child hidden
/// inside another child get no samples. A convex hull is sampled at its points, without
/// Bullet's collision margin (0.04 m by default, outside the points): give
/// a hull a margin well below r (setMargin) so that contact and fluid see
/// the same surface.
[[nodiscard]] std::optional<std::vector<Vec3>> sampleShape(const btCollisionShape& shape,
                                                           Real particleRadius, std::string* error);

/// Signed distance from `local` (shape frame, m) to the shape's surface:
/// negative inside. Exact for the primitives; for a convex hull it is the
/// largest face-plane distance, exact inside and a lower bound outside near
/// edges and corners (so tests against it err towards "too close"). For a
/// triangle mesh it builds a MeshQuery per call (slow: keep a MeshQuery for
/// many points). The largest Real for shapes it does not know.
[[nodiscard]] Real signedDistance(const btCollisionShape& shape, const Vec3& local);

}  // namespace flotsam::coupling
