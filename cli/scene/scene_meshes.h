#pragma once
// Private to flotsam::scene: bodies of shape type `convex` and `mesh` made
// ready for Bullet — the file loaded, the collision shape built in the body's
// frame, mass properties from the closed triangle mesh itself.

#include <flotsam/cli/scene.h>
#include <flotsam/coupling/mesh_query.h>

#include <btBulletDynamicsCommon.h>

#include <cstddef>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

namespace flotsam::cli {

/// A mesh body ready for Bullet. The body frame is the mesh's own frame
/// for a static body and its principal frame (origin at the centre of mass,
/// axes the principal axes of inertia) for a dynamic one.
struct MeshBody {
  /// The triangles a `mesh` shape refers to (null for `convex`); must
  /// outlive the shape.
  std::unique_ptr<btTriangleMesh> triangles;
  /// btConvexHullShape (convex), btBvhTriangleMeshShape (static mesh) or
  /// btGImpactMeshShape (dynamic mesh: a concave body; the dispatcher needs
  /// btGImpactCollisionAlgorithm registered).
  std::unique_ptr<btCollisionShape> shape;
  /// The body frame in the mesh's frame: body pose = mesh pose × frame.
  btTransform frame = btTransform::getIdentity();
  /// Dynamic: mass (kg) and principal moments of inertia (kg·m²).
  double mass = 0;
  btVector3 inertia = btVector3(0, 0, 0);
  /// The solid's volume (the hull's for convex), m³; 0 for an open mesh.
  double volume = 0;
  /// Surface area (the hull's for convex), box and bounding radius in the
  /// mesh's own frame (see BodyGeometry).
  BodyGeometry geometry;
  /// The body's surface in the body frame, for keeping fluid out at start.
  std::unique_ptr<coupling::MeshQuery> query;
  /// Whether the surface is closed (an inside exists).
  bool closed = false;
};

/// What went wrong, under which key of the body (e.g. "shape.file").
struct MeshBodyError {
  std::string key;
  std::string message;
};

/// Loads `body.shape.file` and builds its shape, for fluid particles of
/// radius `particleRadius` (m; sets the collision margin: a tenth of it, so
/// that contact happens at the surface the fluid sees). Refuses, with the
/// key and a message naming the file: an unreadable or empty file, a
/// `convex` body whose points span no volume, a dynamic `mesh` that is not
/// closed or whose volume is zero or negative (inside out).
[[nodiscard]] std::optional<MeshBody> makeMeshBody(const BodySettings& body, double particleRadius,
                                                   MeshBodyError& error);

/// The mesh bodies the reader built while checking a scene, by body index,
/// each with the settings it was built from (Scene::preparedMeshes), so that
/// a run loads each mesh file and builds its shape once. Thread-safe.
class PreparedMeshes {
 public:
  /// Keeps `mesh`, made by makeMeshBody(body, particleRadius), for body `index`.
  void keep(std::size_t index, const BodySettings& body, double particleRadius, MeshBody mesh);
  /// The mesh body kept for `index`, taken (a second call finds none), when
  /// it was made from the same shape, `dynamic`, density, mass and particle
  /// radius as these; null otherwise.
  [[nodiscard]] std::unique_ptr<MeshBody> take(std::size_t index, const BodySettings& body,
                                               double particleRadius);

 private:
  struct Kept {
    BodySettings body;
    double particleRadius = 0;
    std::unique_ptr<MeshBody> mesh;
  };
  std::mutex m_mutex;
  std::map<std::size_t, Kept> m_kept;
};

/// The mesh body `prepared` kept for body `index` when it matches (see
/// PreparedMeshes::take), else makeMeshBody's. `prepared` may be null.
[[nodiscard]] std::optional<MeshBody> takeOrMakeMeshBody(PreparedMeshes* prepared,
                                                         std::size_t index,
                                                         const BodySettings& body,
                                                         double particleRadius,
                                                         MeshBodyError& error);

}  // namespace flotsam::cli
