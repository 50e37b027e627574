// Properties every smoothing kernel must have, checked for each kernel type
// against the analytic definition of a kernel (unit integral, compact support,
// radial symmetry, ∇W = dW/dr · x/|x|), not against stored values.
#include "kernels/sph_kernels.h"  // the core's own, from src/

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace flotsam {
namespace {

// Supports the tests run at: the realistic 4r for r = 1 mm, 5 mm, 1 cm and a
// unit support. Small supports make α = O(1/R³) large, which is where float
// rounding of q = r/h at the support edge would show.
constexpr Real kSupports[] = {Real(0.004), Real(0.02), Real(0.04), Real(1)};

constexpr Real kEps = std::numeric_limits<Real>::epsilon();

template <class K>
class KernelTest : public ::testing::Test {};

using KernelTypes = ::testing::Types<CubicSplineKernel, WendlandC2Kernel>;
TYPED_TEST_SUITE(KernelTest, KernelTypes);

TYPED_TEST(KernelTest, IntegratesToOneWhenSummedOverFineLattice) {
  // Midpoint rule on a cubic lattice of spacing R/40 over [−R, R]³, summed
  // in double. For a compactly supported kernel the lattice sum's error is
  // the kernel's Fourier transform at the reciprocal lattice vectors
  // 2π k/Δx, which decays with its smoothness: ~(Δx/R)⁴ ≈ 4e-7 for these C²
  // kernels; float rounding of each W adds ~1e-7 at random. (Measured: 6e-8.)
  // A wrong normalisation constant (1-D or 2-D α, h for 2h) is off by tens
  // of percent; even π written as 3.14 is off by 5e-4.
  constexpr double kNormalisationTol = 1e-5;  // 25× the quadrature error bound
  constexpr int kCellsPerSupport = 40;
  for (Real R : kSupports) {
    const TypeParam K(R);
    const double dx = double(R) / kCellsPerSupport;
    double sum = 0;
    for (int i = -kCellsPerSupport; i < kCellsPerSupport; ++i)
      for (int j = -kCellsPerSupport; j < kCellsPerSupport; ++j)
        for (int k = -kCellsPerSupport; k < kCellsPerSupport; ++k) {
          const double x = (i + 0.5) * dx, y = (j + 0.5) * dx, z = (k + 0.5) * dx;
          sum += double(K.W(Real(std::sqrt(x * x + y * y + z * z))));
        }
    EXPECT_NEAR(sum * dx * dx * dx, 1.0, kNormalisationTol) << TypeParam::kName << " R=" << R;
  }
}

TYPED_TEST(KernelTest, VanishesWithItsGradientAtAndBeyondTheSupport) {
  for (Real R : kSupports) {
    const TypeParam K(R);
    for (Real f : {Real(1), Real(1) + 4 * kEps, Real(1.001), Real(1.5), Real(10)}) {
      const Real r = R * f;
      EXPECT_EQ(K.W(r), 0) << TypeParam::kName << " R=" << R << " r/R=" << f;
      const Vec3 x = Vec3(1, 2, -2).normalized() * r;
      EXPECT_EQ(K.gradW(x, x.norm()), Vec3::Zero())
          << TypeParam::kName << " R=" << R << " r/R=" << f;
    }
  }
}

TYPED_TEST(KernelTest, IsPositiveAndNonIncreasingInsideTheSupport) {
  constexpr int kSamples = 2000;
  for (Real R : kSupports) {
    const TypeParam K(R);
    Real previous = K.W(0);
    for (int s = 1; s < kSamples; ++s) {
      const Real r = R * Real(s) / kSamples;
      const Real w = K.W(r);
      EXPECT_GT(w, 0) << TypeParam::kName << " R=" << R << " r=" << r;
      EXPECT_LE(w, previous) << TypeParam::kName << " R=" << R << " r=" << r;
      previous = w;
    }
  }
}

TYPED_TEST(KernelTest, W0EqualsWAtZero) {
  // W0() is the self term of every density sum; it must be W(0) exactly.
  for (Real R : kSupports) {
    const TypeParam K(R);
    EXPECT_EQ(K.W0(), K.W(0)) << TypeParam::kName << " R=" << R;
    EXPECT_GT(K.W0(), 0) << TypeParam::kName << " R=" << R;
  }
}

TYPED_TEST(KernelTest, IsSymmetricAndItsGradientAntisymmetricWhenXIsMirrored) {
  const Vec3 directions[] = {Vec3(1, 0, 0), Vec3(0, -1, 0), Vec3(0.3f, 0.4f, -0.5f),
                             Vec3(-2, 1, 3)};
  for (Real R : kSupports) {
    const TypeParam K(R);
    for (const Vec3& d : directions)
      for (Real f : {Real(0.05), Real(0.3), Real(0.5), Real(0.77), Real(0.99)}) {
        const Vec3 x = d.normalized() * (f * R);
        const Vec3 mx = -x;
        // −x has exactly the same norm bit for bit, so equality is exact.
        EXPECT_EQ(K.W(x.norm()), K.W(mx.norm()));
        EXPECT_EQ(K.gradW(x, x.norm()), -K.gradW(mx, mx.norm()))
            << TypeParam::kName << " R=" << R << " f=" << f;
      }
  }
}

TYPED_TEST(KernelTest, GradientPointsTowardsTheCentreWhenInsideTheSupport) {
  // W decreases outwards, so ∇W(x) = W'(r) x/r is anti-parallel to x.
  constexpr Real kParallelTol = 64 * kEps;  // cos of the angle: rounding of x · dWdrOverR only
  const Vec3 d = Vec3(0.3f, -0.7f, 0.2f).normalized();
  for (Real R : kSupports) {
    const TypeParam K(R);
    for (int s = 1; s < 100; ++s) {
      const Vec3 x = d * (R * Real(s) / 100);
      const Vec3 g = K.gradW(x, x.norm());
      ASSERT_GT(g.norm(), 0) << TypeParam::kName << " R=" << R << " s=" << s;
      EXPECT_NEAR(g.normalized().dot(d), -1, kParallelTol) << TypeParam::kName << " R=" << R;
    }
  }
}

TYPED_TEST(KernelTest, GradientMatchesCentralDifferenceOfW) {
  // Central difference of W along x̂ with step δ = 1e-3 R. Truncation error
  // δ² |W'''| / 6 with |W'''| ≤ 120 W(0)/R³ (Wendland at q = 0; the cubic
  // spline has 36 W(0)/R³), i.e. ≤ 2e-5 W(0)/R; float rounding of W gives
  // ~ε W(0)/δ ≈ 1.2e-4 W(0)/R. A wrong derivative constant (a missing 1/h, a
  // wrong sign, dW/dq for dW/dr) is off by order one.
  constexpr Real kRelStep = Real(1e-3);
  constexpr double kFdTol = 1e-3;  // × W(0)/R: the two errors above (≈ 1.4e-4) with margin
  const Vec3 d = Vec3(-0.48f, 0.6f, 0.64f).normalized();
  for (Real R : kSupports) {
    const TypeParam K(R);
    const Real delta = kRelStep * R;
    const double scale = double(K.W0()) / double(R);
    for (Real f : {Real(0.01), Real(0.1), Real(0.25), Real(0.4), Real(0.6), Real(0.75), Real(0.9),
                   Real(0.97)}) {
      const Real r = f * R;
      const double fd = (double(K.W(r + delta)) - double(K.W(r - delta))) / (2 * double(delta));
      const Vec3 x = d * r;
      const Vec3 g = K.gradW(x, x.norm());
      // The radial component of ∇W is dW/dr.
      EXPECT_NEAR(double(g.dot(d)), fd, kFdTol * scale)
          << TypeParam::kName << " R=" << R << " r/R=" << f;
      // And ∇W has no tangential component.
      EXPECT_NEAR(double((g - g.dot(d) * d).norm()), 0, kFdTol * scale);
    }
  }
}

TEST(KernelNames, MapsSceneNamesToKernelsAndBack) {
  EXPECT_EQ(kernelFromName("cubic"), KernelType::CubicSpline);
  EXPECT_EQ(kernelFromName("wendland"), KernelType::WendlandC2);
  EXPECT_EQ(kernelName(KernelType::CubicSpline), std::string("cubic"));
  EXPECT_EQ(kernelName(KernelType::WendlandC2), std::string("wendland"));
}

TEST(KernelNames, RefusesUnknownNamesWhenNotImplemented) {
  EXPECT_EQ(kernelFromName("quintic"), std::nullopt);
  EXPECT_EQ(kernelFromName(""), std::nullopt);
  EXPECT_EQ(kernelFromName("Cubic"), std::nullopt);  // names are case-sensitive
  EXPECT_EQ(kernelFromName("cubic "), std::nullopt);
}

TEST(KernelVisit, PassesTheKernelOfTheNamedTypeWithTheGivenSupport) {
  const Real R = Real(0.04);
  EXPECT_EQ(visitKernel(KernelType::CubicSpline, R, [](const auto& K) { return K.W0(); }),
            CubicSplineKernel(R).W0());
  EXPECT_EQ(visitKernel(KernelType::WendlandC2, R, [](const auto& K) { return K.W0(); }),
            WendlandC2Kernel(R).W0());
}

}  // namespace
}  // namespace flotsam
