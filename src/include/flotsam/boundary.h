#pragma once
/// @file boundary.h
/// Boundary particles after Akinci et al. 2012, "Versatile rigid-fluid coupling
/// for incompressible SPH", ACM TOG 31(4). A boundary set is a cloud of samples
/// on a solid's surface, kept in the solid's own frame. Each sample b carries a
/// volume V_b = 1 / Σ_k W_bk over the samples k of all solids near it (eq. 4),
/// so that a fluid particle sees Ψ_b = ρ0 V_b as the mass of the missing fluid
/// and dense or sparse sampling does not change what the fluid feels.

#include <flotsam/handle.h>
#include <flotsam/kernels.h>
#include <flotsam/real.h>

#include <cstdint>
#include <span>
#include <vector>

namespace flotsam {

/// Handle of a boundary set in a FluidWorld (handle.h): index + generation,
/// null when index is zero. A handle to a removed set is stale and is refused.
using BoundaryId = Handle<struct BoundaryTag>;

/// How a boundary set moves.
enum class BoundaryMotion {
  Static,  ///< never moves; volumes computed together with every other static set
  Rigid,   ///< moves as a rigid body (pose and velocities set every step)
};

/// Settings for a boundary set.
struct BoundaryDef {
  /// Sample positions in the set's own frame, m. Spacing at most one fluid
  /// particle diameter so that no fluid particle slips between samples.
  std::vector<Vec3> localPoints;
  BoundaryMotion motion = BoundaryMotion::Static;
  /// Initial pose: world = rotation · local + translation.
  Quat rotation = Quat::Identity();
  Vec3 translation = Vec3::Zero();
  /// Sum the fluid's force and torque on this set each step (bodies.csv reads
  /// them). Off for container walls, whose load nobody reads: it costs a pass
  /// over the fluid–boundary pairs.
  bool reportLoad = true;
  /// Adhesion β of the fluid to this set (Akinci et al. 2013, eq. 8: each
  /// sample b pulls a fluid particle within the support h by
  /// β Ψ_b A(|x_ib|), A their adhesion kernel, 1/m³), m⁴/(kg·s²), ≥ 0 and
  /// finite; 0 (the default) skips the term. Wetting grows with β: 0 beads
  /// (the fluid touches the set only through pressure and friction), a
  /// β of the order of FluidDef::surfaceTension under "akinci2013" spreads.
  /// The set feels the pull back in its load. Acts whatever
  /// FluidDef::surfaceTensionModel says; FluidWorld::addBoundary refuses
  /// a negative or non-finite β.
  Real adhesion = 0;
  /// A rigid set's volume V_b for each sample, m³, in the order of
  /// localPoints, used instead of Akinci's eq. 4 over the set's own samples
  /// (e.g. fitBoundaryVolumes' fit to the fluid the solid displaces). Empty
  /// (the default): Akinci's. Given, it must hold one finite, positive
  /// volume per sample of a BoundaryMotion::Rigid set (static sets' volumes
  /// are summed over every static set, again whenever one is added or
  /// removed): FluidWorld::addBoundary refuses anything else.
  std::vector<Real> localVolumes;
};

/// One placement of the fluid's rest lattice around a solid (one frame, m).
struct RestLattice {
  std::vector<Vec3> inside;  ///< lattice points inside the solid: the missing fluid
  std::vector<Vec3> probes;  ///< lattice points outside it, within the support of its surface
};

/// Volumes for a solid's samples fitted so that they push the fluid as the
/// fluid the solid displaces would: at every probe q of every lattice the
/// samples' Σ_b V_b ∇W(q − x_b) matches that lattice's missing fluid's
/// Σ_y cellVolume ∇W(q − y) (cellVolume its volume per point, m³, (2r)³
/// for the fluid's own lattice), in the least-squares sense, each V_b at
/// least 5% of its Akinci volume (eq. 4 over `samples`, the start of the
/// fit) and drawn weakly back to it where the probes see the sample little.
/// Several placements (a box whose width is not whole cells, aligned to
/// either face) keep the fit from favouring one side. `support` the
/// kernel's, m (4r). On the calling thread, deterministic; the Akinci
/// volumes when there are no probes. For BoundaryDef::localVolumes:
/// Akinci's volumes at a convex edge or corner, where a body's own samples
/// fill a quarter or an eighth of the kernel, are a third to a half too
/// large (bench/results/2core-x86_64/held_cube.md) and the fit is not.
[[nodiscard]] std::vector<Real> fitBoundaryVolumes(std::span<const Vec3> samples,
                                                   std::span<const RestLattice> lattices,
                                                   Real cellVolume, KernelType kernel,
                                                   Real support);

/// Pose and velocity of a rigid set for the coming step, and, for a body
/// the pressure solver may couple strongly, how it responds to a force.
struct RigidState {
  Quat rotation = Quat::Identity();     ///< body frame to world
  Vec3 translation = Vec3::Zero();      ///< origin of the body frame (its centre of mass), m
  Vec3 linearVelocity = Vec3::Zero();   ///< velocity of the frame origin, m/s
  Vec3 angularVelocity = Vec3::Zero();  ///< rad/s, world frame

  /// Strong coupling (DFSPH, after Gissler et al. 2019): a set with a
  /// nonzero response is a free body whose velocity the pressure solve
  /// updates within its iterations from the fluid's force and torque, so
  /// that the fluid's pressure and the body's motion agree at the end of
  /// the step. All zero (the default): the set moves as told over the step
  /// (static, kinematic, or a body coupled weakly by its owner). Solvers
  /// without a strong form (WCSPH) ignore these fields.
  /// Inverse mass per world axis, 1/kg (Bullet's linear factor folded in), ≥ 0.
  Vec3 inverseMass = Vec3::Zero();
  /// Inverse inertia tensor in the world frame, 1/(kg·m²) (angular factor folded in).
  Mat3 inverseInertia = Mat3::Zero();
  /// Acceleration of everything but the fluid (gravity, the user's forces), m/s².
  Vec3 externalAcceleration = Vec3::Zero();
  /// Angular acceleration of everything but the fluid (I⁻¹ τ), rad/s².
  Vec3 externalAngularAcceleration = Vec3::Zero();

  /// Whether the solver may couple this set strongly.
  [[nodiscard]] bool responds() const {
    return inverseMass.squaredNorm() > 0 || inverseInertia.squaredNorm() > 0;
  }
};

/// The fluid's load on a boundary set during the last step.
struct BoundaryLoad {
  Vec3 force = Vec3::Zero();   ///< N, world frame
  Vec3 torque = Vec3::Zero();  ///< N·m about the set's frame origin, world frame
  /// Fluid–sample pairs that produced the load; 0 when no fluid touched the set.
  std::size_t contacts = 0;
  /// Fluid particles among those pairs, each counted once: the water within
  /// a support radius of the set's samples (its mass is this × the
  /// particle mass).
  std::size_t particles = 0;
};

}  // namespace flotsam
