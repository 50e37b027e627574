// The triangle hierarchy (mesh_bvh.h) and the public MeshQuery over it.
#include <flotsam/coupling/mesh_query.h>

#include "mesh_bvh.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

namespace flotsam::coupling {

namespace detail {

namespace {

constexpr std::uint32_t kLeafSize = 4;

bool lexLess(const Vec3d& a, const Vec3d& b) {
  return std::tie(a.x(), a.y(), a.z()) < std::tie(b.x(), b.y(), b.z());
}

// Closest point of triangle abc to p and the feature it lies on (Ericson,
// "Real-Time Collision Detection", 2005, section 5.1.5). The triangle has a
// non-zero area (zero-area ones never enter the hierarchy).
ClosestHit closestOnTriangle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  ClosestHit h;
  const Vec3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    h.point = a;
    h.feature = Feature::Vertex0;
  } else {
    const Vec3d bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    const Vec3d cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    const double vc = d1 * d4 - d3 * d2;
    const double vb = d5 * d2 - d1 * d6;
    const double va = d3 * d6 - d5 * d4;
    if (d3 >= 0 && d4 <= d3) {
      h.point = b;
      h.feature = Feature::Vertex1;
    } else if (vc <= 0 && d1 >= 0 && d3 <= 0) {
      h.point = a + (d1 / (d1 - d3)) * ab;
      h.feature = Feature::Edge0;
    } else if (d6 >= 0 && d5 <= d6) {
      h.point = c;
      h.feature = Feature::Vertex2;
    } else if (vb <= 0 && d2 >= 0 && d6 <= 0) {
      h.point = a + (d2 / (d2 - d6)) * ac;
      h.feature = Feature::Edge2;
    } else if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
      h.point = b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
      h.feature = Feature::Edge1;
    } else {
      const double denom = 1 / (va + vb + vc);
      h.point = a + ab * (vb * denom) + ac * (vc * denom);
      h.feature = Feature::Face;
    }
  }
  h.distance2 = (p - h.point).squaredNorm();
  return h;
}

// Slab test: the ray's parameter interval inside the box, clipped to
// [tMin, tMax]; false if empty.
bool rayBox(const Eigen::AlignedBox3d& box, const Vec3d& o, const Vec3d& invDir, double tMin,
            double tMax) {
  for (int i = 0; i < 3; ++i) {
    double t0 = (box.min()[i] - o[i]) * invDir[i];
    double t1 = (box.max()[i] - o[i]) * invDir[i];
    if (t0 > t1) std::swap(t0, t1);
    // NaN from 0·∞ (ray in the slab's plane) keeps the old bounds.
    if (t0 > tMin) tMin = t0;
    if (t1 < tMax) tMax = t1;
    if (tMin > tMax) return false;
  }
  return true;
}

struct RayHit {
  bool hit = false;
  bool ambiguous = false;
  double t = 0;
};

// Möller and Trumbore 1997, either side. `eps` (barycentric) marks hits
// that pass so close to an edge or corner that a neighbour may claim them
// too, or miss them both.
RayHit rayTriangle(const Vec3d& o, const Vec3d& d, const Vec3d& a, const Vec3d& b, const Vec3d& c,
                   double eps) {
  RayHit r;
  const Vec3d e1 = b - a, e2 = c - a;
  const Vec3d pvec = d.cross(e2);
  const double det = e1.dot(pvec);
  const double scale = e1.norm() * e2.norm();
  if (!(std::abs(det) > 1e-12 * scale)) {
    // Parallel to the plane (or nearly): a ray in the plane grazes it.
    const double dist = std::abs((o - a).dot(e1.cross(e2))) / std::max(scale, 1e-300);
    r.ambiguous = dist < eps * std::sqrt(scale);
    return r;
  }
  const double inv = 1 / det;
  const Vec3d tvec = o - a;
  const double u = tvec.dot(pvec) * inv;
  if (u < -eps || u > 1 + eps) return r;
  const Vec3d qvec = tvec.cross(e1);
  const double v = d.dot(qvec) * inv;
  if (v < -eps || u + v > 1 + eps) return r;
  r.t = e2.dot(qvec) * inv;
  r.hit = u >= 0 && v >= 0 && u + v <= 1;
  r.ambiguous = u < eps || v < eps || 1 - u - v < eps;
  return r;
}

}  // namespace

