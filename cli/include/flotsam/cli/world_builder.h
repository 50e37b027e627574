#pragma once
/// @file world_builder.h
/// Builds a FluidWorld from a validated Scene: the fluid settings, the
/// container's walls as a static boundary set, and the fluid blocks. Used by
/// `flotsam run` and `flotsam check`, and by demos and benchmarks that start
/// from a scene file.

#include <flotsam/cli/scene.h>
#include <flotsam/fluid_world.h>
#include <flotsam/result.h>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

class btDiscreteDynamicsWorld;
class btRigidBody;

namespace flotsam::coupling {
struct CouplingDef;
class FluidCoupling;
}  // namespace flotsam::coupling

namespace flotsam::cli {

/// How far beyond the container's box (in particle radii) a fluid particle
/// counts as escaped: the walls' samples lie in two layers up to 2r outside
/// the box (sampleContainerWalls), so a particle there is pressed into the
/// wall, not gone.
inline constexpr double kDomainMarginInRadii = 2.0;

class SceneBodies;

/// A world built from a scene, with the handles of what was added.
struct SceneWorld {
  SceneWorld();
  SceneWorld(SceneWorld&&) noexcept;
  SceneWorld& operator=(SceneWorld&&) noexcept;
  ~SceneWorld();

  /// The fluid world, populated and ready to step.
  std::unique_ptr<FluidWorld> world;
  /// Every boundary set added, container walls first (for output of their samples).
  std::vector<BoundaryId> boundaries;
  /// The container's walls; null when the scene has no container.
  BoundaryId container;
  /// Fluid lattice points left out because they lie in or within one
  /// particle radius of a body.
  std::size_t skippedInBodies = 0;
  /// Of skippedInBodies, per body in the scene's order (a point near two
  /// bodies counts for the first); empty without bodies.
  std::vector<std::size_t> displacedByBody;
  /// Boundary samples of each body, in the scene's order; empty without bodies.
  std::vector<std::size_t> samplesByBody;
  /// What the built world shows that the scene file alone did not, as
  /// `warning: FILE: KEY: problem` lines (flotsam check and run print
  /// them): bodies that start inside each other by more than a particle
  /// radius, which Bullet pushes apart at the first tick.
  std::vector<std::string> warnings;
  /// The Bullet world, its bodies and their coupling with `world`; null for
  /// a scene without bodies (it then runs on the fluid alone). Declared after
  /// `world`, so it is destroyed first: the coupling borrows the fluid.
  std::unique_ptr<SceneBodies> bodies;

  /// The coupling of `world` with the Bullet world; null without one (a
  /// scene without bodies built with the first buildSceneWorld).
  [[nodiscard]] coupling::FluidCoupling* coupling() const;
  /// The scene's body i (scene order) as a Bullet body, null past the end.
  [[nodiscard]] btRigidBody* body(std::size_t i) const;
};

/// A built world (`*result`), or why it could not be built (`result.error()`,
/// flotsam/result.h): `KEY: problem` (a setting the core refused, a body
/// that cannot be sampled or that leaves no fluid), without the
/// "error: FILE: " prefix: always a problem of the scene (exit code 2).
using SceneWorldResult = Result<SceneWorld>;

/// The core's settings for a scene: simulation and fluid keys, and the
/// domain (the container's box grown by kDomainMarginInRadii · r, reaching
/// beyond an open top by the container's height as well, so that splashes
/// above the walls are not "escaped"; unset without a container), both
/// grown to hold the part of every emitter that lies outside it; the
/// emitters (their stop defaulting to the run's end) and the drains.
[[nodiscard]] FluidDef fluidDefFromScene(const Scene& scene);

/// Samples of the container's walls (all faces, less the lid when open_top),
/// from sampleContainerWalls: two layers outside the box; empty without a container.
[[nodiscard]] std::vector<Vec3> containerWallSamples(const Scene& scene);

/// A body's state as Bullet has it (its own transform, not the motion state's).
struct BodyPose {
  Vec3 position = Vec3::Zero();  ///< centre of mass, m
  Quat rotation = Quat::Identity();
  Vec3 linearVelocity = Vec3::Zero();   ///< m/s
  Vec3 angularVelocity = Vec3::Zero();  ///< rad/s
};

/// The bodies' states, in the scene's order (empty without bodies).
[[nodiscard]] std::vector<BodyPose> bodyPoses(const SceneWorld& world);

/// Creates the world, adds the container's walls, makes the bodies, fills
/// the blocks (leaving out points in or near a body) and couples the bodies.
/// Bodies that cannot reach the fluid within the scene's duration do not
/// raise the WCSPH stiffness derived from drop heights (FluidDef::expectedSpeed).
/// `threads` and `onFluidStep` go to the coupling (coupling::CouplingDef).
[[nodiscard]] SceneWorldResult buildSceneWorld(
    const Scene& scene, int threads = 0, std::function<void(const StepStats&)> onFluidStep = {});

/// Builds the scene into a game's own Bullet world: the container's walls and
/// the bodies are added to `world` (borrowed, as the bodies and walls are
/// the SceneWorld's and leave `world` when it is destroyed: destroy it
/// first), its gravity is left as it is (the fluid takes the scene's), and
/// the fluid is coupled to it with `def` (coupling::CouplingDef: task
/// system, frame budget) even when the scene has no bodies, so that every
/// stepSimulation of the game advances the fluid. SceneWorld::coupling()
/// and SceneWorld::body() reach what was made.
[[nodiscard]] SceneWorldResult buildSceneWorld(const Scene& scene, btDiscreteDynamicsWorld& world,
                                               const coupling::CouplingDef& def);

}  // namespace flotsam::cli
