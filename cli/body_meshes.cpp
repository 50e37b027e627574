#include "body_meshes.h"

#include <BulletCollision/CollisionShapes/btShapeHull.h>
#include <btBulletCollisionCommon.h>

namespace flotsam::cli {

namespace {

void addTriangle(TriangleMesh& mesh, const btVector3& a, const btVector3& b, const btVector3& c) {
  const btVector3 n = (b - a).cross(c - a);
  const btScalar len = n.length();
  const Vec3 normal =
      len > 0 ? Vec3(Real(n.x() / len), Real(n.y() / len), Real(n.z() / len)) : Vec3::UnitY();
  const auto first = std::uint32_t(mesh.vertices.size());
  for (const btVector3* v : {&a, &b, &c}) {
    mesh.vertices.emplace_back(Real(v->x()), Real(v->y()), Real(v->z()));
    mesh.normals.push_back(normal);
  }
  mesh.triangles.push_back({first, first + 1, first + 2});
}

struct Collect final : btTriangleCallback {
  TriangleMesh* mesh = nullptr;
  const btTransform* pose = nullptr;
  void processTriangle(btVector3* t, int, int) override {
    addTriangle(*mesh, *pose * t[0], *pose * t[1], *pose * t[2]);
  }
};

}  // namespace

TriangleMesh bodySurfaceMesh(const btCollisionShape& shape, const btTransform& pose) {
  TriangleMesh mesh;
  if (shape.isConvex()) {
    btShapeHull hull(static_cast<const btConvexShape*>(&shape));
    if (!hull.buildHull(shape.getMargin())) return mesh;
    const btVector3* v = hull.getVertexPointer();
    const unsigned int* index = hull.getIndexPointer();
    for (int t = 0; t + 2 < hull.numIndices(); t += 3)
      addTriangle(mesh, pose * v[index[t]], pose * v[index[t + 1]], pose * v[index[t + 2]]);
  } else if (shape.isConcave()) {
    Collect collect;
    collect.mesh = &mesh;
    collect.pose = &pose;
    const btScalar big = BT_LARGE_FLOAT;
    static_cast<const btConcaveShape&>(shape).processAllTriangles(
        &collect, btVector3(-big, -big, -big), btVector3(big, big, big));
  } else if (shape.isCompound()) {
    const auto& compound = static_cast<const btCompoundShape&>(shape);
    for (int c = 0; c < compound.getNumChildShapes(); ++c) {
      const TriangleMesh child =
          bodySurfaceMesh(*compound.getChildShape(c), pose * compound.getChildTransform(c));
      const auto first = std::uint32_t(mesh.vertices.size());
      mesh.vertices.insert(mesh.vertices.end(), child.vertices.begin(), child.vertices.end());
      mesh.normals.insert(mesh.normals.end(), child.normals.begin(), child.normals.end());
      for (auto t : child.triangles)
        mesh.triangles.push_back({first + t[0], first + t[1], first + t[2]});
    }
  }
  return mesh;
}

}  // namespace flotsam::cli
