#include "body_guard.h"

#include "point_hash_grid.h"

#include <flotsam/coupling/bullet_math.h>

#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btConvexShape.h>
#include <BulletCollision/CollisionShapes/btStridingMeshInterface.h>
#include <BulletCollision/CollisionShapes/btTriangleMeshShape.h>
#include <BulletCollision/Gimpact/btGImpactShape.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace flotsam::coupling {

namespace {

const btStridingMeshInterface* meshInterfaceOf(const btCollisionShape& shape) {
  switch (shape.getShapeType()) {
    case TRIANGLE_MESH_SHAPE_PROXYTYPE:
      return static_cast<const btTriangleMeshShape&>(shape).getMeshInterface();
    case GIMPACT_SHAPE_PROXYTYPE: {
      const auto& g = static_cast<const btGImpactShapeInterface&>(shape);
      if (g.getGImpactShapeType() != CONST_GIMPACT_TRIMESH_SHAPE) return nullptr;
      return static_cast<const btGImpactMeshShape&>(shape).getMeshInterface();
    }
    default:
      return nullptr;
  }
}

// Radius about the origin of a frame that holds every point of `points`.
Real reachOf(const Aabb& box) {
  Real r = 0;
  for (int k = 0; k < 8; ++k) {
    const Vec3 corner((k & 1) ? box.hi.x() : box.lo.x(), (k & 2) ? box.hi.y() : box.lo.y(),
                      (k & 4) ? box.hi.z() : box.lo.z());
    r = std::max(r, corner.norm());
  }
  return r;
}

// At most this many corners of the coarse grid over a mesh's box: one
// closest-point query each when the guard is made (a 5 m terrain: 65,000
// corners 4.4 cm apart, built once).
constexpr double kMaxOutsideCorners = 65536;

}  // namespace

BodyGuard::OutsideCells BodyGuard::outsideCells(const MeshQuery& mesh) {
  OutsideCells c;
  const Aabb box = mesh.bounds();
  const Vec3 size = box.hi - box.lo;
  const double volume = std::max(1e-30, double(size.x()) * double(size.y()) * double(size.z()));
  c.cell = Real(std::max(double(size.maxCoeff()) / 128, std::cbrt(volume / kMaxOutsideCorners)));
  if (!(c.cell > 0) || !std::isfinite(double(c.cell))) return {};
  c.lo = box.lo;
  for (int k = 0; k < 3; ++k) c.n[k] = std::max(1, int(std::ceil(size[k] / c.cell)));
  c.corner.resize(std::size_t(c.n[0] + 1) * std::size_t(c.n[1] + 1) * std::size_t(c.n[2] + 1));
  std::size_t at = 0;
  for (int z = 0; z <= c.n[2]; ++z)
    for (int y = 0; y <= c.n[1]; ++y)
      for (int x = 0; x <= c.n[0]; ++x, ++at)
        c.corner[at] = float(mesh.signedDistance(c.lo + c.cell * Vec3(Real(x), Real(y), Real(z))));
  return c;
}

bool BodyGuard::OutsideCells::surelyOutside(const Vec3& local) const {
  if (corner.empty()) return false;
  int idx[3];
  for (int k = 0; k < 3; ++k) {
    const Real u = (local[k] - lo[k]) / cell;
    // Outside the grid is outside the mesh's box: rescueParticles skips it.
    if (!(u >= 0 && u < Real(n[k]))) return false;
    idx[k] = int(u);
  }
  const std::size_t sx = 1, sy = std::size_t(n[0] + 1), sz = sy * std::size_t(n[1] + 1);
  const std::size_t base =
      std::size_t(idx[0]) * sx + std::size_t(idx[1]) * sy + std::size_t(idx[2]) * sz;
  for (int k = 0; k < 8; ++k) {
    const int dx = k & 1, dy = (k >> 1) & 1, dz = (k >> 2) & 1;
    const float d =
        corner[base + std::size_t(dx) * sx + std::size_t(dy) * sy + std::size_t(dz) * sz];
    if (!(d > 0)) continue;
    const Vec3 at = lo + cell * Vec3(Real(idx[0] + dx), Real(idx[1] + dy), Real(idx[2] + dz));
    // A margin of a part in 10^4 of the cell for the float rounding.
    if ((local - at).norm() < Real(d) - Real(1e-4) * cell) return true;
  }
  return false;
}

