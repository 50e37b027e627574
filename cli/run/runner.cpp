// The run loop: steps to each output time, watches for divergence, and hands
// the frames to RunOutputs.

#include <flotsam/cli/runner.h>

#include <flotsam/cli/world_builder.h>
#include <flotsam/coupling/body_watch.h>

#include "run/checkpoint.h"
#include "run/progress.h"
#include "run/run_outputs.h"
#include "world/bullet_bodies.h"

#include <csignal>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace flotsam::cli {

namespace {

using Clock = std::chrono::steady_clock;

constexpr std::uint32_t kDivergenceFlags = kStepNonFinite | kStepEscaped | kStepDtCollapsed;
// Longest Bullet tick in a scene with bodies, s: contacts between bodies are
// resolved at this rate (the fluid takes its own, shorter steps inside).
constexpr double kMaxTick = 1.0 / 240;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Bounds, speed and energy of the fluid as it is now, for the t = 0 row.
FluidRow initialRow(const FluidWorld& world) {
  FluidRow row;
  const double rho0 = double(world.def().restDensity);
  const auto rho = world.densities();
  double sum = 0, maxErr = 0;
  for (Real r : rho) {
    const double e = std::max(0.0, (double(r) - rho0) / rho0);
    sum += e;
    maxErr = std::max(maxErr, e);
  }
  row.avgDensityError = rho.empty() ? 0 : sum / double(rho.size());
  row.maxDensityError = maxErr;
  double v2sum = 0, v2max = 0;
  for (const Vec3& v : world.velocities()) {
    const double q = v.cast<double>().squaredNorm();
    v2sum += q;
    v2max = std::max(v2max, q);
  }
  row.maxSpeed = std::sqrt(v2max);
  row.kineticEnergy = 0.5 * double(world.particleMass()) * v2sum;
  return row;
}

// Fills the parts of a row that are read off the world: counts and bounds.
// False when a bound is not finite (the row must not be written).
bool finishRow(const FluidWorld& world, double time, FluidRow& row) {
  row.time = time;
  row.step = world.steps();
  row.fluidParticles = world.particleCount();
  row.boundaryParticles = world.boundaryParticleCount();
  // Before any step (the t = 0 row) every particle counts as awake.
  if (row.step == 0) row.awakeParticles = row.fluidParticles;
  const auto x = world.positions();
  row.lo = x.empty() ? Vec3::Zero() : x[0];
  row.hi = row.lo;
  for (const Vec3& p : x) {
    row.lo = row.lo.cwiseMin(p);
    row.hi = row.hi.cwiseMax(p);
  }
  const bool finite = row.lo.allFinite() && row.hi.allFinite() && std::isfinite(row.dt) &&
                      std::isfinite(row.avgDensityError) && std::isfinite(row.maxDensityError) &&
                      std::isfinite(row.maxSpeed) && std::isfinite(row.kineticEnergy);
  // cwiseMin skips NaN on some paths; check every particle once when the bounds look fine.
  if (!finite) return false;
  for (const Vec3& p : x)
    if (!p.allFinite()) return false;
  return true;
}

// The settings that hold the fluid's pressure up, of the solver in use:
// WCSPH's equation of state, or an iterative solver's tolerance and cap.
std::string pressureHint(const Scene& scene) {
  if (scene.simulation.solver == "wcsph") return "raise simulation.stiffness";
  return "lower simulation.max_density_error or raise simulation.max_iterations";
}

// What went wrong in a step, and which setting to change.
std::string divergenceReason(std::uint32_t flags, const StepStats& stats, const FluidWorld& world,
                             const Scene& scene) {
  const bool fixed = scene.simulation.fixedDt.has_value();
  std::string reason;
  const auto add = [&](const std::string& part) {
    if (!reason.empty()) reason += "; ";
    reason += part;
  };
  if (flags & kStepNonFinite)
    add(std::string("positions or velocities became NaN or infinite: lower ") +
        (fixed ? "simulation.fixed_dt" : "simulation.dt_max or simulation.cfl"));
  if (flags & kStepEscaped)
    add(std::to_string(stats.escapedParticles) + " of " + std::to_string(world.particleCount()) +
        " fluid particles left the " + (scene.container ? "container" : "domain") + ": lower " +
        (fixed ? "simulation.fixed_dt" : "simulation.cfl") + ", or " + pressureHint(scene));
  if (flags & kStepDtCollapsed)
    add("the adaptive time step fell below a millionth of a healthy fluid's (the fluid blew up): "
        "lower simulation.cfl, or " +
        pressureHint(scene));
  if (reason.empty())
    add("the time step did not advance: check simulation.dt_max and simulation.fixed_dt");
  return reason;
}

std::string pointText(const Vec3& p) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "(%.4g, %.4g, %.4g)", double(p.x()), double(p.y()), double(p.z()));
  return buf;
}

