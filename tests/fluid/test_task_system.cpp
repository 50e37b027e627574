// The task interface: the built-in pool runs every item exactly once, never
// gives one worker index to two chunks at once, passes exceptions to the
// caller, and sleeps when idle instead of spinning.
#include <flotsam/task_system.h>

#include "parallel.h"  // the core's own, from src/

#include <gtest/gtest.h>

#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <new>
#include <thread>
#include <vector>

namespace flotsam {
namespace {

double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

TEST(ThreadPool, RunsEveryItemExactlyOnceForAnyCountAndRange) {
  for (int threads : {1, 2, 3, 8}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.threadCount(), threads);
    const Parallel par(&pool.taskSystem());
    for (std::size_t n :
         {std::size_t(0), std::size_t(1), std::size_t(255), std::size_t(257), std::size_t(10007)})
      for (std::size_t range : {std::size_t(1), std::size_t(64), kMinRange}) {
        std::vector<std::atomic<int>> hits(n);
        par.forEach(
            n, [&](std::size_t i) { hits[i].fetch_add(1); }, range);
        for (std::size_t i = 0; i < n; ++i)
          ASSERT_EQ(hits[i].load(), 1)
              << "item " << i << " of " << n << ", " << threads << " threads, range " << range;
      }
  }
}

TEST(Parallel, CutsALoopIntoRangesOfEqualCostThatCoverEveryItemOnce) {
  // Items whose costs differ a hundredfold along the range (a dense block
  // next to spray): each worker's range must hold its share of the total
  // cost to within one item's, and every item must run exactly once; with
  // costs of another length, or all zero, the loop is cut as usual.
  for (int threads : {2, 3, 8})
    for (std::size_t n : {std::size_t(257), std::size_t(1000), std::size_t(10007)}) {
      ThreadPool pool(threads);
      std::vector<std::uint64_t> costs(n + 1, 0);
      std::uint64_t largest = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const std::uint64_t cost = i < n / 3 ? 100 : 1 + i % 3;
        largest = std::max(largest, cost);
        costs[i + 1] = costs[i] + cost;
      }
      const Parallel par(&pool.taskSystem(), costs);
      std::vector<std::atomic<int>> hits(n);
      std::atomic<int> ranges{0};
      par.forRange(n, [&](std::size_t begin, std::size_t end, std::uint32_t) {
        ranges.fetch_add(1);
        for (std::size_t i = begin; i < end; ++i) hits[i].fetch_add(1);
      });
      for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(hits[i].load(), 1) << "item " << i;
      const std::size_t parts = std::min<std::size_t>(std::size_t(threads), n / kMinRange);
      EXPECT_LE(ranges.load(), int(parts));
      // The costs of one range: a worker may run two ranges (the pool hands
      // out parts to whichever thread is free), so compare the ranges' own.
      std::vector<std::uint64_t> rangeCosts;
      std::mutex lock;
      par.forRange(n, [&](std::size_t begin, std::size_t end, std::uint32_t) {
        std::lock_guard guard(lock);
        rangeCosts.push_back(costs[end] - costs[begin]);
      });
      const double share = double(costs[n]) / double(parts);
      for (std::uint64_t c : rangeCosts)
        EXPECT_NEAR(double(c), share, double(largest)) << threads << " threads, " << n << " items";
      for (const std::vector<std::uint64_t>& other :
           {std::vector<std::uint64_t>(n, 0), std::vector<std::uint64_t>(n + 1, 0)}) {
        const Parallel usual(&pool.taskSystem(), other);
        std::vector<std::atomic<int>> again(n);
        usual.forEach(n, [&](std::size_t i) { again[i].fetch_add(1); });
        for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(again[i].load(), 1) << "item " << i;
      }
    }
}

TEST(ThreadPool, NeverRunsTwoChunksOnOneWorkerAtOnce) {
  ThreadPool pool(4);
  const Parallel par(&pool.taskSystem());
  std::vector<std::atomic<int>> busy(par.workers());
  std::atomic<bool> clash{false};
  for (int round = 0; round < 200; ++round)
    par.forRange(
        4096,
        [&](std::size_t, std::size_t, std::uint32_t worker) {
          ASSERT_LT(worker, par.workers());
          if (busy[worker].fetch_add(1) != 0) clash = true;
          std::this_thread::yield();
          busy[worker].fetch_sub(1);
        },
        16);
  EXPECT_FALSE(clash.load());
}

TEST(ThreadPool, PassesAnExceptionFromAChunkToTheCaller) {
  ThreadPool pool(2);
  const Parallel par(&pool.taskSystem());
  EXPECT_THROW(par.forEach(100000,
                           [](std::size_t i) {
                             if (i == 77777) throw std::bad_alloc();
                           }),
               std::bad_alloc);
  // And the pool still works afterwards.
  std::atomic<std::size_t> sum{0};
  par.forEach(1000, [&](std::size_t i) { sum += i; });
  EXPECT_EQ(sum.load(), std::size_t(999 * 1000 / 2));
}

TEST(ThreadPool, SleepsWhenIdle) {
  // Spinning threads would spend about the idle wall time each in CPU.
  constexpr auto kIdle = std::chrono::milliseconds(300);
  // Allowance: the spin before sleeping (microseconds) plus scheduler noise.
  constexpr double kMaxIdleCpuSeconds = 0.03;
  ThreadPool pool(3);
  const Parallel par(&pool.taskSystem());
  std::atomic<std::size_t> sum{0};
  par.forEach(100000, [&](std::size_t i) { sum += i; });
  const double before = cpuSeconds();
  std::this_thread::sleep_for(kIdle);
  const double idle = cpuSeconds() - before;
  EXPECT_LT(idle, kMaxIdleCpuSeconds)
      << "the pool's threads used " << idle << " s of CPU in 0.3 s idle";
}

}  // namespace
}  // namespace flotsam
