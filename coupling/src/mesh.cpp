// Welding, bounds, the edge census, simple transforms and the icosphere.
#include <flotsam/coupling/mesh.h>

#include "point_hash_grid.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>

namespace flotsam::coupling {

std::size_t weldVertices(TriangleMesh& mesh, Real tolerance) {
  const std::size_t n = mesh.vertices.size();
  std::vector<std::uint32_t> remap(n);
  std::vector<Vec3> kept;
  kept.reserve(n);
  const double tol = std::max(0.0, double(tolerance));
  if (tol > 0) {
    detail::PointHashGrid grid(tol);
    const double tol2 = tol * tol;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p = mesh.vertices[i].cast<double>();
      // The earliest kept vertex within the tolerance, so the result does
      // not depend on the grid's bucket order.
      std::uint32_t best = std::numeric_limits<std::uint32_t>::max();
      grid.forEachNear(p, [&](std::uint32_t id) {
        if (id < best && (kept[id].cast<double>() - p).squaredNorm() <= tol2) best = id;
        return true;
      });
      if (best == std::numeric_limits<std::uint32_t>::max()) {
        best = std::uint32_t(kept.size());
        kept.push_back(mesh.vertices[i]);
        grid.insert(p, best);
      }
      remap[i] = best;
    }
  } else {
    std::map<std::tuple<Real, Real, Real>, std::uint32_t> exact;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3& v = mesh.vertices[i];
      const auto [it, inserted] =
          exact.try_emplace({v.x(), v.y(), v.z()}, std::uint32_t(kept.size()));
      if (inserted) kept.push_back(v);
      remap[i] = it->second;
    }
  }
  // Drop triangles with a repeated corner, then vertices nobody uses.
  std::vector<std::array<std::uint32_t, 3>> triangles;
  triangles.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    if (t[0] >= n || t[1] >= n || t[2] >= n) continue;
    const std::array<std::uint32_t, 3> w = {remap[t[0]], remap[t[1]], remap[t[2]]};
    if (w[0] == w[1] || w[1] == w[2] || w[2] == w[0]) continue;
    triangles.push_back(w);
  }
  constexpr std::uint32_t kUnused = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> compact(kept.size(), kUnused);
  std::vector<Vec3> vertices;
  vertices.reserve(kept.size());
  for (auto& t : triangles)
    for (std::uint32_t& v : t) {
      if (compact[v] == kUnused) {
        compact[v] = std::uint32_t(vertices.size());
        vertices.push_back(kept[v]);
      }
      v = compact[v];
    }
  mesh.vertices.swap(vertices);
  mesh.triangles.swap(triangles);
  return n - mesh.vertices.size();
}

Aabb bounds(const TriangleMesh& mesh) {
  if (mesh.vertices.empty()) return {};
  Aabb box{mesh.vertices[0], mesh.vertices[0]};
  for (const Vec3& v : mesh.vertices) {
    box.lo = box.lo.cwiseMin(v);
    box.hi = box.hi.cwiseMax(v);
  }
  return box;
}

MeshTopology checkClosed(const TriangleMesh& mesh) {
  MeshTopology topo;
  // Each directed edge as (low, high, runs low→high); sorting groups the
  // uses of one undirected edge together. A sort, not a hash map: 100k
  // triangles take a few milliseconds and the order is deterministic.
  struct Use {
    std::uint32_t lo, hi;
    bool forward;
  };
  std::vector<Use> uses;
  uses.reserve(3 * mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) {
      ++topo.degenerateTriangles;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[std::size_t(k)], b = t[std::size_t((k + 1) % 3)];
      uses.push_back({std::min(a, b), std::max(a, b), a < b});
    }
  }
  std::sort(uses.begin(), uses.end(),
            [](const Use& x, const Use& y) { return std::tie(x.lo, x.hi) < std::tie(y.lo, y.hi); });
  for (std::size_t i = 0; i < uses.size();) {
    std::size_t j = i;
    int forward = 0;
    while (j < uses.size() && uses[j].lo == uses[i].lo && uses[j].hi == uses[i].hi) {
      forward += uses[j].forward ? 1 : 0;
      ++j;
    }
    const std::size_t count = j - i;
    ++topo.edges;
    if (count == 1)
      ++topo.boundaryEdges;
    else if (count > 2)
      ++topo.nonManifoldEdges;
    else if (forward != 1)
      ++topo.misorientedEdges;
    i = j;
  }
  return topo;
}

TriangleMesh toPrincipalFrame(const TriangleMesh& mesh, const MassProperties& props) {
  TriangleMesh out = mesh;
  const Mat3 toLocal = props.principalAxes.transpose();
  for (Vec3& v : out.vertices) v = toLocal * (v - props.centreOfMass);
  return out;
}

TriangleMesh flipped(const TriangleMesh& mesh) {
  TriangleMesh out = mesh;
  for (auto& t : out.triangles) std::swap(t[1], t[2]);
  return out;
}

TriangleMesh icosphere(Real radius, int levels) {
  const double R = double(radius);
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<std::array<std::uint32_t, 3>> f = {
      {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    const auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = std::uint32_t(v.size() - 1);
    };
    std::vector<std::array<std::uint32_t, 3>> next;
    for (const auto& tri : f) {
      const std::uint32_t a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]),
                          c = midpoint(tri[2], tri[0]);
      next.insert(next.end(), {{tri[0], a, c}, {tri[1], b, a}, {tri[2], c, b}, {a, b, c}});
    }
    f.swap(next);
  }
  TriangleMesh m;
  for (const auto& p : v) m.vertices.push_back((R * p).cast<Real>());
  m.triangles = f;
  return m;
}

}  // namespace flotsam::coupling
