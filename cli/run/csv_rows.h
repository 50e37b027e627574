#pragma once
// Private to flotsam::scene: what the rows of fluid.csv, bodies.csv and
// probes.csv hold (shared/scene-format.md); output/output_files.h writes them.

#include <flotsam/cli/scene.h>
#include <flotsam/real.h>

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace flotsam::cli {

/// The header of fluid.csv, exactly.
inline constexpr std::string_view kFluidCsvHeader =
    "time,step,dt,fluid_particles,boundary_particles,avg_density_error,max_density_error,"
    "solver_iterations,max_speed,kinetic_energy,min_x,min_y,min_z,max_x,max_y,max_z,"
    "rescued_particles,awake_particles";
/// The header of bodies.csv, exactly.
inline constexpr std::string_view kBodiesCsvHeader =
    "time,name,x,y,z,qx,qy,qz,qw,vx,vy,vz,wx,wy,wz,fx,fy,fz,tx,ty,tz";

/// One row of fluid.csv.
struct FluidRow {
  double time = 0;         ///< s, the frame's time
  std::uint64_t step = 0;  ///< steps taken
  double dt = 0;           ///< s, the last step's size (0 before any)
  std::size_t fluidParticles = 0;
  std::size_t boundaryParticles = 0;
  double avgDensityError = 0;  ///< fraction of ρ0
  double maxDensityError = 0;  ///< fraction of ρ0
  int solverIterations = 0;    ///< in the last step
  double maxSpeed = 0;         ///< m/s
  double kineticEnergy = 0;    ///< J
  Vec3 lo = Vec3::Zero();      ///< bounds of the fluid particles, m
  Vec3 hi = Vec3::Zero();
  /// Particles the confinement put back since the previous row (an extra
  /// column: a scene that relies on it shows here).
  std::uint64_t rescuedParticles = 0;
  /// Fluid particles solved in the last step (an extra column after
  /// rescued_particles): all of them when nothing sleeps, and at t = 0.
  std::uint64_t awakeParticles = 0;
};

/// probes.csv's header (no newline): time, then each probe's column, NAME,
/// or NAME_x, NAME_y, NAME_z for a velocity probe.
[[nodiscard]] std::string probesCsvHeader(std::span<const ProbeSettings> probes);
/// probes.csv's text for one row (no newline): `time`, then `values`.
[[nodiscard]] std::string formatProbesRow(double time, std::span<const double> values);

/// fluid.csv's text for one row (no newline).
[[nodiscard]] std::string formatFluidRow(const FluidRow& row);

}  // namespace flotsam::cli
