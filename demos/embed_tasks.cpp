// The fluid's parallel loops on the game's own job system: Flotsam starts no
// thread of its own. The "engine" here is a minimal job system (a queue and a
// few worker threads) standing in for a game engine's; binding one is the
// two callbacks of flotsam::TaskSystem.
#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/tank.h>
#include <flotsam/task_system.h>

#include <btBulletDynamicsCommon.h>

#include <condition_variable>
#include <cstdio>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

// The engine's job system: jobs go into a queue that worker threads drain;
// a batch is a counter that its jobs count down.
class JobSystem {
 public:
  explicit JobSystem(unsigned workers) {
    for (unsigned w = 0; w < workers; ++w) m_threads.emplace_back([this, w] { serve(w + 1); });
  }
  ~JobSystem() {
    {
      std::lock_guard lock(m_mutex);
      m_stop = true;
    }
    m_ready.notify_all();
    for (std::thread& t : m_threads) t.join();
  }
  unsigned threads() const { return unsigned(m_threads.size()) + 1; }  // workers and the caller

  struct Batch {
    int left = 0;
    std::condition_variable done;
  };
  // Queues `job` (called with the index of the thread that runs it) in `batch`.
  void submit(Batch& batch, std::function<void(unsigned)> job) {
    std::lock_guard lock(m_mutex);
    ++batch.left;
    m_jobs.push_back([&batch, job = std::move(job), this](unsigned thread) {
      job(thread);
      std::lock_guard lock(m_mutex);
      if (--batch.left == 0) batch.done.notify_all();
    });
    m_ready.notify_one();
  }
  void wait(Batch& batch) {
    std::unique_lock lock(m_mutex);
    batch.done.wait(lock, [&] { return batch.left == 0; });
  }

 private:
  void serve(unsigned thread) {
    std::unique_lock lock(m_mutex);
    for (;;) {
      m_ready.wait(lock, [&] { return m_stop || !m_jobs.empty(); });
      if (m_stop) return;
      auto job = std::move(m_jobs.front());
      m_jobs.pop_front();
      lock.unlock();
      job(thread);
      lock.lock();
    }
  }
  std::mutex m_mutex;
  std::condition_variable m_ready;
  std::deque<std::function<void(unsigned)>> m_jobs;
  std::vector<std::thread> m_threads;
  bool m_stop = false;
};

// flotsam::TaskSystem on the engine: a task becomes one job per worker, each
// a contiguous share of the range; the worker index is the engine's thread.
flotsam::TaskSystem bind(JobSystem& jobs) {
  flotsam::TaskSystem t;
  t.workerCount = jobs.threads();
  t.userContext = &jobs;
  t.enqueueTask = [](flotsam::TaskCallback* task, std::size_t count, std::size_t minRange,
                     void* taskContext, void* user) -> void* {
    auto& engine = *static_cast<JobSystem*>(user);
    auto* batch = new JobSystem::Batch;
    const std::size_t parts = std::min<std::size_t>(engine.threads() - 1, count / minRange);
    for (std::size_t k = 0; k < parts; ++k)
      engine.submit(*batch, [=](unsigned thread) {
        task(count * k / parts, count * (k + 1) / parts, thread, taskContext);
      });
    return batch;
  };
  t.finishTask = [](void* handle, void* user) {
    auto* batch = static_cast<JobSystem::Batch*>(handle);
    static_cast<JobSystem*>(user)->wait(*batch);
    delete batch;
  };
  return t;
}

int main() {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, btScalar(-9.81), 0));

  JobSystem engine(2);
  const flotsam::TaskSystem tasks = bind(engine);

  flotsam::FluidDef def;
  def.particleRadius = 0.015f;
  auto madeFluid = flotsam::FluidWorld::create(def);
  if (!madeFluid) return std::fprintf(stderr, "error: %s\n", madeFluid.error().c_str()), 1;
  std::unique_ptr<flotsam::FluidWorld> fluid = std::move(*madeFluid);
  flotsam::coupling::CouplingDef cdef;
  cdef.tasks = &tasks;           // the fluid's loops run on the engine's threads
  cdef.maxStepsPerTick = 2;      // and a frame takes at most two fluid steps
  cdef.budgetMaxIterations = 8;  // of at most 8 iterations per solve
  auto madeCoupling = flotsam::coupling::FluidCoupling::create(world, *fluid, cdef);
  if (!madeCoupling) return std::fprintf(stderr, "error: %s\n", madeCoupling.error().c_str()), 1;
  std::unique_ptr<flotsam::coupling::FluidCoupling> coupling = std::move(*madeCoupling);
  flotsam::coupling::TankDef tank;
  tank.box = {flotsam::Vec3(0, 0, 0), flotsam::Vec3(0.6f, 0.4f, 0.3f)};
  tank.fillDepth = 0.24f;
  if (const auto made = flotsam::coupling::makeTank(*coupling, tank); !made)
    return std::fprintf(stderr, "error: %s\n", made.error().c_str()), 1;

  int bound = 0, steps = 0;
  for (int frame = 0; frame < 60; ++frame) {
    world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60));
    const flotsam::coupling::TickStats& t = coupling->lastTick();
    steps += t.fluidSteps;
    bound += t.budgetBound ? 1 : 0;
  }
  std::printf(
      "%zu particles on %u engine threads: %d fluid steps in 60 frames, budget bound in %d\n",
      fluid->particleCount(), engine.threads(), steps, bound);
  return coupling->diverged() || steps == 0 ? 1 : 0;
}
