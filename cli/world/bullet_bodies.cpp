#include "world/bullet_bodies.h"

#include "scene/scene_limits.h"
#include "scene/scene_meshes.h"

#include <flotsam/coupling/bullet_math.h>
#include <flotsam/coupling/shape_sampling.h>
#include <flotsam/sampling.h>

#include <BulletCollision/Gimpact/btGImpactCollisionAlgorithm.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace flotsam::cli {

namespace {

using coupling::fromBullet;
using coupling::toBullet;

Vec3 toReal(const SceneVec& v) { return v.cast<Real>(); }

Result<std::unique_ptr<btCollisionShape>> makeShape(const ShapeSettings& s) {
  const Real radius = Real(s.radius);
  switch (s.type) {
    case ShapeType::Box:
      return std::make_unique<btBoxShape>(toBullet(toReal(s.halfExtents)));
    case ShapeType::Sphere:
      return std::make_unique<btSphereShape>(radius);
    case ShapeType::Capsule:
      // Bullet's convention: height is the straight part between the caps.
      return std::make_unique<btCapsuleShape>(radius, Real(s.height));
    case ShapeType::Cylinder:
      return std::make_unique<btCylinderShape>(btVector3(radius, Real(s.height) / 2, radius));
    case ShapeType::Convex:
    case ShapeType::Mesh:
      break;  // makeMeshBody
  }
  return fail(std::string("shape.type: \"") + shapeTypeName(s.type) + "\" is not a primitive");
}

}  // namespace

double shapeVolume(const ShapeSettings& s) {
  constexpr double pi = std::numbers::pi;
  switch (s.type) {
    case ShapeType::Box:
      return 8 * s.halfExtents.prod();
    case ShapeType::Sphere:
      return 4.0 / 3.0 * pi * s.radius * s.radius * s.radius;
    case ShapeType::Capsule:
      return pi * s.radius * s.radius * s.height + 4.0 / 3.0 * pi * s.radius * s.radius * s.radius;
    case ShapeType::Cylinder:
      return pi * s.radius * s.radius * s.height;
    case ShapeType::Convex:
    case ShapeType::Mesh:
      break;
  }
  return 0;
}

Result<std::unique_ptr<SceneBodies>> SceneBodies::create(const Scene& scene,
                                                         btDiscreteDynamicsWorld* external) {
  std::unique_ptr<SceneBodies> sb(new SceneBodies);
  const Vec3 g = toReal(scene.simulation.gravity);
  if (external) {
    sb->m_world = external;
    // Dynamic concave meshes are btGImpactMeshShape, which needs its algorithm.
    if (auto* d = dynamic_cast<btCollisionDispatcher*>(external->getDispatcher()))
      btGImpactCollisionAlgorithm::registerAlgorithm(d);
  } else {
    sb->m_config = std::make_unique<btDefaultCollisionConfiguration>();
    sb->m_dispatcher = std::make_unique<btCollisionDispatcher>(sb->m_config.get());
    btGImpactCollisionAlgorithm::registerAlgorithm(sb->m_dispatcher.get());
    sb->m_broadphase = std::make_unique<btDbvtBroadphase>();
    sb->m_solver = std::make_unique<btSequentialImpulseConstraintSolver>();
    sb->m_ownWorld = std::make_unique<btDiscreteDynamicsWorld>(
        sb->m_dispatcher.get(), sb->m_broadphase.get(), sb->m_solver.get(), sb->m_config.get());
    sb->m_world = sb->m_ownWorld.get();
    sb->m_world->setGravity(toBullet(g));
  }
  if (scene.container) {
    std::uint32_t faces = kAllFaces;
    if (scene.container->openTop) faces &= ~std::uint32_t(topFace(g));
    const Aabb box{toReal(scene.container->min), toReal(scene.container->max)};
    // Where the sampled walls are (scene_limits.h); the bodies' continuous
    // collision below keeps a fast body from passing through walls this thin.
    const Real thickness = Real(kWallThicknessInRadii * scene.simulation.particleRadius);
    sb->m_walls = std::make_unique<coupling::StaticWalls>(*sb->m_world, box, faces, thickness);
  }
  for (std::size_t i = 0; i < scene.bodies.size(); ++i) {
    const BodySettings& b = scene.bodies[i];
    const std::string key = "bodies[" + std::to_string(i) + "].";
    btTransform pose;
    pose.setIdentity();
    pose.setOrigin(toBullet(toReal(b.position)));
    pose.setRotation(toBullet(Quat(b.rotation.cast<Real>())));
    std::unique_ptr<btCollisionShape> shape;
    std::unique_ptr<coupling::MeshQuery> query;
    bool closed = true;
    btTransform frame = btTransform::getIdentity();
    Real mass = 0;
    btVector3 inertia(0, 0, 0);
    if (b.shape.type == ShapeType::Convex || b.shape.type == ShapeType::Mesh) {
      MeshBodyError why;
      auto mb = takeOrMakeMeshBody(scene.preparedMeshes.get(), i, b,
                                   scene.simulation.particleRadius, why);
      if (!mb) return fail(key + why.key + ": " + why.message);
      // `position` and `rotation` place the mesh's own origin; the body's
      // frame sits at its centre of mass within it.
      pose = pose * mb->frame;
      frame = mb->frame;
      shape = std::move(mb->shape);
      query = std::move(mb->query);
      closed = mb->closed;
      if (mb->triangles) sb->m_meshTriangles.push_back(std::move(mb->triangles));
      if (b.dynamic) {
        mass = Real(mb->mass);
        inertia = mb->inertia;
      }
    } else {
      Result<std::unique_ptr<btCollisionShape>> made = makeShape(b.shape);
      if (!made) return fail(key + made.error());
      shape = std::move(*made);
      if (b.dynamic) mass = Real(b.mass ? *b.mass : *b.density * shapeVolume(b.shape));
      if (mass > 0) shape->calculateLocalInertia(mass, inertia);
    }
    auto motion = std::make_unique<btDefaultMotionState>(pose);
    btRigidBody::btRigidBodyConstructionInfo info(mass, motion.get(), shape.get(), inertia);
    info.m_friction = Real(b.friction);
    info.m_restitution = Real(b.restitution);
    auto body = std::make_unique<btRigidBody>(info);
    if (mass > 0) {
      // Continuous collision: a body that moves more than half its smallest
      // extent in a tick is swept (a ball of 0.4 of it) against the others
      // and the walls, which are only 3r thick, instead of tunnelling.
      btVector3 lo, hi;
      shape->getAabb(btTransform::getIdentity(), lo, hi);
      const btVector3 size = hi - lo;
      const btScalar smallest = size[size.minAxis()];
      body->setCcdMotionThreshold(smallest / 2);
      body->setCcdSweptSphereRadius(btScalar(0.4) * smallest / 2);
    }
    body->setLinearVelocity(toBullet(toReal(b.linearVelocity)));
    body->setAngularVelocity(toBullet(toReal(b.angularVelocity)));
    sb->m_world->addRigidBody(body.get());
    sb->m_shapes.push_back(std::move(shape));
    sb->m_queries.push_back(std::move(query));
    sb->m_closed.push_back(closed);
    sb->m_frames.push_back(frame);
    sb->m_motions.push_back(std::move(motion));
    sb->m_bodies.push_back(std::move(body));
    sb->m_names.push_back(b.name);
    sb->m_adhesion.push_back(Real(b.adhesion));
  }
  sb->buildBoxGrid(Real(scene.simulation.particleRadius));
  return sb;
}

