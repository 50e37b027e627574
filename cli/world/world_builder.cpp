#include <flotsam/cli/world_builder.h>

#include <flotsam/sampling.h>

#include "scene/json_reader.h"
#include "world/bullet_bodies.h"

#include <flotsam/coupling/bullet_math.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <unordered_map>

namespace flotsam::cli {

namespace {

Vec3 toReal(const SceneVec& v) { return v.cast<Real>(); }

Aabb containerBox(const ContainerSettings& c) { return {toReal(c.min), toReal(c.max)}; }

// The box an emitter's particles fill while it holds them: its opening,
// swept kEmitterHoldDepth·r along the normal, grown by r.
Aabb emitterReach(const EmitterDef& e, Real r) {
  Aabb box{e.center, e.center};
  const Vec3 sweep = kEmitterHoldDepth * r * e.normal.normalized();
  for (const Vec3& p : emitterLayer(e, r)) {
    box.lo = box.lo.cwiseMin(p).cwiseMin(p + sweep);
    box.hi = box.hi.cwiseMax(p).cwiseMax(p + sweep);
  }
  return box.inflated(r);
}

Aabb merged(const Aabb& a, const Aabb& b) { return {a.lo.cwiseMin(b.lo), a.hi.cwiseMax(b.hi)}; }

}  // namespace

FluidDef fluidDefFromScene(const Scene& scene) {
  const SimulationSettings& sim = scene.simulation;
  FluidDef def;
  def.particleRadius = Real(sim.particleRadius);
  def.kernel = sim.kernel;
  def.solver = sim.solver;
  def.restDensity = Real(scene.fluid.restDensity);
  def.viscosity = Real(scene.fluid.viscosity);
  def.viscositySolver = scene.fluid.viscositySolver;
  if (const auto& air = scene.fluid.airDrag) {
    AirDragDef drag;
    drag.airDensity = Real(air->airDensity);
    drag.airViscosity = Real(air->airViscosity);
    drag.wind = air->wind.cast<Real>();
    drag.liquidSurfaceTension = Real(air->liquidSurfaceTension);
    drag.liquidViscosity = Real(air->liquidViscosity);
    def.airDrag = drag;
  }
  if (const auto& vort = scene.fluid.vorticity)
    def.vorticity =
        VorticityDef{Real(vort->coefficient), Real(vort->inertia), Real(vort->angularViscosity)};
  def.boundaryViscosity =
      scene.fluid.boundaryViscosity ? Real(*scene.fluid.boundaryViscosity) : Real(-1);
  def.surfaceTension = Real(scene.fluid.surfaceTension);
  def.surfaceTensionModel = scene.fluid.surfaceTensionModel;
  def.artificialViscosity = Real(scene.fluid.artificialViscosity);
  def.stiffness = sim.stiffness ? Real(*sim.stiffness) : Real(0);
  def.maxDensityError = Real(sim.maxDensityError);
  def.maxDivergenceError = Real(sim.maxDivergenceError);
  def.maxIterations = sim.maxIterations;
  def.cfl = Real(sim.cfl);
  def.dtMax = Real(sim.dtMax);
  def.fixedDt = sim.fixedDt ? Real(*sim.fixedDt) : Real(0);
  def.gravity = toReal(sim.gravity);
  def.sleep = sim.sleep;
  if (scene.container) {
    // Centres stay inside the container (a safety net, see FluidDef); the
    // open top is not a wall.
    Aabb confinement = containerBox(*scene.container);
    if (scene.container->openTop) {
      const int bit = std::countr_zero(static_cast<std::uint32_t>(topFace(def.gravity)));
      if (bit % 2 == 1)
        confinement.hi[bit / 2] = std::numeric_limits<Real>::infinity();
      else
        confinement.lo[bit / 2] = -std::numeric_limits<Real>::infinity();
    }
    def.confinement = confinement;
    Aabb domain =
        containerBox(*scene.container).inflated(Real(kDomainMarginInRadii) * def.particleRadius);
    if (scene.container->openTop) {
      // The lid's face bit is 1 << (2·axis + side), side 1 for the max face.
      const int bit = std::countr_zero(static_cast<std::uint32_t>(topFace(def.gravity)));
      const int axis = bit / 2;
      const Real height = Real(scene.container->max[axis] - scene.container->min[axis]);
      if (bit % 2 == 1)
        domain.hi[axis] += height;
      else
        domain.lo[axis] -= height;
    }
    def.domain = domain;
  }
  for (const EmitterSettings& e : scene.fluid.emitters)
    def.emitters.push_back(emitterDef(e, sim.duration));
  for (const DrainSettings& d : scene.fluid.drains)
    def.drains.push_back({{toReal(d.min), toReal(d.max)}});
  // An emitter may lie outside the container (a tap above a tank, an inlet
  // through a wall): the confinement and the domain reach out to it, or its
  // fresh particles would be put back on a wall and counted as escaped.
  for (const EmitterDef& e : def.emitters) {
    const Aabb reach = emitterReach(e, def.particleRadius);
    if (def.confinement) def.confinement = merged(*def.confinement, reach);
    if (def.domain) def.domain = merged(*def.domain, reach);
  }
  return def;
}

std::vector<Vec3> containerWallSamples(const Scene& scene) {
  if (!scene.container) return {};
  std::uint32_t faces = kAllFaces;
  if (scene.container->openTop)
    faces &= ~static_cast<std::uint32_t>(topFace(toReal(scene.simulation.gravity)));
  return sampleContainerWalls(containerBox(*scene.container), Real(scene.simulation.particleRadius),
                              faces);
}

std::vector<BodyPose> bodyPoses(const SceneWorld& world) {
  std::vector<BodyPose> poses;
  if (!world.bodies) return poses;
  for (std::size_t i = 0; i < world.bodies->size(); ++i) {
    const btRigidBody& b = world.bodies->body(i);
    const btTransform& t = b.getCenterOfMassTransform();
    // The orientation of the body as the scene gave it (a mesh's own axes,
    // not the principal axes Bullet integrates in); the position is the
    // centre of mass, as bodies.csv specifies.
    const btQuaternion q = t.getRotation() * world.bodies->frame(i).getRotation().inverse();
    poses.push_back({coupling::fromBullet(t.getOrigin()), coupling::fromBullet(q),
                     coupling::fromBullet(b.getLinearVelocity()),
                     coupling::fromBullet(b.getAngularVelocity())});
  }
  return poses;
}

SceneWorld::SceneWorld() = default;
SceneWorld::SceneWorld(SceneWorld&&) noexcept = default;
SceneWorld& SceneWorld::operator=(SceneWorld&&) noexcept = default;
SceneWorld::~SceneWorld() = default;

namespace {

// The core's (fluid_world.h): the speed assumed when nothing can move, m/s.
constexpr Real kMinSpeed = Real(flotsam::kMinExpectedSpeed);

// The expected maximum speed for the WCSPH stiffness when some body cannot
// reach the fluid within the scene's duration; 0 (the core derives it from
// every solid's height) otherwise. The core counts a body's height above the
// lowest point as a drop it will make: a body 10 km above a pool then set the
// speed of sound to 4.4 km/s and the time step 40× shorter, for a fall it
// never finishes in the run. Here a body whose lowest point is farther above
// the fluid than it can travel in the duration (|v| T + g T² / 2) does not
// count.
Real expectedSpeedWithoutFarBodies(const Scene& scene, const SceneBodies& bodies) {
  const Vec3 g = toReal(scene.simulation.gravity);
  const Real gn = g.norm();
  if (!(gn > 0) || scene.fluid.blocks.empty()) return 0;
  const Vec3 up = -g / gn;
  const Real T = Real(scene.simulation.duration);
  const auto extent = [&](const Vec3& lo, const Vec3& hi, Real& bottom, Real& top) {
    bottom = std::numeric_limits<Real>::max();
    top = std::numeric_limits<Real>::lowest();
    for (int c = 0; c < 8; ++c) {
      const Vec3 corner((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(),
                        (c & 4) ? hi.z() : lo.z());
      bottom = std::min(bottom, up.dot(corner));
      top = std::max(top, up.dot(corner));
    }
  };
  Real top = std::numeric_limits<Real>::lowest(), bottom = std::numeric_limits<Real>::max();
  for (const FluidBlock& b : scene.fluid.blocks) {
    Real lo, hi;
    extent(toReal(b.min), toReal(b.max), lo, hi);
    top = std::max(top, hi);
    bottom = std::min(bottom, lo);
  }
  const Real fluidTop = top;
  if (scene.container) {
    Real lo, hi;
    extent(toReal(scene.container->min), toReal(scene.container->max), lo, hi);
    bottom = std::min(bottom, lo);
  }
  bool anyFar = false;
  Real v0 = 0;
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const Aabb box = bodies.worldBox(i);
    Real lo, hi;
    extent(box.lo, box.hi, lo, hi);
    const Real speed = coupling::fromBullet(bodies.body(i).getLinearVelocity()).norm();
    const Real reach = speed * T + gn * T * T / 2;
    if (lo - fluidTop > reach) {
      anyFar = true;
      continue;
    }
    top = std::max(top, hi);
    bottom = std::min(bottom, lo);
    v0 = std::max(v0, speed);
  }
  if (!anyFar) return 0;
  return std::max(kMinSpeed, std::sqrt(2 * gn * std::max(Real(0), top - bottom) + v0 * v0));
}

// Fills the scene's blocks as FluidWorld::addBlock does one by one (lattice
// points closer than half a spacing to a particle already there are taken,
// those `blocker` refuses are left out and counted), in one pass: the
// particles of all blocks are bucketed once, not once per block (which is
// quadratic in the blocks), identical blocks are filled once, and a
// point is put to the bodies only when no block took it already.
void fillBlocks(const Scene& scene, FluidWorld& world, const SceneBodies* bodies,
                SceneWorld& built) {
  const Real r = Real(scene.simulation.particleRadius);
  const Real d = 2 * r;
  const Real clearance = r;
  const auto cellKey = [d](const Vec3& p, int dx, int dy, int dz) {
    const Eigen::Array3d c = (p.template cast<double>() / double(d)).array().floor();
    const auto pack = [](double v, int off) {
      return std::uint64_t(std::int64_t(v) + off + (1 << 20)) & 0x1fffff;
    };
    return pack(c[0], dx) | pack(c[1], dy) << 21 | pack(c[2], dz) << 42;
  };
  std::vector<Vec3> accepted(world.positions().begin(), world.positions().end());
  const std::size_t existing = accepted.size();
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> buckets;
  for (std::size_t i = 0; i < accepted.size(); ++i)
    buckets[cellKey(accepted[i], 0, 0, 0)].push_back(std::uint32_t(i));
  const auto taken = [&](const Vec3& p) {
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const auto it = buckets.find(cellKey(p, dx, dy, dz));
          if (it == buckets.end()) continue;
          for (std::uint32_t e : it->second)
            if ((accepted[e] - p).squaredNorm() < Real(0.25) * d * d) return true;
        }
    return false;
  };
  if (bodies) built.displacedByBody.assign(bodies->size(), 0);
  std::set<std::array<Real, 6>> seen;
  for (const FluidBlock& block : scene.fluid.blocks) {
    const Vec3 lo = toReal(block.min), hi = toReal(block.max);
    if (!seen.insert({lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z()}).second) continue;
    // A block's own points are 2r apart, never within r of each other: they
    // join the buckets as they are accepted.
    for (const Vec3& p : latticeInBox(lo, hi, r)) {
      if (taken(p)) continue;
      if (bodies) {
        const std::size_t by = bodies->blockingBody(p, clearance);
        if (by != SceneBodies::kNone) {
          ++built.displacedByBody[by];
          ++built.skippedInBodies;
          continue;
        }
      }
      buckets[cellKey(p, 0, 0, 0)].push_back(std::uint32_t(accepted.size()));
      accepted.push_back(p);
    }
  }
  world.addParticles(std::span<const Vec3>(accepted).subspan(existing));
}

// "bodies[2] (hull): ..." for a scene whose bodies took every fluid particle.
std::string noFluidError(const Scene& scene, const SceneWorld& built) {
  std::string names;
  std::size_t first = SceneBodies::kNone, count = 0;
  for (std::size_t i = 0; i < built.displacedByBody.size(); ++i) {
    if (built.displacedByBody[i] == 0) continue;
    if (first == SceneBodies::kNone) first = i;
    ++count;
  }
  if (first == SceneBodies::kNone)
    return "fluid.blocks: the scene's blocks hold no fluid particles";
  for (std::size_t i = 0; i < built.displacedByBody.size(); ++i)
    if (built.displacedByBody[i] > 0) {
      if (!names.empty()) names += ", ";
      names += "bodies[" + std::to_string(i) + "] \"" + scene.bodies[i].name +
               "\": " + std::to_string(built.displacedByBody[i]);
    }
  std::string message = "bodies[" + std::to_string(first) + "].shape: ";
  if (count == 1)
    message += "the body \"" + scene.bodies[first].name + "\" takes the place of all ";
  else
    message += "the bodies take the place of all ";
  message += std::to_string(built.skippedInBodies);
  message +=
      " fluid particles of the blocks (lattice points in or within one particle radius of a body: ";
  message += names;
  message += "), so no fluid is left";
  if (scene.bodies[first].shape.type == ShapeType::Mesh)
    message +=
        "; an inside-out or self-intersecting static mesh counts all space outside it as inside";
  return message;
}

}  // namespace

