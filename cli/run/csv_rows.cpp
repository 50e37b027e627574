#include "run/csv_rows.h"

#include "output/number_format.h"

namespace flotsam::cli {

std::string probesCsvHeader(std::span<const ProbeSettings> probes) {
  std::string header = "time";
  for (const ProbeSettings& p : probes) {
    if (p.kind == ProbeKind::Velocity) {
      for (const char* axis : {"_x", "_y", "_z"}) header += "," + p.name + axis;
    } else {
      header += "," + p.name;
    }
  }
  return header;
}

std::string formatProbesRow(double time, std::span<const double> values) {
  std::string row = formatNumber(time);
  for (const double v : values) {
    row += ',';
    row += formatNumber(v);
  }
  return row;
}

std::string formatFluidRow(const FluidRow& row) {
  std::string s;
  s.reserve(256);
  const auto num = [&](double v) {
    appendNumber(s, v);
    s += ',';
  };
  const auto real = [&](Real v) {
    appendNumber(s, v);
    s += ',';
  };
  const auto count = [&](unsigned long long v) {
    appendInteger(s, v);
    s += ',';
  };
  num(row.time);
  count(row.step);
  num(row.dt);
  count(row.fluidParticles);
  count(row.boundaryParticles);
  num(row.avgDensityError);
  num(row.maxDensityError);
  count(static_cast<unsigned long long>(row.solverIterations < 0 ? 0 : row.solverIterations));
  num(row.maxSpeed);
  num(row.kineticEnergy);
  for (int a = 0; a < 3; ++a) real(row.lo[a]);
  for (int a = 0; a < 3; ++a) real(row.hi[a]);
  count(row.rescuedParticles);
  count(row.awakeParticles);
  s.pop_back();  // the last comma
  return s;
}

}  // namespace flotsam::cli
