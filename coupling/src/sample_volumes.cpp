// Sample volumes fitted to the fluid a shape displaces (shape_sampling.h,
// fitSampleVolumes): the rest lattice around the shape from its signed
// distance, the fit itself in the core (boundary.h, fitBoundaryVolumes).
#include <flotsam/boundary.h>
#include <flotsam/coupling/shape_sampling.h>

#include <btBulletCollisionCommon.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace flotsam::coupling {
namespace {

// Whether the inside of `shape` is known everywhere: convex shapes and
// compounds of them (a triangle mesh may be open).
bool insideKnown(const btCollisionShape& shape) {
  if (shape.isConvex()) return true;
  if (shape.getShapeType() != COMPOUND_SHAPE_PROXYTYPE) return false;
  const auto& compound = static_cast<const btCompoundShape&>(shape);
  for (int c = 0; c < compound.getNumChildShapes(); ++c)
    if (!insideKnown(*compound.getChildShape(c))) return false;
  return true;
}

}  // namespace

std::vector<Real> fitSampleVolumes(const btCollisionShape& shape, std::span<const Vec3> samples,
                                   Real particleRadius, KernelType kernel) {
  if (samples.empty() || !insideKnown(shape)) return {};
  const Real r = particleRadius, spacing = 2 * r, support = 4 * r;
  // The lattice: spacing 2r, aligned to the surface's bounds (the samples'
  // widened by r, their first layer's depth) so that a box's faces fall
  // midway between its planes, the fluid's first layer r out of each face;
  // aligned to the low or the high bound on each axis, eight placements,
  // so that a box whose width is not whole cells is fitted alike on both
  // sides.
  Vec3 lo = samples[0], hi = samples[0];
  for (const Vec3& p : samples) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const ShapeDistanceField distance(shape);
  // Only the lattice points within reach of a sample matter: within the
  // support of a probe that is within the support of the surface.
  const int reach = int(std::ceil((support + spacing) / spacing));
  std::vector<RestLattice> lattices(8);
  for (int placement = 0; placement < 8; ++placement) {
    Vec3 origin;  // a lattice point r outside the surface's bounds
    for (int axis = 0; axis < 3; ++axis)
      origin[axis] = (placement >> axis) & 1 ? hi[axis] + 2 * r : lo[axis] - 2 * r;
    std::vector<std::array<std::int32_t, 3>> cells;
    cells.reserve(samples.size() * std::size_t((2 * reach + 1) * (2 * reach + 1)));
    for (const Vec3& p : samples) {
      const Vec3 c = (p - origin) / spacing;
      const std::array<std::int32_t, 3> at{std::int32_t(std::lround(c.x())),
                                           std::int32_t(std::lround(c.y())),
                                           std::int32_t(std::lround(c.z()))};
      for (int i = -reach; i <= reach; ++i)
        for (int j = -reach; j <= reach; ++j)
          for (int k = -reach; k <= reach; ++k) cells.push_back({at[0] + i, at[1] + j, at[2] + k});
    }
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    RestLattice& lattice = lattices[std::size_t(placement)];
    for (const auto& c : cells) {
      const Vec3 x = origin + spacing * Vec3(Real(c[0]), Real(c[1]), Real(c[2]));
      const Real d = distance(x);
      if (d < 0)
        lattice.inside.push_back(x);
      else if (d > r / 2 && d < support)
        lattice.probes.push_back(x);
    }
  }
  return fitBoundaryVolumes(samples, lattices, spacing * spacing * spacing, kernel, support);
}

}  // namespace flotsam::coupling
