#include "run/run_outputs.h"

#include <flotsam/fluid_query.h>

#include "output/number_format.h"
#include "output/ply_writer.h"
#include "output/png_writer.h"
#include "world/body_meshes.h"
#include "world/bullet_bodies.h"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/file.h>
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

// What a fluid frame holds beside the positions, the same in a VTU and a
// PLY frame (shared/scene-format.md, "Frames"): its point data and fields.
struct FluidFrameData {
  std::array<VtkPointData, 4> points;
  std::array<VtkFieldValue, 2> fields;
};

FluidFrameData fluidFrameData(const FluidWorld& world, double time, double particleRadius) {
  return {{{
              {"id", 1, world.ids()},
              {"velocity", 3, flat(world.velocities())},
              {"density", 1, world.densities()},
              {"pressure", 1, world.pressures()},
          }},
          {{{"time", time}, {"particle_radius", particleRadius}}}};
}

// The lock file of an output folder: it stays when the run ends (removing
// it would race with a run that has just opened it).
constexpr const char* kLockFile = ".flotsam.lock";

// The columns of a bodies.csv row after time and name.
constexpr const char* kBodyColumns[19] = {"x",  "y",  "z",  "qx", "qy", "qz", "qw",
                                          "vx", "vy", "vz", "wx", "wy", "wz", "fx",
                                          "fy", "fz", "tx", "ty", "tz"};

