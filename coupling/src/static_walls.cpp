#include <flotsam/coupling/bullet_math.h>
#include <flotsam/coupling/static_walls.h>

#include <btBulletDynamicsCommon.h>

namespace flotsam::coupling {

StaticWalls::StaticWalls(btDiscreteDynamicsWorld& world, const Aabb& box, std::uint32_t faces,
                         Real thickness)
    : m_world(&world) {
  const Vec3 centre = (box.lo + box.hi) / 2;
  const Vec3 half = (box.hi - box.lo) / 2;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      if (!(faces & (1u << (2 * axis + side)))) continue;
      // A slab just outside the face, overlapping its neighbours at the
      // edges so that no corner leaves a gap.
      Vec3 slabHalf = half + Vec3::Constant(thickness);
      slabHalf[axis] = thickness / 2;
      Vec3 slabCentre = centre;
      slabCentre[axis] = side ? box.hi[axis] + thickness / 2 : box.lo[axis] - thickness / 2;
      auto shape = std::make_unique<btBoxShape>(toBullet(slabHalf));
      btTransform pose;
      pose.setIdentity();
      pose.setOrigin(toBullet(slabCentre));
      btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, shape.get());
      info.m_startWorldTransform = pose;
      auto body = std::make_unique<btRigidBody>(info);
      world.addRigidBody(body.get());
      m_shapes.push_back(std::move(shape));
      m_bodies.push_back(std::move(body));
    }
}

StaticWalls::~StaticWalls() {
  for (auto& body : m_bodies) m_world->removeRigidBody(body.get());
}

}  // namespace flotsam::coupling
