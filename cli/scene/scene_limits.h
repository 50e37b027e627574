#pragma once
// Private to flotsam::scene: the checks of a scene as a whole, once every
// key has been read on its own — values the core cannot hold or no scene
// means (errors), what the scene would need in memory (an error when the
// machine has less), and values outside the ranges the tests cover
// (warnings, README "Reliability").

#include <flotsam/cli/scene.h>

#include "scene/json_reader.h"

#include <span>
#include <string>
#include <vector>

namespace flotsam::cli {

/// Body density (or mass ÷ volume) as a multiple of rest_density: outside
/// [kMinDensityRatio, kMaxDensityRatio] a body is a typo or a unit mistake
/// (1e-40, 1e30 kg), and the coupling's forces leave float's range.
inline constexpr double kMinDensityRatio = 1e-6;
inline constexpr double kMaxDensityRatio = 1e6;
/// |angle_deg| above this is no rotation anyone means (and past ~1e306 the
/// conversion to radians overflows).
inline constexpr double kMaxAngleDeg = 1e6;
/// |gravity| above this, m/s² (10⁴ g), is not an experiment of this library.
inline constexpr double kMaxGravity = 1e5;
/// cfl above this is refused: no explicit step is stable there.
inline constexpr double kMaxCfl = 100;
/// A dynamic body smaller than this many particle radii (the cube root of
/// its volume) has no sample of its own and a mass and inertia near float's
/// underflow (a 1 nm mesh).
inline constexpr double kMinDynamicBodySizeInRadii = 0.1;

/// The ranges the tests cover; outside them `flotsam check` warns.
inline constexpr double kTestedMinRadius = 0.005;        ///< m
inline constexpr double kTestedMaxRadius = 0.1;          ///< m
inline constexpr double kTestedMinDensityRatio = 0.001;  ///< body density / ρ0
inline constexpr double kTestedMaxDensityRatio = 100;    ///< body density / ρ0
inline constexpr double kTestedMinRestDensity = 100;     ///< kg/m³
inline constexpr double kTestedMaxRestDensity = 10000;   ///< kg/m³
inline constexpr double kTestedMinBodySizeInRadii = 4;   ///< smallest full extent / r
/// Thickness of the container's walls in Bullet, in particle radii: where the
/// sampled walls are (two layers, r and 2r outside each face, each r thick),
/// and nowhere else, so that a body beside or under the tank is not pushed.
inline constexpr double kWallThicknessInRadii = 3;
inline constexpr double kTestedMaxGravity = 20;  ///< m/s²
inline constexpr double kTestedMaxCfl = 1;
/// The core's explicit viscous bound, dt ≤ 0.1 h² / ν with h = 2r
/// (src/time_step.cpp), and the step count beyond which a run is warned of:
/// a million steps are hours on a laptop for any scene worth the name.
inline constexpr double kViscousStepFactor = 0.1;
inline constexpr double kWarnedSteps = 1e6;

/// Bytes per fluid particle, neighbour lists included: 521 B at 1M
/// particles (bench/results/2core-x86_64/performance.txt, DFSPH, peak
/// RSS), rounded up for the set-up's transient copies. Below about 370,000
/// particles DFSPH keeps each pair's kernel gradient for its iterations
/// (12 B a pair, 192 MiB at most; src/solvers/dfsph_jacobi.h), which no
/// machine this check could refuse lacks.
inline constexpr double kBytesPerFluidParticle = 600;
/// Bytes per boundary sample: the core's local, world and gathered copies,
/// volume and grid slots (~100 B), and the sampler's de-duplication set
/// while the body is sampled.
inline constexpr double kBytesPerBoundarySample = 200;

/// Fills `body.geometry` of a primitive shape (box, sphere, capsule, cylinder).
void fillPrimitiveGeometry(BodySettings& body);

/// Errors for values the core cannot hold or no scene means: coordinates
/// beyond Real's resolution of a particle radius, angles, body densities
/// and masses, tiny dynamic bodies, gravity, cfl, the particle mass. Call
/// on a scene whose keys were all read without a problem.
void checkSceneLimits(const Scene& scene, Diagnostics& diag);

/// Estimates the memory the scene needs (fluid particles, the container's
/// and each body's boundary samples, neighbour lists) and reports, at the
/// key responsible, when it exceeds `machineBytes`. Call after
/// checkSceneLimits found nothing.
void checkSceneMemory(const Scene& scene, double machineBytes, Diagnostics& diag);

/// Physical memory of this machine (the cgroup's limit when lower), bytes;
/// 0 when unknown.
[[nodiscard]] double physicalMemoryBytes();

/// `warning: FILE: KEY: ...` lines for values outside the tested ranges;
/// `overridden`: the key paths set by --set (their lines say so).
[[nodiscard]] std::vector<std::string> sceneWarnings(const Scene& scene,
                                                     std::span<const std::string> overridden);

/// Fluid lattice points the blocks hold, counting identical blocks once
/// and bounding overlaps from above.
[[nodiscard]] double estimatedFluidParticles(const Scene& scene);

}  // namespace flotsam::cli
