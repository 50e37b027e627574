// Adding Flotsam to an existing Bullet world: the world, its bodies and its
// stepSimulation call stay as they were.
#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/static_walls.h>
#include <flotsam/sampling.h>

#include <btBulletDynamicsCommon.h>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

int main() {
  // The game's own world: a ground plane and a few crates (half extent 6 cm).
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, btScalar(-9.81), 0));

  btStaticPlaneShape groundShape(btVector3(0, 1, 0), 0);
  btRigidBody ground(btRigidBody::btRigidBodyConstructionInfo(0, nullptr, &groundShape));
  world.addRigidBody(&ground);

  btBoxShape crateShape(btVector3(btScalar(0.06), btScalar(0.06), btScalar(0.06)));
  const float density[] = {300, 600, 2000, 600};  // kg/m³; water is 1000
  const float x[] = {0.15f, 0.3f, 0.45f, 1.0f};   // the last one stands outside the tank
  std::vector<std::unique_ptr<btRigidBody>> crates;
  for (int i = 0; i < 4; ++i) {
    const btScalar mass = btScalar(density[i] * 0.12 * 0.12 * 0.12);
    btVector3 inertia;
    crateShape.calculateLocalInertia(mass, inertia);
    btRigidBody::btRigidBodyConstructionInfo info(mass, nullptr, &crateShape, inertia);
    info.m_startWorldTransform.setOrigin(btVector3(x[i], i < 3 ? 0.4f : 0.06f, 0.15f));
    crates.push_back(std::make_unique<btRigidBody>(info));
    world.addRigidBody(crates.back().get());
  }

  // Flotsam: a tank standing on the ground (its walls are static Bullet
  // bodies for the crates and boundary particles for the fluid) ...
  const flotsam::Aabb tank{flotsam::Vec3(0, 0, 0), flotsam::Vec3(0.6f, 0.4f, 0.3f)};
  const std::uint32_t sides = flotsam::kAllFaces & ~flotsam::kFaceYMax;  // open top
  flotsam::coupling::StaticWalls walls(world, tank, sides, btScalar(0.1));

  // ... water 0.24 m deep, particles of radius 1.5 cm ...
  flotsam::FluidDef def;
  def.particleRadius = 0.015f;
  std::string error;
  auto fluid = flotsam::FluidWorld::create(def, &error);
  if (!fluid) return std::fprintf(stderr, "error: %s\n", error.c_str()), 1;
  fluid->addBoundary({.localPoints = flotsam::sampleContainerWalls(tank, def.particleRadius, sides),
                      .reportLoad = false});
  fluid->addBlock(tank.lo, flotsam::Vec3(0.6f, 0.24f, 0.3f));

  // ... and the coupling: each crate is sampled into boundary particles, and
  // from now on every Bullet tick also advances the fluid.
  flotsam::coupling::FluidCoupling coupling(world, *fluid);
  std::vector<flotsam::coupling::BodyHandle> handles;
  for (auto& crate : crates) {
    handles.push_back(coupling.addBody(*crate, &error));
    if (handles.back().isNull()) return std::fprintf(stderr, "error: %s\n", error.c_str()), 1;
  }

  for (int frame = 1; frame <= 150; ++frame) {
    if (frame == 120) coupling.resetAverages();                        // average the last 0.5 s
    world.stepSimulation(btScalar(1.0 / 60), 4, btScalar(1.0 / 240));  // as before Flotsam
  }
  for (int i = 0; i < 4; ++i)
    std::printf("crate %d (%4.0f kg/m3): y = %.3f m, fluid force %6.2f N, weight %5.2f N\n", i,
                double(density[i]), double(crates[i]->getCenterOfMassPosition().y()),
                double(coupling.averageLoad(handles[i])->force.y()),
                9.81 / crates[i]->getInvMass());
  for (auto& crate : crates) world.removeRigidBody(crate.get());
  world.removeRigidBody(&ground);
  return coupling.diverged() ? 3 : 0;
}
