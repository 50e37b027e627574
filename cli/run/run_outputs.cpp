#include "run/run_outputs.h"

#include "run/frame_names.h"

#include <flotsam/fluid_query.h>

#include "output/number_format.h"
#include "world/bullet_bodies.h"

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>

namespace flotsam::cli {

namespace {

namespace fs = std::filesystem;

// The columns of a bodies.csv row after time and name.
constexpr const char* kBodyColumns[19] = {"x",  "y",  "z",  "qx", "qy", "qz", "qw",
                                          "vx", "vy", "vz", "wx", "wy", "wz", "fx",
                                          "fy", "fz", "tx", "ty", "tz"};

// The first non-finite value of `values`, as "NAME of particle I = nan" (or inf).
template <class T>
std::string firstNonFinite(std::string_view name, std::span<const T> values, int components) {
  for (std::size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i])) {
      std::string s(name);
      s += " of particle " + std::to_string(i / std::size_t(components));
      s += " = " + formatNumber(double(values[i]));
      return s;
    }
  return {};
}

}  // namespace

RunOutputs::RunOutputs(const Scene& scene, const RunOptions& options, const SceneWorld& world,
                       std::string threeJs)
    : m_scene(scene),
      m_options(options),
      m_world(world),
      m_frames(options.outDir / "frames"),
      m_threeJs(std::move(threeJs)) {}

RunOutputs::~RunOutputs() {
  if (m_lock >= 0) ::close(m_lock);  // releases the flock
}

Result<void> RunOutputs::open() {
  const fs::path& dir = m_options.outDir;
  if (auto r = prepareFolder(); !r) return r;
  if (auto r = removeStaleFrames(); !r) return r;
  if (m_options.html)
    if (auto r = openViewer(); !r) return r;
  if (auto r = m_fluidCsv.open(dir / "fluid.csv", kFluidCsvHeader); !r) return r;
  if (auto r = m_bodiesCsv.open(dir / "bodies.csv", kBodiesCsvHeader); !r) return r;
  if (!m_scene.probes.empty())
    if (auto r = m_probesCsv.open(dir / "probes.csv", probesCsvHeader(m_scene.probes)); !r)
      return r;
  if (m_options.vtk) {
    if (auto r = m_fluidPvd.open(m_frames / "fluid.pvd"); !r) return r;
    if (auto r = m_bodiesPvd.open(m_frames / "bodies.pvd"); !r) return r;
  }
  openRenderer();
  startPressureAverage();
  return {};
}

std::vector<RunOutputs::CsvSize> RunOutputs::csvSizes() const {
  std::vector<CsvSize> sizes = {{"fluid.csv", m_fluidCsv.size()},
                                {"bodies.csv", m_bodiesCsv.size()}};
  if (!m_scene.probes.empty()) sizes.push_back({"probes.csv", m_probesCsv.size()});
  return sizes;
}

Result<void> RunOutputs::resume(const std::vector<CsvSize>& sizes, std::uint64_t lastFrame,
                                const std::function<double(std::uint64_t)>& frameTime) {
  const fs::path& dir = m_options.outDir;
  const auto sizeOf = [&](const std::string& name) -> std::optional<std::uint64_t> {
    for (const CsvSize& c : sizes)
      if (c.name == name) return c.bytes;
    return std::nullopt;
  };
  const auto fluidSize = sizeOf("fluid.csv"), bodiesSize = sizeOf("bodies.csv");
  if (!fluidSize || !bodiesSize)
    return fail((dir / "checkpoint.bin").string() + ": holds no size for fluid.csv or bodies.csv");
  if (auto r = prepareFolder(); !r) return r;
  if (auto r = m_fluidCsv.openToContinue(dir / "fluid.csv", *fluidSize); !r) return r;
  if (auto r = m_bodiesCsv.openToContinue(dir / "bodies.csv", *bodiesSize); !r) return r;
  if (!m_scene.probes.empty()) {
    const auto probesSize = sizeOf("probes.csv");
    if (!probesSize)
      return fail((dir / "checkpoint.bin").string() + ": holds no size for probes.csv");
    if (auto r = m_probesCsv.openToContinue(dir / "probes.csv", *probesSize); !r) return r;
  }
  // The checkpoint is at a frame: the next row averages from here.
  startPressureAverage();
  if (auto r = removeStaleFrames(lastFrame); !r) return r;
  if (m_options.vtk) {
    if (auto r = m_fluidPvd.open(m_frames / "fluid.pvd"); !r) return r;
    if (auto r = m_bodiesPvd.open(m_frames / "bodies.pvd"); !r) return r;
    std::error_code ec;
    m_boundaryWritten = fs::exists(m_frames / "boundary.vtu", ec);
    for (std::uint64_t k = 0; k <= lastFrame; ++k)
      for (auto [stem, pvd] :
           {std::pair{"fluid", &m_fluidPvd}, std::pair{"bodies", &m_bodiesPvd}}) {
        const std::string file = frameName(stem, k, "vtu");
        if (fs::exists(m_frames / file, ec))
          if (auto r = pvd->add(frameTime(k), file); !r) return r;
      }
  }
  if (m_options.surface) {
    std::error_code ec;
    for (std::uint64_t k = 0; k <= lastFrame; ++k)
      if (const std::string file = frameName("surface", k, "obj"); fs::exists(m_frames / file, ec))
        m_surfaceSeries.push_back({file, frameTime(k)});
    if (auto r = writeFileSeries(m_frames / "surface.obj.series", m_surfaceSeries); !r) return r;
  }
  openRenderer();
  return {};
}

