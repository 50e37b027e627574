#pragma once
// Private to the flotsam program: SIGINT and SIGTERM, for a run and for a
// sweep (shared/scene-format.md, "Interrupted runs"). A signal that was
// ignored when the program started (a background job's SIGINT) stays
// ignored in both.

#include <atomic>

namespace flotsam::cli {

/// For a run: installs handlers for SIGINT and SIGTERM and returns the flag
/// they set. The first signal stores its number in the flag (the run loop
/// finishes the step it is in and stops); a second one, of either kind, ends
/// the process at once with that signal's default action. Call once.
[[nodiscard]] const std::atomic<int>& installStopSignals();

/// What a sweep has received: the last signal's number (0 before any) and
/// how many arrived, each set from the handler.
struct SignalTally {
  const std::atomic<int>& last;
  const std::atomic<int>& count;
};

/// For a sweep, which passes each signal on to its runs: installs handlers
/// for SIGINT and SIGTERM that only count them, without SA_RESTART, so that
/// a signal wakes a wait for a child. Call once, instead of installStopSignals.
[[nodiscard]] SignalTally installCountingSignals();

/// In a child process between fork and exec: SIGINT and SIGTERM back to
/// their default actions.
void restoreDefaultStopSignals();

}  // namespace flotsam::cli
