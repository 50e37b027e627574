#pragma once
// Private to the flotsam program: its exit codes, the one table main, sweep
// and the sweep's collection use (shared/scene-format.md, "Exit codes").

#include <csignal>

namespace flotsam::cli {

/// How the program ends.
enum ExitCode : int {
  kExitOk = 0,        ///< finished (a sweep: every run finished or diverged)
  kExitFailure = 1,   ///< another failure: a folder not writable, a run that failed
  kExitBadInput = 2,  ///< bad input: the command line, a scene, a checkpoint
  kExitDiverged = 3,  ///< the simulation diverged; the outputs are valid up to it
};

/// The code of a program ended by `signal` (or stopped by it, as a run is by
/// SIGINT and SIGTERM): 128 plus its number, as the shells report it.
[[nodiscard]] constexpr int exitCodeForSignal(int signal) { return 128 + signal; }

/// Whether `code` is that of a run stopped by SIGINT or SIGTERM (130, 143).
[[nodiscard]] constexpr bool isInterruptedExit(int code) {
  return code == exitCodeForSignal(SIGINT) || code == exitCodeForSignal(SIGTERM);
}

/// Whether `code` is that of a run that went to its end: finished or diverged.
[[nodiscard]] constexpr bool isFinishedExit(int code) {
  return code == kExitOk || code == kExitDiverged;
}

}  // namespace flotsam::cli