// True when `name` is `stem`_DIGITS.`extension`, or that with .tmp after it
// (the temporary a frame is written through, left by a run that was killed).
bool isFrameFile(std::string_view name, std::string_view stem, std::string_view extension) {
  constexpr std::string_view kTmp = ".tmp";
  if (name.size() > kTmp.size() && name.substr(name.size() - kTmp.size()) == kTmp)
    name.remove_suffix(kTmp.size());
  if (name.size() < stem.size() + extension.size() + 3 || name.substr(0, stem.size()) != stem ||
      name[stem.size()] != '_')
    return false;
  const std::size_t dot = name.size() - extension.size() - 1;
  if (name[dot] != '.' || name.substr(dot + 1) != extension) return false;
  const std::string_view digits = name.substr(stem.size() + 1, dot - stem.size() - 1);
  return !digits.empty() &&
         std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// True when `name` is `file` or its temporary.
bool isFileOrTemporary(std::string_view name, std::string_view file) {
  return name == file || (name.size() == file.size() + 4 && name.substr(0, file.size()) == file &&
                          name.substr(file.size()) == ".tmp");
}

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

bool RunOutputs::lockFolder(std::string& error) {
  const fs::path path = m_options.outDir / kLockFile;
  errno = 0;
  m_lock = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (m_lock < 0) {
    error = "cannot create the lock file " + path.string() + ": " + std::strerror(errno);
    return false;
  }
  while (::flock(m_lock, LOCK_EX | LOCK_NB) != 0) {
    if (errno == EINTR) continue;
    if (errno != EWOULDBLOCK) {
      error = "cannot lock the output folder " + m_options.outDir.string() + ": " +
              std::strerror(errno);
      return false;
    }
    // Who holds it, when the holder wrote its process id.
    char buf[32] = {};
    const ssize_t n = ::pread(m_lock, buf, sizeof buf - 1, 0);
    const std::string pid = n > 0 ? std::string(buf, std::size_t(n)) : std::string();
    error = "the output folder " + m_options.outDir.string() + " is in use by another run" +
            (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos
                 ? std::string()
                 : " (process " + pid + ")") +
            ": wait for it to end or give this run another --out";
    ::close(m_lock);
    m_lock = -1;
    return false;
  }
  // The holder's process id, for the message of a run that is refused
  // (failing to record it costs only that).
  const std::string pid = std::to_string(::getpid());
  const bool recorded = ::ftruncate(m_lock, 0) == 0 &&
                        ::pwrite(m_lock, pid.data(), pid.size(), 0) == ssize_t(pid.size());
  static_cast<void>(recorded);
  return true;
}

bool RunOutputs::removeStaleFrames(std::string& error, std::optional<std::uint64_t> keepUpTo) {
  std::error_code ec;
  if (!fs::is_directory(m_frames, ec)) return true;
  // A frame file's index: the digits between the stem's '_' and the '.'.
  const auto index = [](const std::string& name) {
    const std::size_t a = name.find('_'), b = name.find('.');
    return a == std::string::npos || b == std::string::npos || b <= a + 1
               ? std::uint64_t(0)
               : std::uint64_t(std::stoull(name.substr(a + 1, b - a - 1)));
  };
  const bool keepsName = keepUpTo.has_value();
  std::vector<fs::path> stale;
  for (const fs::directory_entry& e : fs::directory_iterator(m_frames, ec)) {
    if (e.is_directory(ec)) continue;
    const std::string name = e.path().filename().string();
    const bool temporary = name.size() > 4 && name.substr(name.size() - 4) == ".tmp";
    const auto frame = [&](const char* stem, const char* extension) {
      return isFrameFile(name, stem, extension) &&
             (!keepsName || temporary || index(name) > *keepUpTo);
    };
    const bool vtk = m_options.vtk && (frame("fluid", "vtu") || frame("bodies", "vtu") ||
                                       (!keepsName && isFileOrTemporary(name, "boundary.vtu")) ||
                                       isFileOrTemporary(name, "fluid.pvd") ||
                                       isFileOrTemporary(name, "bodies.pvd"));
    const bool png = m_options.png && frame("frame", "png");
    const bool ply = m_options.ply && frame("fluid", "ply");
    const bool surface = m_options.surface &&
                         (frame("surface", "obj") || isFileOrTemporary(name, "surface.obj.series"));
    if (vtk || png || ply || surface) stale.push_back(e.path());
  }
  if (ec) {
    error = "cannot list " + m_frames.string() + ": " + ec.message();
    return false;
  }
  for (const fs::path& p : stale) {
    fs::remove(p, ec);
    if (ec) {
      error = "cannot remove the earlier run's " + p.string() + ": " + ec.message();
      return false;
    }
  }
  return true;
}

bool RunOutputs::prepareFolder(std::string& error) {
  const fs::path& dir = m_options.outDir;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    error = "cannot create the output folder " + dir.string() + ": " +
            (ec ? ec.message() : std::string("a file of that name is in the way"));
    return false;
  }
  // Before any file of the folder is touched: a second run must leave the first's alone.
  if (!lockFolder(error)) return false;
  if (m_options.vtk || m_options.png || m_options.ply || m_options.surface) {
    fs::create_directories(m_frames, ec);
    if (ec || !fs::is_directory(m_frames)) {
      error = "cannot create the frames folder " + m_frames.string() + ": " +
              (ec ? ec.message() : std::string("a file of that name is in the way"));
      return false;
    }
  }
  for (const char* name : {"summary.json", "summary.json.tmp"}) {
    fs::remove(dir / name, ec);
    if (ec) {
      error = "cannot replace " + (dir / name).string() + ": " + ec.message();
      return false;
    }
  }
  return true;
}

bool RunOutputs::open(std::string& error) {
  const fs::path& dir = m_options.outDir;
  if (!prepareFolder(error)) return false;
  if (!removeStaleFrames(error)) return false;
  if (m_options.html && !openViewer(error)) return false;
  if (!m_fluidCsv.open(dir / "fluid.csv", kFluidCsvHeader, error)) return false;
  if (!m_bodiesCsv.open(dir / "bodies.csv", kBodiesCsvHeader, error)) return false;
  if (!m_scene.probes.empty() &&
      !m_probesCsv.open(dir / "probes.csv", probesCsvHeader(m_scene.probes), error))
    return false;
  if (m_options.vtk) {
    if (!m_fluidPvd.open(m_frames / "fluid.pvd", error)) return false;
    if (!m_bodiesPvd.open(m_frames / "bodies.pvd", error)) return false;
  }
  openRenderer();
  return true;
}

