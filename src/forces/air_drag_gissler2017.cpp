// Air drag (FluidDef::airDrag; the model in fluid_world.h, AirDragDef):
// Gissler, Band, Peer, Ihmsen & Teschner 2017, "Approximate air-fluid
// interactions for SPH" (VRIPHYS), the drag part.
//
// Two choices of our own. The neighbour count of a full neighbourhood is
// the lattice's at our support (26 at 4r, the lattice the fluid's mass is
// calibrated on), not a fixed number. And boundary samples shadow a
// particle as fluid neighbours do: water against a wall facing the wind
// feels none of it.
#include "air_drag_gissler2017.h"

#include "../sleep.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace flotsam {

namespace {
// The Taylor analogy's constants (Gissler et al. 2017, after O'Rourke &
// Amsden 1987) and the deformed droplet's widening.
constexpr double kCF = 1.0 / 3, kCk = 8, kCd = 5, kCb = 0.5;
// Liu et al.'s rise of the drag coefficient with the deformation (eq. 9).
constexpr double kDeformedDrag = 2.632;
// A Reynolds number this low is a particle at rest in the air.
constexpr double kMinReynolds = 0.2;
}  // namespace

double sphereDragCoefficient(double re) {
  re = std::max(re, kMinReynolds);
  return re <= 1000 ? 24 / re * (1 + std::pow(re, 2.0 / 3) / 6) : 0.424;
}

double deformationPerSpeedSquared(const AirDragDef& air, double restDensity, double L) {
  const double sigma = air.liquidSurfaceTension, mu = air.liquidViscosity;
  // Damping time and natural frequency of the droplet's oscillation (eq. 6).
  const double td = 2 * restDensity * L * L / (kCd * mu);
  const double omega2 = kCk * sigma / (restDensity * L * L * L) - 1 / (td * td);
  // The deformation's first peak under a step in the air's force, as a
  // fraction of its steady value (eq. 7): 1 when overdamped.
  double peak = 1;
  if (omega2 > 0) {
    const double omega = std::sqrt(omega2);
    const double tmax =
        2 / omega * (std::numbers::pi - std::atan(td * omega + std::sqrt(1 + td * td * omega2)));
    peak =
        1 - std::exp(-tmax / td) * (std::cos(omega * tmax) + std::sin(omega * tmax) / (omega * td));
  }
  // eq. 8, with the Weber number ρ_a |v_a − v|² L / σ over its speed².
  const double weberPerSpeed2 = double(air.airDensity) * L / sigma;
  return kCF * weberPerSpeed2 * peak / (kCk * kCb);
}

double dropletRadius(Real mass, Real restDensity) {
  const double volume = double(mass) / double(restDensity);
  return std::cbrt(3 * volume / (4 * std::numbers::pi));
}

int fullNeighborCount(Real radius, Real support) {
  const double spacing = 2 * double(radius), reach = double(support) / spacing;
  const int k = int(std::ceil(reach));
  int count = 0;
  for (int a = -k; a <= k; ++a)
    for (int b = -k; b <= k; ++b)
      for (int c = -k; c <= k; ++c)
        if ((a || b || c) && std::sqrt(double(a * a + b * b + c * c)) < reach) ++count;
  return count;
}

void addAirDrag(const AirDragParams& p, Real dt, WorldState& s, const Parallel& par) {
  const AirDragDef& air = p.air;
  const double L = dropletRadius(p.mass, p.restDensity);
  const double diameter2 = 4 * double(p.radius) * double(p.radius);
  // The neighbour count at which a particle counts as in bulk (eq. 10).
  const double bulk = 2.0 / 3 * fullNeighborCount(p.radius, p.support);
  const double rho = p.restDensity, rhoAir = air.airDensity, muAir = air.airViscosity;
  const double deformation = deformationPerSpeedSquared(air, rho, L);
  par.forEach(s.x.size(), [&](std::size_t i) {
    if (isAsleep(s.asleep, i)) return;
    const Vec3 rel = air.wind - s.v[i];
    const double speed = double(rel.norm());
    if (!(speed > 0)) return;
    const Vec3 dir = rel / Real(speed);
    const double y = std::min(1.0, deformation * speed * speed);
    const double re = 2 * rhoAir * speed * L / muAir;
    const double dropletDrag = sphereDragCoefficient(re) * (1 + kDeformedDrag * y);
    const double widened = L * (1 + kCb * y);
    const double dropletArea = std::numbers::pi * widened * widened;
    const std::uint32_t fluidCount = s.fluidNbrs.end[i] - s.fluidNbrs.begin[i];
    const std::uint32_t boundaryCount = s.boundaryNbrs.end[i] - s.boundaryNbrs.begin[i];
    const double n = double(fluidCount + boundaryCount);
    const double f = std::min(n, bulk) / bulk;
    const double drag = (1 - f) * dropletDrag + f;              // eq. 10
    const double area = (1 - f) * dropletArea + f * diameter2;  // eq. 13
    // Shadowed by what lies upstream (eqs. 14–15).
    double upstream = 0;
    const Vec3 xi = s.x[i];
    auto shade = [&](const Vec3& xj) {
      const Vec3 d = xi - xj;
      const Real len = d.norm();
      if (len > 0) upstream = std::max(upstream, double(dir.dot(d)) / double(len));
    };
    for (std::uint32_t k = s.fluidNbrs.begin[i]; k < s.fluidNbrs.end[i]; ++k)
      shade(s.x[s.fluidNbrs.indices[k]]);
    for (std::uint32_t k = s.boundaryNbrs.begin[i]; k < s.boundaryNbrs.end[i]; ++k)
      shade(s.bx[s.boundaryNbrs.indices[k]]);
    const double exposed = std::clamp(1 - upstream, 0.0, 1.0);
    double accel = 0.5 * rhoAir * drag * exposed * area * speed * speed / double(p.mass);
    // Never past the air's velocity within the step.
    if (dt > 0) accel = std::min(accel, speed / double(dt));
    s.a[i] += Real(accel) * dir;
  });
}

}  // namespace flotsam
