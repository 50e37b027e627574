#pragma once
/// @file scene.h
/// A scene file (JSON, see shared/scene-format.md) read and validated into
/// plain settings structs, in SI units. Reading never throws and never exits:
/// it returns the scene or every problem it found, one line per problem, in
/// the form `error: <file>: <key path>: <problem>`.
///
/// Scene values are kept in double, whatever flotsam::Real is: frame times,
/// durations and box bounds are compared and counted here, and float would
/// round `0.3` before the lattice count is taken. They are converted to Real
/// once, when the world is built (world_builder.h).

#include <flotsam/coupling/coupling_settings.h>
#include <flotsam/fluid_world.h>
#include <flotsam/kernels.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace flotsam::cli {

/// The mesh bodies a reader built (private to flotsam::scene; see
/// Scene::preparedMeshes).
class PreparedMeshes;

/// A vector as read from a scene file (double precision, SI units).
using SceneVec = Eigen::Vector3d;

/// The `simulation` object.
struct SimulationSettings {
  /// Fluid particle radius r, m, > 0. Required. Lattice spacing 2r, kernel
  /// support 4r, particle mass ρ0 / Σ_k W(x_k) over the rest lattice (so a
  /// block at rest reads ρ0 with either kernel; FluidDef::particleRadius).
  double particleRadius = 0;
  /// Smoothing kernel; key `kernel`, "cubic" (default) or "wendland".
  KernelType kernel = KernelType::CubicSpline;
  /// Pressure solver by registry name: "dfsph" (divergence-free,
  /// incompressible; the default, as the scene format specifies) or "wcsph"
  /// (weakly compressible).
  std::string solver = "dfsph";
  /// Fluid–body coupling; key `coupling`: "strong" (the default: a body's
  /// velocity is solved with the fluid's pressure, where the solver has a
  /// strong form, DFSPH) or "weak" (the body's velocity is fixed during the
  /// pressure solve and its load applied after it; WCSPH is always weak).
  bool strongCoupling = true;
  /// Extra key `added_mass`: coupling::CouplingDef::addedMass, the least
  /// inertia a light body meets the fluid with, as a coefficient of the
  /// water it displaces, 0 to kMaxAddedMass (0: off).
  double addedMass = coupling::kDefaultAddedMass;
  /// WCSPH stiffness κ, m²/s², > 0; nullopt (key absent or null): derived by
  /// the core from 10 × the expected maximum speed.
  std::optional<double> stiffness;
  /// Target average density error of iterative solvers, fraction of ρ0, > 0. Default 0.001.
  double maxDensityError = kDefaultMaxDensityError;
  /// Extra key `max_divergence_error`: DFSPH's target average divergence
  /// error, the density change per step the velocity field would cause, as a
  /// fraction of ρ0, > 0. Default 0.001.
  double maxDivergenceError = kDefaultMaxDivergenceError;
  /// Iteration cap of iterative solvers, ≥ 1. Default 100.
  int maxIterations = kDefaultMaxIterations;
  /// CFL number of the adaptive step, > 0. Default 0.4.
  double cfl = kDefaultCfl;
  /// Largest time step, s, > 0. Default 0.005.
  double dtMax = kDefaultDtMax;
  /// Fixed time step, s, > 0; nullopt (default, or null): adaptive.
  std::optional<double> fixedDt;
  /// Gravity, m/s². Default (0, −9.81, 0).
  SceneVec gravity = SceneVec(0, -9.81, 0);
  /// Simulated time, s, > 0. Required.
  double duration = 0;
  /// Output frames (CSV rows, VTK and PNG frames) per simulated second, > 0. Default 50.
  double outputFps = 50;
  /// Key `sleep`: fluid at rest stops being solved until something reaches
  /// it (FluidDef::sleep). Default kDefaultSleep.
  bool sleep = kDefaultSleep;
};

/// One entry of `fluid.blocks`: a box filled with fluid particles.
struct FluidBlock {
  SceneVec min = SceneVec::Zero();  ///< lower corner, m
  SceneVec max = SceneVec::Zero();  ///< upper corner, m; > min on every axis
};

