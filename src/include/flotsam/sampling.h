#pragma once
/// @file sampling.h
/// Point sets for filling fluid volumes and sampling solid surfaces.

#include <flotsam/real.h>

#include <cstdint>
#include <vector>

namespace flotsam {

/// Faces of an axis-aligned box, as bits.
enum BoxFace : std::uint32_t {
  kFaceXMin = 1u << 0,
  kFaceXMax = 1u << 1,
  kFaceYMin = 1u << 2,
  kFaceYMax = 1u << 3,
  kFaceZMin = 1u << 4,
  kFaceZMax = 1u << 5,
  kAllFaces = 63u,
};

/// The face whose outward normal points against `gravity`: the lid of a
/// container (+y for the default gravity; +y when gravity is zero).
[[nodiscard]] BoxFace topFace(const Vec3& gravity);

/// Samples the chosen faces of `box` on a grid no coarser than `spacing` (m)
/// along each edge, edges and corners included once.
[[nodiscard]] std::vector<Vec3> sampleBoxSurface(const Aabb& box, Real spacing,
                                                 std::uint32_t faces);

/// Boundary samples for the walls of a container whose fluid lives inside
/// `inner`, for fluid particles of radius r. Two layers of samples lie outside
/// each chosen face, at r and 2r from it, on an in-plane grid of spacing at
/// most 2r. Why not samples on the face itself: a fluid particle of the rest
/// lattice sits r from the face, and a sample layer that close adds 0.7 ρ0 to
/// its density where the missing fluid is worth only 0.15 ρ0 (cubic spline,
/// h = 2r), so the fluid would start 55% compressed and blow off the walls.
/// With samples where the solid's own "particles" would sit (their surface is
/// the face), the Akinci sum gives ρ0 within 1.3% at the face; one layer alone
/// gives +6%, the second layer's samples lower the first layer's volumes.
[[nodiscard]] std::vector<Vec3> sampleContainerWalls(const Aabb& inner, Real particleRadius,
                                                     std::uint32_t faces);

/// Lattice points of spacing 2r filling [lo, hi]: the first at lo + r, none
/// past hi − r (with a tolerance of 1e-6 · 2r), x fastest.
[[nodiscard]] std::vector<Vec3> latticeInBox(const Vec3& lo, const Vec3& hi, Real radius);

}  // namespace flotsam
