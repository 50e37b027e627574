// The water surface through OpenVDB: the colour field on a grid, meshed by
// volumeToMesh (see surface_mesh.h for the field). Built as a
// module that surface_loader.cpp opens on the first --surface frame, so that
// a run asking for no surface never loads OpenVDB and its libraries.
#include "output/surface/surface_module.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Dense.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <cmath>
#include <cstdio>
#include <mutex>

namespace flotsam::cli {

namespace {

// Cubic spline (Monaghan 1992) of support radius 1, without its constant:
// the field is normalised by the lattice sum, in which the constant cancels.
double cubicSpline(double q) {
  if (q >= 1) return 0;
  if (q <= 0.5) return 6 * q * q * q - 6 * q * q + 1;
  const double s = 1 - q;
  return 2 * s * s * s;
}

// Σ_k W(|x_k|) over the rest lattice of spacing 2r around a particle
// (support `support`, m): c's value in the bulk of a block at rest.
double latticeSum(double r, double support) {
  const int reach = int(std::ceil(support / (2 * r)));
  double sum = 0;
  for (int i = -reach; i <= reach; ++i)
    for (int j = -reach; j <= reach; ++j)
      for (int k = -reach; k <= reach; ++k)
        sum += cubicSpline(2 * r * std::sqrt(double(i * i + j * j + k * k)) / support);
  return sum;
}

bool inRange(double v, double lo, double hi) { return v >= lo && v <= hi; }

std::string shortNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

namespace {

Result<TriangleMesh> reconstruct(std::span<const Vec3> positions, double particleRadius,
                                 const SurfaceSettings& settings, std::uint64_t maxVoxels) {
  if (!(particleRadius > 0) || !std::isfinite(particleRadius))
    return fail("surface: the particle radius must be > 0 m, got " + shortNumber(particleRadius));
  if (!inRange(settings.voxelSize, kMinSurfaceVoxel, kMaxSurfaceVoxel) ||
      !inRange(settings.smoothing, kMinSurfaceSmoothing, kMaxSurfaceSmoothing) ||
      !(settings.isoValue > 0 && settings.isoValue < 1))
    return fail(
        "surface: settings out of range (voxel size in [0.1, 4] r, smoothing in [2, 8] r, "
        "iso value in (0, 1))");
  TriangleMesh mesh;
  if (positions.empty()) return mesh;
  const double r = particleRadius;
  const double h = settings.voxelSize * r;
  const double support = settings.smoothing * r;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(HUGE_VAL), hi = -lo;
  for (const Vec3& p : positions) {
    const Eigen::Vector3d x = p.cast<double>();
    if (!x.allFinite()) return fail("surface: a particle position is not finite");
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  const Eigen::Vector3d extent = ((hi - lo).array() + 2 * support) / h + 3;
  if (extent.prod() > double(maxVoxels))
    return fail("surface: the particles' box needs " +
                std::to_string(std::uint64_t(extent.prod())) + " voxels of " +
                shortNumber(settings.voxelSize) + " r, more than " + std::to_string(maxVoxels) +
                "; raise --surface-voxel");

  static std::once_flag initialised;
  std::call_once(initialised, [] { openvdb::initialize(); });

  // The field on a dense block over the particles' box grown by the
  // support (a tenth of the time of writing each voxel through a sparse
  // grid's accessor), handed to OpenVDB as a sparse grid. −c, so that the
  // inside is below the level as in a level set (volumeToMesh's
  // orientation); the background 0 is outside.
  const int reach = int(std::ceil(support / h));
  const openvdb::Coord origin(int(std::floor(lo.x() / h)) - reach,
                              int(std::floor(lo.y() / h)) - reach,
                              int(std::floor(lo.z() / h)) - reach);
  const openvdb::Coord last(int(std::floor(hi.x() / h)) + reach + 1,
                            int(std::floor(hi.y() / h)) + reach + 1,
                            int(std::floor(hi.z() / h)) + reach + 1);
  const openvdb::CoordBBox box(origin, last);
  openvdb::tools::Dense<float, openvdb::tools::LayoutZYX> dense(box, 0.0f);
  float* field = dense.data();
  const std::size_t sx = dense.xStride(), sy = dense.yStride();
  const double norm = 1 / latticeSum(r, support);
  const double reachInVoxels = support / h, reach2 = reachInVoxels * reachInVoxels;
  // In particle order, one after another: the sums are the same whatever the machine.
  for (const Vec3& p : positions) {
    const Eigen::Vector3d x = p.cast<double>() / h;
    const int ci = int(std::floor(x.x())), cj = int(std::floor(x.y())), ck = int(std::floor(x.z()));
    for (int i = ci - reach + 1; i <= ci + reach; ++i)
      for (int j = cj - reach + 1; j <= cj + reach; ++j) {
        const double dxy = (i - x.x()) * (i - x.x()) + (j - x.y()) * (j - x.y());
        float* row = field + std::size_t(i - origin.x()) * sx + std::size_t(j - origin.y()) * sy;
        if (dxy >= reach2) continue;
        for (int k = ck - reach + 1; k <= ck + reach; ++k) {
          const double d2 = dxy + (k - x.z()) * (k - x.z());
          if (d2 < reach2)
            row[k - origin.z()] -= float(norm * cubicSpline(std::sqrt(d2) / reachInVoxels));
        }
      }
  }
  openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(0.0f);
  grid->setTransform(openvdb::math::Transform::createLinearTransform(h));
  openvdb::tools::copyFromDense(dense, *grid, 0.0f);

  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*grid, points, triangles, quads, -settings.isoValue, 0.0);

  mesh.vertices.reserve(points.size());
  for (const openvdb::Vec3s& p : points)
    mesh.vertices.emplace_back(Real(p.x()), Real(p.y()), Real(p.z()));
  // volumeToMesh winds a level set's faces counter-clockwise seen from outside.
  mesh.triangles.reserve(triangles.size() + 2 * quads.size());
  for (const openvdb::Vec3I& t : triangles) mesh.triangles.push_back({t[0], t[1], t[2]});
  for (const openvdb::Vec4I& q : quads) {
    mesh.triangles.push_back({q[0], q[1], q[2]});
    mesh.triangles.push_back({q[0], q[2], q[3]});
  }
  std::vector<Eigen::Vector3d> normals(mesh.vertices.size(), Eigen::Vector3d::Zero());
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
    const Eigen::Vector3d n = (mesh.vertices[t[1]].cast<double>() - a)
                                  .cross(mesh.vertices[t[2]].cast<double>() - a);  // twice the area
    for (std::uint32_t v : t) normals[v] += n;
  }
  mesh.normals.reserve(normals.size());
  for (const Eigen::Vector3d& n : normals) {
    const double len = n.norm();
    mesh.normals.push_back(len > 0 ? Vec3((n / len).cast<Real>()) : Vec3(Vec3::UnitY()));
  }
  return mesh;
}

}  // namespace

}  // namespace flotsam::cli

extern "C" bool flotsam_surface_reconstruct_v1(const flotsam::cli::SurfaceCall* call) {
  if (call->realSize != sizeof(flotsam::Real)) {
    *call->error = "surface: the module was built with another precision than the program";
    return false;
  }
  flotsam::Result<flotsam::cli::TriangleMesh> mesh = flotsam::cli::reconstruct(
      call->positions, call->particleRadius, *call->settings, call->maxVoxels);
  if (!mesh) {
    *call->error = mesh.error();
    return false;
  }
  *call->mesh = std::move(*mesh);
  return true;
}
