#include "run_outputs.h"

#include "number_format.h"
#include "scene_bodies.h"

#include <flotsam/cli/png_writer.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

namespace flotsam::cli {

namespace {

namespace fs = std::filesystem;

// Size of the preview frames, pixels.
constexpr int kPreviewWidth = 640;
constexpr int kPreviewHeight = 480;
// Speed drawn in the hottest colour when gravity gives no scale, m/s.
constexpr double kMinPreviewSpeed = 0.5;

std::string frameName(const char* stem, std::uint64_t index, const char* extension) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s_%05llu.%s", stem, static_cast<unsigned long long>(index),
                extension);
  return buf;
}

// The region a preview frames: the container, or else the blocks, with a
// margin of a lattice spacing.
Aabb previewRegion(const Scene& scene) {
  Eigen::Vector3d lo, hi;
  if (scene.container) {
    lo = scene.container->min;
    hi = scene.container->max;
  } else {
    lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::max());
    hi = Eigen::Vector3d::Constant(std::numeric_limits<double>::lowest());
    for (const FluidBlock& b : scene.fluid.blocks) {
      lo = lo.cwiseMin(b.min);
      hi = hi.cwiseMax(b.max);
    }
  }
  const double margin = 2 * scene.simulation.particleRadius;
  return {(lo.array() - margin).matrix().cast<Real>(), (hi.array() + margin).matrix().cast<Real>()};
}

// The speed of a fall from the top of the region to its bottom, √(2 g H):
// about the fastest a sloshing fluid moves.
Real previewSpeedScale(const Scene& scene, const Aabb& region) {
  const double g = scene.simulation.gravity.norm();
  const Eigen::Vector3d extent = (region.hi - region.lo).cast<double>();
  // The region's height along gravity.
  const double h = g > 0 ? extent.cwiseProduct(scene.simulation.gravity / g).cwiseAbs().sum() : 0;
  return Real(std::max(kMinPreviewSpeed, std::sqrt(2 * g * h)));
}

std::span<const Real> flat(std::span<const Vec3> v) {
  return {reinterpret_cast<const Real*>(v.data()), v.size() * 3};
}

}  // namespace

RunOutputs::RunOutputs(const Scene& scene, const RunOptions& options, const SceneWorld& world)
    : m_scene(scene), m_options(options), m_world(world), m_frames(options.outDir / "frames") {}

bool RunOutputs::open(std::string& error) {
  const fs::path& dir = m_options.outDir;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    error = "cannot create the output folder " + dir.string() + ": " +
            (ec ? ec.message() : std::string("a file of that name is in the way"));
    return false;
  }
  if (m_options.vtk || m_options.png) {
    fs::create_directories(m_frames, ec);
    if (ec || !fs::is_directory(m_frames)) {
      error = "cannot create the frames folder " + m_frames.string() + ": " +
              (ec ? ec.message() : std::string("a file of that name is in the way"));
      return false;
    }
  }
  fs::remove(dir / "summary.json", ec);
  if (ec) {
    error = "cannot replace " + (dir / "summary.json").string() + ": " + ec.message();
    return false;
  }
  if (!m_fluidCsv.open(dir / "fluid.csv", kFluidCsvHeader, error)) return false;
  if (!m_bodiesCsv.open(dir / "bodies.csv", kBodiesCsvHeader, error)) return false;
  if (m_options.vtk) {
    if (!m_fluidPvd.open(m_frames / "fluid.pvd", error)) return false;
    if (!m_bodiesPvd.open(m_frames / "bodies.pvd", error)) return false;
  }
  if (m_options.png) {
    const Aabb region = previewRegion(m_scene);
    m_renderer = std::make_unique<PreviewRenderer>(region, Real(m_scene.simulation.particleRadius),
                                                   previewSpeedScale(m_scene, region),
                                                   kPreviewWidth, kPreviewHeight);
  }
  return true;
}

bool RunOutputs::writeFrame(std::uint64_t index, const FluidRow& row, std::string& error) {
  if (!m_fluidCsv.writeLine(formatFluidRow(row), error)) return false;
  if (m_world.bodies && !writeBodyRows(row.time, error)) return false;
  if (m_options.vtk && !writeVtkFrame(index, row.time, error)) return false;
  if (m_options.png && !writePngFrame(index, row.time, error)) return false;
  return true;
}

