// A call into code we cannot trust with hostile input (assimp's importers:
// not ours, not hardened, and not instrumented, so a sanitizer cannot see
// their stray writes) runs in a child process. Whatever it does there (a
// wild write, an abort, a loop, an allocation without end), the caller gets
// an answer or a one-line problem, and its own memory is untouched.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

namespace flotsam::coupling {

struct IsolationLimits {
  double seconds = 60;                                ///< wall time before the child is killed
  std::size_t maxAnswerBytes = std::size_t(1) << 31;  ///< a longer answer is refused
};

struct IsolatedResult {
  bool ok = false;     ///< the work ran to its end and said it succeeded
  std::string answer;  ///< what the work wrote: its result, or its own problem when !ok
  std::string
      problem;  ///< why there is no answer (crash, time, size); empty when the work answered
};

/// Runs `work` in a forked child. `work` fills its string (the answer) and
/// returns true on success or false with the answer holding its message; the
/// child sends both back through a pipe and ends with _exit. The child's
/// fatal signals are its own: a crash is reported in `problem` ("crashed with
/// signal 11 (Segmentation fault)"), as is a child that is still running after
/// `limits.seconds` (it is killed) or an answer above `limits.maxAnswerBytes`.
/// Outside sanitizer builds the child's address space is limited to what the
/// process uses now plus the machine's memory, so runaway allocations fail in
/// the child. Call it from one thread at a time: fork copies only the caller's.
[[nodiscard]] IsolatedResult runIsolated(const std::function<bool(std::string&)>& work,
                                         const IsolationLimits& limits = {});

}  // namespace flotsam::coupling
