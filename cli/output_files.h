#pragma once
// Private to flotsam::scene: the run's output files in their fixed formats
// (shared/scene-format.md): fluid.csv and bodies.csv, written and flushed
// row by row so that a run that stops early leaves valid files, and files
// replaced whole through a temporary and a rename (summary.json, .pvd).

#include <flotsam/real.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

namespace flotsam::cli {

/// The header of fluid.csv, exactly.
inline constexpr std::string_view kFluidCsvHeader =
    "time,step,dt,fluid_particles,boundary_particles,avg_density_error,max_density_error,"
    "solver_iterations,max_speed,kinetic_energy,min_x,min_y,min_z,max_x,max_y,max_z,"
    "rescued_particles";
/// The header of bodies.csv, exactly.
inline constexpr std::string_view kBodiesCsvHeader =
    "time,name,x,y,z,qx,qy,qz,qw,vx,vy,vz,wx,wy,wz,fx,fy,fz,tx,ty,tz";

/// One row of fluid.csv.
struct FluidRow {
  double time = 0;               ///< s, the frame's time
  std::uint64_t step = 0;        ///< steps taken
  double dt = 0;                 ///< s, the last step's size (0 before any)
  std::size_t fluidParticles = 0;
  std::size_t boundaryParticles = 0;
  double avgDensityError = 0;    ///< fraction of ρ0
  double maxDensityError = 0;    ///< fraction of ρ0
  int solverIterations = 0;      ///< in the last step
  double maxSpeed = 0;           ///< m/s
  double kineticEnergy = 0;      ///< J
  Vec3 lo = Vec3::Zero();        ///< bounds of the fluid particles, m
  Vec3 hi = Vec3::Zero();
  /// Particles the confinement put back since the previous row (an extra
  /// column: a scene that relies on it shows here).
  std::uint64_t rescuedParticles = 0;
};

/// A CSV file written row by row, each row flushed.
class CsvFile {
 public:
  CsvFile() = default;
  ~CsvFile();
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;

  /// Creates (or truncates) `path` and writes `header`. False and `error` on failure.
  [[nodiscard]] bool open(const std::filesystem::path& path, std::string_view header,
                          std::string& error);
  /// Writes one line (a newline is added) and flushes. False and `error` on failure.
  [[nodiscard]] bool writeLine(std::string_view line, std::string& error);
  /// Closes the file; false and `error` when the last bytes could not be written.
  [[nodiscard]] bool close(std::string& error);

 private:
  std::FILE* m_file = nullptr;
  std::filesystem::path m_path;
};

/// fluid.csv's text for one row (no newline).
[[nodiscard]] std::string formatFluidRow(const FluidRow& row);

/// Writes `text` to `path` through `path.tmp` and a rename, so that readers
/// see the old file or the new one, never half of one.
[[nodiscard]] bool writeFileAtomically(const std::filesystem::path& path, std::string_view text,
                                       std::string& error);

}  // namespace flotsam::cli
