#pragma once
// Private to the fluid core: the pressure a fluid–sample pair carries in
// both solvers' wall term, Σ_b Ψ_b (p_i + p_b)/ρ_i² ∇W_ib (wcsph.cpp's file
// comment).
#include <flotsam/real.h>

#include <algorithm>

namespace flotsam {

/// p_i + p_b for fluid particle i (pressure `pi` > 0, density `rhoi`) and a
/// wall sample b at x_b = x_i − xib, with p_b extrapolated hydrostatically
/// from p_i (Adami et al. 2012): p_i + p_b = 2 (p_i − ρ_i g·x_ib / 2), twice
/// the pressure at the pair's midpoint, which lies on the solid's face when
/// the particle sits r outside it and the sample r inside. Clipped at zero
/// there, at the midpoint, and not at the sample: where the midpoint is
/// above the fluid's surface (its extrapolated pressure negative) the pair
/// carries no pressure at all. Clipped at the sample, a pair kept its own
/// p_i half, so a particle under a free surface pushed every sample within
/// its kernel's reach with about ρ0 g r whatever the sample's height: a
/// 0.01 ρ0 plank rode 2.1 r over the top particles, its bottom 0.65 r over
/// its Archimedes draft, on the kernel's tail (bench/results/2core-x86_64/
/// interface_offsets.md).
/// Where no pair is clipped (p_i ≥ ρ_i g·x_ib / 2 for all of them) the sum
/// is the same linear expression as before.
[[nodiscard]] inline Real hydrostaticPairPressure(const Vec3& g, Real pi, Real rhoi,
                                                  const Vec3& xib) {
  return std::max(Real(0), 2 * pi - rhoi * g.dot(xib));
}

/// Whether no pair of particle i is clipped (hydrostaticPairPressure), so
/// that its wall sum is linear in p_i: `reach` is max_b g·x_ib over its
/// samples.
[[nodiscard]] inline bool noPairClipped(Real pi, Real rhoi, Real reach) {
  return 2 * pi >= rhoi * reach;
}

}  // namespace flotsam
