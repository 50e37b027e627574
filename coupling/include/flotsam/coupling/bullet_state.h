#pragma once
/// @file bullet_state.h
/// Saving and restoring the state of a Bullet world's rigid bodies between
/// two stepSimulation calls, for a game (or the command line) that saves the
/// fluid with FluidCoupling::save: the bodies are the game's, and this is
/// one way to save them, not the only one.
///
/// Saved per rigid body, in the world's order of collision objects: the
/// world transform, the interpolation transform and velocities, the linear
/// and angular velocity, the activation state, deactivation time and hit
/// fraction, and the motion state's transform; of the world, the clock of
/// stepSimulation (the fraction of a fixed step carried to the next call).
/// With `contacts`, also what decides which contacts Bullet finds and in
/// which order its solver visits them: every persistent manifold's points
/// (warm-start impulses, lifetimes, cached local points) in the
/// dispatcher's order, and, with Bullet's default btDbvtBroadphase, the
/// broadphase: its pairs in order, both trees node for node, the stages'
/// lists and the counters of its incremental cleanup. A restored world then
/// continues bit for bit, contacts that exist when saved and those that
/// begin later alike (tests/coupling/test_coupling_snapshot.cpp,
/// tests/cli/test_checkpoint.cpp). Another broadphase is rebuilt from the
/// poses instead, and a pair that first meets after the restore may then be
/// found in another order (the results differ in the last bits).
///
/// Not saved: forces applied between ticks (applyForce), which Bullet clears
/// after every stepSimulation and the game applies again; constraints' own
/// state (warm-start impulses of joints); a user's contact callbacks' data
/// (m_userPersistentData is saved as null).

#include <flotsam/result.h>
#include <flotsam/snapshot.h>

#include <span>
#include <string>

class btDiscreteDynamicsWorld;

namespace flotsam::coupling {

/// The state of `world`'s rigid bodies (and with `contacts` its contact
/// cache) as a snapshot of kind "BULL" with `fingerprint`. Call between
/// stepSimulation calls.
[[nodiscard]] SnapshotBytes saveBulletState(btDiscreteDynamicsWorld& world, bool contacts = true,
                                            std::uint64_t fingerprint = 0);

/// Puts the state saveBulletState captured back into `world`, which must
/// hold the same collision objects in the same order (the same shapes and
/// masses; build it as the saved one was built). With a saved contact
/// cache, the broadphase is rebuilt as saved (or, without one, collision
/// detection runs once at the restored poses), the pairs' manifolds are
/// made by one dispatch, and each manifold's points are then replaced by
/// the saved ones, the manifolds in the saved order. The reason, the world
/// untouched, when the bytes are refused or the bodies differ.
[[nodiscard]] Result<void> restoreBulletState(btDiscreteDynamicsWorld& world,
                                              std::span<const std::byte> bytes,
                                              std::uint64_t fingerprint = 0);

}  // namespace flotsam::coupling