// The bounds a body keeps in this scene until something goes wrong
// (runner.h, "Divergence"), and what they were made of, for the messages.
struct BodyWatch {
  coupling::BodyLimits limits;
  std::vector<Real> reach;  // per body, m
  double size = 0;          // m, the scene box's largest side
  double fallSpeed = 0;     // m/s, across the domain's height
  double initialSpeed = 0;  // m/s, the fastest body centre or rim at the start
};

BodyWatch watchBodies(const Scene& scene, const SceneBodies& bodies) {
  BodyWatch watch;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  const auto grow = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    // A body whose pose is not finite does not stretch the domain; the
    // watch reports it instead.
    if (!a.allFinite() || !b.allFinite()) return;
    lo = lo.cwiseMin(a.cwiseMin(b));
    hi = hi.cwiseMax(a.cwiseMax(b));
  };
  if (scene.container) grow(scene.container->min, scene.container->max);
  for (const FluidBlock& b : scene.fluid.blocks) grow(b.min, b.max);
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const btRigidBody& body = bodies.body(i);
    const Aabb box = coupling::bodyBounds(body);
    grow(box.lo.cast<double>(), box.hi.cast<double>());
    const Real reach = coupling::bodyReach(body);
    watch.reach.push_back(reach);
    const double v = body.getLinearVelocity().length();
    const double w = double(body.getAngularVelocity().length()) * double(reach);
    if (std::isfinite(v) && std::isfinite(w))
      watch.initialSpeed = std::max({watch.initialSpeed, v, w});
  }
  if (!(lo.array() <= hi.array()).all()) lo = hi = Eigen::Vector3d::Zero();
  // At least a kernel support, so that a scene of one point has a size.
  watch.size = std::max((hi - lo).maxCoeff(), 4 * scene.simulation.particleRadius);
  const double margin = kBodyDomainMargin * watch.size;
  const Eigen::Vector3d dlo = lo.array() - margin, dhi = hi.array() + margin;
  watch.limits.domain = {dlo.cast<Real>(), dhi.cast<Real>()};
  // The domain's height along gravity (its largest side without gravity).
  const Eigen::Vector3d& gravity = scene.simulation.gravity;
  const double g = gravity.norm();
  const Eigen::Vector3d extent = dhi - dlo;
  const double height =
      g > 0 ? extent.cwiseProduct(gravity / g).cwiseAbs().sum() : extent.maxCoeff();
  watch.fallSpeed = std::sqrt(2 * std::max(g, kBodyBoundMinGravity) * height);
  watch.limits.maxSpeed = kBodySpeedSafety * (watch.fallSpeed + watch.initialSpeed);
  return watch;
}

