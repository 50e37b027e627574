// Adding Flotsam fluid to an existing Bullet world: the world, its bodies and
// its stepSimulation call stay as they were.
#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/static_walls.h>
#include <flotsam/sampling.h>

#include <btBulletDynamicsCommon.h>

#include <cstdio>
#include <string>

int main() {
  // The game's own Bullet world and a crate in it.
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, btScalar(-9.81), 0));

  btBoxShape crateShape(btVector3(btScalar(0.08), btScalar(0.08), btScalar(0.08)));
  const btScalar crateMass = btScalar(0.5 * 1000 * 0.16 * 0.16 * 0.16);  // half as dense as water
  btVector3 inertia;
  crateShape.calculateLocalInertia(crateMass, inertia);
  btDefaultMotionState crateMotion(btTransform(btQuaternion::getIdentity(), btVector3(0.3f, 0.5f, 0.2f)));
  btRigidBody crate(btRigidBody::btRigidBodyConstructionInfo(crateMass, &crateMotion, &crateShape, inertia));
  world.addRigidBody(&crate);

  // A tank: static walls for Bullet, boundary particles for the fluid.
  const flotsam::Aabb tank{flotsam::Vec3(0, 0, 0), flotsam::Vec3(0.6f, 0.6f, 0.4f)};
  const std::uint32_t sides = flotsam::kAllFaces & ~flotsam::kFaceYMax;  // open top
  flotsam::coupling::StaticWalls walls(world, tank, sides, btScalar(0.1));

  // The fluid: water 0.25 m deep, particles of radius 2 cm.
  flotsam::FluidDef def;
  def.particleRadius = 0.02f;
  std::string error;
  auto fluid = flotsam::FluidWorld::create(def, &error);
  if (!fluid) return std::fprintf(stderr, "error: %s\n", error.c_str()), 1;
  fluid->addBoundary({.localPoints = flotsam::sampleContainerWalls(tank, def.particleRadius, sides),
                      .reportLoad = false});
  fluid->addBlock(tank.lo, flotsam::Vec3(0.6f, 0.25f, 0.4f));

  // Couple them: the crate is sampled into boundary particles; from now on
  // every Bullet tick also advances the fluid.
  flotsam::coupling::FluidCoupling coupling(world, *fluid);
  const auto crateHandle = coupling.addBody(crate, &error);
  if (crateHandle.isNull()) return std::fprintf(stderr, "error: %s\n", error.c_str()), 1;

  for (int frame = 1; frame <= 120; ++frame) {
    world.stepSimulation(btScalar(1.0 / 60), 4, btScalar(1.0 / 240));  // as before Flotsam
    if (frame % 30 == 0)
      std::printf("t = %.1f s  crate at y = %.3f m  fluid force %.2f N (weight %.2f N)\n",
                  frame / 60.0, double(crate.getCenterOfMassPosition().y()),
                  double(coupling.averageLoad(crateHandle)->force.y()), 9.81 * double(crateMass));
    if (frame % 30 == 0) coupling.resetAverages();
  }
  world.removeRigidBody(&crate);
  return coupling.diverged() ? 3 : 0;
}
