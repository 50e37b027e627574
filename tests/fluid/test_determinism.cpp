// Determinism: the same scene gives the same bits whatever the thread count,
// and a pinned state hash catches any change of the numbers on purpose
// (Box2D test/test_determinism.c; Jolt PhysicsDeterminismTests.cpp).
#include "fluid_test_util.h"

#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>
#include <flotsam/task_system.h>

#include "solvers/dfsph_jacobi.h"  // the core's own, from src/

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

namespace flotsam {
namespace {

constexpr Real kRadius = Real(0.005);
// Past two reorderings (steps 0, 32, 64), so slots move while we compare.
constexpr int kSteps = 80;

// A small dam break with a moving rigid paddle that reports its load: every
// code path of a step (fluid and boundary search, viscosity and wall
// friction, cohesion, pressure, loads, reordering) runs.
struct SceneRun {
  std::uint64_t hash = 0;
  std::vector<StepStats> stats;
  std::vector<BoundaryLoad> loads;
  std::vector<std::uint32_t> ids;
};

SceneRun runScene(int threads, const TaskSystem* tasks = nullptr,
                  const std::string& solver = "wcsph") {
  FluidDef def;
  def.solver = solver;
  def.particleRadius = kRadius;
  def.surfaceTension = 1;
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.16), Real(0.12), Real(0.03))};
  def.domain = inner.inflated(2 * kRadius);
  auto world = test::createWorld(def);
  SceneRun run;
  if (!world) return run;
  // The paddle sits inside the column, so it is loaded from the first step.
  const Vec3 paddleAt(Real(0.05), Real(0.03), Real(0.015));
  const Aabb paddleBox{Vec3::Constant(-Real(0.01)), Vec3::Constant(Real(0.01))};
  const Aabb paddleHole{paddleBox.lo + paddleAt, paddleBox.hi + paddleAt};
  world->addBlock(inner.lo, Vec3(Real(0.06), Real(0.1), inner.hi.z()), Vec3::Zero(),
                  [&](const Vec3& p) { return !paddleHole.inflated(kRadius).contains(p); });
  test::addContainer(*world, inner, kAllFaces);
  BoundaryDef paddle;
  paddle.localPoints = sampleBoxSurface(paddleBox, 2 * kRadius, kAllFaces);
  paddle.motion = BoundaryMotion::Rigid;
  paddle.translation = paddleAt;
  const BoundaryId id = world->addBoundary(paddle);
  for (int k = 0; k < kSteps; ++k) {
    // A scripted pose and velocity (they need not agree for this test).
    RigidState state;
    state.translation = paddleAt + Vec3(-Real(0.0001) * Real(k), 0, 0);
    state.linearVelocity = Vec3(-Real(0.05), 0, 0);
    state.angularVelocity = Vec3(0, 0, Real(1));
    state.rotation = Quat(Eigen::AngleAxis<Real>(Real(0.002) * Real(k), Vec3::UnitZ()));
    EXPECT_TRUE(world->setRigidState(id, state));
    run.stats.push_back(world->step({.tasks = tasks, .threads = threads}));
    run.loads.push_back(*world->load(id));
  }
  run.hash = world->stateHash();
  run.ids.assign(world->ids().begin(), world->ids().end());
  return run;
}

bool sameBits(const StepStats& a, const StepStats& b) {
  return std::memcmp(&a.dt, &b.dt, sizeof(double)) == 0 &&
         a.solverIterations == b.solverIterations &&
         std::memcmp(&a.avgDensityError, &b.avgDensityError, sizeof(double)) == 0 &&
         std::memcmp(&a.maxDensityError, &b.maxDensityError, sizeof(double)) == 0 &&
         std::memcmp(&a.maxSpeed, &b.maxSpeed, sizeof(double)) == 0 &&
         std::memcmp(&a.kineticEnergy, &b.kineticEnergy, sizeof(double)) == 0 &&
         a.escapedParticles == b.escapedParticles &&
         a.activeBoundaryParticles == b.activeBoundaryParticles && a.flags == b.flags;
}

bool sameBits(const BoundaryLoad& a, const BoundaryLoad& b) {
  return std::memcmp(a.force.data(), b.force.data(), 3 * sizeof(Real)) == 0 &&
         std::memcmp(a.torque.data(), b.torque.data(), 3 * sizeof(Real)) == 0;
}

TEST(Determinism, GivesBitIdenticalStateWhenRunOnOneTwoOrThreeThreads) {
  const SceneRun one = runScene(1);
  ASSERT_EQ(one.stats.size(), std::size_t(kSteps));
  for (int threads : {2, 3}) {
    const SceneRun many = runScene(threads);
    ASSERT_EQ(many.stats.size(), one.stats.size());
    EXPECT_EQ(many.hash, one.hash) << std::hex << "1 thread: 0x" << one.hash << ", " << std::dec
                                   << threads << " threads: 0x" << std::hex << many.hash;
    for (int k = 0; k < kSteps; ++k) {
      EXPECT_TRUE(sameBits(many.stats[std::size_t(k)], one.stats[std::size_t(k)]))
          << "step stats differ at step " << k << " with " << threads << " threads";
      EXPECT_TRUE(sameBits(many.loads[std::size_t(k)], one.loads[std::size_t(k)]))
          << "paddle load differs at step " << k << " with " << threads << " threads";
    }
    EXPECT_EQ(many.ids, one.ids);
  }
  // The scene does something: the fluid moves, the paddle is pushed, and the
  // particles were reordered (slots no longer in creation order).
  EXPECT_FALSE(std::is_sorted(one.ids.begin(), one.ids.end())) << "no reordering happened";
  EXPECT_GT(one.stats.back().kineticEnergy, 0);
  EXPECT_GT(one.loads.back().force.norm(), 0);
}

