#include "run/divergence.h"

#include <flotsam/cli/runner.h>

#include "world/bullet_bodies.h"

#include <csignal>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace flotsam::cli {

namespace {

// The settings that hold the fluid's pressure up, of the solver in use:
// WCSPH's equation of state, or an iterative solver's tolerance and cap.
std::string pressureHint(const Scene& scene) {
  if (scene.simulation.solver == "wcsph") return "raise simulation.stiffness";
  return "lower simulation.max_density_error or raise simulation.max_iterations";
}

std::string pointText(const Vec3& p) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "(%.4g, %.4g, %.4g)", double(p.x()), double(p.y()), double(p.z()));
  return buf;
}

}  // namespace

std::string divergenceReason(std::uint32_t flags, const StepStats& stats, const FluidWorld& world,
                             const Scene& scene) {
  const bool fixed = scene.simulation.fixedDt.has_value();
  std::string reason;
  const auto add = [&](const std::string& part) {
    if (!reason.empty()) reason += "; ";
    reason += part;
  };
  if (flags & kStepNonFinite)
    add(std::string("positions or velocities became NaN or infinite: lower ") +
        (fixed ? "simulation.fixed_dt" : "simulation.dt_max or simulation.cfl"));
  if (flags & kStepEscaped)
    add(std::to_string(stats.escapedParticles) + " of " + std::to_string(world.particleCount()) +
        " fluid particles left the " + (scene.container ? "container" : "domain") + ": lower " +
        (fixed ? "simulation.fixed_dt" : "simulation.cfl") + ", or " + pressureHint(scene));
  if (flags & kStepDtCollapsed)
    add("the adaptive time step fell below a millionth of a healthy fluid's (the fluid blew up): "
        "lower simulation.cfl, or " +
        pressureHint(scene));
  if (reason.empty())
    add("the time step did not advance: check simulation.dt_max and simulation.fixed_dt");
  return reason;
}

BodyWatch watchBodies(const Scene& scene, const SceneBodies& bodies) {
  BodyWatch watch;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  const auto grow = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    // A body whose pose is not finite does not stretch the domain; the
    // watch reports it instead.
    if (!a.allFinite() || !b.allFinite()) return;
    lo = lo.cwiseMin(a.cwiseMin(b));
    hi = hi.cwiseMax(a.cwiseMax(b));
  };
  if (scene.container) grow(scene.container->min, scene.container->max);
  for (const FluidBlock& b : scene.fluid.blocks) grow(b.min, b.max);
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const btRigidBody& body = bodies.body(i);
    const Aabb box = coupling::bodyBounds(body);
    grow(box.lo.cast<double>(), box.hi.cast<double>());
    const Real reach = coupling::bodyReach(body);
    watch.reach.push_back(reach);
    const double v = body.getLinearVelocity().length();
    const double w = double(body.getAngularVelocity().length()) * double(reach);
    if (std::isfinite(v) && std::isfinite(w))
      watch.initialSpeed = std::max({watch.initialSpeed, v, w});
  }
  if (!(lo.array() <= hi.array()).all()) lo = hi = Eigen::Vector3d::Zero();
  // At least a kernel support, so that a scene of one point has a size.
  watch.size = std::max((hi - lo).maxCoeff(), 4 * scene.simulation.particleRadius);
  const double margin = kBodyDomainMargin * watch.size;
  const Eigen::Vector3d dlo = lo.array() - margin, dhi = hi.array() + margin;
  watch.limits.domain = {dlo.cast<Real>(), dhi.cast<Real>()};
  // The domain's height along gravity (its largest side without gravity).
  const Eigen::Vector3d& gravity = scene.simulation.gravity;
  const double g = gravity.norm();
  const Eigen::Vector3d extent = dhi - dlo;
  const double height =
      g > 0 ? extent.cwiseProduct(gravity / g).cwiseAbs().sum() : extent.maxCoeff();
  watch.fallSpeed = std::sqrt(2 * std::max(g, kBodyBoundMinGravity) * height);
  watch.limits.maxSpeed = kBodySpeedSafety * (watch.fallSpeed + watch.initialSpeed);
  return watch;
}

std::optional<std::string> bodyTrouble(const BodyWatch& watch, const SceneBodies& bodies) {
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const coupling::BodyCheck c = coupling::checkBody(bodies.body(i), watch.reach[i], watch.limits);
    if (c.fault == coupling::BodyFault::None) continue;
    const std::string index = "bodies[" + std::to_string(i) + "]";
    std::string s = "body \"" + bodies.name(i) + "\" (" + index + ") ";
    char buf[320];
    switch (c.fault) {
      case coupling::BodyFault::NotFinite:
        s += "has a position, orientation or velocity that is NaN or infinite: check " + index +
             "'s values, or lower simulation.dt_max";
        break;
      case coupling::BodyFault::LeftDomain:
        std::snprintf(
            buf, sizeof buf,
            "left the scene's domain: its centre is at %s m, the domain %s to %s m (the "
            "container, fluid blocks and bodies at the start, %.4g m across, with %g times "
            "that on every side)",
            pointText(c.position).c_str(), pointText(watch.limits.domain.lo).c_str(),
            pointText(watch.limits.domain.hi).c_str(), watch.size, kBodyDomainMargin);
        s += buf;
        s +=
            ": a body much lighter than the fluid, or a step too long for the coupling, throws it; "
            "check " +
            index + ".density or .mass, or lower simulation.dt_max";
        break;
      case coupling::BodyFault::TooFast:
        std::snprintf(buf, sizeof buf,
                      "moves at %.4g m/s, faster than a body of this scene can (bound %.4g m/s = "
                      "%g x (%.4g m/s, a fall across the domain's height, + %.4g m/s, the fastest "
                      "initial speed))",
                      c.speed, watch.limits.maxSpeed, kBodySpeedSafety, watch.fallSpeed,
                      watch.initialSpeed);
        s += buf;
        s +=
            ": a body much lighter than the fluid, or a step too long for the coupling, is thrown; "
            "check " +
            index + ".density or .mass, or lower simulation.dt_max";
        break;
      case coupling::BodyFault::None:
        break;
    }
    return s;
  }
  return std::nullopt;
}

const char* signalName(int signal) {
  switch (signal) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    default:
      return "a signal";
  }
}

}  // namespace flotsam::cli
