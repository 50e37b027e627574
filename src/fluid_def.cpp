// FluidDef: the names of its solvers and models, the figures derived from
// it, and the check FluidWorld::create makes of it (fluid_def_check.h).
#include <flotsam/fluid_def.h>

#include "fluid_def_check.h"

#include <flotsam/sources.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numbers>
#include <string>

namespace flotsam {

namespace {
constexpr std::string_view kViscositySolvers[] = {"explicit", "implicit"};
constexpr std::string_view kSurfaceTensionModels[] = {kDefaultSurfaceTensionModel, "akinci2013"};
}  // namespace

std::span<const std::string_view> viscositySolverNames() { return kViscositySolvers; }
std::span<const std::string_view> surfaceTensionModelNames() { return kSurfaceTensionModels; }

double artificialViscosityNu(const FluidDef& def) {
  if (!(def.artificialViscosity > 0)) return 0;
  const double h = 2.0 * double(def.particleRadius);
  return double(def.artificialViscosity) * h * std::sqrt(double(def.gravity.norm()) * h);
}

double akinci2013SurfaceTension(const FluidDef& def) {
  if (def.surfaceTensionModel != "akinci2013" || !(def.surfaceTension > 0)) return 0;
  constexpr double kCohesion = 0.00298, kCurvature = 0.026;
  const double h = 4.0 * double(def.particleRadius), rho0 = double(def.restDensity);
  return double(def.surfaceTension) * (kCohesion * rho0 * rho0 * h * h + kCurvature * rho0 * h);
}

double akinci2013CapillaryStep(const FluidDef& def) {
  const double sigma = akinci2013SurfaceTension(def);
  if (!(sigma > 0)) return std::numeric_limits<double>::infinity();
  const double dx = 2.0 * double(def.particleRadius);
  return 0.5 * std::sqrt(double(def.restDensity) * dx * dx * dx / (2 * std::numbers::pi * sigma));
}

Result<void> checkFluidDef(const FluidDef& def) {
  if (!positive(def.particleRadius)) return fail("particle_radius: must be > 0 m");
  if (!positive(def.restDensity)) return fail("rest_density: must be > 0 kg/m³");
  if (!nonNegative(def.viscosity)) return fail("viscosity: must be >= 0 m²/s");
  if (!std::isfinite(def.boundaryViscosity)) return fail("boundary_viscosity: must be finite");
  if (!(nonNegative(def.artificialViscosity) &&
        def.artificialViscosity <= Real(kMaxArtificialViscosity)))
    return fail("artificial_viscosity: must be in [0, " +
                std::to_string(int(kMaxArtificialViscosity)) + "]");
  if (!nonNegative(def.surfaceTension)) return fail("surface_tension: must be >= 0");
  if (std::find(std::begin(kSurfaceTensionModels), std::end(kSurfaceTensionModels),
                def.surfaceTensionModel) == std::end(kSurfaceTensionModels))
    return fail("surface_tension_model: unknown surface tension model \"" +
                def.surfaceTensionModel + "\" (available: becker2007, akinci2013)");
  if (!std::isfinite(def.stiffness)) return fail("stiffness: must be finite");
  if (!positive(def.cfl)) return fail("cfl: must be > 0");
  if (!positive(def.dtMax)) return fail("dt_max: must be > 0 s");
  if (!std::isfinite(def.fixedDt)) return fail("fixed_dt: must be finite");
  if (!positive(def.maxDensityError)) return fail("max_density_error: must be > 0");
  if (std::find(std::begin(kViscositySolvers), std::end(kViscositySolvers), def.viscositySolver) ==
      std::end(kViscositySolvers))
    return fail("viscosity_solver: unknown viscosity solver \"" + def.viscositySolver +
                "\" (available: explicit, implicit)");
  if (!(std::isfinite(def.viscosityMaxError) && def.viscosityMaxError > 0 &&
        def.viscosityMaxError < 1))
    return fail("viscosity_max_error: must be in (0, 1)");
  if (def.viscosityMaxIterations < 1) return fail("viscosity_max_iterations: must be >= 1");
  if (def.viscositySolver == "implicit" && positive(def.particleRadius)) {
    const double h = 2 * double(def.particleRadius);
    const double nu = std::max(double(def.viscosity), double(def.boundaryViscosity));
    const double number = nu * std::max(double(def.dtMax), double(def.fixedDt)) / (h * h);
    if (!(number <= kMaxImplicitViscousNumber))
      return fail("viscosity: nu dt / h^2 = " + std::to_string(number) +
                  " is past what the implicit solve resolves in this precision (" +
                  std::to_string(kMaxImplicitViscousNumber) + "): lower viscosity or dt_max");
  }
  if (!positive(def.maxDivergenceError)) return fail("max_divergence_error: must be > 0");
  if (def.maxIterations < 1) return fail("max_iterations: must be >= 1");
  if (!def.gravity.allFinite()) return fail("gravity: must be finite");
  if (def.airDrag) {
    const AirDragDef& air = *def.airDrag;
    if (!positive(air.airDensity)) return fail("air_drag.air_density: must be > 0 kg/m³");
    if (!positive(air.airViscosity)) return fail("air_drag.air_viscosity: must be > 0 Pa·s");
    if (!air.wind.allFinite()) return fail("air_drag.wind: must be finite");
    if (!positive(air.liquidSurfaceTension))
      return fail("air_drag.liquid_surface_tension: must be > 0 N/m");
    if (!positive(air.liquidViscosity)) return fail("air_drag.liquid_viscosity: must be > 0 Pa·s");
  }
  if (def.vorticity) {
    const VorticityDef& vort = *def.vorticity;
    if (!positive(vort.coefficient)) return fail("vorticity.coefficient: must be > 0 m²/s");
    if (!positive(vort.inertia)) return fail("vorticity.inertia: must be > 0 m²");
    if (!nonNegative(vort.angularViscosity))
      return fail("vorticity.angular_viscosity: must be >= 0 m²/s");
  }
  std::string sourceErrors;
  for (std::size_t i = 0; i < def.emitters.size(); ++i)
    for (const std::string& e :
         validateEmitter(def.emitters[i], "emitters[" + std::to_string(i) + "]"))
      sourceErrors += (sourceErrors.empty() ? "" : "; ") + e;
  for (std::size_t i = 0; i < def.drains.size(); ++i)
    for (const std::string& e : validateDrain(def.drains[i], "drains[" + std::to_string(i) + "]"))
      sourceErrors += (sourceErrors.empty() ? "" : "; ") + e;
  if (!sourceErrors.empty()) return fail(sourceErrors);
  return {};
}

}  // namespace flotsam
