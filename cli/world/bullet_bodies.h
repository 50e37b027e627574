#pragma once
// Private to flotsam::scene: the Bullet side of a scene — a dynamics world,
// the container's walls as static bodies, one rigid body per scene body, and
// the coupling that ties them to the fluid.

#include <flotsam/cli/scene.h>
#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/mesh_query.h>
#include <flotsam/coupling/static_walls.h>
#include <flotsam/fluid_world.h>
#include <flotsam/result.h>

#include <btBulletDynamicsCommon.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

namespace flotsam::cli {

/// Bullet objects of a scene. Owns everything it creates; members are
/// destroyed in reverse order, so the coupling and the bodies leave the world
/// before it goes.
class SceneBodies {
 public:
  /// Creates the world (gravity from the scene), the container's walls and
  /// the bodies' shapes and rigid bodies. An error naming the body when a
  /// body cannot be made. With `external`, the walls and
  /// bodies go into that world instead (borrowed; its gravity is left as it
  /// is) and leave it when this is destroyed.
  [[nodiscard]] static Result<std::unique_ptr<SceneBodies>> create(
      const Scene& scene, btDiscreteDynamicsWorld* external = nullptr);
  ~SceneBodies();
  SceneBodies(const SceneBodies&) = delete;
  SceneBodies& operator=(const SceneBodies&) = delete;

  /// True when `p` (world, m) is inside a body or closer than `clearance` to
  /// its surface: no fluid particle starts there.
  [[nodiscard]] bool blocks(const Vec3& p, Real clearance) const {
    return blockingBody(p, clearance) != kNone;
  }
  /// The first body (scene order) that blocks `p` as blocks() says, or kNone.
  /// Only bodies whose box (grown by the `clearance` given to create) holds
  /// `p` are asked, through a hash grid of the boxes: a lattice point costs
  /// the bodies near it, not all of them.
  [[nodiscard]] std::size_t blockingBody(const Vec3& p, Real clearance) const;
  static constexpr std::size_t kNone = ~std::size_t(0);
  /// Body i's axis-aligned box in the world as Bullet has it, m.
  [[nodiscard]] Aabb worldBox(std::size_t i) const;

  /// Two bodies that overlap as they stand, by more than a depth.
  struct Overlap {
    std::size_t first, second;  ///< scene order, first < second
    double depth;               ///< m, Bullet's deepest penetration
  };
  /// The pairs of bodies whose shapes overlap by more than `deeperThan` (m)
  /// where they stand, found by Bullet's narrow phase on the pairs whose
  /// boxes meet; in scene order.
  [[nodiscard]] std::vector<Overlap> overlaps(double deeperThan) const;

  /// Couples the bodies with `fluid` (call once, after the fluid is filled).
  /// An error naming the body when a shape cannot be sampled.
  [[nodiscard]] Result<void> couple(FluidWorld& fluid, const coupling::CouplingDef& def);

  [[nodiscard]] btDiscreteDynamicsWorld& world() { return *m_world; }
  [[nodiscard]] coupling::FluidCoupling& coupling() { return *m_coupling; }
  [[nodiscard]] std::size_t size() const { return m_bodies.size(); }
  [[nodiscard]] const std::string& name(std::size_t i) const { return m_names[i]; }
  [[nodiscard]] const btRigidBody& body(std::size_t i) const { return *m_bodies[i]; }
  [[nodiscard]] coupling::BodyHandle handle(std::size_t i) const { return m_handles[i]; }
  /// Where Bullet's body frame (centre of mass, principal axes) sits in the
  /// frame the scene places (a mesh's own; identity for a primitive).
  [[nodiscard]] const btTransform& frame(std::size_t i) const { return m_frames[i]; }

 private:
  SceneBodies() = default;
  void buildBoxGrid(Real clearance);

  std::unique_ptr<btDefaultCollisionConfiguration> m_config;
  std::unique_ptr<btCollisionDispatcher> m_dispatcher;
  std::unique_ptr<btDbvtBroadphase> m_broadphase;
  std::unique_ptr<btSequentialImpulseConstraintSolver> m_solver;
  std::unique_ptr<btDiscreteDynamicsWorld> m_ownWorld;  // null in a user's world
  btDiscreteDynamicsWorld* m_world = nullptr;
  std::unique_ptr<coupling::StaticWalls> m_walls;
  std::vector<std::unique_ptr<btTriangleMesh>> m_meshTriangles;  // outlive the shapes that use them
  std::vector<std::unique_ptr<btCollisionShape>> m_shapes;
  std::vector<std::unique_ptr<coupling::MeshQuery>> m_queries;  // per body; null for primitives
  std::vector<bool> m_closed;                                   // per body
  std::vector<btTransform> m_frames;                            // per body
  std::vector<std::unique_ptr<btDefaultMotionState>> m_motions;
  std::vector<std::unique_ptr<btRigidBody>> m_bodies;
  std::vector<std::string> m_names;
  std::vector<Real> m_adhesion;  // per body: BodySettings::adhesion
  // The bodies' boxes (grown by the clearance) in a hash grid of cells of
  // m_cell: per cell, the bodies whose box meets it, in scene order; bodies
  // that would fill too many cells are in m_everywhere instead.
  double m_cell = 1;
  Real m_gridClearance = 0;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> m_boxCells;
  std::vector<std::uint32_t> m_everywhere;
  std::vector<Aabb> m_boxes;
  std::unique_ptr<coupling::FluidCoupling> m_coupling;
  std::vector<coupling::BodyHandle> m_handles;
};

/// Volume of a primitive shape, m³ (for a body given by density).
[[nodiscard]] double shapeVolume(const ShapeSettings& shape);

}  // namespace flotsam::cli
