// A step's figures and the state hash of the determinism tests.
#include "diagnostics.h"

#include "world_state.h"

#include <algorithm>
#include <cmath>

namespace flotsam {

namespace {
std::uint64_t fnv1a(std::uint64_t h, const void* data, std::size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ULL;
  }
  return h;
}
}  // namespace

void diagnose(WorldState& s, const FluidDef& def, Real mass, StepStats& stats,
              const Parallel& par) {
  const std::size_t n = s.x.size();
  const double rho0 = def.restDensity;
  constexpr std::size_t kBlock = 4096;
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  s.diagnosticBlocks.resize(blocks);
  par.forEach(blocks, [&](std::size_t blk) {
    DiagnosticBlock d;
    for (std::size_t i = blk * kBlock; i < std::min(n, (blk + 1) * kBlock); ++i) {
      const double err = std::max(0.0, (double(s.rho[i]) - rho0) / rho0);
      d.sumErr += err;
      d.maxErr = std::max(d.maxErr, err);
      const double q = s.v[i].cast<double>().squaredNorm();
      d.ke += q;
      d.v2max = std::max(d.v2max, q);
      if (!s.x[i].allFinite() || !s.v[i].allFinite()) d.finite = false;
      if (def.domain && !def.domain->contains(s.x[i])) ++d.escaped;
    }
    s.diagnosticBlocks[blk] = d;
  });
  double sumErr = 0, maxErr = 0, ke = 0, v2max = 0;
  bool finite = true;
  std::size_t escaped = 0;
  for (const DiagnosticBlock& d : s.diagnosticBlocks) {
    sumErr += d.sumErr;
    maxErr = std::max(maxErr, d.maxErr);
    ke += d.ke;
    v2max = std::max(v2max, d.v2max);
    finite = finite && d.finite;
    escaped += d.escaped;
  }
  stats.avgDensityError = n ? sumErr / double(n) : 0;
  stats.maxDensityError = maxErr;
  stats.kineticEnergy = 0.5 * double(mass) * ke;
  stats.maxSpeed = std::sqrt(v2max);
  stats.escapedParticles = escaped;
  stats.activeBoundaryParticles = s.bx.size();
  if (!finite || !std::isfinite(ke)) stats.flags |= kStepNonFinite;
  if (n && double(escaped) > double(def.escapeFraction) * double(n)) stats.flags |= kStepEscaped;
}

std::uint64_t hashState(const WorldState& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  h = fnv1a(h, s.x.data(), s.x.size() * sizeof(Vec3));
  h = fnv1a(h, s.v.data(), s.v.size() * sizeof(Vec3));
  // The vorticity model's ω, when on (empty, and so no bytes, when off).
  h = fnv1a(h, s.omega.data(), s.omega.size() * sizeof(Vec3));
  return h;
}

}  // namespace flotsam
