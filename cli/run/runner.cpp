// The run loop, phase by phase (SceneRun): the world built, the outputs
// opened (or a checkpoint resumed), the first frame, then each frame's steps
// (Bullet ticks with the fluid inside, or fluid steps alone), its row, its
// files and its checkpoint, and at the end the summary. Divergence:
// divergence.cpp; what is written where: run_outputs.cpp.

#include <flotsam/cli/runner.h>

#include <flotsam/cli/world_builder.h>

#include "output/html_viewer.h"
#include "run/checkpoint.h"
#include "run/divergence.h"
#include "run/progress.h"
#include "run/run_outputs.h"
#include "run/step_totals.h"
#include "world/bullet_bodies.h"

#include "invariants.h"  // the core's FLOTSAM_ASSERT, from src/

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace flotsam::cli {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The scene's fingerprint when the caller gives none.
std::uint64_t defaultSceneFingerprint(const Scene& scene) {
  std::string text = scene.name + '\n' + scene.sourceName + '\n';
  for (const std::string& o : scene.overrides) text += o + '\n';
  return fnv1a64(std::as_bytes(std::span(text.data(), text.size())));
}

// One run of a scene. Each phase returns false when the run ends there:
// `m_result` then says how (a refusal, a failure); a run that diverges or is
// interrupted goes on to its summary instead (m_diverged, m_interrupted).
class SceneRun {
 public:
  SceneRun(const Scene& scene, const RunOptions& options)
      : m_scene(scene),
        m_options(options),
        m_start(Clock::now()),
        m_threads(options.threads > 0 ? options.threads : defaultThreadCount()),
        m_schedule{scene.simulation.duration, scene.simulation.outputFps} {}
  SceneRun(const SceneRun&) = delete;
  SceneRun& operator=(const SceneRun&) = delete;

  RunResult run();

 private:
  bool buildWorld();
  bool openOutputs();
  bool resumeFromCheckpoint();
  bool writeFirstFrame();
  bool writeFrames();
  void tickBodiesTo(double target, ProgressBar& progress);
  void stepFluidTo(double target, ProgressBar& progress);
  bool takeFrameRow(std::uint64_t k, double target);
  bool writeFrameFiles(std::uint64_t k, double target);
  bool checkpointAfter(std::uint64_t k, double target);
  void finishSummary();
  bool writeEndFiles();

  // A fluid step's figures, from the coupling's steps or the loop's own.
  void onFluidStep(const StepStats& s);
  // True once a stop signal has come (and m_interrupted is set).
  bool stopRequested();
  // False (and m_diverged set) when frame k would hold NaN or inf.
  bool frameIsFinite(std::uint64_t k);
  bool stopped() const { return m_diverged || m_interrupted; }
  bool refuse(RunStatus status, std::string message);
  bool fail(std::string message);

  const Scene& m_scene;
  const RunOptions& m_options;
  const Clock::time_point m_start;
  const int m_threads;
  const FrameSchedule m_schedule;
  RunResult m_result;
  RunSummary& m_summary = m_result.summary;

  StepTotals m_totals;
  std::uint64_t m_rescuedSinceRow = 0;  // confinement rescues since the last fluid.csv row
  StepStats m_stats;                    // of the last step taken
  double m_tickSeconds = 0;             // inside stepSimulation
  std::string m_threeJs;
  std::optional<SceneWorld> m_world;
  FluidWorld* m_fluid = nullptr;
  std::uint64_t m_fingerprint = 0;
  std::optional<RunOutputs> m_outputs;
  FluidRow m_row;
  // The watch's bounds come from the scene's start, also in a resumed run.
  std::optional<BodyWatch> m_watch;
  std::optional<CheckpointPlace> m_resumed;
  std::uint64_t m_checkpointSlot = 0;
  std::optional<DivergedAt> m_diverged;
  std::optional<DivergedAt> m_interrupted;
};

bool SceneRun::refuse(RunStatus status, std::string message) {
  m_result.status = status;
  m_result.message = std::move(message);
  return false;
}

bool SceneRun::fail(std::string message) {
  m_result.status = RunStatus::Failed;
  m_result.message = std::move(message);
  m_summary.wallSeconds = secondsSince(m_start);
  return false;
}

void SceneRun::onFluidStep(const StepStats& s) {
  m_stats = s;
  StepTimes& p = m_summary.fluidPhases;
  p.search += s.times.search;
  p.density += s.times.density;
  p.nonPressure += s.times.nonPressure;
  p.pressure += s.times.pressure;
  p.integrate += s.times.integrate;
  if (!(s.flags & kDivergenceFlags)) {
    m_totals.add(s);
    m_rescuedSinceRow += s.rescuedParticles;
  }
}

bool SceneRun::stopRequested() {
  if (m_options.betweenSteps) m_options.betweenSteps();
  const int signal =
      m_options.stopSignal ? m_options.stopSignal->load(std::memory_order_relaxed) : 0;
  if (signal == 0) return false;
  m_result.signal = signal;
  m_interrupted = DivergedAt{m_fluid->time(), m_fluid->steps(),
                             std::string("interrupted by ") + signalName(signal)};
  return true;
}

bool SceneRun::frameIsFinite(std::uint64_t k) {
  std::string bad = m_outputs->findNonFinite(m_row);
  if (bad.empty()) return true;
  m_diverged =
      DivergedAt{m_fluid->time(), m_fluid->steps(),
                 "frame " + std::to_string(k) + " would hold a value that is not finite (" + bad +
                     "): lower simulation.dt_max or simulation.cfl"};
  return false;
}

// three.js (before the world: a run that cannot write its page does not
// start, and it is read once), the world, and the refusals that need it.
bool SceneRun::buildWorld() {
  if (m_options.html) {
    Result<std::string> threeJs = readThreeJs(m_options.threeJs);
    if (!threeJs)
      return refuse(RunStatus::BadInput,
                    "--html: three.js " + m_options.threeJs.string() + ": " + threeJs.error());
    m_threeJs = std::move(*threeJs);
  }
  SceneWorldResult built =
      buildSceneWorld(m_scene, m_threads, [this](const StepStats& s) { onFluidStep(s); });
  if (!built.ok()) return refuse(RunStatus::BadInput, built.error());
  for (const std::string& line : built->warnings) std::fprintf(stderr, "%s\n", line.c_str());
  if (m_options.resume && m_options.html)
    return refuse(RunStatus::BadInput,
                  "--html cannot be combined with --resume: view.html is recorded from the "
                  "frames of one process");
  m_world = std::move(*built);
  m_fluid = m_world->world.get();
  FLOTSAM_ASSERT(m_fluid != nullptr, "a world that was built has a fluid");
  m_fingerprint =
      m_options.sceneFingerprint ? m_options.sceneFingerprint : defaultSceneFingerprint(m_scene);
  m_summary.threads = m_threads;
  m_summary.fluidParticles = m_fluid->particleCount();
  m_summary.boundaryParticles = m_fluid->boundaryParticleCount();
  return true;
}

bool SceneRun::openOutputs() {
  FLOTSAM_ASSERT(m_world.has_value(), "the outputs are opened on a built world");
  m_outputs.emplace(m_scene, m_options, *m_world, std::move(m_threeJs));
  if (m_world->bodies) m_watch = watchBodies(m_scene, *m_world->bodies);
  if (m_options.resume) {
    if (!resumeFromCheckpoint()) return false;
  } else if (const Result<void> opened = m_outputs->open(); !opened) {
    return fail(opened.error());
  }
  m_checkpointSlot = m_resumed ? m_resumed->slot : 0;
  return true;
}

// The checkpoint's world and figures, and the CSV files cut back to it.
bool SceneRun::resumeFromCheckpoint() {
  const std::filesystem::path& dir = m_options.outDir;
  Result<CheckpointPlace> place = resumeCheckpoint(dir, m_fingerprint, *m_world);
  if (!place) return refuse(RunStatus::BadCheckpoint, place.error());
  if (!restoreFigures(place->figures, m_totals, m_summary, m_tickSeconds, m_stats))
    return refuse(RunStatus::BadCheckpoint,
                  (dir / kCheckpointFile).string() + ": corrupt: the run's figures");
  // The CSV files must still hold what they held at the checkpoint.
  for (const RunOutputs::CsvSize& c : place->csv) {
    std::error_code ec;
    const std::uintmax_t have = std::filesystem::file_size(dir / c.name, ec);
    if (ec || have < c.bytes)
      return refuse(RunStatus::BadCheckpoint,
                    (dir / c.name).string() + ": " +
                        (ec ? std::string("missing") : std::to_string(have) + " bytes") +
                        ", shorter than the " + std::to_string(c.bytes) + " bytes it had at " +
                        kCheckpointFile + ": not the run the checkpoint belongs to");
  }
  m_resumed = std::move(place).take();
  if (const Result<void> resumed = m_outputs->resume(
          m_resumed->csv, m_resumed->frame, [&](std::uint64_t k) { return m_schedule.time(k); });
      !resumed)
    return fail(resumed.error());
  m_summary.frames = m_resumed->frame + 1;
  return true;
}

// Frame 0, at t = 0 (not in a resumed run).
bool SceneRun::writeFirstFrame() {
  if (m_resumed) return true;
  const auto outputStart = Clock::now();
  // Not after a restore: computing densities reorders the particles at
  // step 0 of a reordering interval, which the run that never stopped
  // did not do there.
  m_fluid->computeDensities(m_threads);
  m_row = initialRow(*m_fluid);
  if (!finishRow(*m_fluid, 0.0, m_row)) return fail("the initial fluid state is not finite");
  if (m_watch) {
    if (auto trouble = bodyTrouble(*m_watch, *m_world->bodies))
      m_diverged = DivergedAt{m_fluid->time(), m_fluid->steps(), *trouble};
  }
  if (!m_diverged && frameIsFinite(0)) {
    if (const Result<void> written = m_outputs->writeFrame(0, m_row); !written)
      return fail(written.error());
    m_summary.frames = 1;
  }
  m_summary.outputSeconds += secondsSince(outputStart);
  return true;
}

// Bullet ticks of at most kMaxBulletTick to `target`, the fluid advancing inside
// each (coupling::FluidCoupling). One variable-size tick per call
// (maxSubSteps 0), so that Bullet never rounds a tick away.
void SceneRun::tickBodiesTo(double target, ProgressBar& progress) {
  FLOTSAM_ASSERT(m_watch.has_value(), "a scene with bodies watches them");
  SceneBodies& bodies = *m_world->bodies;
  const double tolerance = kFrameTimeTolerance / m_scene.simulation.outputFps;
  const double span = target - m_fluid->time();
  const int ticks =
      span > tolerance ? std::max(1, int(std::ceil(span / kMaxBulletTick - 1e-9))) : 0;
  for (int tick = 0; tick < ticks; ++tick) {
    const auto tickStart = Clock::now();
    bodies.world().stepSimulation(btScalar(span / ticks), 0);
    m_tickSeconds += secondsSince(tickStart);
    if (bodies.coupling().diverged()) {
      const coupling::CouplingReport report = bodies.coupling().takeReport();
      m_diverged = DivergedAt{
          m_fluid->time(), m_fluid->steps(),
          divergenceReason(report.flags & kDivergenceFlags, report.last, *m_fluid, m_scene)};
      return;
    }
    if (auto trouble = bodyTrouble(*m_watch, bodies)) {
      m_diverged = DivergedAt{m_fluid->time(), m_fluid->steps(), *trouble};
      return;
    }
    if (stopRequested()) return;
    progress.update(m_fluid->time(), m_fluid->steps());
  }
}

}  // namespace