// The first body in trouble and what is wrong with it, or nothing.
std::optional<std::string> bodyTrouble(const BodyWatch& watch, const SceneBodies& bodies) {
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const coupling::BodyCheck c = coupling::checkBody(bodies.body(i), watch.reach[i], watch.limits);
    if (c.fault == coupling::BodyFault::None) continue;
    const std::string index = "bodies[" + std::to_string(i) + "]";
    std::string s = "body \"" + bodies.name(i) + "\" (" + index + ") ";
    char buf[320];
    switch (c.fault) {
      case coupling::BodyFault::NotFinite:
        s += "has a position, orientation or velocity that is NaN or infinite: check " + index +
             "'s values, or lower simulation.dt_max";
        break;
      case coupling::BodyFault::LeftDomain:
        std::snprintf(
            buf, sizeof buf,
            "left the scene's domain: its centre is at %s m, the domain %s to %s m (the "
            "container, fluid blocks and bodies at the start, %.4g m across, with %g times "
            "that on every side)",
            pointText(c.position).c_str(), pointText(watch.limits.domain.lo).c_str(),
            pointText(watch.limits.domain.hi).c_str(), watch.size, kBodyDomainMargin);
        s += buf;
        s +=
            ": a body much lighter than the fluid, or a step too long for the coupling, throws it; "
            "check " +
            index + ".density or .mass, or lower simulation.dt_max";
        break;
      case coupling::BodyFault::TooFast:
        std::snprintf(buf, sizeof buf,
                      "moves at %.4g m/s, faster than a body of this scene can (bound %.4g m/s = "
                      "%g x (%.4g m/s, a fall across the domain's height, + %.4g m/s, the fastest "
                      "initial speed))",
                      c.speed, watch.limits.maxSpeed, kBodySpeedSafety, watch.fallSpeed,
                      watch.initialSpeed);
        s += buf;
        s +=
            ": a body much lighter than the fluid, or a step too long for the coupling, is thrown; "
            "check " +
            index + ".density or .mass, or lower simulation.dt_max";
        break;
      case coupling::BodyFault::None:
        break;
    }
    return s;
  }
  return std::nullopt;
}

const char* signalName(int signal) {
  switch (signal) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    default:
      return "a signal";
  }
}

// Running figures over the good steps of a run.
struct StepTotals {
  std::uint64_t steps = 0;
  double iterations = 0;
  double divergenceIterations = 0;
  double errorTimesDt = 0;
  double time = 0;
  double maxError = 0;
  std::uint64_t unconverged = 0;

  void add(const StepStats& s) {
    ++steps;
    if (s.flags & kStepSolverNotConverged) ++unconverged;
    iterations += s.solverIterations;
    divergenceIterations += s.divergenceIterations;
    errorTimesDt += s.avgDensityError * s.dt;
    time += s.dt;
    maxError = std::max(maxError, s.maxDensityError);
  }
};

// The runner's figures that a resumed run carries on (checkpoint.h): the
// totals, the wall time split (added to, not restored as a wall time), and
// the last step's figures that a row repeats.
SnapshotBytes saveFigures(const StepTotals& t, const RunSummary& summary, double tickSeconds,
                          const StepStats& last) {
  SnapshotWriter w;
  w.put(t.steps);
  w.put(t.iterations);
  w.put(t.divergenceIterations);
  w.put(t.errorTimesDt);
  w.put(t.time);
  w.put(t.maxError);
  w.put(t.unconverged);
  const StepTimes& p = summary.fluidPhases;
  for (double x : {p.search, p.density, p.nonPressure, p.pressure, p.integrate,
                   summary.outputSeconds, tickSeconds})
    w.put(x);
  putStepStats(w, last);
  return w.payload();
}
bool restoreFigures(std::span<const std::byte> bytes, StepTotals& t, RunSummary& summary,
                    double& tickSeconds, StepStats& last) {
  SnapshotReader r(bytes);
  r.get(t.steps, "figures");
  r.get(t.iterations, "figures");
  r.get(t.divergenceIterations, "figures");
  r.get(t.errorTimesDt, "figures");
  r.get(t.time, "figures");
  r.get(t.maxError, "figures");
  r.get(t.unconverged, "figures");
  StepTimes& p = summary.fluidPhases;
  for (double* x : {&p.search, &p.density, &p.nonPressure, &p.pressure, &p.integrate,
                    &summary.outputSeconds, &tickSeconds})
    r.get(*x, "figures");
  getStepStats(r, last);
  return r.ok() && r.atEnd();
}