namespace {

// Bodies that start inside each other by more than r are thrown apart by
// Bullet at the first tick (40 bricks placed at one point threw the water
// out of the container within a step, exit 3): said before the run.
std::vector<std::string> overlapWarnings(const Scene& scene, const SceneBodies& bodies) {
  Diagnostics warn(scene.sourceName, "warning");
  const double r = scene.simulation.particleRadius;
  for (const SceneBodies::Overlap& o : bodies.overlaps(r)) {
    char depth[32];
    std::snprintf(depth, sizeof depth, "%.3g", o.depth);
    warn.error(indexPath("bodies", o.second) + ".position",
               "the body starts " + std::string(depth) + " m inside " +
                   indexPath("bodies", o.first) + " (\"" + scene.bodies[o.first].name +
                   "\"): Bullet pushes the two apart at the first tick, throwing them and the "
                   "water; move them apart");
  }
  return warn.take();
}

SceneWorldResult build(const Scene& scene, btDiscreteDynamicsWorld* external,
                       coupling::CouplingDef couplingDef) {
  SceneWorld built;
  if (!scene.bodies.empty() || external) {
    Result<std::unique_ptr<SceneBodies>> bodies = SceneBodies::create(scene, external);
    if (!bodies) return fail(bodies.error());
    built.bodies = std::move(*bodies);
    built.warnings = overlapWarnings(scene, *built.bodies);
  }
  FluidDef def = fluidDefFromScene(scene);
  if (built.bodies && !(def.stiffness > 0))
    def.expectedSpeed = expectedSpeedWithoutFarBodies(scene, *built.bodies);
  Result<std::unique_ptr<FluidWorld>> world = FluidWorld::create(def);
  if (!world)
    return fail("the fluid core refused the scene's settings: " +
                (world.error().empty() ? std::string("no reason given") : world.error()));
  built.world = std::move(*world);
  if (scene.container) {
    BoundaryDef walls;
    walls.localPoints = containerWallSamples(scene);
    walls.motion = BoundaryMotion::Static;
    walls.reportLoad = false;  // nobody reads the load on the walls
    walls.adhesion = Real(scene.container->adhesion);
    built.container = built.world->addBoundary(walls);
    built.boundaries.push_back(built.container);
  }
  // Fluid never starts inside a body or within one particle radius of it
  // (shared/scene-format.md): the start-up explosion of other libraries.
  fillBlocks(scene, *built.world, built.bodies.get(), built);
  if (built.world->particleCount() == 0 && scene.fluid.emitters.empty())
    return fail(noFluidError(scene, built));
  if (built.bodies) {
    coupling::CouplingDef def = std::move(couplingDef);
    def.strongCoupling = scene.simulation.strongCoupling;
    def.addedMass = scene.simulation.addedMass;
    if (Result<void> coupled = built.bodies->couple(*built.world, def); !coupled)
      return fail(coupled.error());
    for (std::size_t i = 0; i < built.bodies->size(); ++i) {
      built.boundaries.push_back(built.bodies->coupling().boundaryOf(built.bodies->handle(i)));
      built.samplesByBody.push_back(built.bodies->coupling().sampleCount(built.bodies->handle(i)));
    }
  }
  return built;
}

}  // namespace

SceneWorldResult buildSceneWorld(const Scene& scene, int threads,
                                 std::function<void(const StepStats&)> onFluidStep) {
  coupling::CouplingDef def;
  def.threads = threads;
  def.onFluidStep = std::move(onFluidStep);
  return build(scene, nullptr, std::move(def));
}

SceneWorldResult buildSceneWorld(const Scene& scene, btDiscreteDynamicsWorld& world,
                                 const coupling::CouplingDef& def) {
  return build(scene, &world, def);
}

coupling::FluidCoupling* SceneWorld::coupling() const {
  return bodies ? &bodies->coupling() : nullptr;
}

btRigidBody* SceneWorld::body(std::size_t i) const {
  return bodies && i < bodies->size() ? const_cast<btRigidBody*>(&bodies->body(i)) : nullptr;
}

}  // namespace flotsam::cli
