// Boundary samples of triangle meshes (mesh_sampling.h): surface points at a
// covering density, thinned, then grown into two layers inside a closed mesh
// by projection onto the sets at depth r and 2r.
#include <flotsam/coupling/mesh_sampling.h>

#include "mesh_bvh.h"
#include "point_hash_grid.h"

#include <Eigen/SVD>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <sstream>
#include <tuple>

namespace flotsam::coupling {

namespace {

using detail::MeshBvh;
using detail::Vec3d;

// In particle radii: the layers' depths, the spacing along an arc or a sharp
// edge, and the surface coverage (the largest hole of a square grid of
// spacing 2r, as sampleShape and the container walls have).
constexpr double kFirstDepth = 1;
constexpr double kSecondDepth = 2;
constexpr double kSpacing = 2;
// Lattice step (in r) on triangles whose 2r lattice would cover the surface
// within less than kDenseBelow · √2 r (see surfacePoints): below that a
// lattice of r/2, thinned, leaves fewer points than the lattice itself.
constexpr double kDenseStep = 0.5;
constexpr double kDenseBelow = 0.75;
// First pass of the thinning: points at least this far apart (in r).
constexpr double kSparseRadius = 1.6;
constexpr double kCoverage = std::numbers::sqrt2;
// Relative slack on divisions: 0.1 m in float is 0.1000000015, and
// 0.2 / 0.02 must still make 10 divisions, not 11.
constexpr double kDivisionSlack = 1e-5;
// Samples closer than this (in r) are one sample: projections that converge
// on the same inner edge or corner from two faces meet to rounding.
constexpr double kMergeRadius = 2e-3;

int divisions(double ratio) { return std::max(1, int(std::ceil(ratio * (1 - kDivisionSlack)))); }

// Largest distance from a point of triangle abc to its nearest corner: the
// circumradius when no angle is obtuse; otherwise the farther of the points
// on the longest side that are as far from its ends as from the opposite
// corner (where the Voronoi edges leave the triangle).
double coverageRadius(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  std::array<Vec3d, 3> p = {a, b, c};
  // Put the longest side opposite corner 2.
  const double l01 = (p[0] - p[1]).squaredNorm(), l12 = (p[1] - p[2]).squaredNorm(),
               l20 = (p[2] - p[0]).squaredNorm();
  if (l12 >= l01 && l12 >= l20)
    std::rotate(p.begin(), p.begin() + 1, p.end());  // side 12 → 01
  else if (l20 >= l01 && l20 >= l12)
    std::rotate(p.begin(), p.begin() + 2, p.end());  // side 20 → 01
  const Vec3d ab = p[1] - p[0], ac = p[2] - p[0], bc = p[2] - p[1];
  const double area2 = ab.cross(ac).norm();  // twice the area
  if (!(area2 > 0)) return 0.5 * std::sqrt(ab.squaredNorm());
  if (ab.squaredNorm() <= ac.squaredNorm() + bc.squaredNorm())
    return std::sqrt(ab.squaredNorm() * ac.squaredNorm() * bc.squaredNorm()) / (2 * area2);
  const Vec3d u = ab.normalized();
  const double s1 = ac.squaredNorm() / (2 * ac.dot(u));
  const double s2 = bc.squaredNorm() / (2 * bc.dot(-u));
  return std::max(s1, s2);
}

// A point on the surface, what it lies on, and how far the nearest other
// generated point may be from a surface point it stands for.
struct SurfacePoint {
  Vec3d p;
  double coverage;
  enum class Kind : std::uint8_t { Vertex, Edge, Face } kind;
  std::uint32_t a, b;  // vertex; edge's vertices; triangle
};

std::uint64_t mixBits(std::uint64_t v) {
  v += 0x9e3779b97f4a7c15ull;
  v = (v ^ (v >> 30)) * 0xbf58476d1ce4e5b9ull;
  v = (v ^ (v >> 27)) * 0x94d049bb133111ebull;
  return v ^ (v >> 31);
}

std::uint64_t positionHash(const Vec3d& p) {
  std::uint64_t h = 0;
  for (int i = 0; i < 3; ++i) {
    double c = p[i];
    if (c == 0) c = 0;  // −0 and +0 alike
    std::uint64_t bits;
    std::memcpy(&bits, &c, sizeof bits);
    h = mixBits(h ^ bits);
  }
  return h;
}

class Sampler {
 public:
  Sampler(const MeshBvh& bvh, double r) : m_bvh(bvh), m_r(r) {}