MeshBvh::MeshBvh(const TriangleMesh& mesh) {
  // Canonical vertices (one per distinct position) and triangles (corners
  // rotated to start at the smallest position, orientation kept).
  struct Tri {
    std::array<Vec3d, 3> p;
  };
  std::vector<Tri> tris;
  tris.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    if (t[0] >= mesh.vertices.size() || t[1] >= mesh.vertices.size() ||
        t[2] >= mesh.vertices.size())
      continue;
    Tri tri{{mesh.vertices[t[0]].cast<double>(), mesh.vertices[t[1]].cast<double>(),
             mesh.vertices[t[2]].cast<double>()}};
    if (!((tri.p[1] - tri.p[0]).cross(tri.p[2] - tri.p[0]).squaredNorm() > 0) ||
        !tri.p[0].allFinite() || !tri.p[1].allFinite() || !tri.p[2].allFinite())
      continue;  // zero area: no normal, and its edges belong to neighbours
    int first = 0;
    for (int k = 1; k < 3; ++k)
      if (lexLess(tri.p[std::size_t(k)], tri.p[std::size_t(first)])) first = k;
    std::rotate(tri.p.begin(), tri.p.begin() + first, tri.p.end());
    tris.push_back(tri);
  }
  std::sort(tris.begin(), tris.end(), [](const Tri& x, const Tri& y) {
    for (std::size_t k = 0; k < 3; ++k) {
      if (lexLess(x.p[k], y.p[k])) return true;
      if (lexLess(y.p[k], x.p[k])) return false;
    }
    return false;
  });

  // The hierarchy: sort a permutation, then lay the triangles out in it.
  std::vector<Vec3d> centroids(tris.size());
  for (std::size_t i = 0; i < tris.size(); ++i)
    centroids[i] = (tris[i].p[0] + tris[i].p[1] + tris[i].p[2]) / 3;
  std::vector<std::uint32_t> order(tris.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = std::uint32_t(i);
  m_tris.resize(tris.size());  // build() reads m_tris' size only through `order`
  {
    struct Range {
      std::uint32_t begin, end, node;
    };
    // Iterative build: the boxes need the triangles, filled in below.
    m_nodes.reserve(2 * tris.size() / kLeafSize + 2);
    std::vector<Range> todo;
    if (!tris.empty()) {
      m_nodes.push_back({});
      todo.push_back({0, std::uint32_t(tris.size()), 0});
    }
    while (!todo.empty()) {
      const Range r = todo.back();
      todo.pop_back();
      Eigen::AlignedBox3d cbox;
      for (std::uint32_t i = r.begin; i < r.end; ++i) cbox.extend(centroids[order[i]]);
      if (r.end - r.begin <= kLeafSize) {
        m_nodes[r.node].first = r.begin;
        m_nodes[r.node].count = r.end - r.begin;
        continue;
      }
      int axis = 0;
      cbox.sizes().maxCoeff(&axis);
      const std::uint32_t mid = (r.begin + r.end) / 2;
      std::nth_element(order.begin() + r.begin, order.begin() + mid, order.begin() + r.end,
                       [&](std::uint32_t a, std::uint32_t b) {
                         if (centroids[a][axis] != centroids[b][axis])
                           return centroids[a][axis] < centroids[b][axis];
                         return a < b;
                       });
      const std::uint32_t left = std::uint32_t(m_nodes.size());
      m_nodes.push_back({});
      const std::uint32_t right = std::uint32_t(m_nodes.size());
      m_nodes.push_back({});
      m_nodes[r.node].first = left;  // inner: children at `first`, `first + 1`
      m_nodes[r.node].count = 0;
      todo.push_back({mid, r.end, right});
      todo.push_back({r.begin, mid, left});
    }
  }

  // Vertices in order of first use along the final triangle order.
  std::map<std::tuple<double, double, double>, std::uint32_t> index;
  for (std::size_t i = 0; i < order.size(); ++i) {
    const Tri& tri = tris[order[i]];
    for (std::size_t k = 0; k < 3; ++k) {
      const Vec3d& p = tri.p[k];
      const auto [it, inserted] =
          index.try_emplace({p.x(), p.y(), p.z()}, std::uint32_t(m_verts.size()));
      if (inserted) m_verts.push_back(p);
      m_tris[i][k] = it->second;
    }
  }
  for (const Vec3d& v : m_verts) m_bounds.extend(v);

  // Node boxes, children before parents (children have larger indices).
  for (std::size_t n = m_nodes.size(); n-- > 0;) {
    Node& node = m_nodes[n];
    node.box.setEmpty();
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i)
        for (const std::uint32_t v : m_tris[i]) node.box.extend(m_verts[v]);
    } else {
      node.box.extend(m_nodes[node.first].box);
      node.box.extend(m_nodes[node.first + 1].box);
    }
  }

  // Normals: faces, angle-weighted vertices, and edges as the sum of the
  // faces that share them (matched through a sorted list of edge uses).
  const std::size_t nt = m_tris.size();
  m_faceNormal.resize(nt);
  m_vertexNormal.assign(m_verts.size(), Vec3d::Zero());
  m_vertexTris.assign(m_verts.size(), {});
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& tri = m_tris[t];
    const Vec3d& a = m_verts[tri[0]];
    const Vec3d& b = m_verts[tri[1]];
    const Vec3d& c = m_verts[tri[2]];
    m_faceNormal[t] = (b - a).cross(c - a).normalized();
    for (std::size_t k = 0; k < 3; ++k) {
      const Vec3d& p = m_verts[tri[k]];
      const Vec3d e1 = (m_verts[tri[(k + 1) % 3]] - p).normalized();
      const Vec3d e2 = (m_verts[tri[(k + 2) % 3]] - p).normalized();
      const double angle = std::acos(std::clamp(e1.dot(e2), -1.0, 1.0));
      m_vertexNormal[tri[k]] += angle * m_faceNormal[t];
      m_vertexTris[tri[k]].push_back(std::uint32_t(t));
    }
  }
  struct Use {
    std::uint32_t lo, hi, tri, edge;
  };
  std::vector<Use> uses;
  uses.reserve(3 * nt);
  for (std::size_t t = 0; t < nt; ++t)
    for (std::uint32_t k = 0; k < 3; ++k) {
      const std::uint32_t a = m_tris[t][k], b = m_tris[t][(k + 1) % 3];
      uses.push_back({std::min(a, b), std::max(a, b), std::uint32_t(t), k});
    }
  std::sort(uses.begin(), uses.end(), [](const Use& x, const Use& y) {
    return std::tie(x.lo, x.hi, x.tri, x.edge) < std::tie(y.lo, y.hi, y.tri, y.edge);
  });
  m_edgeNormal.assign(nt, {Vec3d::Zero(), Vec3d::Zero(), Vec3d::Zero()});
  for (std::size_t i = 0; i < uses.size();) {
    std::size_t j = i;
    Vec3d sum = Vec3d::Zero();
    while (j < uses.size() && uses[j].lo == uses[i].lo && uses[j].hi == uses[i].hi)
      sum += m_faceNormal[uses[j++].tri];
    for (std::size_t k = i; k < j; ++k) m_edgeNormal[uses[k].tri][uses[k].edge] = sum;
    i = j;
  }
}

