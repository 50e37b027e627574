#pragma once
/// @file runner.h
/// Runs a validated Scene to its duration and writes the outputs of
/// shared/scene-format.md into a folder: fluid.csv and bodies.csv (a row per
/// output frame, the first at t = 0, flushed row by row), summary.json (at
/// the end, also after a divergence) and, on request, VTK and PNG frames.
/// Output frames land at t_k = k / output_fps (computed from k, never
/// accumulated), the last at `duration`; the step before a frame is limited
/// so that it ends there.

#include <flotsam/cli/scene.h>
#include <flotsam/cli/surface_mesh.h>
#include <flotsam/cli/world_builder.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace flotsam::cli {

/// Where Debian's libjs-three puts the single-file build of three.js, the
/// default of RunOptions::threeJs.
inline constexpr const char* kDefaultThreeJsPath = "/usr/share/javascript/three/three.min.js";

/// How to run a scene.
struct RunOptions {
  /// Folder for the outputs; created (with its parents) when missing.
  std::filesystem::path outDir;
  /// Threads of the fluid per step, ≥ 1; 0 uses defaultThreadCount()
  /// (task_system.h: OMP_NUM_THREADS when set, else the hardware threads).
  int threads = 0;
  /// Write frames/fluid_NNNNN.vtu, frames/bodies_NNNNN.vtu and their .pvd collections.
  bool vtk = false;
  /// Write frames/frame_NNNNN.png previews.
  bool png = false;
  /// Write view.html, the playback page (html_viewer.h), at the end of the
  /// run, also one that diverged or was interrupted.
  bool html = false;
  /// three.js, inlined into view.html; a run with `html` whose file cannot
  /// be read is refused as RunStatus::BadInput before anything is written.
  std::filesystem::path threeJs = kDefaultThreeJsPath;
  /// Write frames/fluid_NNNNN.ply point clouds (binary PLY).
  bool ply = false;
  /// Write frames/surface_NNNNN.obj: the water surface (reconstructed with
  /// `surfaceSettings`) and the bodies as meshes in their poses. Needs a
  /// build with OpenVDB (surfaceReconstructionAvailable()).
  bool surface = false;
  /// How --surface reconstructs the water (voxel size and smoothing, in r).
  SurfaceSettings surfaceSettings;
  /// Draw a progress bar on stderr (only when stderr is a terminal).
  bool progress = false;
  /// When not null: a flag a signal handler sets to the signal's number
  /// (e.g. SIGINT). Once it is non-zero the run finishes the step it is in
  /// (with bodies, the Bullet tick), writes no further frame, writes
  /// summary.json with status "interrupted" and ends as
  /// RunStatus::Interrupted. Polled after every step; not owned.
  const std::atomic<int>* stopSignal = nullptr;
  /// When set: called on the run's thread after every step, before
  /// `stopSignal` is read, so that a caller that cannot take signals in a
  /// handler (Python, whose handlers run on its main thread when asked) may
  /// look for one and set the flag there. Not called before the first step.
  std::function<void()> betweenSteps;
  /// --checkpoint-every: when > 0, the run's whole state (fluid, coupling,
  /// Bullet's bodies and contact cache, the run's own figures and the CSV
  /// files' lengths) is written to checkpoint.bin in `outDir` at the first
  /// output frame at or after every multiple of this many simulated
  /// seconds, through checkpoint.bin.tmp and a rename. 0: no checkpoints.
  /// A run stopped by `stopSignal` writes none of its own: it stops inside
  /// a frame, and resumes from its last checkpoint.
  double checkpointEvery = 0;
  /// --resume: continue the run in `outDir` from its checkpoint.bin: the CSV
  /// files are cut back to the checkpoint's frame and continued, and every
  /// row and frame after it is bit-identical to those of a run that never
  /// stopped. Refused as RunStatus::BadCheckpoint when there is no
  /// checkpoint, or one of another scene, build or precision.
  bool resume = false;
  /// Names the scene as the user gave it (e.g. a hash of the scene file's
  /// bytes and the --set overrides), saved in checkpoints; a checkpoint
  /// with another is refused. 0: a hash of the scene's name, file name and
  /// overrides.
  std::uint64_t sceneFingerprint = 0;
  /// Called once at the end of a run that reached its duration or diverged,
  /// with the world as it is then (e.g. for a demo's own report). Optional.
  std::function<void(const SceneWorld&)> onFinish;
  /// Called after each output frame but the first (t = 0) is written, with
  /// the world at that frame's time (s), e.g. to average a measurement over
  /// frames. Optional.
  std::function<void(const SceneWorld&, double time)> onFrame;
};

/// How a run ended.
enum class RunStatus {
  Ok,        ///< reached the duration
  Diverged,  ///< stopped at a step flagged non-finite, escaped or collapsed; outputs valid up to it
  Failed,    ///< could not run or write its outputs (e.g. the folder is not writable)
  BadInput,  ///< the scene could not be set up (buildSceneWorld refused it); nothing written
  Interrupted,  ///< stopped at RunOptions::stopSignal; outputs valid up to the last frame
  /// --resume found no checkpoint, or one it refuses (another scene, build
  /// or precision, corrupt, or a folder whose CSV files do not match it);
  /// the message names the file and the reason. Nothing written.
  BadCheckpoint,
};

