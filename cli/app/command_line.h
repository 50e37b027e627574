#pragma once
// The `flotsam` program's command line (shared/scene-format.md, "Command line").

#include <flotsam/cli/surface_mesh.h>

#include <optional>
#include <string>
#include <vector>

namespace flotsam::cli {

/// What the user asked for.
enum class Command { Run, Check, Sweep, Help, Version };

/// A parsed command line.
struct CommandLine {
  Command command = Command::Help;
  /// For Sweep: the arguments after `sweep`, parsed by sweep.h.
  std::vector<std::string> sweepArgs;
  std::string scene;                   ///< the scene file, as given
  std::optional<std::string> outDir;   ///< --out
  std::vector<std::string> overrides;  ///< --set, in order
  /// --threads (≥ 1), 0 when not given. More than the machine's hardware
  /// threads is lowered to them, with a warning: results do not depend on
  /// the thread count, and threads past the hardware's only take turns.
  int threads = 0;
  bool vtk = false;      ///< --vtk
  bool png = false;      ///< --png
  bool html = false;     ///< --html
  bool ply = false;      ///< --ply
  bool surface = false;  ///< --surface
  /// --surface-voxel and --surface-smoothing (in particle radii), defaults otherwise.
  SurfaceSettings surfaceSettings;
  /// --checkpoint-every SECONDS (> 0, simulated), 0 when not given.
  double checkpointEvery = 0;
  bool resume = false;   ///< --resume
  bool quiet = false;    ///< --quiet
  bool profile = false;  ///< --profile
};

/// A command line, or what is wrong with it (no "error: " prefix).
struct [[nodiscard]] ParsedCommandLine {
  std::optional<CommandLine> value;
  std::string error;
  /// Full `warning: ...` lines about a usable command line (e.g. --threads
  /// lowered to the machine's hardware threads).
  std::vector<std::string> warnings;
};

/// Parses argv[1..argc).
[[nodiscard]] ParsedCommandLine parseCommandLine(int argc, const char* const* argv);

/// The text of `flotsam --help`.
[[nodiscard]] const char* usageText();

}  // namespace flotsam::cli