/// One entry of `fluid.emitters`: a disc (`radius`) or a rectangle (`size`)
/// that fluid flows out of (flotsam/sources.h).
struct EmitterSettings {
  SceneVec center = SceneVec::Zero();   ///< centre of the opening, m
  SceneVec normal = SceneVec::UnitX();  ///< direction of the flow, non-zero
  /// True for a rectangle (`size`), false for a disc (`radius`).
  bool rectangle = false;
  double radius = 0;  ///< disc radius, m, > 0
  /// Rectangle width and height across the normal, m, each > 0 (EmitterDef).
  double width = 0, height = 0;
  double speed = 0;  ///< m/s along the normal, > 0
  double start = 0;  ///< s, ≥ 0. Default 0
  /// s, ≥ start; nullopt (default): the run's end.
  std::optional<double> stop;
};

/// One entry of `fluid.drains`: fluid whose centre enters the box is removed.
struct DrainSettings {
  SceneVec min = SceneVec::Zero();  ///< lower corner, m
  SceneVec max = SceneVec::Zero();  ///< upper corner, m; > min on every axis
};

/// `fluid.air_drag` (an extra key; FluidDef::airDrag, AirDragDef, for the
/// model): `true` for still air at 20 °C, or an object of these, each
/// optional.
struct AirDragSettings {
  double airDensity = 1.2041;            ///< `air_density`, kg/m³, > 0
  double airViscosity = 1.845e-5;        ///< `air_viscosity`, dynamic, Pa·s, > 0
  SceneVec wind = SceneVec::Zero();      ///< `wind`, m/s: the air's velocity
  double liquidSurfaceTension = 0.0724;  ///< `liquid_surface_tension`, N/m, > 0
  double liquidViscosity = 1.02e-3;      ///< `liquid_viscosity`, dynamic, Pa·s, > 0
};

/// `fluid.vorticity` (an extra key; FluidDef::vorticity, VorticityDef, for
/// the micropolar model): `true` for the defaults, or an object of these,
/// each optional.
struct VorticitySettings {
  /// `coefficient`, ν_t, m²/s, > 0
  double coefficient = double(VorticityDef{}.coefficient);
  /// `inertia`, Θ, m², > 0
  double inertia = double(VorticityDef{}.inertia);
  /// `angular_viscosity`, ζ, m²/s, ≥ 0
  double angularViscosity = double(VorticityDef{}.angularViscosity);
};

/// The `fluid` object.
struct FluidSettings {
  /// Rest density ρ0, kg/m³, > 0. Default 1000.
  double restDensity = 1000;
  /// Kinematic viscosity ν, m²/s, ≥ 0 (0 disables the term). Default 0.01.
  double viscosity = 0.01;
  /// Kinematic viscosity between fluid and solids (wall friction), m²/s, ≥ 0;
  /// 0 is free slip. Absent: the fluid's `viscosity` (an extra key; see
  /// FluidDef::boundaryViscosity).
  std::optional<double> boundaryViscosity;
  /// How viscosity enters a step: "explicit" or "implicit" (an extra key,
  /// `viscosity_solver`; see FluidDef::viscositySolver). Default "explicit".
  std::string viscositySolver = "explicit";
  /// Cohesion coefficient of surfaceTensionModel, ≥ 0 (0 disables the
  /// term). Default 0.
  double surfaceTension = 0;
  /// `surface_tension_model` (an extra key; FluidDef::surfaceTensionModel):
  /// "becker2007" (the default) or "akinci2013".
  std::string surfaceTensionModel = std::string(kDefaultSurfaceTensionModel);
  /// Artificial viscosity α, 0 to 10 (an extra key, `artificial_viscosity`;
  /// see FluidDef::artificialViscosity): the stabilisation water at its own
  /// viscosity needs under DFSPH. Default 0 (off).
  double artificialViscosity = 0;
  /// Air drag; nullopt (the default, or `false`): none.
  std::optional<AirDragSettings> airDrag;
  /// The micropolar vorticity model; nullopt (the default, or `false`): none.
  std::optional<VorticitySettings> vorticity;
  /// Boxes filled with fluid; overlapping blocks do not double particles.
  std::vector<FluidBlock> blocks;
  /// Sources and sinks of fluid. Default none.
  std::vector<EmitterSettings> emitters;
  std::vector<DrainSettings> drains;
};

