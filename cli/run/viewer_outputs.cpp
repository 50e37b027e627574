// view.html: the bodies as the page draws them, the frames it records.
#include "run/run_outputs.h"

#include "run/frame_names.h"

#include "world/body_meshes.h"
#include "world/bullet_bodies.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

namespace flotsam::cli {

namespace fs = std::filesystem;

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

Result<void> RunOutputs::openViewer() {
  std::error_code ec;
  for (const char* name : {"view.html", "view.html.tmp"}) {
    fs::remove(m_options.outDir / name, ec);
    if (ec)
      return fail("cannot replace " + (m_options.outDir / name).string() + ": " + ec.message());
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
  return {};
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
  m_viewer->addFrame(index, time, world.positions(), world.velocities(), framePressures(), poses);
}

Result<void> RunOutputs::writeViewer() {
  if (!m_viewer) return {};
  return m_viewer->write(m_options.outDir / "view.html", m_threeJs);
}

}  // namespace flotsam::cli
