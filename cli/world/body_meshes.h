#pragma once
// Private to flotsam::scene: the bodies' surfaces as triangle meshes in
// their poses, for --surface frames.

#include <flotsam/cli/surface_mesh.h>

class btCollisionShape;
class btTransform;

namespace flotsam::cli {

/// The surface of `shape` placed at `pose` (world, m), flat-shaded: the
/// triangles share their corners (each edge of a closed shape is in exactly
/// two triangles) and each has its own normal in `faceNormals`. Convex shapes
/// (primitives, hulls) as the hull of 42 support points (a box exactly, a
/// sphere as a 42-vertex polyhedron); triangle meshes as their triangles.
[[nodiscard]] TriangleMesh bodySurfaceMesh(const btCollisionShape& shape, const btTransform& pose);

}  // namespace flotsam::cli