// A user's task system as a game engine might bind one: each task runs on
// `workers` fresh std::threads that claim chunks of minRange items from an
// atomic counter (so chunks and their order differ from the built-in
// pool's), and finishTask joins them.
struct SpawningTasks {
  std::uint32_t workers;
  struct Task {
    std::vector<std::thread> threads;
  };
  TaskSystem system() {
    TaskSystem t;
    t.workerCount = workers;
    t.userContext = this;
    t.enqueueTask = [](TaskCallback* fn, std::size_t count, std::size_t minRange, void* ctx,
                       void* user) -> void* {
      auto* self = static_cast<SpawningTasks*>(user);
      auto task = std::make_unique<Task>();
      auto next = std::make_shared<std::atomic<std::size_t>>(0);
      for (std::uint32_t w = 0; w < self->workers; ++w)
        task->threads.emplace_back([=] {
          for (;;) {
            const std::size_t begin = next->fetch_add(minRange);
            if (begin >= count) return;
            fn(begin, std::min(count, begin + minRange), w, ctx);
          }
        });
      ++self->tasks;
      return task.release();
    };
    t.finishTask = [](void* handle, void*) {
      std::unique_ptr<Task> task(static_cast<Task*>(handle));
      for (std::thread& th : task->threads) th.join();
    };
    return t;
  }
  std::size_t tasks = 0;
};

// The same scene under the built-in pool, a user's task system backed by
// std::thread and one thread gives the same bits, for both solvers.
TEST(Determinism, GivesBitIdenticalStateUnderAUserTaskSystem) {
  for (const std::string solver : {"wcsph", "dfsph"}) {
    const SceneRun serial = runScene(1, nullptr, solver);
    const SceneRun pool = runScene(2, nullptr, solver);
    SpawningTasks user{3};
    const TaskSystem system = user.system();
    const SceneRun spawned = runScene(0, &system, solver);
    EXPECT_GT(user.tasks, std::size_t(kSteps)) << "the user's task system was not used";
    ASSERT_EQ(spawned.stats.size(), serial.stats.size());
    EXPECT_EQ(pool.hash, serial.hash) << solver;
    EXPECT_EQ(spawned.hash, serial.hash) << solver << std::hex << ": one thread 0x" << serial.hash
                                         << ", user tasks 0x" << spawned.hash;
    for (int k = 0; k < kSteps; ++k) {
      EXPECT_TRUE(sameBits(spawned.stats[std::size_t(k)], serial.stats[std::size_t(k)]))
          << solver << ": step stats differ at step " << k;
      EXPECT_TRUE(sameBits(spawned.loads[std::size_t(k)], serial.loads[std::size_t(k)]))
          << solver << ": paddle load differs at step " << k;
    }
    EXPECT_EQ(spawned.ids, serial.ids);
  }
}

TEST(Determinism, GivesTheSameBitsWithAndWithoutDfsphsGradientCache) {
  // A step keeps each fluid pair's ∇W for its Jacobi iterations only below
  // a pair count (dfsph::kMaxCachedGradients); above it they recompute it.
  // Both must give the state to the bit, so the size of a scene never
  // changes its physics.
  const SceneRun cached = runScene(2, nullptr, "dfsph");
  dfsph::limitCachedGradients(0);
  const SceneRun uncached = runScene(2, nullptr, "dfsph");
  dfsph::limitCachedGradients(dfsph::kMaxCachedGradients);
  ASSERT_EQ(cached.stats.size(), uncached.stats.size());
  for (std::size_t k = 0; k < cached.stats.size(); ++k)
    EXPECT_TRUE(sameBits(cached.stats[k], uncached.stats[k])) << "step " << k;
  EXPECT_EQ(cached.hash, uncached.hash)
      << std::hex << "cached 0x" << cached.hash << ", uncached 0x" << uncached.hash;
}

TEST(Determinism, MatchesThePinnedHashWhenBuiltInFloat) {
  // The hash of positions and velocities after kSteps steps of the scene
  // above. It changes whenever the numbers do: if a change is intended,
  // update the constant to the value printed here, in the same commit.
  // Pinned for float builds (double builds compute other bits).
  constexpr std::uint64_t kPinnedHash = 0x2424924ce7a17e6bULL;
  if constexpr (!std::is_same_v<Real, float>) GTEST_SKIP() << "hash pinned for float builds";
  const std::uint64_t hash = runScene(2).hash;
  EXPECT_EQ(hash, kPinnedHash) << "state hash after " << kSteps << " steps is 0x" << std::hex
                               << hash << "; pinned 0x" << kPinnedHash;
}

}  // namespace
}  // namespace flotsam
