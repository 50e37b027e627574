#include "world/body_meshes.h"

#include <BulletCollision/CollisionShapes/btShapeHull.h>
#include <LinearMath/btConvexHullComputer.h>
#include <btBulletCollisionCommon.h>

#include <map>

namespace flotsam::cli {

namespace {

// Builds a mesh whose triangles share their corners: a corner met again at
// the same position (bit for bit: the same vertex of the shape under the
// same pose) is the same vertex, so each edge of a closed surface belongs to
// exactly two triangles, as a renderer's manifold check wants. Each triangle
// keeps its own flat normal.
class SharedCorners {
 public:
  explicit SharedCorners(TriangleMesh& mesh) : m_mesh(mesh) {}

  void add(const btVector3& a, const btVector3& b, const btVector3& c) {
    const std::array<std::uint32_t, 3> t = {corner(a), corner(b), corner(c)};
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return;  // no area: no face
    const btVector3 n = (b - a).cross(c - a);
    const btScalar len = n.length();
    m_mesh.faceNormals.push_back(len > 0
                                     ? Vec3(Real(n.x() / len), Real(n.y() / len), Real(n.z() / len))
                                     : Vec3(Vec3::UnitY()));
    m_mesh.triangles.push_back(t);
  }

  // Vertex normals, the area-weighted mean of the faces' around each corner.
  void finish() {
    std::vector<Vec3> sum(m_mesh.vertices.size(), Vec3::Zero());
    for (std::size_t i = 0; i < m_mesh.triangles.size(); ++i)
      for (std::uint32_t v : m_mesh.triangles[i]) sum[v] += m_mesh.faceNormals[i];
    m_mesh.normals.clear();
    for (const Vec3& s : sum) {
      const Real len = s.norm();
      m_mesh.normals.push_back(len > 0 ? Vec3(s / len) : Vec3(Vec3::UnitY()));
    }
  }

 private:
  std::uint32_t corner(const btVector3& p) {
    const Vec3 v(Real(p.x()), Real(p.y()), Real(p.z()));
    const auto [at, added] =
        m_index.try_emplace({v.x(), v.y(), v.z()}, std::uint32_t(m_mesh.vertices.size()));
    if (added) m_mesh.vertices.push_back(v);
    return at->second;
  }

  TriangleMesh& m_mesh;
  std::map<std::array<Real, 3>, std::uint32_t> m_index;
};

// Calls f(corners) for every triangle of a concave shape (a triangle mesh),
// in Bullet's order, in the shape's frame.
template <class F>
void forEachTriangle(const btConcaveShape& shape, F&& f) {
  struct Collect final : btTriangleCallback {
    F* f = nullptr;
    void processTriangle(btVector3* t, int, int) override { (*f)(t); }
  } collect;
  collect.f = &f;
  const btScalar big = btScalar(BT_LARGE_FLOAT);
  shape.processAllTriangles(&collect, btVector3(-big, -big, -big), btVector3(big, big, big));
}

}  // namespace

TriangleMesh bodySurfaceMesh(const btCollisionShape& shape, const btTransform& pose) {
  TriangleMesh mesh;
  if (shape.isConvex()) {
    btShapeHull hull(static_cast<const btConvexShape*>(&shape));
    if (!hull.buildHull(shape.getMargin())) return mesh;
    const btVector3* v = hull.getVertexPointer();
    const unsigned int* index = hull.getIndexPointer();
    SharedCorners corners(mesh);
    for (int t = 0; t + 2 < hull.numIndices(); t += 3)
      corners.add(pose * v[index[t]], pose * v[index[t + 1]], pose * v[index[t + 2]]);
    corners.finish();
  } else if (shape.isConcave()) {
    SharedCorners corners(mesh);
    forEachTriangle(static_cast<const btConcaveShape&>(shape), [&](const btVector3* t) {
      corners.add(pose * t[0], pose * t[1], pose * t[2]);
    });
    corners.finish();
  } else if (shape.isCompound()) {
    // Each child is a closed surface of its own: its corners are shared
    // within it, not with a child touching it.
    const auto& compound = static_cast<const btCompoundShape&>(shape);
    for (int c = 0; c < compound.getNumChildShapes(); ++c) {
      const TriangleMesh child =
          bodySurfaceMesh(*compound.getChildShape(c), pose * compound.getChildTransform(c));
      const auto first = std::uint32_t(mesh.vertices.size());
      mesh.vertices.insert(mesh.vertices.end(), child.vertices.begin(), child.vertices.end());
      mesh.normals.insert(mesh.normals.end(), child.normals.begin(), child.normals.end());
      mesh.faceNormals.insert(mesh.faceNormals.end(), child.faceNormals.begin(),
                              child.faceNormals.end());
      for (auto t : child.triangles)
        mesh.triangles.push_back({first + t[0], first + t[1], first + t[2]});
    }
  }
  return mesh;
}

std::vector<float> shapeTriangles(const btCollisionShape& shape, std::size_t cap) {
  std::vector<float> out;
  const auto add = [&](const btVector3& a, const btVector3& b, const btVector3& c) {
    for (const btVector3* p : {&a, &b, &c})
      for (int k = 0; k < 3; ++k) out.push_back(float((*p)[k]));
  };
  if (shape.isConcave()) {
    bool over = false;
    forEachTriangle(static_cast<const btConcaveShape&>(shape), [&](const btVector3* t) {
      if (out.size() / 9 >= cap) over = true;
      if (!over) add(t[0], t[1], t[2]);
    });
    if (over) out.clear();
  } else if (shape.getShapeType() == CONVEX_HULL_SHAPE_PROXYTYPE) {
    const auto& hull = static_cast<const btConvexHullShape&>(shape);
    std::vector<btVector3> points;
    for (int i = 0; i < hull.getNumPoints(); ++i) points.push_back(hull.getScaledPoint(i));
    if (points.size() < 4) return out;
    btConvexHullComputer ch;
    ch.compute(&points[0].x(), int(sizeof(btVector3)), int(points.size()), 0, 0);
    for (int f = 0; f < ch.faces.size(); ++f) {
      // Each face is a loop of edges: a fan of triangles from its first corner.
      const btConvexHullComputer::Edge* start = &ch.edges[ch.faces[f]];
      const btConvexHullComputer::Edge* e = start->getNextEdgeOfFace();
      const btVector3& a = ch.vertices[start->getSourceVertex()];
      while (e->getNextEdgeOfFace() != start) {
        if (out.size() / 9 >= cap) return {};
        add(a, ch.vertices[e->getSourceVertex()], ch.vertices[e->getTargetVertex()]);
        e = e->getNextEdgeOfFace();
      }
    }
  }
  return out;
}

}  // namespace flotsam::cli