/// Figures of a run, as written to summary.json.
struct RunSummary {
  double wallSeconds = 0;             ///< wall-clock time of the whole run, s
  double simulatedSeconds = 0;        ///< simulated time reached, s
  std::uint64_t steps = 0;            ///< time steps taken
  std::size_t fluidParticles = 0;     ///< fluid particles
  std::size_t boundaryParticles = 0;  ///< boundary samples of all sets
  double avgSolverIterations = 0;     ///< mean pressure-solver iterations per step
  /// Of avgSolverIterations, DFSPH's divergence solve's (0 for WCSPH).
  double avgDivergenceIterations = 0;
  double avgDensityError =
      0;  ///< time average (weighted by dt) of the per-step average density error
  double maxDensityError = 0;          ///< largest per-step maximum density error
  int threads = 0;                     ///< threads of the fluid used
  std::uint64_t frames = 0;            ///< output frames (fluid.csv rows) written
  std::uint64_t unconvergedSteps = 0;  ///< steps whose iterative solver stopped at max_iterations
  /// Where the wall time went, s: fluid steps, the coupling's own work in
  /// Bullet's ticks (poses, loads, sub-cycling), the rest of Bullet's
  /// stepSimulation, and writing outputs. Set-up is the remainder of wallSeconds.
  double fluidSeconds = 0;
  /// fluidSeconds split by the fluid's phases (summed StepStats::times).
  StepTimes fluidPhases;
  double couplingSeconds = 0;
  double bulletSeconds = 0;
  double outputSeconds = 0;
  /// The fluid's arrays at the end of the run, bytes (FluidWorld::memory),
  /// by what they grow with, in MemoryScale's order: particles, fluid pairs,
  /// boundary pairs, samples, cells, other.
  std::array<std::size_t, 6> memoryBytes{};
};

/// The result of runScene.
struct [[nodiscard]] RunResult {
  /// How the run ended.
  RunStatus status = RunStatus::Failed;
  /// For Diverged: the time, the step, the reason and the setting to change;
  /// for Failed: what went wrong. Empty when Ok. No "error: " prefix.
  std::string message;
  /// The run's figures (as far as it got).
  RunSummary summary;
  /// For Interrupted: the signal's number (RunOptions::stopSignal's value).
  int signal = 0;
};

/// The output frame times of a run: t_k = k / fps for k = 0, 1, … while below
/// the duration (within a millionth of a frame interval), and the duration last.
struct FrameSchedule {
  double duration = 0;  ///< s, > 0
  double fps = 0;       ///< frames per simulated second, > 0

  /// Frames including the one at t = 0.
  [[nodiscard]] std::uint64_t count() const;
  /// Time of frame k (0 ≤ k < count()), s.
  [[nodiscard]] double time(std::uint64_t k) const;
};

/// A frame's time and the world's are taken as equal within this fraction of
/// a frame interval: the world adds up its steps in floating point, and
/// without a tolerance a rounding residue would cost a step of 1e-17 s.
inline constexpr double kFrameTimeTolerance = 1e-6;

/// The dtLimit (StepContext) of `world`'s next step towards the time
/// `target` (s), as a run steps a fluid without bodies to its frames: the
/// remaining time, or half of it where one step would leave a sliver (a
/// step of nanoseconds, over which DFSPH's pressures are huge). Step while
/// `target − time()` exceeds a tolerance (kFrameTimeTolerance of an output
/// interval in a run). `longestStep`: fixed_dt when set, else dt_max, s.
[[nodiscard]] double stepLimitTowards(const FluidWorld& world, double target, double longestStep);

/// Longest Bullet tick in a scene with bodies, s: contacts between bodies are
/// resolved at this rate (the fluid takes its own, shorter steps inside).
inline constexpr double kMaxBulletTick = 1.0 / 240;

/// A body may go this many times the scene's largest side past the scene's
/// box before it counts as thrown out (splashes throw light bodies high, a
/// body may fall off the edge of a container).
inline constexpr double kBodyDomainMargin = 10;
/// The speed bound's factor over the free-fall speed across the domain plus
/// the fastest initial speed: what gravity alone can give a body inside the
/// domain, doubled for what the fluid can hand on (jets of a splash).
inline constexpr double kBodySpeedSafety = 2;
/// Gravity, m/s², the speed bound assumes at least: a scene without gravity
/// gets the bound of one under standard gravity, so that drift near rest
/// never counts as a blow-up.
inline constexpr double kBodyBoundMinGravity = 9.80665;

/// The data rows of a CSV file a run wrote (fluid.csv, bodies.csv), each
/// split at its commas, the header left out; empty when the file cannot be
/// read. For demos and benchmarks that read a run back.
[[nodiscard]] std::vector<std::vector<std::string>> readCsvRows(const std::filesystem::path& path);

/// Builds the scene's world and runs it, writing the outputs into
/// `options.outDir`. Nothing is created or written when the world cannot be
/// built. Never throws for a bad folder or a blow-up; see RunResult.
///
/// Divergence: the run stops as RunStatus::Diverged when a fluid step is
/// flagged (non-finite, escaped, collapsed time step), when a body's state
/// is non-finite, its centre of mass leaves the scene's domain (the box of
/// the container, the fluid blocks and the bodies at the start, grown by
/// kBodyDomainMargin times its largest side on every side) or it moves
/// faster than the scene's speed bound (kBodySpeedSafety times the speed of
/// a fall across the domain's height, plus the fastest initial speed of a
/// body's centre or rim), and when a frame would hold NaN or inf. No output
/// ever holds NaN or inf.
[[nodiscard]] RunResult runScene(const Scene& scene, const RunOptions& options);

}  // namespace flotsam::cli
