// The time-step rule (CFL, viscous and solver bounds) and the stiffness of
// the weakly compressible equation of state.
#include "time_step.h"

#include "emission.h"
#include "world_state.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace flotsam {

namespace {
// Explicit Laplacian viscosity is stable for dt ≤ 0.1 h² / ν (h the smoothing
// length, 2r); past it the viscous term overshoots and rings.
constexpr double kViscousDtFactor = 0.1;
// kMinExpectedSpeed (fluid_world.h) only sets the stiffness of an otherwise
// idle fluid.
constexpr Real kMinSpeed = Real(kMinExpectedSpeed);
// Speed of sound as a multiple of the expected maximum speed: density
// fluctuates by about (v/c)² = 1%.
constexpr Real kSoundSpeedFactor = 10;
// The ν that bounds the step: the explicit term's largest; only the
// artificial viscosity's when the viscosity is implicit (its solve is stable
// for any step; the artificial viscosity is always explicit).
// The vorticity model's angular viscosity ζ (explicit) bounds it too.
double viscousBoundNu(const FluidDef& def) {
  const double artificial = artificialViscosityNu(def);
  const double angular = def.vorticity ? double(def.vorticity->angularViscosity) : 0.0;
  if (def.viscositySolver == "implicit") return std::max(artificial, angular);
  return std::max({double(def.viscosity) + artificial, double(def.boundaryViscosity), angular});
}
// The CFL bound: a particle moving at `speed` crosses at most `cfl` of its
// diameter 2r in a step. Infinite when nothing moves.
double cflBound(double cfl, const FluidDef& def, double speed) {
  return speed > 0 ? cfl * 2.0 * double(def.particleRadius) / speed
                   : std::numeric_limits<double>::infinity();
}
// The explicit viscosity's bound, 0.1 h² / ν; infinite without one.
double viscousBound(const FluidDef& def) {
  const double nu = viscousBoundNu(def);
  if (!(nu > 0)) return std::numeric_limits<double>::infinity();
  const double h = 2.0 * double(def.particleRadius);
  return kViscousDtFactor * h * h / nu;
}
}  // namespace

FallLevel fallLevel(const WorldState& s, const Vec3& gravity, Real reach) {
  // How far along gravity the lowest boundary reaches, plus `reach`: a
  // particle past it, moving on along gravity, can meet no wall or body
  // again.
  FallLevel level;
  const Real g = gravity.norm();
  if (!(g > 0)) return level;
  level.down = Vec3(gravity / g);
  Real lowest = -std::numeric_limits<Real>::infinity();
  bool any = false;
  for (const BoundarySlot& set : s.sets) {
    if (!set.alive || set.local.empty()) continue;
    const Aabb b = worldBounds(set);
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3 c((corner & 1) ? b.hi.x() : b.lo.x(), (corner & 2) ? b.hi.y() : b.lo.y(),
                   (corner & 4) ? b.hi.z() : b.lo.z());
      lowest = std::max(lowest, level.down.dot(c));
    }
    any = true;
  }
  if (any && std::isfinite(double(lowest))) level.past = lowest + reach;
  return level;
}

double maxFluidSpeed(const WorldState& s, const std::optional<Aabb>& domain, const Vec3& gravity,
                     Real reach) {
  const FallLevel level = fallLevel(s, gravity, reach);
  const Vec3 down = level.down;
  const Real past = level.past;
  // The fallen particles count with their speed relative to their mean
  // velocity: a clump or a sheet falling together still needs steps short
  // enough for its own motion, not for its fall.
  auto fallen = [&](std::size_t i) { return down.dot(s.x[i]) > past && down.dot(s.v[i]) >= 0; };
  Eigen::Vector3d fallSum = Eigen::Vector3d::Zero();
  std::size_t fallCount = 0;
  Real v2 = 0;
  for (std::size_t i = 0; i < s.v.size(); ++i) {
    if (domain && !domain->contains(s.x[i])) continue;
    if (fallen(i)) {
      fallSum += s.v[i].cast<double>();
      ++fallCount;
      continue;
    }
    const Real q = s.v[i].squaredNorm();
    // NaN fails the comparison; diagnose() reports it.
    if (q > v2) v2 = q;
  }
  if (fallCount > 0) {
    const Vec3 mean = (fallSum / double(fallCount)).cast<Real>();
    for (std::size_t i = 0; i < s.v.size(); ++i) {
      if ((domain && !domain->contains(s.x[i])) || !fallen(i)) continue;
      const Real q = (s.v[i] - mean).squaredNorm();
      if (q > v2) v2 = q;
    }
  }
  return std::sqrt(double(v2));
}

