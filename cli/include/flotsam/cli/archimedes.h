#pragma once
/// @file archimedes.h
/// Reading Archimedes off a run: the water level of a pool from volumes and
/// the fraction of a box body below it. Used by the buoyancy demo and the
/// trade-off benchmark.

#include <flotsam/cli/scene.h>
#include <flotsam/cli/world_builder.h>

#include <cstddef>
#include <span>

namespace flotsam::cli {

/// Fraction of a box body's volume below the plane y = `level`, by sampling
/// its volume on a 24³ grid in its own frame (any tilt). `centre` and
/// `rotation` are the body's pose. 0 for a shape that is not a box.
[[nodiscard]] double submergedFraction(const BodySettings& body, const Vec3& centre,
                                       const Quat& rotation, double level);

/// The water level of the scene's container, m: the fluid's own volume
/// `fluidParticles` · (2r)³ plus what the scene's box bodies at `poses`
/// displace below the level, spread over the container's floor (y up).
/// Read off the top particles instead, the level wanders by a quarter radius
/// as the surface layer loses its lattice order and reads low beside the
/// walls. 0 without a container.
[[nodiscard]] double waterLevel(const Scene& scene, std::size_t fluidParticles,
                                std::span<const BodyPose> poses);

}  // namespace flotsam::cli
