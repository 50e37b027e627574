#pragma once
// Private to the flotsam program: a sweep's runs as child processes, each an
// ordinary `flotsam run` of this same program into its configuration's folder.

#include "app/sweep/sweep.h"

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>

namespace flotsam::cli {

/// What runSweepConfigurations did.
struct SweepRunReport {
  std::size_t ran = 0;       ///< runs started
  std::size_t finished = 0;  ///< of them, ended ok or diverged (exit 0 or 3)
  std::size_t failed = 0;    ///< of them, ended otherwise (a message names run.log)
  std::size_t skipped = 0;   ///< finished before (summary.json status ok or diverged)
  /// SIGINT or SIGTERM received (and passed on to the runs); 0 when none.
  int signal = 0;
  /// Exit code of the last run that ended (0 when none ran).
  int lastExitCode = 0;
};

/// This program's absolute path (/proc/self/exe).
[[nodiscard]] std::string selfExecutable();

/// Whether the run in `runDir` has finished: its summary.json says ok or diverged.
[[nodiscard]] bool sweepRunFinished(const std::filesystem::path& runDir);

/// Runs the configurations `indices` of `manifest` (its folder `dir`) that
/// have not finished, at most `jobs` (≥ 1) at a time, each as
/// `flotsam run SCENE --out DIR/<config> --quiet --threads T --set ...`
/// with its stdout and stderr in `<config>/run.log`. After each one ends,
/// `<config>/resources.json` records its exit code, wall seconds and peak
/// resident memory (the child's getrusage). SIGINT and SIGTERM are passed on
/// to the running runs (which stop at the end of their step and say so in
/// their summary.json) and start no more. Unless `quiet`, one line per run
/// on stderr.
[[nodiscard]] SweepRunReport runSweepConfigurations(const SweepManifest& manifest,
                                                    const std::filesystem::path& dir,
                                                    std::span<const std::size_t> indices, int jobs,
                                                    bool quiet);

}  // namespace flotsam::cli
