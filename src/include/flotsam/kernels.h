#pragma once
/// @file kernels.h
/// The SPH smoothing kernels a world can use, by name (FluidDef::kernel).

#include <optional>
#include <string_view>

namespace flotsam {

/// The kernels a scene can name: "cubic", the cubic B-spline (Monaghan
/// 1992), and "wendland", Wendland C2 (Wendland 1995); both with the
/// support radius 4r.
enum class KernelType { CubicSpline, WendlandC2 };

/// "cubic" or "wendland"; nullopt for anything else.
[[nodiscard]] std::optional<KernelType> kernelFromName(std::string_view name);
[[nodiscard]] const char* kernelName(KernelType type);

}  // namespace flotsam