std::optional<TriangleMesh> meshOfShape(const btCollisionShape& shape) {
  const btStridingMeshInterface* mi = meshInterfaceOf(shape);
  if (!mi) return std::nullopt;
  const Vec3 scale = fromBullet(mi->getScaling());
  TriangleMesh mesh;
  for (int part = 0; part < mi->getNumSubParts(); ++part) {
    const unsigned char* vertexBase = nullptr;
    const unsigned char* indexBase = nullptr;
    int numVerts = 0, vertexStride = 0, indexStride = 0, numFaces = 0;
    PHY_ScalarType vertexType = PHY_FLOAT, indexType = PHY_INTEGER;
    mi->getLockedReadOnlyVertexIndexBase(&vertexBase, numVerts, vertexType, vertexStride,
                                         &indexBase, indexStride, numFaces, indexType, part);
    const auto first = std::uint32_t(mesh.vertices.size());
    for (int i = 0; i < numVerts; ++i) {
      const unsigned char* v = vertexBase + std::size_t(i) * std::size_t(vertexStride);
      double c[3];
      for (int k = 0; k < 3; ++k) {
        if (vertexType == PHY_DOUBLE) {
          std::memcpy(&c[k], v + k * sizeof(double), sizeof(double));
        } else {
          float f;
          std::memcpy(&f, v + k * sizeof(float), sizeof(float));
          c[k] = f;
        }
      }
      mesh.vertices.push_back(Vec3(Real(c[0]), Real(c[1]), Real(c[2])).cwiseProduct(scale));
    }
    for (int f = 0; f < numFaces; ++f) {
      const unsigned char* t = indexBase + std::size_t(f) * std::size_t(indexStride);
      std::array<std::uint32_t, 3> tri{};
      for (int k = 0; k < 3; ++k) {
        if (indexType == PHY_SHORT) {
          std::uint16_t s;
          std::memcpy(&s, t + k * sizeof s, sizeof s);
          tri[std::size_t(k)] = s;
        } else if (indexType == PHY_UCHAR) {
          tri[std::size_t(k)] = t[k];
        } else {
          std::uint32_t u;
          std::memcpy(&u, t + k * sizeof u, sizeof u);
          tri[std::size_t(k)] = u;
        }
        tri[std::size_t(k)] += first;
      }
      mesh.triangles.push_back(tri);
    }
    mi->unLockReadOnlyVertexBase(part);
  }
  return mesh;
}

std::unique_ptr<BodyGuard> BodyGuard::forShape(const btCollisionShape& shape) {
  std::unique_ptr<BodyGuard> guard(new BodyGuard);
  const auto addConvex = [&](const btCollisionShape& s, const btTransform& pose) {
    if (!s.isConvex()) return;
    auto solid = ConvexSupport::fromShape(static_cast<const btConvexShape&>(s));
    if (!solid) return;
    const Quat q = fromBullet(pose.getRotation());
    const Vec3 t = fromBullet(pose.getOrigin());
    const Aabb& b = solid->bounds();
    guard->m_reach = std::max(guard->m_reach, t.norm() + reachOf(b));
    guard->m_pieces.push_back({std::move(*solid), q, t});
  };
  if (shape.getShapeType() == COMPOUND_SHAPE_PROXYTYPE) {
    const auto& compound = static_cast<const btCompoundShape&>(shape);
    for (int c = 0; c < compound.getNumChildShapes(); ++c)
      addConvex(*compound.getChildShape(c), compound.getChildTransform(c));
  } else if (shape.isConvex()) {
    addConvex(shape, btTransform::getIdentity());
  } else if (auto mesh = meshOfShape(shape)) {
    weldVertices(*mesh, 0);
    if (!checkClosed(*mesh).closed()) return nullptr;  // no inside to guard
    guard->m_mesh = std::make_unique<MeshQuery>(*mesh);
    guard->m_reach = reachOf(guard->m_mesh->bounds());
    guard->m_outside = outsideCells(*guard->m_mesh);
  }
  if (guard->m_pieces.empty() && !guard->m_mesh) return nullptr;
  return guard;
}