bool RunOutputs::writeBodyRows(double time, std::string& error) {
  SceneBodies& bodies = *m_world.bodies;
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const btRigidBody& body = bodies.body(i);
    // The body's own transform: the motion state's is interpolated.
    const btTransform& pose = body.getCenterOfMassTransform();
    // The orientation of the frame the scene placed (a mesh's own axes).
    const btQuaternion q = pose.getRotation() * bodies.frame(i).getRotation().inverse();
    const auto load = bodies.coupling().averageLoad(bodies.handle(i));
    const Vec3 f = load ? load->force : Vec3::Zero();
    const Vec3 t = load ? load->torque : Vec3::Zero();
    std::string line = formatNumber(time);
    line += ',';
    line += bodies.name(i);
    const double values[] = {
        pose.getOrigin().x(), pose.getOrigin().y(), pose.getOrigin().z(),
        q.x(), q.y(), q.z(), q.w(),
        body.getLinearVelocity().x(), body.getLinearVelocity().y(), body.getLinearVelocity().z(),
        body.getAngularVelocity().x(), body.getAngularVelocity().y(), body.getAngularVelocity().z(),
        f.x(), f.y(), f.z(), t.x(), t.y(), t.z()};
    for (double v : values) {
      line += ',';
      line += formatNumber(v);
    }
    if (!m_bodiesCsv.writeLine(line, error)) return false;
  }
  // Forces and torques are averages over the interval that ends at this frame.
  bodies.coupling().resetAverages();
  return true;
}

bool RunOutputs::writeVtkFrame(std::uint64_t index, double time, std::string& error) {
  const FluidWorld& world = *m_world.world;
  const VtkPointData fluidData[] = {
      {"velocity", 3, flat(world.velocities())},
      {"density", 1, world.densities()},
      {"pressure", 1, world.pressures()},
  };
  const std::string fluidFile = frameName("fluid", index, "vtu");
  if (!writeVtuPoints(m_frames / fluidFile, world.positions(), fluidData, error)) return false;
  if (!m_fluidPvd.add(time, fluidFile, error)) return false;

  // All boundary sets in one file, with the set's index as a scalar.
  std::vector<Vec3> points;
  std::vector<Real> set;
  for (std::size_t s = 0; s < m_world.boundaries.size(); ++s) {
    const auto p = world.boundaryPositions(m_world.boundaries[s]);
    points.insert(points.end(), p.begin(), p.end());
    set.insert(set.end(), p.size(), Real(s));
  }
  const VtkPointData bodyData[] = {{"set", 1, set}};
  const std::string bodiesFile = frameName("bodies", index, "vtu");
  if (!writeVtuPoints(m_frames / bodiesFile, points, bodyData, error)) return false;
  return m_bodiesPvd.add(time, bodiesFile, error);
}

bool RunOutputs::writePngFrame(std::uint64_t index, double time, std::string& error) {
  const FluidWorld& world = *m_world.world;
  PreviewRenderer& r = *m_renderer;
  r.clear();
  // Walls as glass, bodies as solid wood-brown tiles.
  constexpr std::array<std::uint8_t, 3> kBody = {200, 140, 80};
  for (BoundaryId id : m_world.boundaries) {
    if (id == m_world.container)
      r.drawBoundary(world.boundaryPositions(id));
    else
      r.drawSolid(world.boundaryPositions(id), kBody);
  }
  r.drawFluid(world.positions(), world.velocities());
  r.drawTimeBar(time / m_scene.simulation.duration);
  return writePng(m_frames / frameName("frame", index, "png"), r.width(), r.height(), r.rgb(), error);
}

bool RunOutputs::writeSummary(const RunResult& result, const std::optional<DivergedAt>& diverged,
                              std::string& error) {
  const RunSummary& s = result.summary;
  const SimulationSettings& sim = m_scene.simulation;
  nlohmann::ordered_json j;
  j["status"] = result.status == RunStatus::Ok ? "ok" : result.status == RunStatus::Diverged ? "diverged" : "failed";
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
  j["frames"] = s.frames;
  j["unconverged_steps"] = s.unconvergedSteps;
  j["overrides"] = m_scene.overrides;
  // Before the summary itself is written, so output_s lacks only that.
  const StepTimes& ph = s.fluidPhases;
  j["time_seconds"] = {{"fluid", s.fluidSeconds},
                       {"fluid_phases", {{"neighbour_search", ph.search},
                                         {"density", ph.density},
                                         {"non_pressure", ph.nonPressure},
                                         {"pressure_solve", ph.pressure},
                                         {"integrate_and_loads", ph.integrate}}},
                       {"coupling", s.couplingSeconds},
                       {"bullet", s.bulletSeconds},
                       {"output", s.outputSeconds}};
  if (diverged) {
    j["diverged_at"] = {{"time", diverged->time}, {"step", diverged->step}, {"reason", diverged->reason}};
  }
  // Non-finite numbers would come out as null; none reach here, but the dump
  // must not throw on a name with bytes that are not UTF-8 either.
  const std::string text = j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  return writeFileAtomically(m_options.outDir / "summary.json", text, error);
}

bool RunOutputs::close(std::string& error) {
  m_fluidPvd.close();
  m_bodiesPvd.close();
  const bool fluidOk = m_fluidCsv.close(error);
  const bool bodiesOk = m_bodiesCsv.close(error);
  return fluidOk && bodiesOk;
}

}  // namespace flotsam::cli
