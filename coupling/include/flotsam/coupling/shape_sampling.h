#pragma once
/// @file shape_sampling.h
/// Boundary samples and signed distances for Bullet collision shapes, in the
/// shape's own frame (a rigid body's centre-of-mass frame).

#include <flotsam/kernels.h>
#include <flotsam/real.h>
#include <flotsam/result.h>

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

class btCollisionShape;

namespace flotsam::coupling {

/// Samples for `shape` and fluid particles of radius `particleRadius` (m):
/// two layers inside the surface, at r and 2r below it, spaced at most 2r
/// apart, like the container walls (flotsam::sampleContainerWalls explains
/// why the samples sit inside: a fluid particle at rest r outside the surface
/// then sees ρ0). Layers that would pass the shape's centre collapse onto it.
/// Box, sphere, capsule, cylinder and cone (along any local axis: Bullet's
/// btCapsuleShape/X/Z, btCylinderShape/X/Z, btConeShape/X/Z), convex hull,
/// triangle meshes (btBvhTriangleMeshShape, btGImpactMeshShape: sampleMesh in
/// mesh_sampling.h, inside a closed mesh, on the surface of an open one) and
/// compounds of these are sampled; an error (naming the shape) for any other
/// shape. A shape along x or z gets the samples of the same shape
/// along y turned by the rotation taking (x, y, z) to (y, z, x) for x and to
/// (z, x, y) for z (a sample's coordinates permuted cyclically). A compound
/// is sampled as its union: faces of a child hidden inside another child get
/// no samples. A cone is Bullet's (apex at +height/2 on its axis, base at
/// −height/2) and a convex hull is sampled at its points, both without
/// Bullet's collision margin (0.04 m by default, outside the surface): give
/// them a margin well below r (setMargin) so that contact and fluid see the
/// same surface. Layers of an inset feature come no closer to it than the
/// inset allows: a cone's apex of half angle α is r / sin α above the first
/// layer's apex.
[[nodiscard]] Result<std::vector<Vec3>> sampleShape(const btCollisionShape& shape,
                                                    Real particleRadius);

/// Volumes for `samples` (sampleShape's for `shape`, shape frame, m; fluid
/// particles of radius `particleRadius`, m, and `kernel`) fitted to the
/// fluid the shape displaces (flotsam::fitBoundaryVolumes): the rest lattice
/// of spacing 2r aligned to the samples' bounds widened by r, low or high
/// on each axis (eight placements; a box's faces
/// midway between its planes), its points inside the shape the missing
/// fluid, those r/2 to 4r outside the probes. For BoundaryDef::localVolumes:
/// a box 6 r across then pushes the fluid around it within a few percent of
/// what the missing fluid would, where Akinci's volumes push it 30% harder
/// (held_cube.md). Empty (use Akinci's) for shapes whose inside is not
/// known everywhere: triangle meshes, which may be open, and compounds
/// holding one. Deterministic, on the calling thread. FluidCoupling's
/// bodies do not use it yet: in the solver it takes a held 6 r cube from
/// 1.27 to 1.11 ρ0 V g but leaves bodies that float at 0.8–0.95 ρ0 6% low
/// and a box closing a tank's end 5% under its load (held_cube.md).
[[nodiscard]] std::vector<Real> fitSampleVolumes(const btCollisionShape& shape,
                                                 std::span<const Vec3> samples, Real particleRadius,
                                                 KernelType kernel);

/// Signed distance from `local` (shape frame, m) to the shape's surface:
/// negative inside. Exact for the primitives (box, sphere, and capsule,
/// cylinder and cone along any axis); for a convex hull it is the
/// largest face-plane distance, exact inside and a lower bound outside near
/// edges and corners (so tests against it err towards "too close"). For a
/// triangle mesh it builds a MeshQuery per call (slow: keep a MeshQuery for
/// many points). The largest Real for shapes it does not know.
[[nodiscard]] Real signedDistance(const btCollisionShape& shape, const Vec3& local);

/// signedDistance for many points of one shape: what a query needs (a
/// hull's face planes, a mesh's query structure, a compound's children) is
/// built once, here, so that each call costs what the shape's formula does.
/// Borrows `shape`, which must outlive this.
class ShapeDistanceField {
 public:
  /// Builds the field of `shape` (any shape signedDistance knows).
  explicit ShapeDistanceField(const btCollisionShape& shape);
  ~ShapeDistanceField();
  ShapeDistanceField(ShapeDistanceField&&) noexcept;
  ShapeDistanceField& operator=(ShapeDistanceField&&) noexcept;
  /// signedDistance(shape, local), m.
  [[nodiscard]] Real operator()(const Vec3& local) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace flotsam::coupling
