#include "run/step_totals.h"

#include <algorithm>
#include <cmath>

namespace flotsam::cli {

void StepTotals::add(const StepStats& s) {
  ++steps;
  if (s.flags & kStepSolverNotConverged) ++unconverged;
  iterations += s.solverIterations;
  divergenceIterations += s.divergenceIterations;
  errorTimesDt += s.avgDensityError * s.dt;
  time += s.dt;
  maxError = std::max(maxError, s.maxDensityError);
}

SnapshotBytes saveFigures(const StepTotals& t, const RunSummary& summary, double tickSeconds,
                          const StepStats& last) {
  SnapshotWriter w;
  w.put(t.steps);
  w.put(t.iterations);
  w.put(t.divergenceIterations);
  w.put(t.errorTimesDt);
  w.put(t.time);
  w.put(t.maxError);
  w.put(t.unconverged);
  const StepTimes& p = summary.fluidPhases;
  for (double x : {p.search, p.density, p.nonPressure, p.pressure, p.integrate,
                   summary.outputSeconds, tickSeconds})
    w.put(x);
  putStepStats(w, last);
  return w.payload();
}
bool restoreFigures(std::span<const std::byte> bytes, StepTotals& t, RunSummary& summary,
                    double& tickSeconds, StepStats& last) {
  SnapshotReader r(bytes);
  r.get(t.steps, "figures");
  r.get(t.iterations, "figures");
  r.get(t.divergenceIterations, "figures");
  r.get(t.errorTimesDt, "figures");
  r.get(t.time, "figures");
  r.get(t.maxError, "figures");
  r.get(t.unconverged, "figures");
  StepTimes& p = summary.fluidPhases;
  for (double* x : {&p.search, &p.density, &p.nonPressure, &p.pressure, &p.integrate,
                    &summary.outputSeconds, &tickSeconds})
    r.get(*x, "figures");
  getStepStats(r, last);
  return r.ok() && r.atEnd();
}

FluidRow initialRow(const FluidWorld& world) {
  FluidRow row;
  const double rho0 = double(world.def().restDensity);
  const auto rho = world.densities();
  double sum = 0, maxErr = 0;
  for (Real r : rho) {
    const double e = std::max(0.0, (double(r) - rho0) / rho0);
    sum += e;
    maxErr = std::max(maxErr, e);
  }
  row.avgDensityError = rho.empty() ? 0 : sum / double(rho.size());
  row.maxDensityError = maxErr;
  double v2sum = 0, v2max = 0;
  for (const Vec3& v : world.velocities()) {
    const double q = v.cast<double>().squaredNorm();
    v2sum += q;
    v2max = std::max(v2max, q);
  }
  row.maxSpeed = std::sqrt(v2max);
  row.kineticEnergy = 0.5 * double(world.particleMass()) * v2sum;
  return row;
}

bool finishRow(const FluidWorld& world, double time, FluidRow& row) {
  row.time = time;
  row.step = world.steps();
  row.fluidParticles = world.particleCount();
  row.boundaryParticles = world.boundaryParticleCount();
  // Before any step (the t = 0 row) every particle counts as awake.
  if (row.step == 0) row.awakeParticles = row.fluidParticles;
  const auto x = world.positions();
  row.lo = x.empty() ? Vec3::Zero() : x[0];
  row.hi = row.lo;
  for (const Vec3& p : x) {
    row.lo = row.lo.cwiseMin(p);
    row.hi = row.hi.cwiseMax(p);
  }
  const bool finite = row.lo.allFinite() && row.hi.allFinite() && std::isfinite(row.dt) &&
                      std::isfinite(row.avgDensityError) && std::isfinite(row.maxDensityError) &&
                      std::isfinite(row.maxSpeed) && std::isfinite(row.kineticEnergy);
  // cwiseMin skips NaN on some paths; check every particle once when the bounds look fine.
  if (!finite) return false;
  for (const Vec3& p : x)
    if (!p.allFinite()) return false;
  return true;
}

}  // namespace flotsam::cli
