#pragma once
/// @file fluid_query.h
/// Questions game logic asks of the fluid between steps: where is the water
/// surface above a point, and how fast is the water moving there. For
/// effects and for objects the fluid does not know (never registered as
/// boundaries), so nothing here pushes back on the fluid.

#include <flotsam/real.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace flotsam {

class FluidWorld;

/// A snapshot index of a FluidWorld's particles for queries. Build one after
/// a step (O(N log N), serial, on the calling thread) and ask it as often
/// as you like, from any thread, also while the world steps: it owns a copy
/// of the positions and velocities as they were when it was built. Built
/// on another thread while a step runs, it is refused (refused(): it holds
/// nothing, every answer is "no water"; build it again after the step)
/// rather than copy particles the step is moving; a coupling holds queries
/// off through its whole Bullet tick (FluidWorld::holdQueriesOff).
///
/// "Up" is against the world's gravity (+y when gravity is zero); the
/// horizontal is the plane across it. Both queries sum the fluid particles
/// j within the support radius 4r of a point with the world's kernel W and
/// the rest volume V = m / ρ0 of a particle (m the particle mass), so they
/// need no density from a step.
/// Which pressure a FluidQuery reads: the last step's
/// (FluidWorld::pressures) or its time average since
/// FluidWorld::startPressureAverage (FluidWorld::averagedPressures).
enum class PressureReading { LastStep, Averaged };

class FluidQuery {
 public:
  /// Indexes `world`'s fluid particles as they are now; `world` is borrowed.
  /// `reading`: the pressures pressure() reads.
  explicit FluidQuery(const FluidWorld& world, PressureReading reading = PressureReading::LastStep);
  ~FluidQuery();
  FluidQuery(FluidQuery&&) noexcept;
  FluidQuery& operator=(FluidQuery&&) noexcept;

  /// True when the query was built while the world was stepping on another
  /// thread: it holds no particles (see the class comment).
  [[nodiscard]] bool refused() const;

  /// Fluid fraction φ(x) = Σ_j V W(x − x_j) at `x` (m): 1 at a particle of
  /// fluid at rest (the mass rule of FluidDef::particleRadius; between the
  /// particles of the rest lattice 0.95 with Wendland C2, whose support
  /// spans only two spacings), 0 beyond 4r from every particle, about 1/2
  /// on a flat free surface. A lone particle reaches 1/π (cubic spline) at
  /// most, so spray does not count as water.
  [[nodiscard]] Real fluidFraction(const Vec3& x) const;

  /// Height of the water surface in the vertical column through `at` (m):
  /// the coordinate along up (for gravity along −y, the y) of the highest
  /// point of the column where the fluid fraction crosses 1/2, found by
  /// stepping down from above the column's highest particle in r/2 steps
  /// and bisecting to r/1000. The component of `at` along up is ignored.
  /// Accuracy: on a rest lattice, within 0.1 r of its top; on settled
  /// water, within r/2 of the level the fluid's volume gives (N (2r)³ /
  /// floor area), reading low by about r/4 (its surface particles are not on
  /// a lattice), away from walls (walls add no fluid fraction, so within 4r
  /// of one the crossing reads low); tests/fluid/test_fluid_query*.cpp
  /// measure both. nullopt when
  /// the column holds no water (no point with φ ≥ 1/2). Cost: the particles
  /// within 4r of the column, for each of ~20 evaluations.
  [[nodiscard]] std::optional<Real> surfaceHeight(const Vec3& at) const;

  /// Fluid velocity at `x` (m/s): the Shepard-normalised SPH interpolation
  /// Σ_j v_j W(x − x_j) / Σ_j W(x − x_j) over the particles within 4r (a
  /// weighted mean: exact for a uniform flow, within |∇v| · 4r for any other).
  /// nullopt when no fluid particle is within 4r of `x`. Cost: the particles
  /// within 4r.
  [[nodiscard]] std::optional<Vec3> velocity(const Vec3& x) const;
  /// Fluid pressure at `x` (Pa), also on a wall or a body's face (the
  /// pressure the fluid exerts there): the Shepard mean over the particles
  /// j within 4r of each one's pressure carried to `x` along the hydrostatic
  /// gradient, Σ_j max(0, p_j + ρ_j g·(x − x_j)) W_j / Σ_j W_j (the wall
  /// pressure of Adami, Hu & Adams 2012, clipped at zero above the water's
  /// surface as the solvers' wall pairs are), from the pressures of the world's last step
  /// (FluidWorld::pressures: for DFSPH the pressure that acted over it) or
  /// their time average, as the query was built to read.
  /// On a floor, where every particle lies above the point, the plain mean
  /// would read ρ g · 2r low. nullopt when no fluid particle is within 4r.
  [[nodiscard]] std::optional<Real> pressure(const Vec3& x) const;
  /// The top of the water above or below `at` along up (m, the coordinate
  /// along up): the highest fluid particle within 2r of the vertical line
  /// through `at`, plus r (the scene format's height probe). Unlike
  /// surfaceHeight it counts any particle, spray included. nullopt when no
  /// particle is within 2r of the line.
  [[nodiscard]] std::optional<Real> waterTop(const Vec3& at) const;

 private:
  struct Index;
  std::unique_ptr<Index> m_index;
};

}  // namespace flotsam
