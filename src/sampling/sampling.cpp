#include <flotsam/sampling.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

namespace flotsam {

BoxFace topFace(const Vec3& gravity) {
  if (gravity.squaredNorm() == 0) return kFaceYMax;
  int axis = 0;
  gravity.cwiseAbs().maxCoeff(&axis);
  const bool down = gravity[axis] < 0;  // gravity pulls towards −axis: the lid is at max
  static constexpr BoxFace kMax[3] = {kFaceXMax, kFaceYMax, kFaceZMax};
  static constexpr BoxFace kMin[3] = {kFaceXMin, kFaceYMin, kFaceZMin};
  return down ? kMax[axis] : kMin[axis];
}

std::vector<Vec3> sampleBoxSurface(const Aabb& box, Real spacing, std::uint32_t faces) {
  const Vec3 size = box.hi - box.lo;
  int n[3];
  for (int a = 0; a < 3; ++a) n[a] = std::max(1, int(std::ceil(size[a] / spacing - Real(1e-6))));
  // Integer lattice coordinates make the edge and corner samples shared by two
  // or three faces exactly equal, so deduplication is exact.
  std::vector<std::tuple<int, int, int>> ids;
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, w = (axis + 2) % 3;
    for (int side = 0; side < 2; ++side) {
      if (!(faces & (1u << (2 * axis + side)))) continue;
      for (int i = 0; i <= n[u]; ++i)
        for (int j = 0; j <= n[w]; ++j) {
          int c[3];
          c[axis] = side ? n[axis] : 0;
          c[u] = i;
          c[w] = j;
          ids.emplace_back(c[2], c[1], c[0]);
        }
    }
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  std::vector<Vec3> points;
  points.reserve(ids.size());
  for (const auto& [z, y, x] : ids) {
    const int c[3] = {x, y, z};
    Vec3 p;
    for (int a = 0; a < 3; ++a) p[a] = box.lo[a] + size[a] * Real(c[a]) / Real(n[a]);
    points.push_back(p);
  }
  return points;
}

std::vector<Vec3> sampleContainerWalls(const Aabb& inner, Real particleRadius,
                                       std::uint32_t faces) {
  // See the header for the derivation of these figures.
  constexpr int kLayers = 2;
  constexpr Real kFirstLayerDistance = 1;  // × r outside the face
  constexpr Real kLayerDistance = 1;       // × r between layers
  constexpr Real kInPlaneSpacing = 2;      // × r
  std::vector<Vec3> points;
  for (int layer = 0; layer < kLayers; ++layer) {
    const Real offset = (kFirstLayerDistance + kLayerDistance * Real(layer)) * particleRadius;
    const std::vector<Vec3> shell =
        sampleBoxSurface(inner.inflated(offset), kInPlaneSpacing * particleRadius, faces);
    points.insert(points.end(), shell.begin(), shell.end());
  }
  return points;
}

std::vector<Vec3> latticeInBox(const Vec3& lo, const Vec3& hi, Real radius) {
  const Real d = 2 * radius;
  // The spec's tolerance of 1e-6·2r, plus the rounding of lo and hi to Real:
  // in float, 0.3 is off by 1e-8, which is of the same order.
  const double scale = std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff());
  const double tol = 1e-6 * double(d) + 4.0 * double(std::numeric_limits<Real>::epsilon()) * scale;
  int n[3];
  for (int a = 0; a < 3; ++a) {
    // Count of k ≥ 0 with lo + r + k d ≤ hi − r (+ tol); computed in double so
    // that a block of exactly k diameters holds exactly k particles.
    const double span = double(hi[a]) - double(lo[a]) - 2.0 * double(radius) + tol;
    n[a] = span < 0 ? 0 : int(std::floor(span / double(d))) + 1;
  }
  std::vector<Vec3> points;
  points.reserve(std::size_t(n[0]) * n[1] * n[2]);
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i)
        points.emplace_back(lo[0] + radius + d * Real(i), lo[1] + radius + d * Real(j),
                            lo[2] + radius + d * Real(k));
  return points;
}

}  // namespace flotsam