Result<void> RunOutputs::writeFrame(std::uint64_t index, const FluidRow& row) {
  // A frame that fails part-way is taken back from both CSV files, so that
  // they end at the same frame.
  const std::uint64_t fluidSize = m_fluidCsv.size(), bodiesSize = m_bodiesCsv.size(),
                      probesSize = m_probesCsv.size();
  const Result<void> written = [&]() -> Result<void> {
    if (auto r = m_fluidCsv.writeLine(formatFluidRow(row)); !r) return r;
    if (m_world.bodies)
      if (auto r = writeBodyRows(row.time); !r) return r;
    if (!m_scene.probes.empty())
      if (auto r = m_probesCsv.writeLine(formatProbesRow(row.time, probeValues(row.time))); !r)
        return r;
    if (m_options.vtk)
      if (auto r = writeVtkFrame(index, row.time); !r) return r;
    if (m_options.ply)
      if (auto r = writePlyFrame(index, row.time); !r) return r;
    if (m_options.surface)
      if (auto r = writeSurfaceFrame(index, row.time); !r) return r;
    if (m_options.png)
      if (auto r = writePngFrame(index, row.time); !r) return r;
    return {};
  }();
  if (written && m_viewer) recordViewerFrame(index, row.time);
  if (!written) {
    std::string error = written.error();
    const bool fluidBack = m_fluidCsv.size() == fluidSize || m_fluidCsv.cutBack(fluidSize);
    const bool bodiesBack = m_bodiesCsv.size() == bodiesSize || m_bodiesCsv.cutBack(bodiesSize);
    const bool probesBack = m_scene.probes.empty() || m_probesCsv.size() == probesSize ||
                            m_probesCsv.cutBack(probesSize);
    if (!fluidBack || !bodiesBack || !probesBack)
      error += " (and frame " + std::to_string(index) + "'s rows could not be taken back)";
    return fail(std::move(error));
  }
  // The next row's pressure probes average over the steps from this frame.
  startPressureAverage();
  return {};
}

void RunOutputs::startPressureAverage() {
  // Frames with point data and the playback page show each particle's
  // pressure over the frame's steps too.
  bool averaged = m_options.vtk || m_options.ply || m_options.html;
  for (const ProbeSettings& p : m_scene.probes) averaged |= p.kind == ProbeKind::Pressure;
  if (averaged) m_world.world->startPressureAverage();
  m_framePressuresValid = false;
}

const std::vector<Real>& RunOutputs::framePressures() const {
  if (!m_framePressuresValid) {
    m_framePressures = m_world.world->averagedPressures();
    m_framePressuresValid = true;
  }
  return m_framePressures;
}

void RunOutputs::bodyRowValues(std::size_t i, double (&values)[19]) const {
  const SceneBodies& bodies = *m_world.bodies;
  const btRigidBody& body = bodies.body(i);
  // The body's own transform: the motion state's is interpolated.
  const btTransform& pose = body.getCenterOfMassTransform();
  // The orientation of the frame the scene placed (a mesh's own axes).
  const btQuaternion q = pose.getRotation() * bodies.frame(i).getRotation().inverse();
  const auto load = m_world.bodies->coupling().averageLoad(bodies.handle(i));
  const Vec3 f = load ? load->force : Vec3::Zero();
  const Vec3 t = load ? load->torque : Vec3::Zero();
  const double v[19] = {pose.getOrigin().x(),
                        pose.getOrigin().y(),
                        pose.getOrigin().z(),
                        q.x(),
                        q.y(),
                        q.z(),
                        q.w(),
                        body.getLinearVelocity().x(),
                        body.getLinearVelocity().y(),
                        body.getLinearVelocity().z(),
                        body.getAngularVelocity().x(),
                        body.getAngularVelocity().y(),
                        body.getAngularVelocity().z(),
                        f.x(),
                        f.y(),
                        f.z(),
                        t.x(),
                        t.y(),
                        t.z()};
  std::copy(std::begin(v), std::end(v), values);
}

