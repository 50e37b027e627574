#include <flotsam/coupling/bullet_math.h>
#include <flotsam/coupling/static_walls.h>

#include <btBulletDynamicsCommon.h>

#include <algorithm>

namespace flotsam::coupling {

namespace {

bool sameBox(const Aabb& a, const Aabb& b) { return a.lo == b.lo && a.hi == b.hi; }

}  // namespace

// A wall body that clears its slot when deleted, so that a game deleting
// it does not make the walls delete it again.
class StaticWalls::Wall final : public btRigidBody {
 public:
  Wall(const btRigidBodyConstructionInfo& info, Wall** slot, const Aabb& box, int face)
      : btRigidBody(info), box(box), face(face), m_slot(slot) {}
  ~Wall() override {
    if (m_slot) *m_slot = nullptr;
  }
  Wall(const Wall&) = delete;
  Wall& operator=(const Wall&) = delete;
  void release() { m_slot = nullptr; }
  const Aabb box;  // the walls' box
  const int face;  // the bit number of its flotsam::BoxFace

 private:
  Wall** m_slot;
};

StaticWalls::StaticWalls(btDiscreteDynamicsWorld& world, const Aabb& box, std::uint32_t faces,
                         Real thickness)
    : m_world(&world), m_watch(std::make_unique<WorldWatch>(world)) {
  const std::vector<Aabb> parts = slabs(box, faces, thickness);
  // Slots first, never moved after: each wall keeps a pointer to its own.
  m_bodies.reserve(parts.size());
  std::vector<int> partFaces;  // slabs() gives one slab per face, in face order
  for (int face = 0; face < 6; ++face)
    if (faces & (1u << face)) partFaces.push_back(face);
  for (std::size_t part = 0; part < parts.size(); ++part) {
    const Aabb& slab = parts[part];
    const Vec3 slabHalf = (slab.hi - slab.lo) / 2;
    const Vec3 slabCentre = (slab.hi + slab.lo) / 2;
    auto shape = std::make_unique<btBoxShape>(toBullet(slabHalf));
    btTransform pose;
    pose.setIdentity();
    pose.setOrigin(toBullet(slabCentre));
    btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, shape.get());
    info.m_startWorldTransform = pose;
    m_bodies.push_back(nullptr);
    m_bodies.back() = new Wall(info, &m_bodies.back(), box, partFaces[part]);
    world.addRigidBody(m_bodies.back());
    m_shapes.push_back(std::move(shape));
  }
}

std::vector<Aabb> StaticWalls::slabs(const Aabb& box, std::uint32_t faces, Real thickness) {
  std::vector<Aabb> out;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      if (!(faces & (1u << (2 * axis + side)))) continue;
      Aabb slab = box;
      for (int other = 0; other < 3; ++other) {
        if (other == axis) continue;
        if (faces & (1u << (2 * other))) slab.lo[other] -= thickness;
        if (faces & (1u << (2 * other + 1))) slab.hi[other] += thickness;
      }
      slab.lo[axis] = side ? box.hi[axis] : box.lo[axis] - thickness;
      slab.hi[axis] = side ? box.hi[axis] + thickness : box.lo[axis];
      out.push_back(slab);
    }
  return out;
}

StaticWalls::~StaticWalls() {
  const bool worldAlive = m_watch->worldAlive();
  for (Wall* body : m_bodies) {
    if (!body) continue;  // the game deleted it
    if (worldAlive) m_world->removeRigidBody(body);
    body->release();
    delete body;
  }
}

}  // namespace flotsam::coupling

namespace flotsam::coupling {

std::vector<Aabb> StaticWalls::boxesIn(const btCollisionWorld& world) {
  std::vector<Aabb> boxes;
  const btCollisionObjectArray& objects = world.getCollisionObjectArray();
  for (int i = 0; i < objects.size(); ++i)
    if (const auto* wall = dynamic_cast<const Wall*>(objects[i]))
      if (std::none_of(boxes.begin(), boxes.end(),
                       [&](const Aabb& b) { return sameBox(b, wall->box); }))
        boxes.push_back(wall->box);
  return boxes;
}

bool StaticWalls::isWallAt(const btCollisionWorld& world, int index, const Aabb& box, int face) {
  const btCollisionObjectArray& objects = world.getCollisionObjectArray();
  if (index < 0 || index >= objects.size()) return false;
  const auto* wall = dynamic_cast<const Wall*>(objects[index]);
  return wall && sameBox(wall->box, box) && (face < 0 || wall->face == face);
}

int StaticWalls::indexOfWall(const btCollisionWorld& world, const Aabb& box, int face) {
  for (int i = 0; i < world.getNumCollisionObjects(); ++i)
    if (isWallAt(world, i, box, face)) return i;
  return -1;
}

}  // namespace flotsam::coupling
