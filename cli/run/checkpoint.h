#pragma once
// Private to flotsam::scene: checkpoint.bin, the whole state of a run at an
// output frame (shared/scene-format.md, --checkpoint-every and --resume):
// the build and the scene it belongs to, the frame, the CSV files' lengths,
// the runner's own figures, and the worlds (FluidCoupling::save or
// FluidWorld::save, and saveBulletState with the contact cache).

#include <flotsam/cli/world_builder.h>
#include <flotsam/result.h>
#include <flotsam/snapshot.h>

#include "run/run_outputs.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace flotsam::cli {

/// The checkpoint's file name in the output folder.
inline constexpr const char* kCheckpointFile = "checkpoint.bin";

/// Where a run stands at a checkpoint, besides its worlds.
struct CheckpointPlace {
  std::uint64_t frame = 0;  ///< the last output frame written
  double time = 0;          ///< its time, s
  std::uint64_t slot = 0;   ///< checkpoints are due at multiples of the interval: the last one's
  std::vector<RunOutputs::CsvSize> csv;  ///< the CSV files' lengths after that frame
  SnapshotBytes figures;                 ///< the runner's own running figures
};

/// Writes `dir`/checkpoint.bin (through a temporary and a rename) for the
/// run of `sceneFingerprint` at `place`, with the state of `world`. An
/// error when it cannot be written.
[[nodiscard]] Result<void> writeCheckpoint(const std::filesystem::path& dir,
                                           std::uint64_t sceneFingerprint,
                                           const CheckpointPlace& place, const SceneWorld& world);

/// Reads `dir`/checkpoint.bin and restores `world` from it; the place it was
/// written at, or an error naming the file and the reason (none there,
/// another build, scene or precision, corrupt, another world).
[[nodiscard]] Result<CheckpointPlace> resumeCheckpoint(const std::filesystem::path& dir,
                                                       std::uint64_t sceneFingerprint,
                                                       SceneWorld& world);

}  // namespace flotsam::cli