ClosestHit MeshBvh::closest(const Vec3d& p) const {
  ClosestHit best;
  if (m_nodes.empty()) {
    best.point = p;
    return best;
  }
  std::uint32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = m_nodes[stack[--top]];
    if (node.box.squaredExteriorDistance(p) >= best.distance2) continue;
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        const auto& t = m_tris[i];
        ClosestHit h = closestOnTriangle(p, m_verts[t[0]], m_verts[t[1]], m_verts[t[2]]);
        if (h.distance2 < best.distance2) {
          h.triangle = i;
          best = h;
        }
      }
      continue;
    }
    const std::uint32_t a = node.first, b = node.first + 1;
    const double da = m_nodes[a].box.squaredExteriorDistance(p);
    const double db = m_nodes[b].box.squaredExteriorDistance(p);
    // Nearer child on top of the stack: it usually shrinks the bound first.
    if (da <= db) {
      if (db < best.distance2) stack[top++] = b;
      if (da < best.distance2) stack[top++] = a;
    } else {
      if (da < best.distance2) stack[top++] = a;
      if (db < best.distance2) stack[top++] = b;
    }
  }
  return best;
}

Vec3d MeshBvh::pseudonormal(const ClosestHit& hit) const {
  const auto& t = m_tris[hit.triangle];
  switch (hit.feature) {
    case Feature::Face:
      return m_faceNormal[hit.triangle];
    case Feature::Edge0:
      return m_edgeNormal[hit.triangle][0];
    case Feature::Edge1:
      return m_edgeNormal[hit.triangle][1];
    case Feature::Edge2:
      return m_edgeNormal[hit.triangle][2];
    case Feature::Vertex0:
      return m_vertexNormal[t[0]];
    case Feature::Vertex1:
      return m_vertexNormal[t[1]];
    case Feature::Vertex2:
      return m_vertexNormal[t[2]];
  }
  return m_faceNormal[hit.triangle];
}

double MeshBvh::signedDistance(const Vec3d& p) const {
  const ClosestHit h = closest(p);
  if (m_nodes.empty()) return std::numeric_limits<double>::infinity();
  const double d = std::sqrt(h.distance2);
  return (p - h.point).dot(pseudonormal(h)) < 0 ? -d : d;
}

