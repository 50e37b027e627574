#pragma once
// Small helpers shared by the fluid tests: building worlds and containers and
// finding particles. Kept here so that each test reads as its physics.

#include <flotsam/boundary.h>
#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include <gtest/gtest.h>

#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace flotsam::test {

/// Least-squares line p = a + b d (e.g. pressure against depth).
struct Line {
  double a = 0, b = 0;
  [[nodiscard]] double at(double d) const { return a + b * d; }
};
inline Line fitLine(const std::vector<double>& d, const std::vector<double>& p) {
  const double n = double(d.size());
  double sd = 0, sp = 0, sdd = 0, sdp = 0;
  for (std::size_t k = 0; k < d.size(); ++k) {
    sd += d[k];
    sp += p[k];
    sdd += d[k] * d[k];
    sdp += d[k] * p[k];
  }
  Line line;
  line.b = (n * sdp - sd * sp) / (n * sdd - sd * sd);
  line.a = (sp - line.b * sd) / n;
  return line;
}

/// Depth below `surface` (m) and pressure (Pa) of the fluid particles of the
/// bulk: more than `margin` from the floor, the surface and the side walls
/// of `inner` (`depth` the fluid's full depth), where the kernel is not cut
/// by a boundary. Appended to `ds` and `ps`.
inline void bulkPressureByDepth(const FluidWorld& world, const Aabb& inner, double surface,
                                double depth, double margin, std::vector<double>& ds,
                                std::vector<double>& ps) {
  const auto x = world.positions();
  const auto p = world.pressures();
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double d = surface - double(x[i].y());
    const bool awayFromWalls = x[i].x() > inner.lo.x() + margin &&
                               x[i].x() < inner.hi.x() - margin &&
                               x[i].z() > inner.lo.z() + margin && x[i].z() < inner.hi.z() - margin;
    if (awayFromWalls && d > margin && d < depth - margin) {
      ds.push_back(d);
      ps.push_back(p[i]);
    }
  }
}

/// A world for `def`; fails the test (non-fatally) and returns null if refused.
inline std::unique_ptr<FluidWorld> createWorld(const FluidDef& def) {
  auto world = FluidWorld::create(def);
  EXPECT_TRUE(world) << "FluidWorld::create refused the test's settings: " << world.error();
  return std::move(world).valueOr(nullptr);
}

/// Static Akinci walls on `faces` of the box the fluid lives in.
inline BoundaryId addContainer(FluidWorld& world, const Aabb& inner, std::uint32_t faces) {
  BoundaryDef walls;
  walls.localPoints = sampleContainerWalls(inner, world.def().particleRadius, faces);
  walls.reportLoad = false;
  return world.addBoundary(walls);
}

/// The scene of the wall-load momentum tests: a 0.1 m cube of fluid filling
/// a closed box of the same size, thrown at 0.5 m/s against its +x wall,
/// the walls one set that reports its load. Returns the set and its samples.
struct LoadedBox {
  BoundaryId walls;
  std::vector<Vec3> samples;
};
inline LoadedBox addThrownBlockInClosedBox(FluidWorld& world) {
  const Aabb inner{Vec3::Zero(), Vec3::Constant(Real(0.1))};
  world.addBlock(inner.lo, inner.hi, Vec3(Real(0.5), 0, 0));
  BoundaryDef walls;
  walls.localPoints = sampleContainerWalls(inner, world.def().particleRadius, kAllFaces);
  walls.reportLoad = true;
  const BoundaryId id = world.addBoundary(walls);
  return {id, std::move(walls.localPoints)};
}

/// A tank filled by an emitter and emptied by a drain (the vorticity and
/// pressure-average tests): a 0.1 m block at r = 10 mm in a 0.4 × 0.3 ×
/// 0.1 m open tank, a jet at 1 m/s falling into it from 0.2 m, and a drain
/// along the floor's far end, so that the particle count changes every few
/// steps. `def` is the world's settings with the jet and the drain added.
inline FluidDef withJetAndDrain(FluidDef def) {
  def.particleRadius = Real(0.01);
  EmitterDef e;
  e.center = Vec3(Real(0.02), Real(0.2), Real(0.05));
  e.normal = Vec3(1, Real(-0.3), 0);
  e.shape = EmitterShape::Rectangle;
  e.width = Real(0.08);
  e.height = Real(0.06);
  e.speed = Real(1);
  def.emitters = {e};
  DrainDef drain;
  drain.box = Aabb{Vec3(Real(0.12), 0, 0), Vec3(Real(0.4), Real(0.03), Real(0.1))};
  def.drains = {drain};
  return def;
}
inline std::unique_ptr<FluidWorld> jetAndDrainWorld(const FluidDef& def) {
  auto world = createWorld(def);
  if (!world) return world;
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.4), Real(0.3), Real(0.1))};
  world->addBlock(inner.lo, Vec3(Real(0.1), Real(0.1), Real(0.1)), Vec3::Zero());
  addContainer(*world, inner, kAllFaces & ~kFaceYMax);
  return world;
}

/// Slot of the particle nearest to `target` (particles are reordered, so
/// tests look particles up by where they are or by id).
inline std::size_t nearestParticle(const FluidWorld& world, const Vec3& target) {
  std::size_t best = 0;
  Real bestD2 = std::numeric_limits<Real>::max();
  const auto x = world.positions();
  for (std::size_t i = 0; i < x.size(); ++i) {
    const Real d2 = (x[i] - target).squaredNorm();
    if (d2 < bestD2) {
      bestD2 = d2;
      best = i;
    }
  }
  return best;
}

/// Slot of the particle with stable id `id`.
inline std::size_t slotOfId(const FluidWorld& world, std::uint32_t id) {
  const auto ids = world.ids();
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (ids[i] == id) return i;
  ADD_FAILURE() << "no particle has id " << id;
  return 0;
}

}  // namespace flotsam::test
