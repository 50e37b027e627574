#pragma once
// Private to the core: the one primitive every parallel loop goes through
// (task_system.h). A loop body given as a lambda is called per chunk of a
// range; exceptions thrown in a chunk (std::bad_alloc) reach the caller.
#include <flotsam/task_system.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <span>

namespace flotsam {

/// Fewest items a chunk is given by default: below this the loop bodies
/// (a few hundred nanoseconds an item at most) cost less than handing the
/// chunk to another thread.
inline constexpr std::size_t kMinRange = 256;

/// How a step's loops run: on a task system, or serially when there is none.
class Parallel {
 public:
  /// Serial.
  Parallel() = default;
  /// On `tasks` (null: serial); `tasks` outlives this.
  explicit Parallel(const TaskSystem* tasks) : m_tasks(tasks) {}
  /// On `tasks`, a loop over exactly costs.size() − 1 items cut into one
  /// range per worker of about equal cost instead of equal length:
  /// costs[i] is the running sum of the costs of the items before item i
  /// (non-decreasing, costs[0] = 0). Other loops are cut as usual. No
  /// loop's results depend on how it is cut; the particle loops are cut by
  /// neighbour counts, so that the threads finish together where some
  /// particles have twice the neighbours of others. `costs` outlives this.
  Parallel(const TaskSystem* tasks, std::span<const std::uint64_t> costs)
      : m_tasks(tasks), m_costs(costs) {}

  /// Worker indices the loop bodies may see, ≥ 1 (size of per-worker scratch).
  [[nodiscard]] std::uint32_t workers() const {
    return m_tasks ? std::max<std::uint32_t>(1, m_tasks->workerCount) : 1;
  }

  /// Calls body(begin, end, worker) over chunks that cover [0, n) once.
  template <class Body>
  void forRange(std::size_t n, Body&& body, std::size_t minRange = kMinRange) const {
    if (n == 0) return;
    minRange = std::max<std::size_t>(1, minRange);
    if (workers() == 1 || n <= minRange || !m_tasks->enqueueTask) {
      body(std::size_t(0), n, std::uint32_t(0));
      return;
    }
    if (m_costs.size() != n + 1 || m_costs.back() == 0) {
      run(n, body, minRange);
      return;
    }
    // One range per worker, cut where the running cost passes each share.
    const std::size_t parts = std::min<std::size_t>(workers(), n / minRange);
    const std::uint64_t total = m_costs.back();
    auto cut = [&](std::size_t k) -> std::size_t {
      if (k >= parts) return n;
      const std::uint64_t share = total / parts * k + total % parts * k / parts;
      const auto at = std::lower_bound(m_costs.begin(), m_costs.end(), share);
      return std::min(n, std::size_t(at - m_costs.begin()));
    };
    auto ranges = [&](std::size_t k0, std::size_t k1, std::uint32_t worker) {
      for (std::size_t k = k0; k < k1; ++k) {
        const std::size_t begin = cut(k), end = cut(k + 1);
        if (begin < end) body(begin, end, worker);
      }
    };
    run(parts, ranges, 1);
  }

  /// Calls body(i) for every i in [0, n).
  template <class Body>
  void forEach(std::size_t n, Body&& body, std::size_t minRange = kMinRange) const {
    forRange(
        n,
        [&body](std::size_t begin, std::size_t end, std::uint32_t) {
          for (std::size_t i = begin; i < end; ++i) body(i);
        },
        minRange);
  }

 private:
  template <class Body>
  struct Job {
    Body* body;
    std::exception_ptr error;
    std::atomic<bool> failed{false};
    static void run(std::size_t begin, std::size_t end, std::uint32_t worker, void* ctx) noexcept {
      Job& job = *static_cast<Job*>(ctx);
      if (job.failed.load(std::memory_order_relaxed)) return;
      try {
        (*job.body)(begin, end, worker);
      } catch (...) {
        if (!job.failed.exchange(true)) job.error = std::current_exception();
      }
    }
  };

  template <class Body>
  void run(std::size_t n, Body& body, std::size_t minRange) const {
    Job<Body> job{&body, nullptr, false};
    void* task = m_tasks->enqueueTask(&Job<Body>::run, n, minRange, &job, m_tasks->userContext);
    if (task && m_tasks->finishTask) m_tasks->finishTask(task, m_tasks->userContext);
    if (job.error) std::rethrow_exception(job.error);
  }

  const TaskSystem* m_tasks = nullptr;
  std::span<const std::uint64_t> m_costs;
};

}  // namespace flotsam
