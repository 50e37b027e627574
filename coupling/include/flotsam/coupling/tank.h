#pragma once
/// @file tank.h
/// A tank of fluid in one call: its walls as static Bullet bodies and as the
/// fluid's boundary samples (the same box and faces for both), and the fluid
/// that fills it, kept out of the bodies already standing in it.

#include <flotsam/coupling/static_walls.h>
#include <flotsam/fluid_world.h>
#include <flotsam/result.h>

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

class btDiscreteDynamicsWorld;
class btRigidBody;

namespace flotsam::coupling {

/// Settings of a tank. The fluid's up is against its gravity
/// (FluidDef::gravity; +y when gravity is zero, see flotsam::topFace).
struct TankDef {
  /// The tank's inside, m: the fluid lives in [lo, hi]. Required: finite,
  /// lo < hi on every axis.
  Aabb box;
  /// Leave out the lid (the face against gravity). Default true.
  bool openTop = true;
  /// Thickness of the Bullet wall slabs outside each face, m, > 0. Thick
  /// enough that a fast body is not carried through a wall in one tick.
  /// Default 0.5 m (as the scene reader's walls).
  Real wallThickness = Real(0.5);
  /// Depth of fluid above the floor, along up, m, ≥ 0 (0: no fluid, unless
  /// `fluidBox` is given); the fluid fills the whole floor to that depth.
  /// Ignored when `fluidBox` is set. Default 0.
  Real fillDepth = 0;
  /// A box of fluid instead of a fill depth, m; must lie inside `box`.
  /// Filled like FluidWorld::addBlock: lattice of spacing 2r, the first
  /// point at lo + r, none past hi − r. Default none.
  std::optional<Aabb> fluidBox;
  /// Initial velocity of the fluid, m/s. Default zero.
  Vec3 velocity = Vec3::Zero();
  /// Bodies the fluid must not start in (borrowed, only read here): a
  /// lattice point inside a body's collision shape, at its centre-of-mass
  /// transform, or closer than `clearance` to its surface gets no particle
  /// (as the scene format's bodies; flotsam check reports the count). Any
  /// shape sampleShape takes; for an open triangle mesh, points within
  /// `clearance` of either side. Usually the bodies you register (or will
  /// register) with the FluidCoupling. Default none. Must not be null.
  std::vector<const btRigidBody*> excludeBodies;
  /// Distance a fluid particle keeps from a body's surface at the start, m;
  /// < 0 uses the particle radius r (the default, -1). Closer than r, a
  /// particle overlaps the body's boundary samples and the fluid starts
  /// compressed.
  Real clearance = -1;
};

/// What makeTank made. Owns the Bullet walls (removed from the world when
/// the Tank is destroyed, so destroy it before the world); the fluid's
/// boundary set and particles belong to the FluidWorld.
struct Tank {
  std::unique_ptr<StaticWalls> walls;  ///< the static slabs in the Bullet world
  BoundaryId boundary;                 ///< the walls' boundary set in the fluid
  std::uint32_t faces = 0;             ///< flotsam::BoxFace bits of the walls made
  std::size_t particles = 0;           ///< fluid particles added
  std::size_t excluded = 0;            ///< lattice points left empty for excludeBodies
  /// Fluid particles already in the fluid that the walls displaced (in a
  /// wall, 3r past a face, or closer than the clearance to one): removed.
  std::size_t displaced = 0;
};

/// Makes the tank `def` in `world` and `fluid`: the walls (StaticWalls and
/// sampleContainerWalls + addBoundary, load not reported: nobody reads it),
/// removing the fluid already there that they displace (a tank set into a
/// filled pool: Tank::displaced), then the fluid (addBlock, skipping points in
/// or near excludeBodies and points already holding a particle). Both are borrowed. Refuses (an
/// error naming TankDef.box) a box that coincides, within the
/// particle radius on every face, with the box of walls of an earlier tank
/// still in `world` (StaticWalls::boxesIn). Set the fluid's
/// confinement and domain (FluidDef) yourself when you want them: they are
/// fixed when the FluidWorld is created. An error, one line per problem
/// (`TankDef.box: ...`), and nothing added when `def` is invalid.
[[nodiscard]] Result<Tank> makeTank(btDiscreteDynamicsWorld& world, FluidWorld& fluid,
                                    const TankDef& def);

class FluidCoupling;

/// As above, in the coupling's world and fluid, with the fluid kept out of
/// every body registered with `coupling` (as well as def.excludeBodies):
/// register the bodies first, then make the tank. Refuses (an error naming
/// TankDef.box) a box that coincides, within the particle
/// radius on every face, with a tank made before through this coupling
/// whose walls are still in the fluid. The coupling then keeps the fluid out
/// of the tank's walls, which their samples alone do not always do
/// (CouplingDef::leakGuard): a particle centre found inside a wall (3r thick
/// past each face, as its two layers of samples, or the Bullet slab's
/// thickness where thinner) after a fluid step goes back to the wall's
/// nearer face, its velocity into the wall removed, while the tank's fluid
/// walls are in the fluid. Water inside another tank's box (a neighbour
/// whose box this tank's walls reach into; not a pool this tank stands in)
/// is left alone.
[[nodiscard]] Result<Tank> makeTank(FluidCoupling& coupling, const TankDef& def);

}  // namespace flotsam::coupling
