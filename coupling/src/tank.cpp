#include "body_guard.h"
#include "text.h"

#include <flotsam/coupling/bullet_math.h>
#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/shape_sampling.h>
#include <flotsam/coupling/tank.h>
#include <flotsam/sampling.h>

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <bit>
#include <cmath>

namespace flotsam::coupling {

// fluid_coupling.cpp (a friend of FluidCoupling): the tanks a coupling has made.
std::vector<WatchedTank>& tanksOf(FluidCoupling& coupling);

namespace {

// One excluded body: its pose, its bounds grown by the clearance (a cheap
// first test) and its distance.
struct Obstacle {
  btTransform inverse;  // world to body frame
  btVector3 lo, hi;     // world AABB grown by the clearance
  std::optional<ShapeDistanceField> field;
  std::unique_ptr<MeshQuery> openMesh;  // an open mesh: no inside, both sides count
};

// Why `box` may not be a new tank beside an existing one at `other` (of
// `owner`): the same box within the particle radius r on every face; empty
// when it may.
std::string coincidence(const Aabb& box, const Aabb& other, Real r, const char* owner) {
  const Real apart = std::max((other.lo - box.lo).cwiseAbs().maxCoeff(),
                              (other.hi - box.hi).cwiseAbs().maxCoeff());
  if (!(apart <= r)) return {};
  return "TankDef.box: " + boxText(box) + " coincides with a tank " + owner + " already has (" +
         boxText(other) + ", within the particle radius " + std::to_string(r) +
         " m): its walls would be doubled";
}

bool isBox(const Aabb& b) {
  return b.lo.allFinite() && b.hi.allFinite() && (b.lo.array() < b.hi.array()).all();
}

}  // namespace

Result<Tank> makeTank(btDiscreteDynamicsWorld& world, FluidWorld& fluid, const TankDef& def) {
  std::vector<std::string> problems;
  if (!isBox(def.box))
    problems.push_back("TankDef.box: lo " + vecText(def.box.lo) + " must be < hi " +
                       vecText(def.box.hi) + " on every axis, and finite (m)");
  if (!(def.wallThickness > 0) || !std::isfinite(def.wallThickness))
    problems.push_back("TankDef.wallThickness: must be > 0 m, got " +
                       std::to_string(def.wallThickness));
  if (!(def.fillDepth >= 0) || !std::isfinite(def.fillDepth))
    problems.push_back("TankDef.fillDepth: must be >= 0 m, got " + std::to_string(def.fillDepth));
  if (def.fluidBox) {
    if (!isBox(*def.fluidBox))
      problems.push_back("TankDef.fluidBox: lo " + vecText(def.fluidBox->lo) + " must be < hi " +
                         vecText(def.fluidBox->hi) + " on every axis, and finite (m)");
    else if (isBox(def.box) &&
             !(def.box.contains(def.fluidBox->lo) && def.box.contains(def.fluidBox->hi)))
      problems.push_back("TankDef.fluidBox: " + boxText(*def.fluidBox) +
                         " must lie inside the tank's box " + boxText(def.box) + " (m)");
  }
  if (!def.velocity.allFinite()) problems.push_back("TankDef.velocity: must be finite (m/s)");
  if (!std::isfinite(def.clearance)) problems.push_back("TankDef.clearance: must be finite (m)");
  for (std::size_t i = 0; i < def.excludeBodies.size(); ++i)
    if (!def.excludeBodies[i] || !def.excludeBodies[i]->getCollisionShape())
      problems.push_back("TankDef.excludeBodies[" + std::to_string(i) +
                         "]: must be a body with a collision shape, got null");
  if (!problems.empty()) {
    std::string error;
    for (std::size_t i = 0; i < problems.size(); ++i) error += (i ? "\n" : "") + problems[i];
    return fail(std::move(error));
  }

  const Real r = fluid.def().particleRadius;
  // A second tank on the same box would double its walls without a word:
  // the world's own walls say which boxes have tanks (the coupling's
  // overload also knows those whose Bullet walls the game removed).
  for (const Aabb& box : StaticWalls::boxesIn(world))
    if (std::string why = coincidence(def.box, box, r, "this Bullet world"); !why.empty())
      return fail(std::move(why));
  const Real clearance = def.clearance < 0 ? r : def.clearance;
  const BoxFace top = topFace(fluid.def().gravity);
  Tank tank;
  tank.faces = def.openTop ? (kAllFaces & ~std::uint32_t(top)) : std::uint32_t(kAllFaces);
  tank.walls = std::make_unique<StaticWalls>(world, def.box, tank.faces, def.wallThickness);
  BoundaryDef walls;
  walls.localPoints = sampleContainerWalls(def.box, r, tank.faces);
  walls.motion = BoundaryMotion::Static;
  walls.reportLoad = false;  // nobody reads the load on the walls
  tank.boundary = fluid.addBoundary(walls);
  // Water already there (a pool filled before a tank is set into it) that
  // lies in the new walls, 3r past each face as their two layers of
  // samples, or closer to them than the clearance, is displaced: the samples
  // on top of it compressed it a hundredfold, and a tank made in a filled
  // pool threw the water out at 60 m/s in its first steps.
  for (const Aabb& slab :
       StaticWalls::slabs(def.box, tank.faces, std::min(def.wallThickness, 3 * r)))
    tank.displaced += fluid.removeParticlesIn(slab.inflated(clearance));

  // The fluid: the whole floor to fillDepth along up, or the fluid box.
  std::optional<Aabb> block = def.fluidBox;
  if (!block && def.fillDepth > 0) {
    // The lid's face bit is 1 << (2·axis + side), side 1 for the max face.
    const int bit = std::countr_zero(std::uint32_t(top));
    const int axis = bit / 2;
    block = def.box;
    if (bit % 2 == 1)
      block->hi[axis] = std::min(def.box.hi[axis], def.box.lo[axis] + def.fillDepth);
    else
      block->lo[axis] = std::max(def.box.lo[axis], def.box.hi[axis] - def.fillDepth);
  }
  if (!block) return tank;

  std::vector<Obstacle> obstacles;
  for (const btRigidBody* body : def.excludeBodies) {
    const btCollisionShape& shape = *body->getCollisionShape();
    Obstacle o;
    const btTransform& pose = body->getCenterOfMassTransform();
    o.inverse = pose.inverse();
    shape.getAabb(pose, o.lo, o.hi);
    o.lo -= btVector3(clearance, clearance, clearance);
    o.hi += btVector3(clearance, clearance, clearance);
    if (auto mesh = meshOfShape(shape)) {
      weldVertices(*mesh, 0);
      if (!checkClosed(*mesh).closed()) o.openMesh = std::make_unique<MeshQuery>(*mesh);
    }
    if (!o.openMesh) o.field.emplace(shape);
    obstacles.push_back(std::move(o));
  }
  const auto keep = [&](const Vec3& p) {
    const btVector3 q = toBullet(p);
    for (const Obstacle& o : obstacles) {
      if (q.x() < o.lo.x() || q.y() < o.lo.y() || q.z() < o.lo.z() || q.x() > o.hi.x() ||
          q.y() > o.hi.y() || q.z() > o.hi.z())
        continue;
      const Vec3 local = fromBullet(o.inverse * q);
      const Real d = o.openMesh ? std::abs(o.openMesh->signedDistance(local)) : (*o.field)(local);
      if (d <= clearance) {
        ++tank.excluded;
        return false;
      }
    }
    return true;
  };
  tank.particles = fluid.addBlock(block->lo, block->hi, def.velocity, keep);
  return tank;
}

Result<Tank> makeTank(FluidCoupling& coupling, const TankDef& def) {
  if (!coupling.attached())
    return fail("makeTank: the coupling is detached: one of its worlds was destroyed");
  FluidWorld& fluid = coupling.fluid();
  // A second tank on the same box would double its walls without a word.
  const Real r = fluid.def().particleRadius;
  for (const WatchedTank& other : tanksOf(coupling)) {
    if (fluid.boundaryPositions(other.walls).empty()) continue;  // its walls were removed
    if (std::string why = coincidence(def.box, other.box, r, "this coupling"); !why.empty())
      return fail(std::move(why));
  }
  TankDef withBodies = def;
  for (const btRigidBody* body : coupling.bodies()) withBodies.excludeBodies.push_back(body);
  Result<Tank> tank = makeTank(coupling.world(), fluid, withBodies);
  if (tank) {
    WatchedTank watched;
    watched.box = def.box;
    watched.walls = tank->boundary;
    watched.faces = tank->faces;
    // The solid as the fluid has it: its walls' two layers of samples, r and
    // 2r outside each face, r apart, stand for 3r of wall (as the program's
    // container walls in Bullet), or the Bullet slab's thickness where that
    // is thinner. Water outside a tank beside its
    // walls, or between two tanks closer than the Bullet slabs' 0.5 m, is
    // not inside it.
    const Real solid = std::min(def.wallThickness, 3 * r);
    watched.slabs = StaticWalls::slabs(def.box, tank->faces, solid);
    watched.outer = def.box;
    for (const Aabb& slab : watched.slabs)
      watched.outer = Aabb{watched.outer.lo.cwiseMin(slab.lo), watched.outer.hi.cwiseMax(slab.hi)};
    tanksOf(coupling).push_back(std::move(watched));
  }
  return tank;
}

}  // namespace flotsam::coupling