double stepLimitTowards(const FluidWorld& world, double target, double longestStep) {
  const double remaining = target - world.time();
  if (remaining < 2 * longestStep) {
    // Two even steps rather than a full one and a sliver. A remainder
    // within half the tolerance of one step is one step: the core rounds
    // dt_max through Real, and the residue it leaves is under the tolerance.
    const double next = world.nextTimeStep();
    if (remaining > next * (1 + 0.5 * kFrameTimeTolerance) && remaining < 2 * next)
      return remaining / 2;
  }
  return remaining;
}

namespace {

// Fluid steps to `target` (a scene without bodies).
void SceneRun::stepFluidTo(double target, ProgressBar& progress) {
  FluidWorld& world = *m_fluid;
  const double tolerance = kFrameTimeTolerance / m_scene.simulation.outputFps;
  // No step is longer than this, so steps far from a frame need no look-ahead.
  const double longestStep = m_scene.simulation.fixedDt.value_or(m_scene.simulation.dtMax);
  while (target - world.time() > tolerance) {
    const double limit = stepLimitTowards(world, target, longestStep);
    const double before = world.time();
    const auto stepStart = Clock::now();
    onFluidStep(world.step({.dtLimit = limit, .threads = m_threads}));
    m_summary.fluidSeconds += secondsSince(stepStart);
    std::uint32_t bad = m_stats.flags & kDivergenceFlags;
    if (!(world.time() > before)) bad |= kStepDtCollapsed;
    if (bad) {
      m_diverged =
          DivergedAt{world.time(), world.steps(), divergenceReason(bad, m_stats, world, m_scene)};
      return;
    }
    if (stopRequested()) return;
    progress.update(world.time(), world.steps());
  }
}

// Frame k's fluid.csv row: the last step's figures, the world's bounds.
// False (and m_diverged set) when it is not finite.
bool SceneRun::takeFrameRow(std::uint64_t k, double target) {
  m_row = FluidRow{};
  m_row.rescuedParticles = m_rescuedSinceRow;
  m_rescuedSinceRow = 0;
  if (m_totals.steps > 0) {
    m_row.dt = m_stats.dt;
    m_row.avgDensityError = m_stats.avgDensityError;
    m_row.maxDensityError = m_stats.maxDensityError;
    m_row.solverIterations = m_stats.solverIterations;
    m_row.maxSpeed = m_stats.maxSpeed;
    m_row.kineticEnergy = m_stats.kineticEnergy;
    m_row.awakeParticles = m_stats.awakeParticles;
  } else {
    m_row.awakeParticles = m_fluid->particleCount();
  }
  if (!finishRow(*m_fluid, target, m_row)) {
    m_diverged = DivergedAt{m_fluid->time(), m_fluid->steps(),
                            divergenceReason(kStepNonFinite, m_stats, *m_fluid, m_scene)};
    return false;
  }
  return frameIsFinite(k);
}

bool SceneRun::writeFrameFiles(std::uint64_t k, double target) {
  const auto outputStart = Clock::now();
  if (const Result<void> written = m_outputs->writeFrame(k, m_row); !written)
    return fail(written.error());
  m_summary.outputSeconds += secondsSince(outputStart);
  m_summary.frames = k + 1;
  if (m_options.onFrame) m_options.onFrame(*m_world, target);
  return true;
}

// A checkpoint at the first frame at or after each multiple of the interval
// (frames are where the CSV files can be cut back and the Bullet ticks
// begin), none at the last frame.
bool SceneRun::checkpointAfter(std::uint64_t k, double target) {
  if (!(m_options.checkpointEvery > 0) || k + 1 >= m_schedule.count()) return true;
  const auto slot =
      std::uint64_t(std::floor(target / m_options.checkpointEvery + kFrameTimeTolerance));
  if (slot <= m_checkpointSlot) return true;
  m_checkpointSlot = slot;
  const CheckpointPlace place{k, target, slot, m_outputs->csvSizes(),
                              saveFigures(m_totals, m_summary, m_tickSeconds, m_stats)};
  const auto outputStart = Clock::now();
  if (const Result<void> written =
          writeCheckpoint(m_options.outDir, m_fingerprint, place, *m_world);
      !written)
    return fail(written.error());
  m_summary.outputSeconds += secondsSince(outputStart);
  return true;
}

// Frames 1 to the last: each frame's steps, row, files and checkpoint.
bool SceneRun::writeFrames() {
  const std::uint64_t frames = m_schedule.count();
  ProgressBar progress(m_scene.simulation.duration,
                       m_options.progress && ProgressBar::stderrIsTerminal());
  for (std::uint64_t k = m_resumed ? m_resumed->frame + 1 : 1;
       k < frames && !m_diverged && !stopRequested(); ++k) {
    const double target = m_schedule.time(k);
    FLOTSAM_ASSERT(m_summary.frames == k, "frames are written in order, none left out");
    if (m_world->bodies)
      tickBodiesTo(target, progress);
    else
      stepFluidTo(target, progress);
    if (stopped()) break;
    if (!takeFrameRow(k, target)) break;
    if (!writeFrameFiles(k, target) || !checkpointAfter(k, target)) return false;
  }
  progress.finish();
  return true;
}

// The run's figures as summary.json has them, and how it ended.
void SceneRun::finishSummary() {
  const FluidWorld& world = *m_fluid;
  RunSummary& summary = m_summary;
  if (m_world->bodies) {
    const coupling::CouplingTimes& times = m_world->bodies->coupling().times();
    summary.fluidSeconds = times.fluidSeconds;
    summary.couplingSeconds = times.couplingSeconds;
    summary.bulletSeconds =
        std::max(0.0, m_tickSeconds - times.fluidSeconds - times.couplingSeconds);
  }
  summary.simulatedSeconds = world.time();
  summary.steps = world.steps();
  summary.fluidParticles = world.particleCount();  // emitters and drains change it
  summary.memoryBytes = {};
  for (const MemoryItem& item : world.memory())
    summary.memoryBytes[std::size_t(item.scale)] += item.bytes;
  summary.avgSolverIterations = m_totals.steps ? m_totals.iterations / double(m_totals.steps) : 0;
  summary.avgDivergenceIterations =
      m_totals.steps ? m_totals.divergenceIterations / double(m_totals.steps) : 0;
  summary.avgDensityError =
      m_totals.time > 0 ? m_totals.errorTimesDt / m_totals.time : m_row.avgDensityError;
  summary.maxDensityError = m_totals.maxError;
  summary.unconvergedSteps = m_totals.unconverged;
  const std::optional<DivergedAt>& stopped = m_diverged ? m_diverged : m_interrupted;
  if (stopped) {
    m_result.status = m_diverged ? RunStatus::Diverged : RunStatus::Interrupted;
    char when[96];
    std::snprintf(when, sizeof when, "%s at t = %.6g s (step %llu)",
                  m_diverged ? "diverged" : "interrupted", stopped->time,
                  static_cast<unsigned long long>(stopped->step));
    m_result.message =
        when + std::string(m_diverged ? ": " + stopped->reason
                                      : " by " + std::string(signalName(m_result.signal)));
  } else {
    m_result.status = RunStatus::Ok;
  }
  summary.wallSeconds = secondsSince(m_start);
}

bool SceneRun::writeEndFiles() {
  const std::optional<DivergedAt>& stopped = m_diverged ? m_diverged : m_interrupted;
  if (const Result<void> viewer = m_outputs->writeViewer(); !viewer) return fail(viewer.error());
  if (const Result<void> summary = m_outputs->writeSummary(m_result, stopped); !summary)
    return fail(summary.error());
  if (const Result<void> closed = m_outputs->close(); !closed) return fail(closed.error());
  return true;
}

RunResult SceneRun::run() {
  if (!buildWorld() || !openOutputs() || !writeFirstFrame() || !writeFrames()) return m_result;
  if (m_options.onFinish) m_options.onFinish(*m_world);
  finishSummary();
  writeEndFiles();
  return m_result;
}

}  // namespace

std::uint64_t FrameSchedule::count() const {
  if (!(duration > 0) || !(fps > 0)) return 1;
  // Frames k/fps strictly before the duration (less the tolerance), then the duration.
  const double x = duration * fps;
  const double last = std::ceil(x - kFrameTimeTolerance) - 1;
  return static_cast<std::uint64_t>(std::max(0.0, last)) + 2;
}

double FrameSchedule::time(std::uint64_t k) const {
  return k + 1 >= count() ? duration : double(k) / fps;
}

RunResult runScene(const Scene& scene, const RunOptions& options) {
  SceneRun run(scene, options);
  return run.run();
}

std::vector<std::vector<std::string>> readCsvRows(const std::filesystem::path& path) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    rows.push_back(std::move(cells));
  }
  return rows;
}

}  // namespace flotsam::cli
