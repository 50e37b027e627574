#pragma once
/// @file static_walls.h
/// A container's walls as static Bullet bodies, so that rigid bodies collide
/// with the same walls the fluid sees as boundary particles.

#include <flotsam/coupling/world_watch.h>
#include <flotsam/real.h>

#include <cstdint>
#include <memory>
#include <vector>

class btCollisionWorld;
class btDiscreteDynamicsWorld;
class btRigidBody;
class btCollisionShape;

namespace flotsam::coupling {

/// Static box walls (floor, sides, optional lid) added to a Bullet world.
/// Owns the bodies and shapes it creates (they are Flotsam's, not the user's)
/// and removes them from the world on destruction. A world destroyed first
/// is noticed (world_watch.h): the walls are then deleted without touching
/// it. A wall body the game deletes itself (a cleanup loop deleting every
/// object of the world) is not deleted again.
class StaticWalls {
 public:
  /// Adds slabs of `thickness` (m) outside each chosen face of `box`
  /// (`faces` as flotsam::BoxFace bits) to `world`.
  StaticWalls(btDiscreteDynamicsWorld& world, const Aabb& box, std::uint32_t faces, Real thickness);
  ~StaticWalls();
  StaticWalls(const StaticWalls&) = delete;
  StaticWalls& operator=(const StaticWalls&) = delete;

  /// Number of wall bodies added.
  [[nodiscard]] std::size_t size() const { return m_bodies.size(); }

  /// The slabs the walls of `box` are made of, one per face in `faces`
  /// (flotsam::BoxFace bits), in face order: `thickness` outside the face,
  /// spanning the box along it and past an edge by `thickness` only where
  /// the neighbouring face has a wall too (closed corners have no gap, an
  /// open face stays open).
  [[nodiscard]] static std::vector<Aabb> slabs(const Aabb& box, std::uint32_t faces,
                                               Real thickness);

  /// The boxes of the StaticWalls whose bodies are in `world` now, each
  /// once, in the world's order: a second tank on one of them would double
  /// its walls (makeTank refuses it).
  [[nodiscard]] static std::vector<Aabb> boxesIn(const btCollisionWorld& world);

  /// Where in `world`'s object array a wall of the StaticWalls of `box`
  /// stands: the first such index, or -1 when none is in the world. With
  /// `face` (0 to 5, the bit number of its flotsam::BoxFace), the wall on
  /// that face only; -1: any.
  [[nodiscard]] static int indexOfWall(const btCollisionWorld& world, const Aabb& box,
                                       int face = -1);

  /// Whether the object at `index` of `world`'s array (any int: out of
  /// range is false) is a wall of the StaticWalls of `box` (on `face`, as
  /// above; -1: any). Reads only objects in the world, so a wall deleted
  /// since is never touched.
  [[nodiscard]] static bool isWallAt(const btCollisionWorld& world, int index, const Aabb& box,
                                     int face = -1);

 private:
  class Wall;
  btDiscreteDynamicsWorld* m_world;
  std::unique_ptr<WorldWatch> m_watch;
  std::vector<std::unique_ptr<btCollisionShape>> m_shapes;
  std::vector<Wall*> m_bodies;  // owned; null where the game deleted one
};

}  // namespace flotsam::coupling
