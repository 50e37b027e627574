#pragma once
// Private to flotsam::scene: the keys each object of a scene file may hold
// (shared/scene-format.md), in one place so that the reader, the unknown-key
// check and its "belongs in" hints agree.

#include <array>
#include <string_view>

namespace flotsam::cli::keys {

using namespace std::string_view_literals;

inline constexpr std::array kTop = {"name"sv,      "description"sv, "simulation"sv, "fluid"sv,
                                    "container"sv, "bodies"sv,      "probes"sv};
inline constexpr std::array kSimulation = {"particle_radius"sv,
                                           "kernel"sv,
                                           "solver"sv,
                                           "stiffness"sv,
                                           "max_density_error"sv,
                                           "max_divergence_error"sv,
                                           "max_iterations"sv,
                                           "cfl"sv,
                                           "dt_max"sv,
                                           "fixed_dt"sv,
                                           "gravity"sv,
                                           "duration"sv,
                                           "output_fps"sv,
                                           "coupling"sv,
                                           "added_mass"sv,
                                           "sleep"sv};
inline constexpr std::array kFluid = {"rest_density"sv,       "viscosity"sv,
                                      "boundary_viscosity"sv, "surface_tension"sv,
                                      "viscosity_solver"sv,   "blocks"sv,
                                      "emitters"sv,           "drains"sv,
                                      "air_drag"sv,           "artificial_viscosity"sv,
                                      "vorticity"sv,          "surface_tension_model"sv};
inline constexpr std::array kAirDrag = {"air_density"sv, "air_viscosity"sv, "wind"sv,
                                        "liquid_surface_tension"sv, "liquid_viscosity"sv};
inline constexpr std::array kVorticity = {"coefficient"sv, "inertia"sv, "angular_viscosity"sv};
inline constexpr std::array kEmitter = {"center"sv, "normal"sv, "radius"sv, "size"sv,
                                        "speed"sv,  "start"sv,  "stop"sv};
inline constexpr std::array kDrain = {"min"sv, "max"sv};
inline constexpr std::array kProbe = {"name"sv, "kind"sv, "at"sv};
inline constexpr std::array kBlock = {"min"sv, "max"sv};
inline constexpr std::array kContainer = {"min"sv, "max"sv, "open_top"sv, "adhesion"sv};
inline constexpr std::array kBody = {
    "name"sv,        "shape"sv,    "dynamic"sv,         "density"sv,          "mass"sv,
    "position"sv,    "rotation"sv, "linear_velocity"sv, "angular_velocity"sv, "friction"sv,
    "restitution"sv, "adhesion"sv};
inline constexpr std::array kShape = {"type"sv,   "half_extents"sv, "radius"sv,
                                      "height"sv, "file"sv,         "scale"sv};
inline constexpr std::array kRotation = {"axis"sv, "angle_deg"sv};

/// The object a key belongs in ("simulation", "fluid", "container", or
/// "the top level"), for the hint on a key written in the wrong place; empty
/// when it is no key of those.
[[nodiscard]] inline std::string_view sectionOf(std::string_view key) {
  for (auto k : kSimulation)
    if (k == key) return "simulation";
  for (auto k : kFluid)
    if (k == key) return "fluid";
  for (auto k : kContainer)
    if (k == key && k == "open_top") return "container";
  for (auto k : kTop)
    if (k == key) return "the top level";
  return {};
}

}  // namespace flotsam::cli::keys