std::vector<RunOutputs::CsvSize> RunOutputs::csvSizes() const {
  std::vector<CsvSize> sizes = {{"fluid.csv", m_fluidCsv.size()},
                                {"bodies.csv", m_bodiesCsv.size()}};
  if (!m_scene.probes.empty()) sizes.push_back({"probes.csv", m_probesCsv.size()});
  return sizes;
}

bool RunOutputs::resume(const std::vector<CsvSize>& sizes, std::uint64_t lastFrame,
                        const std::function<double(std::uint64_t)>& frameTime, std::string& error) {
  const fs::path& dir = m_options.outDir;
  const auto sizeOf = [&](const std::string& name) -> std::optional<std::uint64_t> {
    for (const CsvSize& c : sizes)
      if (c.name == name) return c.bytes;
    return std::nullopt;
  };
  const auto fluidSize = sizeOf("fluid.csv"), bodiesSize = sizeOf("bodies.csv");
  if (!fluidSize || !bodiesSize) {
    error = (dir / "checkpoint.bin").string() + ": holds no size for fluid.csv or bodies.csv";
    return false;
  }
  if (!prepareFolder(error)) return false;
  if (!m_fluidCsv.openToContinue(dir / "fluid.csv", *fluidSize, error)) return false;
  if (!m_bodiesCsv.openToContinue(dir / "bodies.csv", *bodiesSize, error)) return false;
  if (!m_scene.probes.empty()) {
    const auto probesSize = sizeOf("probes.csv");
    if (!probesSize) {
      error = (dir / "checkpoint.bin").string() + ": holds no size for probes.csv";
      return false;
    }
    if (!m_probesCsv.openToContinue(dir / "probes.csv", *probesSize, error)) return false;
  }
  if (!removeStaleFrames(error, lastFrame)) return false;
  if (m_options.vtk) {
    if (!m_fluidPvd.open(m_frames / "fluid.pvd", error)) return false;
    if (!m_bodiesPvd.open(m_frames / "bodies.pvd", error)) return false;
    std::error_code ec;
    m_boundaryWritten = fs::exists(m_frames / "boundary.vtu", ec);
    for (std::uint64_t k = 0; k <= lastFrame; ++k)
      for (auto [stem, pvd] :
           {std::pair{"fluid", &m_fluidPvd}, std::pair{"bodies", &m_bodiesPvd}}) {
        const std::string file = frameName(stem, k, "vtu");
        if (fs::exists(m_frames / file, ec) && !pvd->add(frameTime(k), file, error)) return false;
      }
  }
  if (m_options.surface) {
    std::error_code ec;
    for (std::uint64_t k = 0; k <= lastFrame; ++k)
      if (const std::string file = frameName("surface", k, "obj"); fs::exists(m_frames / file, ec))
        m_surfaceSeries.push_back({file, frameTime(k)});
    if (!writeFileSeries(m_frames / "surface.obj.series", m_surfaceSeries, error)) return false;
  }
  openRenderer();
  return true;
}

void RunOutputs::openRenderer() {
  if (m_options.png) {
    const Aabb region = previewRegion(m_scene);
    m_renderer = std::make_unique<PreviewRenderer>(region, Real(m_scene.simulation.particleRadius),
                                                   previewSpeedScale(m_scene, region),
                                                   kPreviewWidth, kPreviewHeight);
  }
}

