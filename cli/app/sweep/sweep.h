#pragma once
// Private to the flotsam program: `flotsam sweep`, the Cartesian product of
// scene variations, each configuration one ordinary `flotsam run` into its
// own folder, then one collected table (README, "Sweeps").
//
// The sweep's folder holds sweep.json, the manifest: the scene, the
// variations and every configuration with its --set strings, so that
// `--collect DIR`, `--run-one DIR K` and the emitted job files work without
// the command line that made it.

#include <flotsam/result.h>

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace flotsam::cli {

/// One `--vary KEY=V1,V2,...`: a scene key (the --set path) and its values,
/// each as typed (JSON, or a bare string), in order.
struct SweepVariation {
  std::string key;
  std::vector<std::string> values;
};

/// One configuration of a sweep: one run.
struct SweepConfiguration {
  /// Folder under the sweep's folder, e.g. `002_particle_radius-0.02_solver-dfsph`.
  std::string dir;
  /// The varied values, one per variation, as typed.
  std::vector<std::string> values;
  /// The `--set KEY=VALUE` strings of this run: the sweep's --set, then one
  /// per variation.
  std::vector<std::string> overrides;
  /// Solver and kernel as the run uses them, e.g. `dfsph/cubic`: the runs of
  /// one family are compared with that family's finest run.
  std::string family;
  /// How coarse the run is, compared lexicographically (smaller is finer):
  /// particle radius (m), max density error, max divergence error, CFL,
  /// dt_max (s), fixed_dt (s, 0 when adaptive).
  std::vector<double> coarseness;
};

/// A sweep as sweep.json records it.
struct SweepManifest {
  std::filesystem::path scene;  ///< absolute path of the scene file
  std::vector<SweepVariation> variations;
  /// `--set KEY=VALUE` strings of every run, in order; each configuration's
  /// overrides start with them.
  std::vector<std::string> overrides;
  std::vector<SweepConfiguration> configurations;
  /// Threads per run (flotsam run --threads), ≥ 1.
  int threads = 1;
  /// Names of the scene's dynamic bodies (the ones compared over time).
  std::vector<std::string> dynamicBodies;
  /// Known answers as typed, `NAME.COLUMN[@T0:T1]=VALUE` (SweepExpect).
  std::vector<std::string> expect;
  /// Known curves, `NAME.COLUMN=FILE` with FILE absolute (SweepCurve).
  std::vector<std::string> expectCurves;
  /// --within: the largest body position difference from the reference, m,
  /// that the summary accepts; nullopt: no choice is named.
  std::optional<double> within;
};

/// One known answer, `--expect NAME.COLUMN=VALUE` or
/// `--expect NAME.COLUMN@T0:T1=VALUE`: NAME is a body's name (a bodies.csv
/// column) or `fluid` (a fluid.csv column). Without a window the run's
/// last-frame value is compared with VALUE; with one, the mean of its
/// frames with T0 ≤ time ≤ T1 (s), e.g. a floating body's height once it
/// has settled.
struct SweepExpect {
  std::string name;    ///< a body's name, or "fluid"
  std::string column;  ///< a column of bodies.csv or fluid.csv
  /// [T0, T1] in s, T0 ≤ T1; nullopt: the last frame.
  std::optional<std::pair<double, double>> window;
  double value = 0;   ///< the known answer, in the column's unit
  std::string label;  ///< the text before '=', e.g. "brick.y@1:1.5"
};

/// Parses an --expect; the problem when malformed. Does not check that the
/// name and column exist.
[[nodiscard]] Result<SweepExpect> parseSweepExpect(const std::string& text);

/// A known curve, `--expect-curve NAME.COLUMN=FILE`: FILE is a CSV with a
/// header line, then `time,value` rows (s, the column's unit) with times
/// increasing. Each run's column, interpolated linearly between its frames,
/// is compared at the curve's times inside the run's time range.
struct SweepCurve {
  std::string name;    ///< a body's name, or "fluid"
  std::string column;  ///< a column of bodies.csv or fluid.csv
  std::filesystem::path file;
  std::vector<double> time, value;  ///< the curve's points, ≥ 1
  std::string label;                ///< "NAME.COLUMN"
};

/// Parses an --expect-curve and reads its file; the problem (naming the
/// file and line) when either is malformed.
[[nodiscard]] Result<SweepCurve> parseSweepCurve(const std::string& text);

/// Splits `V1,V2,...` at the commas outside brackets and quotes, so that a
/// value may be a JSON array (`[0,-9.81,0],[0,-1.62,0]`). Empty values are kept.
[[nodiscard]] std::vector<std::string> splitSweepValues(const std::string& text);

/// The configurations of `variations`, the last variation changing fastest.
/// Family and coarseness are left empty (they need the scene read).
[[nodiscard]] std::vector<SweepConfiguration> sweepProduct(
    std::span<const SweepVariation> variations);

/// sweep.json's text for `manifest`.
[[nodiscard]] std::string manifestText(const SweepManifest& manifest);
/// Reads `dir`/sweep.json; an error naming the file when it is missing or
/// malformed.
[[nodiscard]] Result<SweepManifest> readManifest(const std::filesystem::path& dir);

/// `flotsam sweep ...` with argv[2..argc) as its arguments; returns the exit code.
[[nodiscard]] int sweepCommand(std::span<const char* const> args);

/// --collect: writes sweep.csv, sweep.png (when gnuplot is there) and
/// sweep.txt into `dir` from whatever runs have finished, and prints the
/// summary unless `quiet`. `expect`, `expectCurves` and `within`, when
/// given, replace the manifest's. Returns the exit code (0; 1 when nothing
/// could be written; 2 for a malformed known answer or curve).
[[nodiscard]] int collectSweep(const std::filesystem::path& dir,
                               const std::vector<std::string>& expect,
                               const std::vector<std::string>& expectCurves,
                               std::optional<double> within, bool quiet);

}  // namespace flotsam::cli