double MeshBvh::castRay(const Vec3d& origin, const Vec3d& dir, double tMin, double tMax) const {
  double best = std::numeric_limits<double>::infinity();
  if (m_nodes.empty()) return best;
  const Vec3d inv = dir.cwiseInverse();
  std::uint32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = m_nodes[stack[--top]];
    if (!rayBox(node.box, origin, inv, tMin, std::min(tMax, best))) continue;
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        const auto& t = m_tris[i];
        const RayHit h = rayTriangle(origin, dir, m_verts[t[0]], m_verts[t[1]], m_verts[t[2]], 0);
        if (h.hit && h.t > tMin && h.t <= tMax && h.t < best) best = h.t;
      }
      continue;
    }
    stack[top++] = node.first + 1;
    stack[top++] = node.first;
  }
  return best;
}

bool MeshBvh::crossings(const Vec3d& origin, const Vec3d& dir, int& count) const {
  count = 0;
  const Vec3d inv = dir.cwiseInverse();
  constexpr double kEdgeEps = 1e-9;
  std::uint32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = m_nodes[stack[--top]];
    if (!rayBox(node.box, origin, inv, 0, std::numeric_limits<double>::infinity())) continue;
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        const auto& t = m_tris[i];
        const RayHit h =
            rayTriangle(origin, dir, m_verts[t[0]], m_verts[t[1]], m_verts[t[2]], kEdgeEps);
        if (h.ambiguous) return false;
        if (h.hit && h.t > 0) ++count;
      }
      continue;
    }
    stack[top++] = node.first + 1;
    stack[top++] = node.first;
  }
  return true;
}

bool MeshBvh::contains(const Vec3d& p) const {
  if (m_nodes.empty() || !m_bounds.contains(p)) return false;
  // Unrelated, non-axis directions: a ray along an axis runs along the
  // edges of every axis-aligned face and abstains for no good reason.
  static const Vec3d kDirections[3] = {Vec3d(0.8726, 0.3718, 0.3166).normalized(),
                                       Vec3d(-0.2345, 0.9012, -0.3644).normalized(),
                                       Vec3d(0.1189, -0.4273, -0.8963).normalized()};
  int inside = 0, outside = 0;
  for (const Vec3d& d : kDirections) {
    int count = 0;
    if (!crossings(p, d, count)) continue;
    (count % 2 ? inside : outside) += 1;
  }
  if (inside != outside) return inside > outside;
  return signedDistance(p) < 0;
}

}  // namespace detail

MeshQuery::MeshQuery(const TriangleMesh& mesh) : m_bvh(std::make_unique<detail::MeshBvh>(mesh)) {}
MeshQuery::~MeshQuery() = default;
MeshQuery::MeshQuery(MeshQuery&&) noexcept = default;
MeshQuery& MeshQuery::operator=(MeshQuery&&) noexcept = default;

MeshQuery::Closest MeshQuery::closest(const Vec3& p) const {
  Closest out;
  const Eigen::Vector3d pd = p.cast<double>();
  if (m_bvh->triangleCount() == 0) {
    out.point = p;
    out.distance = std::numeric_limits<Real>::infinity();
    return out;
  }
  const detail::ClosestHit h = m_bvh->closest(pd);
  const Eigen::Vector3d n = m_bvh->pseudonormal(h);
  const double d = std::sqrt(h.distance2);
  out.point = h.point.cast<Real>();
  out.normal = n.normalized().cast<Real>();
  out.distance = Real((pd - h.point).dot(n) < 0 ? -d : d);
  return out;
}

Real MeshQuery::signedDistance(const Vec3& p) const {
  return Real(m_bvh->signedDistance(p.cast<double>()));
}

bool MeshQuery::contains(const Vec3& p) const { return m_bvh->contains(p.cast<double>()); }

std::optional<Real> MeshQuery::castRay(const Vec3& origin, const Vec3& direction,
                                       Real maxDistance) const {
  const Eigen::Vector3d d = direction.cast<double>();
  const double len = d.norm();
  if (!(len > 0) || !(maxDistance > 0)) return std::nullopt;
  const double t = m_bvh->castRay(origin.cast<double>(), d / len, 0, double(maxDistance));
  if (!std::isfinite(t)) return std::nullopt;
  return Real(t);
}

Aabb MeshQuery::bounds() const {
  if (m_bvh->vertices().empty()) return {};
  return {m_bvh->bounds().min().cast<Real>(), m_bvh->bounds().max().cast<Real>()};
}

std::size_t MeshQuery::triangleCount() const { return m_bvh->triangleCount(); }

}  // namespace flotsam::coupling
