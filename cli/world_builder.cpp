#include <flotsam/cli/world_builder.h>

#include <flotsam/sampling.h>

#include "scene_bodies.h"

#include <flotsam/coupling/bullet_math.h>

#include <bit>
#include <limits>

namespace flotsam::cli {

namespace {

Vec3 toReal(const SceneVec& v) { return v.cast<Real>(); }

Aabb containerBox(const ContainerSettings& c) { return {toReal(c.min), toReal(c.max)}; }

}  // namespace

FluidDef fluidDefFromScene(const Scene& scene) {
  const SimulationSettings& sim = scene.simulation;
  FluidDef def;
  def.particleRadius = Real(sim.particleRadius);
  def.kernel = sim.kernel;
  def.solver = sim.solver;
  def.restDensity = Real(scene.fluid.restDensity);
  def.viscosity = Real(scene.fluid.viscosity);
  def.boundaryViscosity = scene.fluid.boundaryViscosity ? Real(*scene.fluid.boundaryViscosity) : Real(-1);
  def.surfaceTension = Real(scene.fluid.surfaceTension);
  def.stiffness = sim.stiffness ? Real(*sim.stiffness) : Real(0);
  def.maxDensityError = Real(sim.maxDensityError);
  def.maxDivergenceError = Real(sim.maxDivergenceError);
  def.maxIterations = sim.maxIterations;
  def.cfl = Real(sim.cfl);
  def.dtMax = Real(sim.dtMax);
  def.fixedDt = sim.fixedDt ? Real(*sim.fixedDt) : Real(0);
  def.gravity = toReal(sim.gravity);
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
    Aabb domain = containerBox(*scene.container).inflated(Real(kDomainMarginInRadii) * def.particleRadius);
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
  return def;
}

std::vector<Vec3> containerWallSamples(const Scene& scene) {
  if (!scene.container) return {};
  std::uint32_t faces = kAllFaces;
  if (scene.container->openTop) faces &= ~static_cast<std::uint32_t>(topFace(toReal(scene.simulation.gravity)));
  return sampleContainerWalls(containerBox(*scene.container), Real(scene.simulation.particleRadius), faces);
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

SceneWorldResult buildSceneWorld(const Scene& scene, int threads,
                                 std::function<void(const StepStats&)> onFluidStep) {
  SceneWorldResult result;
  std::string error;
  SceneWorld built;
  built.world = FluidWorld::create(fluidDefFromScene(scene), &error);
  if (!built.world) {
    result.error = "the fluid core refused the scene's settings: " +
                   (error.empty() ? std::string("no reason given") : error);
    return result;
  }
  if (scene.container) {
    BoundaryDef walls;
    walls.localPoints = containerWallSamples(scene);
    walls.motion = BoundaryMotion::Static;
    walls.reportLoad = false;  // nobody reads the load on the walls
    built.container = built.world->addBoundary(walls);
    built.boundaries.push_back(built.container);
  }
  if (!scene.bodies.empty()) {
    built.bodies = SceneBodies::create(scene, error);
    if (!built.bodies) {
      result.error = error;
      return result;
    }
  }
  // Fluid never starts inside a body or within one particle radius of it
  // (shared/scene-format.md): the start-up explosion of other libraries.
  const Real clearance = Real(scene.simulation.particleRadius);
  std::size_t skipped = 0;
  const auto keep = [&](const Vec3& p) {
    if (built.bodies && built.bodies->blocks(p, clearance)) {
      ++skipped;
      return false;
    }
    return true;
  };
  for (const FluidBlock& block : scene.fluid.blocks)
    built.world->addBlock(toReal(block.min), toReal(block.max), Vec3::Zero(), keep);
  built.skippedInBodies = skipped;
  if (built.world->particleCount() == 0) {
    result.error = "the scene's blocks hold no fluid particles";
    return result;
  }
  if (built.bodies) {
    coupling::CouplingDef def;
    def.threads = threads;
    def.onFluidStep = std::move(onFluidStep);
    def.strongCoupling = scene.simulation.strongCoupling;
    if (!built.bodies->couple(*built.world, def, error)) {
      result.error = error;
      return result;
    }
    for (std::size_t i = 0; i < built.bodies->size(); ++i)
      built.boundaries.push_back(built.bodies->coupling().boundaryOf(built.bodies->handle(i)));
  }
  result.value = std::move(built);
  return result;
}

}  // namespace flotsam::cli