Real deriveStiffness(const FluidDef& def, const WorldState& s) {
  Real speed = def.expectedSpeed;
  if (!(speed > 0)) {
    const Real g = def.gravity.norm();
    Real v0 = 0;
    for (const Vec3& v : s.v) v0 = std::max(v0, v.norm());
    v0 = std::max(v0, maxEmitterSpeed(def, 0, std::numeric_limits<double>::infinity()));
    for (const BoundarySlot& set : s.sets)
      if (set.alive && set.motion == BoundaryMotion::Rigid)
        v0 = std::max(v0, set.state.linearVelocity.norm());
    Real drop = 0;
    if (g > 0 && (!s.x.empty() || !def.emitters.empty())) {
      const Vec3 up = -def.gravity / g;
      Real top = std::numeric_limits<Real>::lowest(), bottom = std::numeric_limits<Real>::max();
      for (const Vec3& p : s.x) {
        top = std::max(top, up.dot(p));
        bottom = std::min(bottom, up.dot(p));
      }
      for (const EmitterDef& e : def.emitters) top = std::max(top, up.dot(e.center));
      // A solid above the fluid may fall into it: its height counts too.
      for (const BoundarySlot& set : s.sets)
        if (set.alive)
          for (const Vec3& p : set.world) {
            bottom = std::min(bottom, up.dot(p));
            if (set.motion == BoundaryMotion::Rigid) top = std::max(top, up.dot(p));
          }
      drop = std::max(Real(0), top - bottom);
    }
    speed = std::max(kMinSpeed, std::sqrt(2 * g * drop + v0 * v0));
  }
  const Real c = kSoundSpeedFactor * speed;
  return c * c;
}

double healthyTimeStep(const FluidDef& def, Real stiffness) {
  double dt = def.dtMax;
  const double speed = std::sqrt(double(stiffness)) / double(kSoundSpeedFactor);
  dt = std::min(dt, cflBound(double(def.cfl), def, speed));
  return std::min({dt, viscousBound(def), akinci2013CapillaryStep(def)});
}

double chooseTimeStep(const FluidDef& def, const WorldState& s, double solverBound,
                      double stretchCfl) {
  if (def.fixedDt > 0) return def.fixedDt;
  const bool stretched = stretchCfl > 0;
  const double cfl = stretched ? stretchCfl : double(def.cfl);
  double dt = stretched ? std::numeric_limits<double>::infinity() : double(def.dtMax);
  // An emitter adds particles at its speed at the end of the step.
  const double v =
      std::max(maxFluidSpeed(s, def.domain, def.gravity, 4 * def.particleRadius),
               double(maxEmitterSpeed(def, 0, std::numeric_limits<double>::infinity())));
  dt = std::min(dt, cflBound(cfl, def, v));
  // Solids near the fluid move its particles too: a fast body must not cross
  // more than the CFL fraction of a particle per step either.
  const Aabb reach = s.fluidBounds.inflated(4 * def.particleRadius);
  double solidSpeed = 0;
  for (const BoundarySlot& set : s.sets) {
    if (!set.alive || set.motion != BoundaryMotion::Rigid || set.local.empty()) continue;
    if (!overlaps(worldBounds(set), reach)) continue;
    const Real arm = set.localBounds.lo.cwiseAbs().cwiseMax(set.localBounds.hi.cwiseAbs()).norm();
    solidSpeed = std::max(solidSpeed, double(set.state.linearVelocity.norm() +
                                             set.state.angularVelocity.norm() * arm));
  }
  dt = std::min(dt, cflBound(cfl, def, solidSpeed));
  dt = std::min(dt, solverBound);
  dt = std::min(dt, viscousBound(def));
  dt = std::min(dt, akinci2013CapillaryStep(def));
  // A fluid at rest stretched without bound would take one step of any
  // length: a stretched step stays within ten unstretched dt_max.
  constexpr double kStretchDtMaxFactor = 10;
  if (stretched) dt = std::min(dt, kStretchDtMaxFactor * double(def.dtMax));
  return dt;
}

}  // namespace flotsam