/// The core's EmitterDef for `e` in a scene of `duration` s (stop defaults to
/// the run's end).
[[nodiscard]] EmitterDef emitterDef(const EmitterSettings& e, double duration);
/// Particles one layer of `e` holds at radius r, and its rate, particles/s.
[[nodiscard]] std::size_t emitterLayerCount(const EmitterSettings& e, double particleRadius);
[[nodiscard]] double emitterRate(const EmitterSettings& e, double particleRadius);
/// Most particles `e` can add over a run of `duration` s (layers due by then
/// × layer size), for the memory estimate.
[[nodiscard]] double emitterMaxParticles(const EmitterSettings& e, double particleRadius,
                                         double duration);

/// The `container` object: a static box whose walls are boundary particles.
struct ContainerSettings {
  SceneVec min = SceneVec::Zero();  ///< lower corner, m
  SceneVec max = SceneVec::Zero();  ///< upper corner, m; > min on every axis
  /// Leave out the lid (the face against gravity). Default true.
  bool openTop = true;
  /// The fluid's adhesion to the walls (an extra key, `adhesion`;
  /// BoundaryDef::adhesion), m⁴/(kg·s²), ≥ 0. Default 0: none.
  double adhesion = 0;
};

/// `bodies[i].shape.type`.
enum class ShapeType { Box, Sphere, Capsule, Cylinder, Convex, Mesh };

/// The scene name of a shape type ("box", "sphere", …).
[[nodiscard]] const char* shapeTypeName(ShapeType type);

/// `bodies[i].shape`. Only the fields of `type` are set; the others keep their defaults.
struct ShapeSettings {
  /// Which shape; decides which of the fields below were read.
  ShapeType type = ShapeType::Box;
  /// Box half extents, m, each > 0.
  SceneVec halfExtents = SceneVec::Zero();
  /// Sphere, capsule and cylinder radius, m, > 0.
  double radius = 0;
  /// Capsule and cylinder height along the local y axis, m, > 0.
  double height = 0;
  /// Convex and mesh: the mesh file, resolved against the scene file's folder.
  std::filesystem::path file;
  /// Convex and mesh: scale per axis (a number in the file means all three), each > 0.
  SceneVec scale = SceneVec::Ones();
};

/// What the reader works out of a body's shape (mesh files included), for
/// the checks of sizes and memory and for `flotsam check`.
struct BodyGeometry {
  /// The solid's volume, m³ (the hull's for convex; 0 for an open mesh).
  double volume = 0;
  /// Surface area, m² (the hull's for convex).
  double area = 0;
  /// Half extents of the shape's box in its own frame, m.
  SceneVec halfSize = SceneVec::Zero();
  /// Largest distance of the surface from `position`, m: the body lies in
  /// the ball of this radius around it, whatever its rotation.
  double boundingRadius = 0;
};

/// One entry of `bodies`: a rigid body for the coupling with Bullet.
struct BodySettings {
  /// Unique name, used in bodies.csv (no commas, quotes or control characters).
  std::string name;
  /// Collision and sampling shape.
  ShapeSettings shape;
  /// False: a static obstacle. Default: true when density or mass is given.
  bool dynamic = false;
  /// Density, kg/m³, > 0 (a dynamic body has density or mass, not both).
  std::optional<double> density;
  /// Mass, kg, > 0.
  std::optional<double> mass;
  /// Centre of mass of a primitive, or a mesh's local origin, m. Default 0.
  SceneVec position = SceneVec::Zero();
  /// Orientation, from `rotation.axis` (non-zero) and `rotation.angle_deg`. Default identity.
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  /// Initial linear velocity, m/s. Default 0.
  SceneVec linearVelocity = SceneVec::Zero();
  /// Initial angular velocity, rad/s, world frame. Default 0.
  SceneVec angularVelocity = SceneVec::Zero();
  /// Body–body friction coefficient in Bullet, ≥ 0. Default 0.5.
  double friction = 0.5;
  /// Body–body restitution in Bullet, in [0, 1]. Default 0.
  double restitution = 0;
  /// The fluid's adhesion to the body (an extra key, `adhesion`;
  /// BoundaryDef::adhesion), m⁴/(kg·s²), ≥ 0. Default 0: the fluid beads.
  double adhesion = 0;
  /// Filled by the reader from the shape; not a scene key.
  BodyGeometry geometry;
};