SceneBodies::~SceneBodies() {
  m_coupling.reset();
  // Removing a body makes Bullet search every overlapping pair for it: with
  // thousands of bodies that is quadratic. The pairs go first, in one pass
  // (in our own world only: a user's keeps its pairs).
  if (m_ownWorld) {
    btOverlappingPairCache* pairs = m_world->getPairCache();
    btBroadphasePairArray& all = pairs->getOverlappingPairArray();
    while (all.size() > 0) {
      const btBroadphasePair& last = all[all.size() - 1];
      pairs->removeOverlappingPair(last.m_pProxy0, last.m_pProxy1, m_dispatcher.get());
    }
  }
  for (auto& body : m_bodies) m_world->removeRigidBody(body.get());
  m_walls.reset();
}

Aabb SceneBodies::worldBox(std::size_t i) const {
  btVector3 lo, hi;
  m_bodies[i]->getCollisionShape()->getAabb(m_bodies[i]->getCenterOfMassTransform(), lo, hi);
  return {fromBullet(lo), fromBullet(hi)};
}

std::vector<SceneBodies::Overlap> SceneBodies::overlaps(double deeperThan) const {
  struct Deepest : btCollisionWorld::ContactResultCallback {
    double depth = 0;
    btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper*, int, int,
                             const btCollisionObjectWrapper*, int, int) override {
      depth = std::max(depth, -double(cp.getDistance()));
      return 0;
    }
  };
  std::vector<Aabb> boxes;
  boxes.reserve(m_bodies.size());
  for (std::size_t i = 0; i < m_bodies.size(); ++i) boxes.push_back(worldBox(i));
  std::vector<Overlap> found;
  for (std::size_t i = 0; i < m_bodies.size(); ++i)
    for (std::size_t j = i + 1; j < m_bodies.size(); ++j) {
      const Aabb& a = boxes[i];
      const Aabb& b = boxes[j];
      if ((a.hi.array() <= b.lo.array()).any() || (b.hi.array() <= a.lo.array()).any()) continue;
      Deepest deepest;
      m_world->contactPairTest(m_bodies[i].get(), m_bodies[j].get(), deepest);
      if (deepest.depth > deeperThan) found.push_back({i, j, deepest.depth});
    }
  return found;
}

