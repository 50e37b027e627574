// Adding Flotsam to an existing Bullet world: the world, its bodies and its
// stepSimulation call stay as they were.
#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/tank.h>
#include <flotsam/fluid_query.h>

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

  // Flotsam: particles of radius 1.5 cm (DFSPH), coupled with the world;
  // from now on every Bullet tick also advances the fluid. Each crate is
  // sampled into boundary particles.
  flotsam::FluidDef def;
  def.particleRadius = 0.015f;
  // A call that may fail returns a flotsam::Result: its value, or error().
  auto madeFluid = flotsam::FluidWorld::create(def);
  if (!madeFluid) return std::fprintf(stderr, "error: %s\n", madeFluid.error().c_str()), 1;
  std::unique_ptr<flotsam::FluidWorld> fluid = std::move(*madeFluid);
  auto madeCoupling = flotsam::coupling::FluidCoupling::create(world, *fluid);
  if (!madeCoupling) return std::fprintf(stderr, "error: %s\n", madeCoupling.error().c_str()), 1;
  std::unique_ptr<flotsam::coupling::FluidCoupling> coupling = std::move(*madeCoupling);
  std::vector<flotsam::coupling::BodyHandle> handles;
  for (auto& crate : crates) {
    const auto handle = coupling->addBody(*crate);
    if (!handle) return std::fprintf(stderr, "error: %s\n", handle.error().c_str()), 1;
    handles.push_back(*handle);
  }

  // A tank standing on the ground, 0.24 m of water in it: its walls are
  // static Bullet bodies for the crates and boundary particles for the fluid.
  flotsam::coupling::TankDef tank;
  tank.box = {flotsam::Vec3(0, 0, 0), flotsam::Vec3(0.6f, 0.4f, 0.3f)};
  tank.fillDepth = 0.24f;
  tank.wallThickness = 0.1f;
  const auto made = flotsam::coupling::makeTank(*coupling, tank);
  if (!made) return std::fprintf(stderr, "error: %s\n", made.error().c_str()), 1;

  double worstTick = 0;
  for (int frame = 1; frame <= 150; ++frame) {
    if (frame == 120) coupling->resetAverages();                       // average the last 0.5 s
    world.stepSimulation(btScalar(1.0 / 60), 4, btScalar(1.0 / 240));  // as before Flotsam
    worstTick = std::max(worstTick, coupling->lastTick().wallSeconds);
  }
  for (int i = 0; i < 4; ++i)
    std::printf("crate %d (%4.0f kg/m3): y = %.3f m, fluid force %6.2f N, weight %5.2f N\n", i,
                double(density[i]), double(crates[i]->getCenterOfMassPosition().y()),
                double(coupling->averageLoad(handles[i])->force.y()),
                9.81 / crates[i]->getInvMass());
  // Game logic: the water level beside the crates, the slowest tick.
  const flotsam::FluidQuery water(*fluid);
  if (const auto level = water.surfaceHeight(flotsam::Vec3(0.55f, 0, 0.05f)))
    std::printf("water level %.3f m; slowest tick %.1f ms\n", double(*level), 1e3 * worstTick);
  const bool misused = coupling->callbacksReplaced() || coupling->lastTick().missedTicks > 0;
  coupling.reset();  // before the bodies it borrows leave the world
  for (auto& crate : crates) world.removeRigidBody(crate.get());
  world.removeRigidBody(&ground);
  return misused ? 1 : 0;
}