std::string RunOutputs::findNonFinite(const FluidRow& row) const {
  const double fluid[] = {
      row.time,          row.dt,     row.avgDensityError, row.maxDensityError, row.maxSpeed,
      row.kineticEnergy, row.lo.x(), row.lo.y(),          row.lo.z(),          row.hi.x(),
      row.hi.y(),        row.hi.z()};
  constexpr const char* kFluidColumns[] = {"time",
                                           "dt",
                                           "avg_density_error",
                                           "max_density_error",
                                           "max_speed",
                                           "kinetic_energy",
                                           "min_x",
                                           "min_y",
                                           "min_z",
                                           "max_x",
                                           "max_y",
                                           "max_z"};
  for (std::size_t c = 0; c < std::size(fluid); ++c)
    if (!std::isfinite(fluid[c]))
      return std::string("fluid.csv's ") + kFluidColumns[c] + " = " + formatNumber(fluid[c]);
  if (m_world.bodies) {
    const SceneBodies& bodies = *m_world.bodies;
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      double values[19];
      bodyRowValues(i, values);
      for (std::size_t c = 0; c < 19; ++c)
        if (!std::isfinite(values[c]))
          return "body \"" + bodies.name(i) + "\" (bodies[" + std::to_string(i) +
                 "]): " + kBodyColumns[c] + " = " + formatNumber(values[c]);
    }
  }
  if (!m_scene.probes.empty()) {
    const std::vector<double>& values = probeValues(row.time);
    for (std::size_t c = 0; c < values.size(); ++c)
      if (!std::isfinite(values[c]))
        return "probes.csv's column " + std::to_string(c + 2) + " = " + formatNumber(values[c]);
  }
  const FluidWorld& world = *m_world.world;
  std::string bad = firstNonFinite("the position", flat(world.positions()), 3);
  const bool pointData = m_options.vtk || m_options.ply;
  if (bad.empty() && (pointData || m_options.png || m_options.html))
    bad = firstNonFinite("the velocity", flat(world.velocities()), 3);
  if (bad.empty() && pointData) bad = firstNonFinite("the density", world.densities(), 1);
  if (bad.empty() && (pointData || m_options.html))
    bad = firstNonFinite("the pressure", std::span<const Real>(framePressures()), 1);
  if (!bad.empty()) return "fluid: " + bad;
  if (m_options.vtk || m_options.png)
    for (std::size_t s = 0; s < m_world.boundaries.size(); ++s) {
      bad = firstNonFinite("the position", flat(world.boundaryPositions(m_world.boundaries[s])), 3);
      if (!bad.empty()) return "boundary set " + std::to_string(s) + ": " + bad;
    }
  return {};
}

const std::vector<double>& RunOutputs::probeValues(double time) const {
  if (m_probeTime == time && !m_probeValues.empty()) return m_probeValues;
  const FluidWorld& world = *m_world.world;
  // A pressure probe reads the pressure averaged over the steps since the
  // last row (startPressureAverage), as a sensor sampled at the frame rate
  // behind its low-pass filter: a single step's pressure swings from step to
  // step, and the frame's last steps are cut to land on it.
  const FluidQuery query(world, PressureReading::Averaged);
  const Vec3 g = world.def().gravity;
  const Vec3 up = g.norm() > 0 ? Vec3(-g.normalized()) : Vec3::UnitY();
  m_probeValues.clear();
  for (const ProbeSettings& p : m_scene.probes) {
    const Vec3 at = p.at.cast<Real>();
    switch (p.kind) {
      case ProbeKind::Height: {
        // The top of the water above the point along up; 0 where none.
        const auto top = query.waterTop(at);
        m_probeValues.push_back(top ? std::max(0.0, double(*top - up.dot(at))) : 0.0);
        break;
      }
      case ProbeKind::Pressure:
        m_probeValues.push_back(double(query.pressure(at).value_or(0)));
        break;
      case ProbeKind::Velocity: {
        const Vec3 v = query.velocity(at).value_or(Vec3::Zero());
        for (int a = 0; a < 3; ++a) m_probeValues.push_back(double(v[a]));
        break;
      }
    }
  }
  m_probeTime = time;
  return m_probeValues;
}

