#pragma once
// Private to the fluid core (tests include it from src/): the SPH smoothing
// kernels. Each kernel is a small value type built from the support radius
// (the distance beyond which it is zero; 4 particle radii in Flotsam).
// Solvers are templates over the kernel type so that the kernel is inlined
// into the neighbour loops; `visitKernel` picks the type once per step.

#include <flotsam/kernels.h>
#include <flotsam/real.h>

#include <cmath>
#include <numbers>

namespace flotsam {

/// Cubic B-spline (Monaghan 1992) with smoothing length h = support / 2:
/// W(q) = α (2/3 − q² + q³/2) for q < 1, α (2 − q)³ / 6 for 1 ≤ q < 2,
/// q = r / h, α = 3 / (2π h³).
struct CubicSplineKernel {
  static constexpr const char* kName = "cubic";

  Real support = 0;  ///< support radius 2h, m
  Real h = 0;        ///< smoothing length, m
  Real alpha = 0;    ///< normalisation 3/(2π h³), 1/m³
  Real invH = 0;

  CubicSplineKernel() = default;
  explicit CubicSplineKernel(Real supportRadius)
      : support(supportRadius),
        h(supportRadius / 2),
        alpha(Real(3) / (Real(2) * std::numbers::pi_v<Real> * h * h * h)),
        invH(Real(1) / h) {}

  /// W(r), 1/m³.
  [[nodiscard]] Real W(Real r) const {
    const Real q = r * invH;
    if (q < 1) return alpha * (Real(2) / 3 - q * q + Real(0.5) * q * q * q);
    if (q < 2) {
      const Real t = 2 - q;
      return alpha * t * t * t / 6;
    }
    return 0;
  }
  /// dW/dr divided by r, so that ∇W(x) = x · dWdrOverR(|x|). Finite at r → 0.
  [[nodiscard]] Real dWdrOverR(Real r) const {
    const Real q = r * invH;
    if (q < 1) return alpha * invH * invH * (Real(-2) + Real(1.5) * q);
    if (q < 2) {
      const Real t = 2 - q;
      return r > 0 ? -Real(0.5) * alpha * invH * t * t / r : 0;
    }
    return 0;
  }
  /// ∇_x W(|x|), 1/m⁴, for x = x_i − x_j at distance r = |x|.
  [[nodiscard]] Vec3 gradW(const Vec3& x, Real r) const { return x * dWdrOverR(r); }
  [[nodiscard]] Real W0() const { return alpha * (Real(2) / 3); }
};

/// Wendland C2 (Wendland 1995) in 3-D with support R:
/// W(q) = 21/(2π R³) (1 − q)⁴ (1 + 4q), q = r / R.
struct WendlandC2Kernel {
  static constexpr const char* kName = "wendland";

  Real support = 0;  ///< support radius R, m
  Real alpha = 0;    ///< 21/(2π R³), 1/m³
  Real invR = 0;

  WendlandC2Kernel() = default;
  explicit WendlandC2Kernel(Real supportRadius)
      : support(supportRadius),
        alpha(Real(21) /
              (Real(2) * std::numbers::pi_v<Real> * supportRadius * supportRadius * supportRadius)),
        invR(Real(1) / supportRadius) {}

  [[nodiscard]] Real W(Real r) const {
    const Real q = r * invR;
    if (q >= 1) return 0;
    const Real t = 1 - q;
    const Real t2 = t * t;
    return alpha * t2 * t2 * (1 + 4 * q);
  }
  /// dW/dr / r = −20 α (1 − q)³ / R², finite everywhere.
  [[nodiscard]] Real dWdrOverR(Real r) const {
    const Real q = r * invR;
    if (q >= 1) return 0;
    const Real t = 1 - q;
    return Real(-20) * alpha * invR * invR * t * t * t;
  }
  [[nodiscard]] Vec3 gradW(const Vec3& x, Real r) const { return x * dWdrOverR(r); }
  [[nodiscard]] Real W0() const { return alpha; }
};

/// Calls f(kernel) with the concrete kernel object for `type`.
template <class F>
decltype(auto) visitKernel(KernelType type, Real support, F&& f) {
  switch (type) {
    case KernelType::WendlandC2:
      return f(WendlandC2Kernel(support));
    case KernelType::CubicSpline:
      break;
  }
  return f(CubicSplineKernel(support));
}

}  // namespace flotsam
