// A run's frame files: VTU (with their .pvd collections), PLY, the surface
// OBJ and the PNG previews.
#include "run/run_outputs.h"

#include "run/frame_names.h"

#include "output/number_format.h"
#include "output/ply_writer.h"
#include "output/png_writer.h"
#include "world/body_meshes.h"
#include "world/bullet_bodies.h"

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

// What a fluid frame holds beside the positions, the same in a VTU and a
// PLY frame (shared/scene-format.md, "Frames"): its point data and fields.
// The pressure is each particle's averaged over the frame's steps
// (RunOutputs::startPressureAverage), as the pressure probes read it.
struct FluidFrameData {
  std::array<VtkPointData, 4> points;
  std::array<VtkFieldValue, 2> fields;
};

FluidFrameData fluidFrameData(const FluidWorld& world, std::span<const Real> pressures, double time,
                              double particleRadius) {
  return {{{
              {"id", 1, world.ids()},
              {"velocity", 3, flat(world.velocities())},
              {"density", 1, world.densities()},
              {"pressure", 1, pressures},
          }},
          {{{"time", time}, {"particle_radius", particleRadius}}}};
}

}  // namespace

std::string frameName(const char* stem, std::uint64_t index, const char* extension) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s_%05llu.%s", stem, static_cast<unsigned long long>(index),
                extension);
  return buf;
}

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

void RunOutputs::openRenderer() {
  if (m_options.png) {
    const Aabb region = previewRegion(m_scene);
    m_renderer = std::make_unique<PreviewRenderer>(region, Real(m_scene.simulation.particleRadius),
                                                   previewSpeedScale(m_scene, region),
                                                   kPreviewWidth, kPreviewHeight);
  }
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

Result<void> RunOutputs::writeBoundarySets(const std::filesystem::path& path, bool statics) const {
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
  return writeVtuPoints(path, points, data);
}

Result<void> RunOutputs::writeVtkFrame(std::uint64_t index, double time) {
  const FluidWorld& world = *m_world.world;
  // Static samples never move: written once, with the first frame. Neither
  // boundary.vtu nor bodies_NNNNN.vtu is written when it would hold no
  // points (no walls, no moving bodies): there is nothing to show, and
  // meshio 5 cannot read a VTU of no points (README, "Frames").
  if (!m_boundaryWritten) {
    if (countSamples(true) > 0)
      if (auto r = writeBoundarySets(m_frames / "boundary.vtu", true); !r) return r;
    m_boundaryWritten = true;
  }
  const FluidFrameData frame =
      fluidFrameData(world, framePressures(), time, m_scene.simulation.particleRadius);
  const std::string fluidFile = frameName("fluid", index, "vtu");
  if (auto r = writeVtuPoints(m_frames / fluidFile, world.positions(), frame.points, frame.fields);
      !r)
    return r;
  if (auto r = m_fluidPvd.add(time, fluidFile); !r) return r;

  if (countSamples(false) == 0) return {};  // bodies.pvd stays an empty collection
  const std::string bodiesFile = frameName("bodies", index, "vtu");
  if (auto r = writeBoundarySets(m_frames / bodiesFile, false); !r) return r;
  return m_bodiesPvd.add(time, bodiesFile);
}

Result<void> RunOutputs::writePlyFrame(std::uint64_t index, double time) {
  const FluidWorld& world = *m_world.world;
  const FluidFrameData frame =
      fluidFrameData(world, framePressures(), time, m_scene.simulation.particleRadius);
  return writePlyPoints(m_frames / frameName("fluid", index, "ply"), world.positions(),
                        frame.points, frame.fields);
}

Result<void> RunOutputs::writeSurfaceFrame(std::uint64_t index, double time) {
  const FluidWorld& world = *m_world.world;
  const Result<TriangleMesh> water = reconstructSurface(
      world.positions(), m_scene.simulation.particleRadius, m_options.surfaceSettings);
  if (!water) return fail(water.error());
  std::vector<TriangleMesh> bodies;
  std::vector<NamedMesh> meshes = {{"water", &*water}};
  if (m_world.bodies) {
    const SceneBodies& b = *m_world.bodies;
    bodies.reserve(b.size());
    for (std::size_t i = 0; i < b.size(); ++i)
      bodies.push_back(
          bodySurfaceMesh(*b.body(i).getCollisionShape(), b.body(i).getCenterOfMassTransform()));
    for (std::size_t i = 0; i < b.size(); ++i) meshes.push_back({b.name(i), &bodies[i]});
  }
  const std::string name = frameName("surface", index, "obj");
  if (auto r = writeObj(m_frames / name, meshes); !r) return r;
  // The series lists the frame once it is whole; a failed write leaves it as it was.
  m_surfaceSeries.push_back({name, time});
  Result<void> series = writeFileSeries(m_frames / "surface.obj.series", m_surfaceSeries);
  if (!series) m_surfaceSeries.pop_back();
  return series;
}

Result<void> RunOutputs::writePngFrame(std::uint64_t index, double time) {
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
  return writePng(m_frames / frameName("frame", index, "png"), r.width(), r.height(), r.rgb());
}

}  // namespace flotsam::cli
