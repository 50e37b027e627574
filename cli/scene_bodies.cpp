#include "scene_bodies.h"

#include "scene_meshes.h"

#include <flotsam/coupling/bullet_math.h>
#include <flotsam/coupling/shape_sampling.h>
#include <flotsam/sampling.h>

#include <BulletCollision/Gimpact/btGImpactCollisionAlgorithm.h>

#include <numbers>

namespace flotsam::cli {

namespace {

using coupling::fromBullet;
using coupling::toBullet;

// The walls' thickness in Bullet: thick enough that a fast body is not
// tunnelled through in one tick.
constexpr Real kWallThickness = Real(0.5);

Vec3 toReal(const SceneVec& v) { return v.cast<Real>(); }

std::unique_ptr<btCollisionShape> makeShape(const ShapeSettings& s, std::string& error) {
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
  error = std::string("shape.type: \"") + shapeTypeName(s.type) + "\" is not a primitive";
  return nullptr;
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

std::unique_ptr<SceneBodies> SceneBodies::create(const Scene& scene, std::string& error) {
  std::unique_ptr<SceneBodies> sb(new SceneBodies);
  sb->m_config = std::make_unique<btDefaultCollisionConfiguration>();
  sb->m_dispatcher = std::make_unique<btCollisionDispatcher>(sb->m_config.get());
  // Dynamic concave meshes are btGImpactMeshShape, which needs its algorithm.
  btGImpactCollisionAlgorithm::registerAlgorithm(sb->m_dispatcher.get());
  sb->m_broadphase = std::make_unique<btDbvtBroadphase>();
  sb->m_solver = std::make_unique<btSequentialImpulseConstraintSolver>();
  sb->m_world = std::make_unique<btDiscreteDynamicsWorld>(
      sb->m_dispatcher.get(), sb->m_broadphase.get(), sb->m_solver.get(), sb->m_config.get());
  const Vec3 g = toReal(scene.simulation.gravity);
  sb->m_world->setGravity(toBullet(g));
  if (scene.container) {
    std::uint32_t faces = kAllFaces;
    if (scene.container->openTop) faces &= ~std::uint32_t(topFace(g));
    const Aabb box{toReal(scene.container->min), toReal(scene.container->max)};
    sb->m_walls = std::make_unique<coupling::StaticWalls>(*sb->m_world, box, faces, kWallThickness);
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
      auto mb = makeMeshBody(b, scene.simulation.particleRadius, why);
      if (!mb) {
        error = key + why.key + ": " + why.message;
        return nullptr;
      }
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
      std::string why;
      shape = makeShape(b.shape, why);
      if (!shape) {
        error = key + why;
        return nullptr;
      }
      if (b.dynamic) mass = Real(b.mass ? *b.mass : *b.density * shapeVolume(b.shape));
      if (mass > 0) shape->calculateLocalInertia(mass, inertia);
    }
    auto motion = std::make_unique<btDefaultMotionState>(pose);
    btRigidBody::btRigidBodyConstructionInfo info(mass, motion.get(), shape.get(), inertia);
    info.m_friction = Real(b.friction);
    info.m_restitution = Real(b.restitution);
    auto body = std::make_unique<btRigidBody>(info);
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
  }
  return sb;
}

SceneBodies::~SceneBodies() {
  m_coupling.reset();
  for (auto& body : m_bodies) m_world->removeRigidBody(body.get());
  m_walls.reset();
}

bool SceneBodies::blocks(const Vec3& p, Real clearance) const {
  for (std::size_t i = 0; i < m_bodies.size(); ++i) {
    const btTransform& pose = m_bodies[i]->getCenterOfMassTransform();
    const Vec3 local = fromBullet(pose.invXform(toBullet(p)));
    if (const auto& q = m_queries[i]) {
      // A mesh: inside or near a closed one; near either side of an open one.
      const Real d = q->signedDistance(local);
      if ((m_closed[i] ? d : std::abs(d)) <= clearance) return true;
    } else if (coupling::signedDistance(*m_shapes[i], local) <= clearance) {
      return true;
    }
  }
  return false;
}

bool SceneBodies::couple(FluidWorld& fluid, const coupling::CouplingDef& def, std::string& error) {
  m_coupling = std::make_unique<coupling::FluidCoupling>(*m_world, fluid, def);
  for (std::size_t i = 0; i < m_bodies.size(); ++i) {
    std::string why;
    const coupling::BodyHandle h = m_coupling->addBody(*m_bodies[i], &why);
    if (h.isNull()) {
      error = "bodies[" + std::to_string(i) + "].shape: " + why;
      return false;
    }
    m_handles.push_back(h);
  }
  return true;
}

}  // namespace flotsam::cli
