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
    Job<Body> job{&body, nullptr, false};
    void* task = m_tasks->enqueueTask(&Job<Body>::run, n, minRange, &job, m_tasks->userContext);
    if (task && m_tasks->finishTask) m_tasks->finishTask(task, m_tasks->userContext);
    if (job.error) std::rethrow_exception(job.error);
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

  const TaskSystem* m_tasks = nullptr;
};

}  // namespace flotsam
