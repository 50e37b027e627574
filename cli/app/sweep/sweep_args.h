#pragma once
// Private to the flotsam program: the command line of `flotsam sweep`.

#include "app/sweep/sweep.h"

#include <cstddef>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace flotsam::cli {

/// The arguments after `sweep`, as given.
struct SweepArgs {
  std::optional<std::string> scene;
  std::vector<SweepVariation> variations;
  std::vector<std::string> overrides;  // --set, the same for every run
  std::optional<std::string> outDir;
  int jobs = 1;
  bool jobsGiven = false;
  int threads = 0;  // 0: not given
  std::optional<double> within;
  std::vector<std::string> expect;
  std::vector<std::string> expectCurves;
  std::optional<std::string> emitJobs;
  std::optional<std::string> emitSlurm;
  std::optional<std::string> collectDir;
  std::optional<std::string> runOneDir;
  std::size_t runOneIndex = 0;
  bool quiet = false;
};

/// The usage lines of `flotsam sweep`.
[[nodiscard]] const char* sweepUsage();

/// Parses the arguments after `sweep` into `out`; an error message (no
/// "error: ") or empty.
[[nodiscard]] std::string parseSweepArgs(std::span<const char* const> argv, SweepArgs& out);

/// `p` made absolute and normal; `p` itself when that fails.
[[nodiscard]] std::filesystem::path absolutePath(const std::filesystem::path& p);

}  // namespace flotsam::cli