namespace {
// Cells of the box grid a body may fill; a larger body is asked for every point.
constexpr double kMaxCellsPerBody = 4096;

std::uint64_t boxCellKey(std::int64_t x, std::int64_t y, std::int64_t z) {
  const auto pack = [](std::int64_t v) { return std::uint64_t(v + (1 << 20)) & 0x1fffff; };
  return pack(x) | pack(y) << 21 | pack(z) << 42;
}
}  // namespace

void SceneBodies::buildBoxGrid(Real clearance) {
  m_gridClearance = clearance;
  m_boxes.clear();
  std::vector<double> extents;
  for (std::size_t i = 0; i < m_bodies.size(); ++i) {
    m_boxes.push_back(worldBox(i).inflated(clearance));
    extents.push_back(double((m_boxes.back().hi - m_boxes.back().lo).maxCoeff()));
  }
  if (extents.empty()) return;
  // Cells as wide as the median body: a typical body meets a few cells.
  std::nth_element(extents.begin(), extents.begin() + std::ptrdiff_t(extents.size() / 2),
                   extents.end());
  m_cell = std::max(extents[extents.size() / 2], 1e-9);
  for (std::size_t i = 0; i < m_boxes.size(); ++i) {
    const Aabb& b = m_boxes[i];
    std::int64_t lo[3], hi[3];
    double cells = 1;
    bool wide = false;
    for (int a = 0; a < 3; ++a) {
      const double l = std::floor(double(b.lo[a]) / m_cell),
                   h = std::floor(double(b.hi[a]) / m_cell);
      // Cells are keyed by 21 bits per axis: a box beyond them is asked everywhere.
      if (!(l > -(1 << 20) + 1 && h < (1 << 20) - 1)) wide = true;
      cells *= h - l + 1;
      lo[a] = std::int64_t(l);
      hi[a] = std::int64_t(h);
    }
    if (wide || !(cells <= kMaxCellsPerBody)) {
      m_everywhere.push_back(std::uint32_t(i));
      continue;
    }
    for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
        for (std::int64_t x = lo[0]; x <= hi[0]; ++x)
          m_boxCells[boxCellKey(x, y, z)].push_back(std::uint32_t(i));
  }
}

std::size_t SceneBodies::blockingBody(const Vec3& p, Real clearance) const {
  const auto blockedBy = [&](std::size_t i) {
    if (clearance <= m_gridClearance && !m_boxes[i].contains(p)) return false;
    const btTransform& pose = m_bodies[i]->getCenterOfMassTransform();
    const Vec3 local = fromBullet(pose.invXform(toBullet(p)));
    if (const auto& q = m_queries[i]) {
      // A mesh: inside or near a closed one; near either side of an open one.
      const Real d = q->signedDistance(local);
      return (m_closed[i] ? d : std::abs(d)) <= clearance;
    }
    return coupling::signedDistance(*m_shapes[i], local) <= clearance;
  };
  if (clearance > m_gridClearance) {  // beyond the grid's boxes: ask every body
    for (std::size_t i = 0; i < m_bodies.size(); ++i)
      if (blockedBy(i)) return i;
    return kNone;
  }
  static const std::vector<std::uint32_t> kNoBodies;
  const std::vector<std::uint32_t>* near = &kNoBodies;
  const double cx = std::floor(double(p.x()) / m_cell), cy = std::floor(double(p.y()) / m_cell),
               cz = std::floor(double(p.z()) / m_cell);
  if (std::abs(cx) < (1 << 20) - 1 && std::abs(cy) < (1 << 20) - 1 &&
      std::abs(cz) < (1 << 20) - 1) {
    const auto it =
        m_boxCells.find(boxCellKey(std::int64_t(cx), std::int64_t(cy), std::int64_t(cz)));
    if (it != m_boxCells.end()) near = &it->second;
  }
  // Both lists are in scene order: merged, the first body that blocks is
  // the same as a scan of all bodies would find.
  std::size_t a = 0, b = 0;
  while (a < near->size() || b < m_everywhere.size()) {
    const bool fromNear =
        b == m_everywhere.size() || (a < near->size() && (*near)[a] < m_everywhere[b]);
    const std::size_t i = fromNear ? (*near)[a++] : m_everywhere[b++];
    if (blockedBy(i)) return i;
  }
  return kNone;
}

Result<void> SceneBodies::couple(FluidWorld& fluid, const coupling::CouplingDef& def) {
  Result<std::unique_ptr<coupling::FluidCoupling>> coupling =
      coupling::FluidCoupling::create(*m_world, fluid, def);
  if (!coupling) return fail(coupling.error());
  m_coupling = std::move(*coupling);
  for (std::size_t i = 0; i < m_bodies.size(); ++i) {
    const Result<coupling::BodyHandle> h = m_coupling->addBody(*m_bodies[i]);
    if (!h) return fail("bodies[" + std::to_string(i) + "].shape: " + h.error());
    if (m_adhesion[i] > 0) {
      const Result<void> set = m_coupling->setAdhesion(*h, m_adhesion[i]);
      if (!set) return fail("bodies[" + std::to_string(i) + "]." + set.error());
    }
    m_handles.push_back(*h);
  }
  return {};
}

}  // namespace flotsam::cli
