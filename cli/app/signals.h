#pragma once
// Private to the flotsam program: SIGINT and SIGTERM during a run
// (shared/scene-format.md, "Interrupted runs").

#include <atomic>

namespace flotsam::cli {

/// Installs handlers for SIGINT and SIGTERM and returns the flag they set.
/// The first signal stores its number in the flag (the run loop finishes the
/// step it is in and stops); a second one, of either kind, ends the process
/// at once with that signal's default action. A signal that was ignored when
/// the program started (a background job's SIGINT) stays ignored. Call once.
[[nodiscard]] const std::atomic<int>& installStopSignals();

}  // namespace flotsam::cli