bool RunOutputs::writeFrame(std::uint64_t index, const FluidRow& row, std::string& error) {
  // A frame that fails part-way is taken back from both CSV files, so that
  // they end at the same frame.
  const std::uint64_t fluidSize = m_fluidCsv.size(), bodiesSize = m_bodiesCsv.size(),
                      probesSize = m_probesCsv.size();
  const bool written =
      m_fluidCsv.writeLine(formatFluidRow(row), error) &&
      (!m_world.bodies || writeBodyRows(row.time, error)) &&
      (m_scene.probes.empty() ||
       m_probesCsv.writeLine(formatProbesRow(row.time, probeValues(row.time)), error)) &&
      (!m_options.vtk || writeVtkFrame(index, row.time, error)) &&
      (!m_options.ply || writePlyFrame(index, row.time, error)) &&
      (!m_options.surface || writeSurfaceFrame(index, row.time, error)) &&
      (!m_options.png || writePngFrame(index, row.time, error));
  if (written && m_viewer) recordViewerFrame(index, row.time);
  if (!written) {
    const bool fluidBack = m_fluidCsv.size() == fluidSize || m_fluidCsv.cutBack(fluidSize);
    const bool bodiesBack = m_bodiesCsv.size() == bodiesSize || m_bodiesCsv.cutBack(bodiesSize);
    const bool probesBack = m_scene.probes.empty() || m_probesCsv.size() == probesSize ||
                            m_probesCsv.cutBack(probesSize);
    if (!fluidBack || !bodiesBack || !probesBack)
      error += " (and frame " + std::to_string(index) + "'s rows could not be taken back)";
  }
  return written;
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
    bad = firstNonFinite("the pressure", world.pressures(), 1);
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
  const FluidQuery query(world);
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

bool RunOutputs::writeBodyRows(double time, std::string& error) {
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
  if (!m_bodiesCsv.writeRows(rows, error)) return false;
  // Forces and torques are averages over the interval that ends at this frame.
  bodies.coupling().resetAverages();
  return true;
}

bool RunOutputs::isStaticSet(std::size_t set) const {
  if (m_world.boundaries[set] == m_world.container) return true;
  const std::size_t body = set - (m_world.container.isNull() ? 0 : 1);
  return body < m_scene.bodies.size() && !m_scene.bodies[body].dynamic;
}

std::size_t RunOutputs::countSamples(bool statics) const {
  std::size_t samples = 0;
  for (std::size_t s = 0; s < m_world.boundaries.size(); ++s)
    if (isStaticSet(s) == statics)
      samples += m_world.world->boundaryPositions(m_world.boundaries[s]).size();
  return samples;
}

bool RunOutputs::writeBoundarySets(const std::filesystem::path& path, bool statics,
                                   std::string& error) const {
  const FluidWorld& world = *m_world.world;
  // The sets in one file, with the scene's index of the body each sample
  // belongs to (-1: the container's walls).
  std::vector<Vec3> points;
  std::vector<Real> body;
  const std::size_t firstBody = m_world.container.isNull() ? 0 : 1;
  for (std::size_t s = 0; s < m_world.boundaries.size(); ++s) {
    if (isStaticSet(s) != statics) continue;
    const auto p = world.boundaryPositions(m_world.boundaries[s]);
    points.insert(points.end(), p.begin(), p.end());
    body.insert(body.end(), p.size(), s < firstBody ? Real(-1) : Real(s - firstBody));
  }
  const VtkPointData data[] = {{"body", 1, std::span<const Real>(body)}};
  return writeVtuPoints(path, points, data, error);
}

bool RunOutputs::writeVtkFrame(std::uint64_t index, double time, std::string& error) {
  const FluidWorld& world = *m_world.world;
  // Static samples never move: written once, with the first frame. Neither
  // boundary.vtu nor bodies_NNNNN.vtu is written when it would hold no
  // points (no walls, no moving bodies): there is nothing to show, and
  // meshio 5 cannot read a VTU of no points (README, "Frames").
  if (!m_boundaryWritten) {
    if (countSamples(true) > 0 && !writeBoundarySets(m_frames / "boundary.vtu", true, error))
      return false;
    m_boundaryWritten = true;
  }
  const FluidFrameData frame = fluidFrameData(world, time, m_scene.simulation.particleRadius);
  const std::string fluidFile = frameName("fluid", index, "vtu");
  if (!writeVtuPoints(m_frames / fluidFile, world.positions(), frame.points, error, frame.fields))
    return false;
  if (!m_fluidPvd.add(time, fluidFile, error)) return false;

  if (countSamples(false) == 0) return true;  // bodies.pvd stays an empty collection
  const std::string bodiesFile = frameName("bodies", index, "vtu");
  if (!writeBoundarySets(m_frames / bodiesFile, false, error)) return false;
  return m_bodiesPvd.add(time, bodiesFile, error);
}

bool RunOutputs::writePlyFrame(std::uint64_t index, double time, std::string& error) {
  const FluidWorld& world = *m_world.world;
  const FluidFrameData frame = fluidFrameData(world, time, m_scene.simulation.particleRadius);
  return writePlyPoints(m_frames / frameName("fluid", index, "ply"), world.positions(),
                        frame.points, frame.fields, error);
}

bool RunOutputs::writeSurfaceFrame(std::uint64_t index, double time, std::string& error) {
  const FluidWorld& world = *m_world.world;
  if (!reconstructSurface(world.positions(), m_scene.simulation.particleRadius,
                          m_options.surfaceSettings, m_water, error))
    return false;
  std::vector<TriangleMesh> bodies;
  std::vector<NamedMesh> meshes = {{"water", &m_water}};
  if (m_world.bodies) {
    const SceneBodies& b = *m_world.bodies;
    bodies.reserve(b.size());
    for (std::size_t i = 0; i < b.size(); ++i)
      bodies.push_back(
          bodySurfaceMesh(*b.body(i).getCollisionShape(), b.body(i).getCenterOfMassTransform()));
    for (std::size_t i = 0; i < b.size(); ++i) meshes.push_back({b.name(i), &bodies[i]});
  }
  const std::string name = frameName("surface", index, "obj");
  if (!writeObj(m_frames / name, meshes, error)) return false;
  // The series lists the frame once it is whole; a failed write leaves it as it was.
  m_surfaceSeries.push_back({name, time});
  if (writeFileSeries(m_frames / "surface.obj.series", m_surfaceSeries, error)) return true;
  m_surfaceSeries.pop_back();
  return false;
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
  r.drawCaptions(m_scene.name, time);
  return writePng(m_frames / frameName("frame", index, "png"), r.width(), r.height(), r.rgb(),
                  error);
}

namespace {

// The pressure drawn in the hottest colour, Pa: the hydrostatic pressure
// under the fluid blocks' height, ρ0 g h, or without gravity the dynamic
// pressure ½ ρ0 v² of the speed scale.
double viewerPressureScale(const Scene& scene, double speedScale) {
  const Eigen::Vector3d& gravity = scene.simulation.gravity;
  const double g = gravity.norm();
  double lo = std::numeric_limits<double>::max(), hi = std::numeric_limits<double>::lowest();
  if (g > 0)
    for (const FluidBlock& b : scene.fluid.blocks) {
      const Eigen::Vector3d up = -gravity / g;
      for (int corner = 0; corner < 8; ++corner) {
        const Eigen::Vector3d p((corner & 1) ? b.max.x() : b.min.x(),
                                (corner & 2) ? b.max.y() : b.min.y(),
                                (corner & 4) ? b.max.z() : b.min.z());
        lo = std::min(lo, p.dot(up));
        hi = std::max(hi, p.dot(up));
      }
    }
  const double rho0 = scene.fluid.restDensity;
  const double hydrostatic = hi > lo ? rho0 * g * (hi - lo) : 0;
  return hydrostatic > 0 ? hydrostatic : 0.5 * rho0 * speedScale * speedScale;
}

}  // namespace

bool RunOutputs::openViewer(std::string& error) {
  std::error_code ec;
  for (const char* name : {"view.html", "view.html.tmp"}) {
    fs::remove(m_options.outDir / name, ec);
    if (ec) {
      error = "cannot replace " + (m_options.outDir / name).string() + ": " + ec.message();
      return false;
    }
  }
  ViewerSettings s;
  s.name = m_scene.name;
  s.particleRadius = m_scene.simulation.particleRadius;
  s.duration = m_scene.simulation.duration;
  s.outputFps = m_scene.simulation.outputFps;
  if (m_scene.container) {
    const ContainerSettings& c = *m_scene.container;
    s.container =
        std::array<double, 6>{c.min.x(), c.min.y(), c.min.z(), c.max.x(), c.max.y(), c.max.z()};
  }
  s.speedScale = double(previewSpeedScale(m_scene, previewRegion(m_scene)));
  s.pressureScale = viewerPressureScale(m_scene, s.speedScale);
  if (m_world.bodies) {
    const SceneBodies& bodies = *m_world.bodies;
    for (std::size_t i = 0; i < bodies.size() && i < m_scene.bodies.size(); ++i) {
      const ShapeSettings& shape = m_scene.bodies[i].shape;
      ViewerShape v;
      v.name = bodies.name(i);
      v.radius = shape.radius;
      v.height = shape.height;
      switch (shape.type) {
        case ShapeType::Box:
          v.type = "box";
          v.halfExtents = {shape.halfExtents.x(), shape.halfExtents.y(), shape.halfExtents.z()};
          break;
        case ShapeType::Sphere:
          v.type = "sphere";
          break;
        case ShapeType::Capsule:
          v.type = "capsule";
          break;
        case ShapeType::Cylinder:
          v.type = "cylinder";
          break;
        case ShapeType::Convex:
        case ShapeType::Mesh: {
          v.triangles = shapeTriangles(*bodies.body(i).getCollisionShape(), kViewerMaxTriangles);
          if (!v.triangles.empty()) {
            v.type = "mesh";
            break;
          }
          // Bullet's box of the shape in the body frame.
          btVector3 lo, hi;
          bodies.body(i).getCollisionShape()->getAabb(btTransform::getIdentity(), lo, hi);
          v.type = "bounds";
          for (int k = 0; k < 3; ++k) {
            v.halfExtents[std::size_t(k)] = 0.5 * double(hi[k] - lo[k]);
            v.centre[std::size_t(k)] = 0.5 * double(hi[k] + lo[k]);
          }
          break;
        }
      }
      s.bodies.push_back(std::move(v));
    }
  }
  m_viewer = std::make_unique<ViewerRecorder>(std::move(s));
  return true;
}

void RunOutputs::recordViewerFrame(std::uint64_t index, double time) {
  const FluidWorld& world = *m_world.world;
  std::vector<ViewerPose> poses;
  if (m_world.bodies) {
    const SceneBodies& bodies = *m_world.bodies;
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      // The body frame (centre of mass, principal axes), which the shapes are given in.
      const btTransform& pose = bodies.body(i).getCenterOfMassTransform();
      const btQuaternion q = pose.getRotation();
      poses.push_back({float(pose.getOrigin().x()), float(pose.getOrigin().y()),
                       float(pose.getOrigin().z()), float(q.x()), float(q.y()), float(q.z()),
                       float(q.w())});
    }
  }
  m_viewer->addFrame(index, time, world.positions(), world.velocities(), world.pressures(), poses);
}

bool RunOutputs::writeViewer(std::string& error) {
  return !m_viewer || m_viewer->write(m_options.outDir / "view.html", m_threeJs, error);
}

bool RunOutputs::writeSummary(const RunResult& result, const std::optional<DivergedAt>& stopped,
                              std::string& error) {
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
  if (stopped) {
    j[result.status == RunStatus::Interrupted ? "interrupted_at" : "diverged_at"] = {
        {"time", stopped->time}, {"step", stopped->step}, {"reason", stopped->reason}};
  }
  // No NaN or inf in summary.json either: JSON has none, and the library
  // would write null where a script expects a number.
  for (const auto& [key, value] : j.items())
    if (value.is_number_float() && !std::isfinite(value.get<double>())) {
      error =
          "summary.json's " + key + " is " + formatNumber(value.get<double>()) + ": not written";
      return false;
    }
  // The dump must not throw on a name with bytes that are not UTF-8.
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
