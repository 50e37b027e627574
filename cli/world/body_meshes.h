#pragma once
// Private to flotsam::scene: Bullet shapes as triangles, the one place that
// turns a body's shape into them: for --surface frames (bodySurfaceMesh) and
// for view.html (shapeTriangles). Both walk a triangle mesh's triangles the
// same way; convex hulls differ on purpose (see each).

#include <flotsam/cli/surface_mesh.h>

#include <cstddef>
#include <vector>

class btCollisionShape;
class btTransform;

namespace flotsam::cli {

/// The surface of `shape` placed at `pose` (world, m), flat-shaded: the
/// triangles share their corners (each edge of a closed shape is in exactly
/// two triangles) and each has its own normal in `faceNormals`. Convex shapes
/// (primitives, hulls) as the hull of 42 support points (a box exactly, a
/// sphere as a 42-vertex polyhedron); triangle meshes as their triangles.
[[nodiscard]] TriangleMesh bodySurfaceMesh(const btCollisionShape& shape, const btTransform& pose);

/// For view.html: the triangles of a mesh shape, or the faces of a convex
/// hull shape's exact hull (btConvexHullComputer, each face a fan), in the
/// body frame, 9 numbers a triangle; empty past `cap` triangles or for
/// another shape (a primitive is drawn as itself).
[[nodiscard]] std::vector<float> shapeTriangles(const btCollisionShape& shape, std::size_t cap);

}  // namespace flotsam::cli