bool BodyGuard::rescueOne(const Mat3& R, const Vec3& x, const Vec3& v, const Vec3& w,
                          Vec3& position, Vec3& velocity) const {
  const Vec3 arm = position - x;
  if (arm.squaredNorm() > m_reach * m_reach) return false;
  // Body frame: the position, and the velocity relative to the body's there.
  Vec3 local = R.transpose() * arm;
  Vec3 rel = R.transpose() * (velocity - v - w.cross(arm));
  std::size_t n = 0;
  if (m_mesh) {
    if (m_outside.surelyOutside(local)) return false;
    n = rescueParticles(*m_mesh, std::span(&local, 1), std::span(&rel, 1));
  } else {
    for (const Piece& piece : m_pieces) {
      Vec3 pl = piece.rotation.conjugate() * (local - piece.translation);
      Vec3 vl = piece.rotation.conjugate() * rel;
      if (rescueParticles(piece.solid, std::span(&pl, 1), std::span(&vl, 1)) == 0) continue;
      local = piece.rotation * pl + piece.translation;
      rel = piece.rotation * vl;
      n = 1;
    }
  }
  if (n == 0) return false;
  position = x + R * local;
  velocity = v + w.cross(position - x) + R * rel;
  return true;
}

std::size_t BodyGuard::apply(const Quat& q, const Vec3& x, const Vec3& v, const Vec3& w,
                             std::span<Vec3> positions, std::span<Vec3> velocities) const {
  const Mat3 R = q.toRotationMatrix();
  std::size_t moved = 0;
  for (std::size_t i = 0; i < positions.size(); ++i)
    moved += rescueOne(R, x, v, w, positions[i], velocities[i]) ? 1 : 0;
  return moved;
}

std::size_t BodyGuard::applyTo(const Quat& q, const Vec3& x, const Vec3& v, const Vec3& w,
                               std::span<Vec3> positions, std::span<Vec3> velocities,
                               std::span<const std::uint32_t> indices,
                               std::vector<std::uint32_t>* moved) const {
  const Mat3 R = q.toRotationMatrix();
  std::size_t count = 0;
  for (const std::uint32_t i : indices)
    if (rescueOne(R, x, v, w, positions[i], velocities[i])) {
      ++count;
      if (moved) moved->push_back(i);
    }
  return count;
}

bool BodyGuard::inside(const Vec3& local) const {
  Vec3 p = local;
  if (m_mesh)
    return !m_outside.surelyOutside(local) && rescueParticles(*m_mesh, std::span(&p, 1), {}) > 0;
  for (const Piece& piece : m_pieces) {
    Vec3 pl = piece.rotation.conjugate() * (local - piece.translation);
    if (rescueParticles(piece.solid, std::span(&pl, 1), {}) > 0) return true;
  }
  return false;
}

std::size_t BodyGuard::pushOut(const Quat& q, const Vec3& x, const Vec3& v, const Vec3& w,
                               const Vec3& up, Real spread, std::span<Vec3> positions,
                               std::span<Vec3> velocities,
                               const std::function<Obstacles()>& obstacles) const {
  const Mat3 R = q.toRotationMatrix();
  const Vec3 upLocal = R.transpose() * up;
  const Real reach2 = m_reach * m_reach;
  std::vector<std::uint32_t> moved;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const Vec3 arm = positions[i] - x;
    if (arm.squaredNorm() > reach2) continue;
    const Vec3 local = R.transpose() * arm;
    if (!inside(local)) continue;
    // The way out along up by bisection: inside at 0, outside at 2 reach
    // (the body lies within `reach` of its origin); to 1e-6 of the reach.
    Real in = 0, out = 2 * m_reach;
    if (upLocal.squaredNorm() > 0 && !inside(local + out * upLocal)) {
      while (out - in > Real(1e-6) * m_reach) {
        const Real mid = Real(0.5) * (in + out);
        (inside(local + mid * upLocal) ? in : out) = mid;
      }
      const Vec3 placed = local + (2 * out + spread) * upLocal;
      if (!inside(placed)) {
        positions[i] = x + R * placed;
        velocities[i] = v + w.cross(positions[i] - x);
        moved.push_back(std::uint32_t(i));
        continue;
      }
    }
    if (apply(q, x, v, w, positions.subspan(i, 1), velocities.subspan(i, 1)) > 0)
      moved.push_back(std::uint32_t(i));
  }
  if (!moved.empty() && up.squaredNorm() > 0)
    liftIntoRoom(R, x, v, w, up, spread, moved, positions, velocities,
                 obstacles ? obstacles() : Obstacles{});
  return moved.size();
}

