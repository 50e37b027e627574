// A tank in one call, bodies that start in the water, and the questions game
// logic asks of it: where is the surface, how fast is the water moving.
#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/tank.h>
#include <flotsam/fluid_query.h>

#include <btBulletDynamicsCommon.h>

#include <cstdio>
#include <memory>
#include <string>

int main() {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, btScalar(-9.81), 0));

  // A log lying along x (a capsule, 600 kg/m³) and a heavy crate, both
  // already in the water when it is made.
  btCapsuleShapeX logShape(btScalar(0.05), btScalar(0.2));
  btBoxShape crateShape(btVector3(btScalar(0.05), btScalar(0.05), btScalar(0.05)));
  const auto makeBody = [&](btCollisionShape& shape, btScalar mass, const btVector3& at) {
    btVector3 inertia;
    shape.calculateLocalInertia(mass, inertia);
    btRigidBody::btRigidBodyConstructionInfo info(mass, nullptr, &shape, inertia);
    info.m_startWorldTransform.setOrigin(at);
    auto body = std::make_unique<btRigidBody>(info);
    world.addRigidBody(body.get());
    return body;
  };
  const btScalar logVolume = btScalar(3.14159 * 0.05 * 0.05 * (0.2 + 4.0 / 3.0 * 0.05));
  auto log = makeBody(logShape, 600 * logVolume, btVector3(0.3f, 0.2f, 0.15f));
  auto crate = makeBody(crateShape, btScalar(2000 * 0.001), btVector3(0.45f, 0.1f, 0.15f));

  flotsam::FluidDef def;
  def.particleRadius = 0.015f;
  def.solver = "dfsph";
  auto madeFluid = flotsam::FluidWorld::create(def);
  if (!madeFluid) return std::fprintf(stderr, "error: %s\n", madeFluid.error().c_str()), 1;
  std::unique_ptr<flotsam::FluidWorld> fluid = std::move(*madeFluid);

  // The tank: walls in Bullet and in the fluid, water 0.21 m deep, none of it
  // inside the log or the crate.
  flotsam::coupling::TankDef tankDef;
  tankDef.box = {flotsam::Vec3(0, 0, 0), flotsam::Vec3(0.6f, 0.4f, 0.3f)};
  tankDef.fillDepth = 0.21f;
  tankDef.excludeBodies = {log.get(), crate.get()};
  auto tank = flotsam::coupling::makeTank(world, *fluid, tankDef);
  if (!tank) return std::fprintf(stderr, "error: %s\n", tank.error().c_str()), 2;

  flotsam::coupling::FluidCoupling coupling(world, *fluid);
  for (btRigidBody* body : {log.get(), crate.get()})
    if (const auto handle = coupling.addBody(*body); !handle)
      return std::fprintf(stderr, "error: %s\n", handle.error().c_str()), 1;
  std::printf("%zu particles, %zu lattice points left empty for the bodies\n", tank->particles,
              tank->excluded);

  for (int frame = 1; frame <= 120; ++frame) {
    world.stepSimulation(btScalar(1.0 / 60), 4, btScalar(1.0 / 240));
    if (frame % 30 != 0) continue;
    // Between steps: a snapshot index, then as many queries as the game wants.
    const flotsam::FluidQuery query(*fluid);
    const auto h = query.surfaceHeight(flotsam::Vec3(0.1f, 0, 0.15f));
    const auto v = query.velocity(flotsam::Vec3(0.3f, 0.1f, 0.15f));
    std::printf(
        "t = %.1f s: surface at x = 0.1 m %.3f m, log at y = %.3f m, water under it "
        "%.3f m/s\n",
        frame / 60.0, h ? double(*h) : -1.0, double(log->getCenterOfMassPosition().y()),
        v ? double(v->norm()) : 0.0);
  }
  world.removeRigidBody(log.get());
  world.removeRigidBody(crate.get());
  return coupling.diverged() ? 3 : 0;
}
