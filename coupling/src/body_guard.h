#pragma once
// Private to flotsam::coupling: the leak guard of one registered body, and
// the triangles of Bullet's mesh shapes.

#include <flotsam/coupling/leak_guard.h>
#include <flotsam/coupling/mesh.h>
#include <flotsam/coupling/mesh_query.h>
#include <flotsam/real.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

class btCollisionShape;

namespace flotsam::coupling {

/// The triangles of a btBvhTriangleMeshShape or btGImpactMeshShape (or any
/// concave shape with a btStridingMeshInterface), in the shape's frame with
/// its local scaling applied; nullopt for other shapes.
[[nodiscard]] std::optional<TriangleMesh> meshOfShape(const btCollisionShape& shape);

/// Puts back fluid particles that ended inside a body: its convex pieces
/// through libccd (a primitive, a hull, a compound's convex children), a
/// closed triangle mesh through its inside test. See leak_guard.h.
class BodyGuard {
 public:
  /// The guard for `shape` (body frame = the shape's frame); null when the
  /// shape has nothing to guard (an open mesh, a plane).
  [[nodiscard]] static std::unique_ptr<BodyGuard> forShape(const btCollisionShape& shape);

  /// Moves every particle inside the body, at pose (q, x) with velocity
  /// (v, w) about x, back to its surface and removes its velocity into the
  /// body (relative to the body's motion there). Returns how many moved.
  std::size_t apply(const Quat& q, const Vec3& x, const Vec3& v, const Vec3& w,
                    std::span<Vec3> positions, std::span<Vec3> velocities) const;

  /// As apply(), for the particles `indices` of `positions` and
  /// `velocities` only, in that order; appends those it moved to `moved`.
  std::size_t applyTo(const Quat& q, const Vec3& x, const Vec3& v, const Vec3& w,
                      std::span<Vec3> positions, std::span<Vec3> velocities,
                      std::span<const std::uint32_t> indices,
                      std::vector<std::uint32_t>* moved) const;

  /// Radius about the body's origin (x of apply) that holds all of it, m.
  [[nodiscard]] Real reach() const { return m_reach; }

  /// The fluid a body landed on (registered, resampled or jumped into it):
  /// every particle inside goes out along `up` (world, unit; the way
  /// displaced water goes, never into a floor or a wall below), as far
  /// above the body's surface there as it was below it plus `spread` (m),
  /// so that a column keeps its spacing instead of landing on one point;
  /// where that is nearer another particle than 1.8 `spread` (the water
  /// over a sunk body), on up its column to the first room, so that the
  /// water it displaces raises the level instead of landing on water
  /// already there. Each takes the body's velocity at its new place. With
  /// `up` zero, or where the way up does not leave the body, as apply().
  /// Returns how many moved.
  /// `obstacles`: the other boundaries' samples (walls, other bodies),
  /// which the way up never crosses and the room keeps 1.8 `spread` from;
  /// asked for only when a particle moved.
  using Obstacles = std::vector<std::span<const Vec3>>;
  std::size_t pushOut(const Quat& q, const Vec3& x, const Vec3& v, const Vec3& w, const Vec3& up,
                      Real spread, std::span<Vec3> positions, std::span<Vec3> velocities,
                      const std::function<Obstacles()>& obstacles = {}) const;

 private:
  struct Piece {
    ConvexSupport solid;
    Quat rotation;     // piece frame → body frame
    Vec3 translation;  // m, body frame
  };
  BodyGuard() = default;
  // pushOut's second half: the particles `moved` up, each to the first room.
  void liftIntoRoom(const Mat3& R, const Vec3& x, const Vec3& v, const Vec3& w, const Vec3& up,
                    Real radius, std::span<const std::uint32_t> moved, std::span<Vec3> positions,
                    std::span<Vec3> velocities, const Obstacles& obstacles) const;
  // apply() for one particle (R the body's rotation); true when it moved.
  bool rescueOne(const Mat3& R, const Vec3& x, const Vec3& v, const Vec3& w, Vec3& position,
                 Vec3& velocity) const;
  // Whether `local` (body frame) is inside: a rescue tried on a copy.
  [[nodiscard]] bool inside(const Vec3& local) const;
  std::vector<Piece> m_pieces;
  std::unique_ptr<MeshQuery> m_mesh;
  Real m_reach = 0;  // m: radius about the body's origin holding all of it
  // A closed mesh's signed distance at the corners of a coarse grid (body
  // frame): the distance is 1-Lipschitz, so a point whose distance to a
  // corner is less than that corner's signed distance is outside, and needs
  // no closest-point query. A terrain's guard asked one for every particle
  // of a flood at every step.
  struct OutsideCells {
    Vec3 lo = Vec3::Zero();
    Real cell = 0;
    int n[3] = {0, 0, 0};       // cells per axis; n + 1 corners
    std::vector<float> corner;  // m, signed distance at each corner
    [[nodiscard]] bool surelyOutside(const Vec3& local) const;
  };
  OutsideCells m_outside;
  [[nodiscard]] static OutsideCells outsideCells(const MeshQuery& mesh);
};

}  // namespace flotsam::coupling