Result<void> RunOutputs::writeBodyRows(double time) {
  SceneBodies& bodies = *m_world.bodies;
  // All rows of the frame in one write: a run killed between frames leaves
  // whole frames, and a failed write takes back all of the frame's rows.
  std::string rows;
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    double values[19];
    bodyRowValues(i, values);
    rows += formatNumber(time);
    rows += ',';
    rows += bodies.name(i);
    for (double v : values) {
      rows += ',';
      rows += formatNumber(v);
    }
    rows += '\n';
  }
  if (auto r = m_bodiesCsv.writeRows(rows); !r) return r;
  // Forces and torques are averages over the interval that ends at this frame.
  bodies.coupling().resetAverages();
  return {};
}

Result<void> RunOutputs::writeSummary(const RunResult& result,
                                      const std::optional<DivergedAt>& stopped) {
  const RunSummary& s = result.summary;
  const SimulationSettings& sim = m_scene.simulation;
  nlohmann::ordered_json j;
  j["status"] = result.status == RunStatus::Ok            ? "ok"
                : result.status == RunStatus::Diverged    ? "diverged"
                : result.status == RunStatus::Interrupted ? "interrupted"
                                                          : "failed";
  j["wall_seconds"] = s.wallSeconds;
  j["simulated_seconds"] = s.simulatedSeconds;
  j["steps"] = s.steps;
  j["fluid_particles"] = s.fluidParticles;
  j["boundary_particles"] = s.boundaryParticles;
  j["avg_solver_iterations"] = s.avgSolverIterations;
  j["avg_divergence_iterations"] = s.avgDivergenceIterations;
  j["avg_density_error"] = s.avgDensityError;
  j["max_density_error"] = s.maxDensityError;
  j["threads"] = s.threads;
  j["solver"] = sim.solver;
  j["precision"] = kPrecisionName;
  // Extra keys (the format allows them): what the run was.
  j["name"] = m_scene.name;
  j["scene"] = m_scene.sourceName;
  j["kernel"] = kernelName(sim.kernel);
  j["particle_radius"] = sim.particleRadius;
  j["stiffness"] = double(m_world.world->stiffness());
  j["duration"] = sim.duration;
  j["output_fps"] = sim.outputFps;
  if (!m_scene.fluid.emitters.empty() || !m_scene.fluid.drains.empty()) {
    j["emitted_particles"] = m_world.world->emittedParticles();
    j["drained_particles"] = m_world.world->drainedParticles();
  }
  j["frames"] = s.frames;
  j["unconverged_steps"] = s.unconvergedSteps;
  j["overrides"] = m_scene.overrides;
  // Before the summary itself is written, so output_s lacks only that.
  const StepTimes& ph = s.fluidPhases;
  j["time_seconds"] = {{"fluid", s.fluidSeconds},
                       {"fluid_phases",
                        {{"neighbour_search", ph.search},
                         {"density", ph.density},
                         {"non_pressure", ph.nonPressure},
                         {"pressure_solve", ph.pressure},
                         {"integrate_and_loads", ph.integrate}}},
                       {"coupling", s.couplingSeconds},
                       {"bullet", s.bulletSeconds},
                       {"output", s.outputSeconds}};
  {
    // The fluid's arrays at the end, by what they grow with.
    const auto& m = s.memoryBytes;
    std::size_t total = 0;
    for (std::size_t bytes : m) total += bytes;
    j["memory_bytes"] = {{"particles", m[0]},      {"fluid_pairs", m[1]},
                         {"boundary_pairs", m[2]}, {"boundary_samples", m[3]},
                         {"grid_cells", m[4]},     {"other", m[5]},
                         {"total", total}};
  }
  if (stopped) {
    j[result.status == RunStatus::Interrupted ? "interrupted_at" : "diverged_at"] = {
        {"time", stopped->time}, {"step", stopped->step}, {"reason", stopped->reason}};
  }
  // No NaN or inf in summary.json either: JSON has none, and the library
  // would write null where a script expects a number.
  for (const auto& [key, value] : j.items())
    if (value.is_number_float() && !std::isfinite(value.get<double>()))
      return fail("summary.json's " + key + " is " + formatNumber(value.get<double>()) +
                  ": not written");
  // The dump must not throw on a name with bytes that are not UTF-8.
  const std::string text = j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  return writeFileAtomically(m_options.outDir / "summary.json", text);
}

Result<void> RunOutputs::close() {
  m_fluidPvd.close();
  m_bodiesPvd.close();
  const Result<void> fluid = m_fluidCsv.close();
  Result<void> bodies = m_bodiesCsv.close();
  // Both are closed; the later failure is the one told, as it always was.
  return !bodies ? bodies : fluid;
}

}  // namespace flotsam::cli
