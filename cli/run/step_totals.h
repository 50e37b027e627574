#pragma once
// Private to flotsam::scene: what a run adds up over its steps, what it saves
// of them in a checkpoint, and the rows of fluid.csv read off the world.

#include <flotsam/cli/runner.h>
#include <flotsam/fluid_world.h>
#include <flotsam/snapshot.h>

#include "run/csv_rows.h"

#include <cstdint>
#include <span>

namespace flotsam::cli {

/// Running figures over the good steps of a run.
struct StepTotals {
  std::uint64_t steps = 0;
  double iterations = 0;
  double divergenceIterations = 0;
  double errorTimesDt = 0;
  double time = 0;
  double maxError = 0;
  std::uint64_t unconverged = 0;

  /// Adds a step that was not flagged as diverged.
  void add(const StepStats& s);
};

/// The runner's figures that a resumed run carries on (checkpoint.h): the
/// totals, the wall time split (added to, not restored as a wall time), and
/// the last step's figures that a row repeats.
[[nodiscard]] SnapshotBytes saveFigures(const StepTotals& t, const RunSummary& summary,
                                        double tickSeconds, const StepStats& last);
/// Reads back what saveFigures wrote; false when `bytes` are not that.
[[nodiscard]] bool restoreFigures(std::span<const std::byte> bytes, StepTotals& t,
                                  RunSummary& summary, double& tickSeconds, StepStats& last);

/// Bounds, speed and energy of the fluid as it is now, for the t = 0 row.
[[nodiscard]] FluidRow initialRow(const FluidWorld& world);

/// Fills the parts of a row that are read off the world: counts and bounds.
/// False when a bound is not finite (the row must not be written).
[[nodiscard]] bool finishRow(const FluidWorld& world, double time, FluidRow& row);

}  // namespace flotsam::cli