  std::vector<SurfacePoint> surfacePoints() const;
  // Keeps a subset that still covers the surface within √2 r (see below).
  std::vector<SurfacePoint> thin(const std::vector<SurfacePoint>& points) const;
  // Inward start directions (outward normals, negated when used) of a
  // surface point for a layer at depth d.
  std::vector<Vec3d> directions(const SurfacePoint& s, double d) const;
  enum class Placed { Exact, Collapsed, Dropped };
  Placed place(const Vec3d& p, const Vec3d& n, double d, Vec3d& out) const;

 private:
  std::vector<std::uint32_t> sharedBy(std::uint32_t a, std::uint32_t b) const;
  void addEdgeArc(std::vector<Vec3d>& out, std::uint32_t t1, std::uint32_t t2, std::uint32_t a,
                  std::uint32_t b, double d) const;

  const MeshBvh& m_bvh;
  double m_r;
};

// Triangles with both a and b as corners, in canonical order.
std::vector<std::uint32_t> Sampler::sharedBy(std::uint32_t a, std::uint32_t b) const {
  std::vector<std::uint32_t> out;
  for (const std::uint32_t t : m_bvh.trianglesOf(a)) {
    const auto& tri = m_bvh.triangles()[t];
    if (tri[0] == b || tri[1] == b || tri[2] == b) out.push_back(t);
  }
  return out;
}

// Surface points. A triangle's lattice starts at its largest angle and steps
// along its two legs at most 2r apart (k1 and k2 divisions): on a rectangle
// split in two, both halves start at a right angle and lay down the same
// square grid of spacing ≤ 2r as the box primitive, where one division
// count for both legs (a barycentric lattice) would crowd the shorter side.
// Each lattice cell is a parallelogram of sides ≤ 2r, covered within √2 r
// (its halves are isosceles-like with the apex angle ≤ 90°: circumradius
// s / (2 cos(φ/2)) ≤ √2 r). Every edge gets points ≤ 2r apart, which
// covers the cells that the far side cuts, except the diagonal of a
// rectangle (or parallelogram) split in two, where the two lattices are one
// grid and already cover it.
std::vector<SurfacePoint> Sampler::surfacePoints() const {
  const auto& verts = m_bvh.vertices();
  const auto& tris = m_bvh.triangles();
  const double step = kSpacing * m_r;
  struct Lattice {
    int origin = 0;  // corner the legs start from
    int k1 = 1, k2 = 1;
    double step = 0;  // m
    double cover = 0;
  };
  std::vector<Lattice> lat(tris.size());
  for (std::size_t t = 0; t < tris.size(); ++t) {
    Lattice& L = lat[t];
    L.step = step;
    double bestCos = 2;
    for (int c = 0; c < 3; ++c) {
      const Vec3d& o = verts[tris[t][std::size_t(c)]];
      const Vec3d u = (verts[tris[t][std::size_t((c + 1) % 3)]] - o).normalized();
      const Vec3d w = (verts[tris[t][std::size_t((c + 2) % 3)]] - o).normalized();
      if (u.dot(w) < bestCos - 1e-12) bestCos = u.dot(w), L.origin = c;
    }
    const Vec3d& o = verts[tris[t][std::size_t(L.origin)]];
    const Vec3d e1 = verts[tris[t][std::size_t((L.origin + 1) % 3)]] - o;
    const Vec3d e2 = verts[tris[t][std::size_t((L.origin + 2) % 3)]] - o;
    // A cell's coverage: the better of its two splits into triangles, an
    // upper bound on the true radius. A triangle smaller than its cell is
    // covered by its corners.
    const auto cellCover = [&](int k1, int k2) {
      const Vec3d s1 = e1 / k1, s2 = e2 / k2, z = Vec3d::Zero();
      const double a = std::max(coverageRadius(z, s1, s2), coverageRadius(s1, s1 + s2, s2));
      const double b = std::max(coverageRadius(z, s1, s1 + s2), coverageRadius(z, s1 + s2, s2));
      return std::min({a, b, coverageRadius(o, o + e1, o + e2)});
    };
    L.k1 = divisions(e1.norm() / step);
    L.k2 = divisions(e2.norm() / step);
    L.cover = cellCover(L.k1, L.k2);
    if (L.cover < kDenseBelow * kCoverage * m_r) {
      // The 2r lattice is much finer than the surface needs (a triangle a
      // little over 2r, or one smaller than a cell), and the thinning can
      // only drop points closer than √2 r less its coverage. A lattice at
      // r/2 lets it thin to nearly √2 r: about half the points.
      L.step = kDenseStep * m_r;
      L.k1 = divisions(e1.norm() / L.step);
      L.k2 = divisions(e2.norm() / L.step);
      L.cover = cellCover(L.k1, L.k2);
    }
  }
  std::vector<SurfacePoint> out;
  // Corners.
  for (std::uint32_t v = 0; v < verts.size(); ++v) {
    double c = 0;
    for (const std::uint32_t t : m_bvh.trianglesOf(v)) c = std::max(c, lat[t].cover);
    out.push_back({verts[v], c, SurfacePoint::Kind::Vertex, v, 0});
  }
  // Edges, each once, from its lower-indexed end.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  edges.reserve(3 * tris.size());
  for (const auto& tri : tris)
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = tri[std::size_t(e)], b = tri[std::size_t((e + 1) % 3)];
      edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  for (auto [a, b] : edges) {
    const std::vector<std::uint32_t> shared = sharedBy(a, b);
    double c = 0, edgeStep = step;
    for (const std::uint32_t t : shared) {
      c = std::max(c, lat[t].cover);
      edgeStep = std::min(edgeStep, lat[t].step);
    }
    const Vec3d& pa = verts[a];
    const Vec3d& pb = verts[b];
    if (shared.size() == 2) {
      // A flat edge across which the two lattices are one grid: both
      // triangles have it as their far side and their origins complete a
      // parallelogram (a rectangle split in two). Their lattice points on it
      // coincide and cover it; points of its own would only crowd it.
      const std::uint32_t i1 = tris[shared[0]][std::size_t(lat[shared[0]].origin)];
      const std::uint32_t i2 = tris[shared[1]][std::size_t(lat[shared[1]].origin)];
      const Vec3d& o1 = verts[i1];
      const Vec3d& o2 = verts[i2];
      const bool farSide = i1 != a && i1 != b && i2 != a && i2 != b;
      const bool oneGrid = farSide && (o1 + o2 - pa - pb).norm() <= 1e-9 * (pb - pa).norm() &&
                           m_bvh.faceNormal(shared[0]).dot(m_bvh.faceNormal(shared[1])) > 1 - 1e-12;
      if (oneGrid) continue;
    }
    const int ke = divisions((pb - pa).norm() / edgeStep);
    for (int i = 1; i < ke; ++i)
      out.push_back({pa + (pb - pa) * (double(i) / ke), c, SurfacePoint::Kind::Edge, a, b});
  }
  // Lattice points o + (i/k1) e1 + (j/k2) e2 off the legs (i, j ≥ 1) and
  // not past the far side (i k2 + j k1 ≤ k1 k2, exactly in integers; points
  // on it are kept: the neighbour across a flat edge lays the same ones).
  for (std::uint32_t t = 0; t < tris.size(); ++t) {
    const Lattice& L = lat[t];
    const Vec3d& o = verts[tris[t][std::size_t(L.origin)]];
    const Vec3d e1 = verts[tris[t][std::size_t((L.origin + 1) % 3)]] - o;
    const Vec3d e2 = verts[tris[t][std::size_t((L.origin + 2) % 3)]] - o;
    for (int i = 1; i < L.k1; ++i)
      for (int j = 1; std::int64_t(i) * L.k2 + std::int64_t(j) * L.k1 <= std::int64_t(L.k1) * L.k2;
           ++j)
        out.push_back({o + e1 * (double(i) / L.k1) + e2 * (double(j) / L.k2), L.cover,
                       SurfacePoint::Kind::Face, t, 0});
  }
  return out;
}

// Greedy thinning with a radius per point, δ = √2 r − coverage: a surface
// point x is within `coverage` of some generated point s; if s is dropped, a
// kept point lies within δ of s, so x is within √2 r of it either way. On a
// 2r lattice the coverage is about √2 r and nothing goes; of a dense
// lattice most points go. Two passes: the first keeps only points at least
// 1.6 r (or δ) from those kept before, a sparse, even spread; the second
// adds, at δ, what the guarantee still needs. One pass at δ alone leaves
// about 12% more points on a fine sphere. Visiting order: small radii first
// (the lattices stay whole), then a hash of the position, which is random
// sequential adsorption in effect and leaves fewer points than a sweep
// would (about 0.55 of the densest packing instead of up to 0.9).
std::vector<SurfacePoint> Sampler::thin(const std::vector<SurfacePoint>& points) const {
  const double kappa = kCoverage * m_r;
  const double minRadius = kMergeRadius * m_r;
  std::vector<double> radius(points.size());
  double largest = minRadius;
  for (std::size_t i = 0; i < points.size(); ++i) {
    radius[i] = std::max(kappa - points[i].coverage, minRadius);
    largest = std::max(largest, radius[i]);
  }
  std::vector<std::uint64_t> hash(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) hash[i] = positionHash(points[i].p);
  std::vector<std::uint32_t> order(points.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = std::uint32_t(i);
  std::sort(order.begin(), order.end(), [&](std::uint32_t x, std::uint32_t y) {
    if (radius[x] != radius[y]) return radius[x] < radius[y];
    if (hash[x] != hash[y]) return hash[x] < hash[y];
    const Vec3d& a = points[x].p;
    const Vec3d& b = points[y].p;
    return std::tie(a.x(), a.y(), a.z()) < std::tie(b.x(), b.y(), b.z());
  });
  const double sparse = kSparseRadius * m_r;
  detail::PointHashGrid grid(std::max(largest, sparse));
  std::vector<char> keep(points.size(), 0);
  for (const int pass : {0, 1}) {
    for (const std::uint32_t i : order) {
      if (keep[i]) continue;
      const double rad = pass == 0 ? std::max(radius[i], sparse) : radius[i];
      const double r2 = rad * rad;
      const bool free = grid.forEachNear(points[i].p, [&](std::uint32_t j) {
        return (points[j].p - points[i].p).squaredNorm() >= r2;
      });
      if (!free) continue;
      keep[i] = 1;
      grid.insert(points[i].p, i);
    }
  }
  std::vector<SurfacePoint> out;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (keep[i]) out.push_back(points[i]);
  return out;
}

// Directions across a concave edge between faces t1 and t2 (sharing a, b):
// the offset there is a circular arc of radius d, sampled at ≤ 2r.
void Sampler::addEdgeArc(std::vector<Vec3d>& out, std::uint32_t t1, std::uint32_t t2,
                         std::uint32_t a, std::uint32_t b, double d) const {
  const auto& tri2 = m_bvh.triangles()[t2];
  std::uint32_t opposite = tri2[0];
  for (const std::uint32_t v : tri2)
    if (v != a && v != b) opposite = v;
  const Vec3d& n1 = m_bvh.faceNormal(t1);
  const Vec3d& n2 = m_bvh.faceNormal(t2);
  const Vec3d toOpposite = m_bvh.vertices()[opposite] - m_bvh.vertices()[a];
  if (!(n1.dot(toOpposite) > 1e-9 * toOpposite.norm())) return;  // convex or flat
  const double phi = std::acos(std::clamp(n1.dot(n2), -1.0, 1.0));
  if (phi > std::numbers::pi - 1e-3) return;  // folded flat onto itself
  const int segments = divisions(d * phi / (kSpacing * m_r));
  for (int j = 1; j < segments; ++j) {
    const double s = double(j) / segments;
    // Slerp from n1 to n2.
    const Vec3d m = (std::sin((1 - s) * phi) * n1 + std::sin(s * phi) * n2) / std::sin(phi);
    out.push_back(m.normalized());
  }
}

std::vector<Vec3d> Sampler::directions(const SurfacePoint& s, double d) const {
  std::vector<Vec3d> first;  // tried first: the pseudonormal
  std::vector<Vec3d> rest;
  switch (s.kind) {
    case SurfacePoint::Kind::Face:
      return {m_bvh.faceNormal(s.a)};
    case SurfacePoint::Kind::Edge: {
      const std::vector<std::uint32_t> shared = sharedBy(s.a, s.b);
      Vec3d sum = Vec3d::Zero();
      for (const std::uint32_t t : shared) {
        sum += m_bvh.faceNormal(t);
        rest.push_back(m_bvh.faceNormal(t));
      }
      if (sum.squaredNorm() > 1e-24) first.push_back(sum.normalized());
      if (shared.size() == 2) addEdgeArc(rest, shared[0], shared[1], s.a, s.b, d);
      break;
    }
    case SurfacePoint::Kind::Vertex: {
      const Vec3d pn = m_bvh.vertexNormal(s.a);
      if (pn.squaredNorm() > 1e-24) first.push_back(pn.normalized());
      for (const std::uint32_t t : m_bvh.trianglesOf(s.a)) {
        rest.push_back(m_bvh.faceNormal(t));
        const auto& tri = m_bvh.triangles()[t];
        for (const std::uint32_t other : tri) {
          if (other == s.a) continue;
          const std::vector<std::uint32_t> shared = sharedBy(s.a, other);
          if (shared.size() == 2 && shared[0] == t)
            addEdgeArc(rest, shared[0], shared[1], s.a, other, d);
        }
      }
      break;
    }
  }
  std::sort(rest.begin(), rest.end(), [](const Vec3d& x, const Vec3d& y) {
    return std::tie(x.x(), x.y(), x.z()) < std::tie(y.x(), y.y(), y.z());
  });
  first.insert(first.end(), rest.begin(), rest.end());
  // Directions closer than this angle start within r/2 of each other at
  // depth d and end up as one sample: keep the first of them.
  const double minCos = std::cos(std::min(0.5 * m_r / d, 1.0));
  std::vector<Vec3d> out;
  for (const Vec3d& m : first) {
    bool near = false;
    for (const Vec3d& k : out) near = near || k.dot(m) > minCos;
    if (!near) out.push_back(m);
  }
  return out;
}

// Moves p − d·n onto the set at distance d inside the mesh: repeatedly the
// closest surface point q, then q + d·(inward unit direction at q), a
// Newton step on the distance. A point already on the set is a fixed point.
// Near a convex edge or corner the steps alternate between the faces, and
// between faces a few degrees apart (a finely faceted curve) that converges
// like alternating projections, by cos² of the angle per round: hopelessly
// slow. So every third step the point jumps to the least-squares solution
// of the planes of the last three steps (each step's g·x = g·q + d, g the
// inward direction): their common point, the inner offset's edge or corner,
// where the plain steps then settle at once. Where the solid is thinner than 2d
// the set does not exist and the planes contradict each other: the sample
// goes midway between p and the opposite side along −n.
Sampler::Placed Sampler::place(const Vec3d& p, const Vec3d& n, double d, Vec3d& out) const {
  constexpr int kMaxIterations = 24;
  constexpr int kSolveEvery = 3;
  const double tiny = 1e-9 * m_r;
  Vec3d c = p - d * n;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Vec3d b = Vec3d::Zero();
  for (int it = 0; it < kMaxIterations; ++it) {
    const detail::ClosestHit h = m_bvh.closest(c);
    const Vec3d away = c - h.point;
    const double u = std::sqrt(h.distance2);
    Vec3d inward;
    if (u < tiny)
      inward = -m_bvh.faceNormal(h.triangle);
    else
      inward = away.dot(m_bvh.pseudonormal(h)) > 0 ? Vec3d(-away / u) : Vec3d(away / u);
    Vec3d next = h.point + d * inward;
    const bool converged = (next - c).norm() <= 1e-7 * d;
    A += inward * inward.transpose();
    b += inward * (inward.dot(h.point) + d);
    if (!converged && it % kSolveEvery == kSolveEvery - 1) {
      // Minimum-norm correction from `next`: directions the planes do not
      // pin (along an edge) stay where the steps put them.
      const Eigen::JacobiSVD<Eigen::Matrix3d> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
      const Vec3d sv = svd.singularValues();
      const Vec3d rhs = svd.matrixU().transpose() * (b - A * next);
      Vec3d y = Vec3d::Zero();
      for (int k = 0; k < 3; ++k)
        if (sv[k] > 1e-6 * sv[0]) y[k] = rhs[k] / sv[k];
      next += svd.matrixV() * y;
      // Only the planes of the last few steps: one met on the way in may
      // not bound the offset where the point ends (a facet the offset has
      // swallowed), and would pull the solution off it for good.
      A.setZero();
      b.setZero();
    }
    c = next;
    if (converged) {
      out = c;
      return Placed::Exact;
    }
  }
  // Midway across, if the ray crossed the thin part roughly square: the
  // midpoint is then about t/2 from the surface. A ray that grazed a face
  // (from an edge or a corner along a neighbouring face) ends near the
  // surface, or outside; its neighbours' samples cover the spot instead.
  const double t = m_bvh.castRay(p, -n, 1e-6 * m_r, 2 * d);
  if (std::isfinite(t)) {
    out = p - 0.5 * t * n;
    if (m_bvh.signedDistance(out) < -0.25 * t) return Placed::Collapsed;
  }
  return Placed::Dropped;
}

// Drops points closer than kMergeRadius·r to an earlier one.
std::vector<Vec3> mergeClose(const std::vector<Vec3d>& points, double r) {
  const double radius = kMergeRadius * r;
  detail::PointHashGrid grid(radius);
  std::vector<Vec3d> kept;
  std::vector<Vec3> out;
  for (const Vec3d& p : points) {
    const bool free = grid.forEachNear(
        p, [&](std::uint32_t j) { return (kept[j] - p).squaredNorm() >= radius * radius; });
    if (!free) continue;
    grid.insert(p, std::uint32_t(kept.size()));
    kept.push_back(p);
    out.push_back(p.cast<Real>());
  }
  return out;
}

}  // namespace

std::optional<MeshSamples> sampleMesh(const TriangleMesh& mesh, const MeshSamplingDef& def,
                                      std::string* error) {
  std::ostringstream problems;
  const auto report = [&](const std::string& message) {
    if (problems.tellp() > 0) problems << "; ";
    problems << message;
  };
  const Real r = def.particleRadius;
  if (!std::isfinite(r) || !(r > 0)) {
    std::ostringstream m;
    m << "particle radius = " << r << ": must be finite and > 0 m";
    report(m.str());
  }
  if (mesh.triangles.empty()) report("the mesh has no triangles");
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    if (!mesh.vertices[i].allFinite()) {
      report("vertex " + std::to_string(i) + " is not finite");
      break;
    }
  // Closedness by position (an unwelded copy of a closed mesh is closed).
  TriangleMesh welded = mesh;
  weldVertices(welded, 0);
  const bool closed = checkClosed(welded).closed();
  bool inside = closed;
  if (def.layers == MeshSampleLayers::Inside) {
    if (!closed) {
      const MeshTopology topo = checkClosed(welded);
      std::ostringstream m;
      m << "two layers inside need a closed mesh; this one has " << topo.boundaryEdges
        << " boundary, " << topo.nonManifoldEdges << " non-manifold and " << topo.misorientedEdges
        << " misoriented edges";
      report(m.str());
    }
    inside = true;
  } else if (def.layers == MeshSampleLayers::OnSurface) {
    inside = false;
  }
  if (problems.tellp() > 0) {
    if (error) *error = problems.str();
    return std::nullopt;
  }

  const MeshBvh bvh(welded);
  if (bvh.triangleCount() == 0) {
    if (error) *error = "every triangle of the mesh has zero area";
    return std::nullopt;
  }
  const double rd = double(r);
  const Sampler sampler(bvh, rd);
  const std::vector<SurfacePoint> surface = sampler.thin(sampler.surfacePoints());

  MeshSamples out;
  out.inside = inside;
  out.surfacePoints = surface.size();
  std::vector<Vec3d> raw;
  if (!inside) {
    for (const SurfacePoint& s : surface) raw.push_back(s.p);
    out.points = mergeClose(raw, rd);
    return out;
  }
  raw.reserve(3 * surface.size());
  for (const double depth : {kFirstDepth, kSecondDepth}) {
    const double d = depth * rd;
    for (const SurfacePoint& s : surface)
      for (const Vec3d& n : sampler.directions(s, d)) {
        Vec3d placed;
        switch (sampler.place(s.p, n, d, placed)) {
          case Sampler::Placed::Exact:
            raw.push_back(placed);
            break;
          case Sampler::Placed::Collapsed:
            raw.push_back(placed);
            ++out.collapsed;
            break;
          case Sampler::Placed::Dropped:
            ++out.dropped;
            break;
        }
      }
  }
  out.points = mergeClose(raw, rd);
  return out;
}

}  // namespace flotsam::coupling