/// What a probe measures (`probes[i].kind`).
enum class ProbeKind { Height, Pressure, Velocity };

/// One entry of `probes`: a measurement point written to probes.csv.
struct ProbeSettings {
  /// Unique; its column of probes.csv (NAME, or NAME_x, NAME_y, NAME_z).
  std::string name;
  ProbeKind kind = ProbeKind::Height;
  /// Where, m, finite.
  SceneVec at = SceneVec::Zero();
};

/// A whole scene, validated.
struct Scene {
  /// `name`; default: the scene file's stem. Names the default output folder.
  std::string name;
  /// `description`, free text; empty when absent.
  std::string description;
  /// The `simulation` object.
  SimulationSettings simulation;
  /// The `fluid` object.
  FluidSettings fluid;
  /// The `container` object; nullopt: no walls.
  std::optional<ContainerSettings> container;
  /// The `bodies` list.
  std::vector<BodySettings> bodies;
  /// The `probes` list; empty: no probes.csv.
  std::vector<ProbeSettings> probes;
  /// The file as given (on the command line), used in messages.
  std::string sourceName;
  /// Folder that relative paths in the scene are resolved against.
  std::filesystem::path baseDir;
  /// The `--set KEY=VALUE` strings applied, in order.
  std::vector<std::string> overrides;
  /// FNV-1a (64 bits) of the scene file's bytes as read: a checkpoint's
  /// scene is told by it without reading the file again (a pipe cannot be).
  std::uint64_t sourceHash = 0;
  /// `warning: <file>: <key path>: <problem>` lines for values outside the
  /// ranges the tests cover (README, "Reliability"); the scene is still valid.
  std::vector<std::string> warnings;
  /// What the reader built from the bodies' mesh files while checking them
  /// (the file loaded, the Bullet shape made), kept so that a run loads and
  /// builds each once: the first world built from this Scene (or a copy)
  /// takes them; a later one, or a body whose shape, density, mass or
  /// `dynamic`, or a particle radius changed since, builds its own. Null for
  /// a Scene assembled in code.
  std::shared_ptr<PreparedMeshes> preparedMeshes;
};

/// A scene or the problems that kept it from being read.
struct [[nodiscard]] SceneResult {
  /// The scene; set exactly when `errors` is empty.
  std::optional<Scene> scene;
  /// Every problem found, each a full line `error: <file>: <key path>: <problem>`.
  std::vector<std::string> errors;
  /// True when the scene was read without problems.
  [[nodiscard]] bool ok() const { return scene.has_value(); }
};

/// Choices of what a reader accepts.
struct SceneReadOptions {
  /// Accept a non-empty `bodies` list. Off: the bodies are still read and
  /// checked, then refused with one more error (for programs that run
  /// fluid only).
  bool acceptBodies = true;
};

/// Reads, overrides and validates the scene file at `path`. `overrides` are
/// `--set` strings: `KEY=VALUE`, KEY a dotted path (`bodies.0.density`),
/// VALUE parsed as JSON or else taken as a string. `path` is shown in messages
/// as given.
[[nodiscard]] SceneResult loadScene(const std::filesystem::path& path,
                                    std::span<const std::string> overrides = {},
                                    const SceneReadOptions& options = {});

/// As loadScene, from text in memory. `displayName` stands for the file in
/// messages; its stem is the default name and its folder the base of relative
/// paths.
[[nodiscard]] SceneResult parseSceneText(std::string_view text, std::string_view displayName,
                                         std::span<const std::string> overrides = {},
                                         const SceneReadOptions& options = {});

/// Lattice points one block holds at radius r (spacing 2r, the first at
/// min + r, none past max − r with a tolerance of 1e-6·2r), not counting
/// overlaps with other blocks. Saturates at SIZE_MAX.
[[nodiscard]] std::size_t blockLatticeCount(const FluidBlock& block, double particleRadius);

/// Largest number of fluid or boundary particles a scene may ask for: the
/// core indexes particles with 32-bit integers.
inline constexpr double kMaxSceneParticles = 2.0e9;

/// Largest number of output frames (duration × output_fps + 1) a scene may ask for.
inline constexpr double kMaxOutputFrames = 1.0e8;

}  // namespace flotsam::cli