// The scene's fingerprint when the caller gives none.
std::uint64_t defaultSceneFingerprint(const Scene& scene) {
  std::string text = scene.name + '\n' + scene.sourceName + '\n';
  for (const std::string& o : scene.overrides) text += o + '\n';
  return fnv1a64(std::as_bytes(std::span(text.data(), text.size())));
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
  const auto start = Clock::now();
  RunResult result;
  RunSummary& summary = result.summary;

  const int threads = options.threads > 0 ? options.threads : defaultThreadCount();
  // Fluid steps taken inside Bullet's ticks report here (coupled scenes).
  StepTotals totals;
  std::uint64_t rescuedSinceRow = 0;  // confinement rescues since the last fluid.csv row
  StepStats stats;                    // of the last step taken
  const auto onFluidStep = [&](const StepStats& s) {
    stats = s;
    StepTimes& p = summary.fluidPhases;
    p.search += s.times.search;
    p.density += s.times.density;
    p.nonPressure += s.times.nonPressure;
    p.pressure += s.times.pressure;
    p.integrate += s.times.integrate;
    if (!(s.flags & kDivergenceFlags)) {
      totals.add(s);
      rescuedSinceRow += s.rescuedParticles;
    }
  };
  std::string threeJs;
  if (options.html) {
    // Before the world is built, and once: a run that cannot write its page
    // does not start.
    std::string problem;
    if (!readThreeJs(options.threeJs, threeJs, problem)) {
      result.status = RunStatus::BadInput;
      result.message = "--html: three.js " + options.threeJs.string() + ": " + problem;
      return result;
    }
  }
  SceneWorldResult built = buildSceneWorld(scene, threads, onFluidStep);
  if (!built.ok()) {
    result.status = RunStatus::BadInput;
    result.message = built.error;
    return result;
  }
  if (options.resume && options.html) {
    result.status = RunStatus::BadInput;
    result.message =
        "--html cannot be combined with --resume: view.html is recorded from the frames of one "
        "process";
    return result;
  }
  const SceneWorld& sceneWorld = *built.value;
  FluidWorld& world = *sceneWorld.world;
  const std::uint64_t fingerprint =
      options.sceneFingerprint ? options.sceneFingerprint : defaultSceneFingerprint(scene);
  summary.threads = threads;
  summary.fluidParticles = world.particleCount();
  summary.boundaryParticles = world.boundaryParticleCount();

  RunOutputs outputs(scene, options, sceneWorld, std::move(threeJs));
  std::string error;
  const auto fail = [&](std::string message) {
    result.status = RunStatus::Failed;
    result.message = std::move(message);
    summary.wallSeconds = secondsSince(start);
    return result;
  };
  FluidRow row;
  // The watch's bounds come from the scene's start, also in a resumed run.
  std::optional<BodyWatch> watch;
  if (sceneWorld.bodies) watch = watchBodies(scene, *sceneWorld.bodies);
  const FrameSchedule schedule{scene.simulation.duration, scene.simulation.outputFps};
  double tickSeconds = 0;  // inside stepSimulation
  std::optional<CheckpointPlace> resumed;
  if (options.resume) {
    resumed = resumeCheckpoint(options.outDir, fingerprint, *built.value, error);
    if (resumed && !restoreFigures(resumed->figures, totals, summary, tickSeconds, stats))
      error = (options.outDir / kCheckpointFile).string() + ": corrupt: the run's figures";
    // The CSV files must still hold what they held at the checkpoint.
    for (std::size_t i = 0; resumed && error.empty() && i < resumed->csv.size(); ++i) {
      const RunOutputs::CsvSize& c = resumed->csv[i];
      std::error_code ec;
      const std::uintmax_t have = std::filesystem::file_size(options.outDir / c.name, ec);
      if (ec || have < c.bytes)
        error = (options.outDir / c.name).string() + ": " +
                (ec ? std::string("missing") : std::to_string(have) + " bytes") +
                ", shorter than the " + std::to_string(c.bytes) + " bytes it had at " +
                kCheckpointFile + ": not the run the checkpoint belongs to";
    }
    if (!resumed || !error.empty()) {
      result.status = RunStatus::BadCheckpoint;
      result.message = error;
      return result;
    }
    if (!outputs.resume(
            resumed->csv, resumed->frame, [&](std::uint64_t k) { return schedule.time(k); }, error))
      return fail(error);
    summary.frames = resumed->frame + 1;
  } else if (!outputs.open(error)) {
    return fail(error);
  }
  std::uint64_t checkpointSlot = resumed ? resumed->slot : 0;
  std::optional<DivergedAt> diverged;
  std::optional<DivergedAt> interrupted;
  const auto stopRequested = [&] {
    const int signal = options.stopSignal ? options.stopSignal->load(std::memory_order_relaxed) : 0;
    if (signal == 0) return false;
    result.signal = signal;
    interrupted = DivergedAt{world.time(), world.steps(),
                             std::string("interrupted by ") + signalName(signal)};
    return true;
  };
  // Checks a frame's values before any of it is written: no output holds NaN or inf.
  const auto frameIsFinite = [&](std::uint64_t k) {
    std::string bad = outputs.findNonFinite(row);
    if (bad.empty()) return true;
    diverged =
        DivergedAt{world.time(), world.steps(),
                   "frame " + std::to_string(k) + " would hold a value that is not finite (" + bad +
                       "): lower simulation.dt_max or simulation.cfl"};
    return false;
  };

  auto outputStart = Clock::now();
  if (!resumed) {
    // Not after a restore: computing densities reorders the particles at
    // step 0 of a reordering interval, which the run that never stopped
    // did not do there.
    world.computeDensities(threads);
    row = initialRow(world);
    if (!finishRow(world, 0.0, row)) return fail("the initial fluid state is not finite");
    if (watch) {
      if (auto trouble = bodyTrouble(*watch, *sceneWorld.bodies))
        diverged = DivergedAt{world.time(), world.steps(), *trouble};
    }
    if (!diverged && frameIsFinite(0)) {
      if (!outputs.writeFrame(0, row, error)) return fail(error);
      summary.frames = 1;
    }
    summary.outputSeconds += secondsSince(outputStart);
  }

  const std::uint64_t frames = schedule.count();
  const double tolerance = kFrameTimeTolerance / scene.simulation.outputFps;
  // No step is longer than this, so steps far from a frame need no look-ahead.
  const double longestStep = scene.simulation.fixedDt.value_or(scene.simulation.dtMax);
  ProgressBar progress(scene.simulation.duration,
                       options.progress && ProgressBar::stderrIsTerminal());

  for (std::uint64_t k = resumed ? resumed->frame + 1 : 1;
       k < frames && !diverged && !stopRequested(); ++k) {
    const double target = schedule.time(k);
    if (sceneWorld.bodies) {
      // Bodies: Bullet ticks of at most kMaxTick, the fluid advancing inside
      // each (coupling::FluidCoupling). One variable-size tick per call
      // (maxSubSteps 0), so that Bullet never rounds a tick away.
      SceneBodies& bodies = *sceneWorld.bodies;
      const double span = target - world.time();
      const int ticks = span > tolerance ? std::max(1, int(std::ceil(span / kMaxTick - 1e-9))) : 0;
      for (int tick = 0; tick < ticks; ++tick) {
        const auto tickStart = Clock::now();
        bodies.world().stepSimulation(btScalar(span / ticks), 0);
        tickSeconds += secondsSince(tickStart);
        if (bodies.coupling().diverged()) {
          const coupling::CouplingReport report = bodies.coupling().takeReport();
          diverged = DivergedAt{
              world.time(), world.steps(),
              divergenceReason(report.flags & kDivergenceFlags, report.last, world, scene)};
          break;
        }
        if (auto trouble = bodyTrouble(*watch, bodies)) {
          diverged = DivergedAt{world.time(), world.steps(), *trouble};
          break;
        }
        if (stopRequested()) break;
        progress.update(world.time(), world.steps());
      }
      if (diverged || interrupted) break;
    }
    while (!sceneWorld.bodies && target - world.time() > tolerance) {
      const double remaining = target - world.time();
      double limit = remaining;
      if (remaining < 2 * longestStep) {
        // Two even steps rather than a full one and a sliver. A remainder
        // within half the tolerance of one step is one step: the core rounds
        // dt_max through Real, and the residue it leaves is under the tolerance.
        const double next = world.nextTimeStep();
        if (remaining > next * (1 + 0.5 * kFrameTimeTolerance) && remaining < 2 * next)
          limit = remaining / 2;
      }
      const double before = world.time();
      const auto stepStart = Clock::now();
      onFluidStep(world.step({.dtLimit = limit, .threads = threads}));
      summary.fluidSeconds += secondsSince(stepStart);
      std::uint32_t bad = stats.flags & kDivergenceFlags;
      if (!(world.time() > before)) bad |= kStepDtCollapsed;
      if (bad) {
        diverged =
            DivergedAt{world.time(), world.steps(), divergenceReason(bad, stats, world, scene)};
        break;
      }
      if (stopRequested()) break;
      progress.update(world.time(), world.steps());
    }
    if (diverged || interrupted) break;
    row = FluidRow{};
    row.rescuedParticles = rescuedSinceRow;
    rescuedSinceRow = 0;
    if (totals.steps > 0) {
      row.dt = stats.dt;
      row.avgDensityError = stats.avgDensityError;
      row.maxDensityError = stats.maxDensityError;
      row.solverIterations = stats.solverIterations;
      row.maxSpeed = stats.maxSpeed;
      row.kineticEnergy = stats.kineticEnergy;
      row.awakeParticles = stats.awakeParticles;
    } else {
      row.awakeParticles = world.particleCount();
    }
    if (!finishRow(world, target, row)) {
      diverged = DivergedAt{world.time(), world.steps(),
                            divergenceReason(kStepNonFinite, stats, world, scene)};
      break;
    }
    if (!frameIsFinite(k)) break;
    outputStart = Clock::now();
    if (!outputs.writeFrame(k, row, error)) return fail(error);
    summary.outputSeconds += secondsSince(outputStart);
    summary.frames = k + 1;
    if (options.onFrame) options.onFrame(sceneWorld, target);
    // A checkpoint at the first frame at or after each multiple of the
    // interval (frames are where the CSV files can be cut back and the
    // Bullet ticks begin), none at the last frame.
    if (options.checkpointEvery > 0 && k + 1 < frames) {
      const auto slot =
          std::uint64_t(std::floor(target / options.checkpointEvery + kFrameTimeTolerance));
      if (slot > checkpointSlot) {
        checkpointSlot = slot;
        const CheckpointPlace place{k, target, slot, outputs.csvSizes(),
                                    saveFigures(totals, summary, tickSeconds, stats)};
        outputStart = Clock::now();
        if (!writeCheckpoint(options.outDir, fingerprint, place, sceneWorld, error))
          return fail(error);
        summary.outputSeconds += secondsSince(outputStart);
      }
    }
  }
  progress.finish();
  if (options.onFinish) options.onFinish(sceneWorld);

  if (sceneWorld.bodies) {
    const coupling::CouplingTimes& times = sceneWorld.bodies->coupling().times();
    summary.fluidSeconds = times.fluidSeconds;
    summary.couplingSeconds = times.couplingSeconds;
    summary.bulletSeconds = std::max(0.0, tickSeconds - times.fluidSeconds - times.couplingSeconds);
  }
  summary.simulatedSeconds = world.time();
  summary.steps = world.steps();
  summary.fluidParticles = world.particleCount();  // emitters and drains change it
  summary.avgSolverIterations = totals.steps ? totals.iterations / double(totals.steps) : 0;
  summary.avgDivergenceIterations =
      totals.steps ? totals.divergenceIterations / double(totals.steps) : 0;
  summary.avgDensityError =
      totals.time > 0 ? totals.errorTimesDt / totals.time : row.avgDensityError;
  summary.maxDensityError = totals.maxError;
  summary.unconvergedSteps = totals.unconverged;
  const std::optional<DivergedAt>& stopped = diverged ? diverged : interrupted;
  if (stopped) {
    result.status = diverged ? RunStatus::Diverged : RunStatus::Interrupted;
    char when[96];
    std::snprintf(when, sizeof when, "%s at t = %.6g s (step %llu)",
                  diverged ? "diverged" : "interrupted", stopped->time,
                  static_cast<unsigned long long>(stopped->step));
    result.message = when + std::string(diverged ? ": " + stopped->reason
                                                 : " by " + std::string(signalName(result.signal)));
  } else {
    result.status = RunStatus::Ok;
  }
  summary.wallSeconds = secondsSince(start);
  if (!outputs.writeViewer(error) || !outputs.writeSummary(result, stopped, error) ||
      !outputs.close(error))
    return fail(error);
  return result;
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