void BodyGuard::liftIntoRoom(const Mat3& R, const Vec3& x, const Vec3& v, const Vec3& w,
                             const Vec3& up, Real radius, std::span<const std::uint32_t> moved,
                             std::span<Vec3> positions, std::span<Vec3> velocities,
                             const Obstacles& obstacles) const {
  // Room: no other particle nearer than kRoomSpacing radii (at rest they
  // sit two radii apart). The particles that can be in the way are those
  // of the columns over and under the body: within its reach of the line
  // along up through its origin, and the room's spacing more.
  constexpr Real kRoomSpacing = Real(1.8);
  const Real gap = kRoomSpacing * radius;
  const Real column = m_reach + 2 * gap;
  const auto sideways = [&](const Vec3& p) {
    const Vec3 arm = p - x;
    return (arm - arm.dot(up) * up).norm();
  };
  // Points by cells of the spacing: a query sees every point within it.
  struct Points {
    detail::PointHashGrid grid;
    std::vector<Vec3> at;
    explicit Points(Real cell) : grid(double(cell)) {}
    void add(const Vec3& p) {
      grid.insert(p.cast<double>(), std::uint32_t(at.size()));
      at.push_back(p);
    }
    // Whether a point lies nearer p than `within` (≤ the cell).
    [[nodiscard]] bool near(const Vec3& p, Real within) const {
      return !grid.forEachNear(p.cast<double>(), [&](std::uint32_t id) {
        return !((at[id] - p).squaredNorm() < within * within);
      });
    }
  };
  std::vector<char> lifting(positions.size(), 0);
  for (const std::uint32_t i : moved) lifting[i] = 1;
  Points water(gap), solid(gap);  // the columns' particles, and the other boundaries' samples there
  Real top = std::numeric_limits<Real>::lowest();  // along up, of the columns' water
  for (std::size_t j = 0; j < positions.size(); ++j) {
    if (lifting[j] || !(sideways(positions[j]) <= column)) continue;
    water.add(positions[j]);
    top = std::max(top, positions[j].dot(up));
  }
  for (const std::span<const Vec3> samples : obstacles)
    for (const Vec3& b : samples)
      if (sideways(b) <= column) solid.add(b);
  const auto roomAt = [&](const Vec3& p) {
    // A radius clear of the body along up too: water rests there, its
    // samples a radius inside the surface (shape_sampling.h).
    if (inside(R.transpose() * (p - x)) || inside(R.transpose() * (p - radius * up - x)))
      return false;
    return !water.near(p, gap) && !solid.near(p, gap);
  };
  // Each particle, in turn, up its column to the first room, half a radius
  // at a time; above the columns' highest water there is always room. Each
  // one placed takes its room from those after it. A column that meets
  // another boundary's samples (a lid, a body over this one; a layer of
  // samples 2r apart passes within √2 r of any line through it) is shut:
  // the particle stays where it was put out of the body, never through a
  // wall.
  const Real stride = Real(0.5) * radius;
  const Real shut = Real(1.5) * radius;
  for (const std::uint32_t i : moved) {
    Vec3 p = positions[i];
    const Real climb = std::max(Real(0), top - p.dot(up)) + 2 * gap;
    const int strides = int(std::min(Real(1e6), std::ceil(climb / stride)));
    bool open = true;
    for (int k = 0; k < strides && !roomAt(p); ++k) {
      p += stride * up;
      if (solid.near(p, shut)) {
        open = false;
        break;
      }
    }
    if (!open) p = positions[i];
    positions[i] = p;
    velocities[i] = v + w.cross(p - x);
    water.add(p);
    top = std::max(top, p.dot(up));
  }
}

}  // namespace flotsam::coupling
