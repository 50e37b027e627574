// SPH density summation with the boundary samples' contribution after
// Akinci et al. 2012, eq. 6 (each sample b counts as fluid of mass Ψ_b).
#include "density.h"

#include "cpu_features.h"

#include "invariants.h"

#include "kernels/sph_kernels.h"
#include "world_state.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <type_traits>

namespace flotsam {

namespace {

// Pairs whose kernel values are taken together, into a buffer on the stack.
constexpr std::size_t kValueBlock = 64;

// W(r_k) into w[k] and dW/dr / r into gradScale[k], r_k = √d2[k], k < n;
// gradScale may be d2 (each entry is read before it is written).
template <class Kernel>
void kernelValuesPortable(const Kernel& K, const Real* d2, std::size_t n, Real* w,
                          Real* gradScale) {
  for (std::size_t k = 0; k < n; ++k) {
    const Real r = std::sqrt(d2[k]);
    w[k] = K.W(r);
    gradScale[k] = K.dWdrOverR(r);
  }
}

#if FLOTSAM_X86_VECTOR
// kernelValuesPortable for the cubic spline, eight pairs at a time: the
// square root, the products, sums and quotients of CubicSplineKernel::W
// and dWdrOverR in the same order and precision (no multiply-add), each
// branch computed and the one the scalar code takes selected, so every
// value is the scalar one to the bit (a test compares them).
__attribute__((target("avx2"))) void cubicValuesAvx2(const CubicSplineKernel& K, const Real* d2,
                                                     std::size_t n, Real* w, Real* gradScale) {
  const __m256 alpha = _mm256_set1_ps(K.alpha), invH = _mm256_set1_ps(K.invH);
  const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1), two = _mm256_set1_ps(2);
  const __m256 twoThirds = _mm256_set1_ps(Real(2) / 3), half = _mm256_set1_ps(Real(0.5));
  const __m256 six = _mm256_set1_ps(6), minusTwo = _mm256_set1_ps(-2);
  const __m256 threeHalves = _mm256_set1_ps(Real(1.5));
  // α invH invH and −0.5 α invH, as the scalar code multiplies them left to right.
  const __m256 innerScale = _mm256_mul_ps(_mm256_mul_ps(alpha, invH), invH);
  const __m256 outerScale = _mm256_mul_ps(_mm256_mul_ps(_mm256_set1_ps(-Real(0.5)), alpha), invH);
  std::size_t k = 0;
  for (; k + 8 <= n; k += 8) {
    const __m256 r = _mm256_sqrt_ps(_mm256_loadu_ps(d2 + k));
    const __m256 q = _mm256_mul_ps(r, invH);
    const __m256 inner = _mm256_cmp_ps(q, one, _CMP_LT_OQ);
    const __m256 outer = _mm256_andnot_ps(inner, _mm256_cmp_ps(q, two, _CMP_LT_OQ));
    // q < 1: α (2/3 − q² + ((q/2) q) q) and α invH invH (−2 + 1.5 q).
    const __m256 qq = _mm256_mul_ps(q, q);
    const __m256 cubic = _mm256_mul_ps(_mm256_mul_ps(_mm256_mul_ps(half, q), q), q);
    const __m256 wInner = _mm256_mul_ps(alpha, _mm256_add_ps(_mm256_sub_ps(twoThirds, qq), cubic));
    const __m256 gInner =
        _mm256_mul_ps(innerScale, _mm256_add_ps(minusTwo, _mm256_mul_ps(threeHalves, q)));
    // 1 ≤ q < 2, t = 2 − q: ((α t) t) t / 6 and (−0.5 α invH) t t / r (r > 0).
    const __m256 t = _mm256_sub_ps(two, q);
    const __m256 wOuter =
        _mm256_div_ps(_mm256_mul_ps(_mm256_mul_ps(_mm256_mul_ps(alpha, t), t), t), six);
    const __m256 positive = _mm256_cmp_ps(r, zero, _CMP_GT_OQ);
    const __m256 gOuter =
        _mm256_and_ps(positive, _mm256_div_ps(_mm256_mul_ps(_mm256_mul_ps(outerScale, t), t), r));
    _mm256_storeu_ps(w + k,
                     _mm256_or_ps(_mm256_and_ps(inner, wInner), _mm256_and_ps(outer, wOuter)));
    _mm256_storeu_ps(gradScale + k,
                     _mm256_or_ps(_mm256_and_ps(inner, gInner), _mm256_and_ps(outer, gOuter)));
  }
  kernelValuesPortable(K, d2 + k, n - k, w + k, gradScale + k);
}
#endif

template <class Kernel>
void kernelValues(const Kernel& K, const Real* d2, std::size_t n, Real* w, Real* gradScale) {
#if FLOTSAM_X86_VECTOR
  if constexpr (std::is_same_v<Kernel, CubicSplineKernel>) {
    if (useVectorPaths()) {
      cubicValuesAvx2(K, d2, n, w, gradScale);
      return;
    }
  }
#endif
  kernelValuesPortable(K, d2, n, w, gradScale);
}

}  // namespace

bool densityHasVectorPath(KernelType kernel) {
  return kernel == KernelType::CubicSpline && cpuHasAvx2();
}

void computeDensitiesAndGradients(WorldState& s, KernelType kernel, Real support, Real mass,
                                  const Parallel& par) {
  const std::size_t n = s.x.size();
  const Real m = mass;
  s.volume.resize(n);
  // The squared distances the search kept become the gradient scales in
  // place: each entry's distance is read before its scale is written.
  // With FluidWorld::prepareStep handing the old scales' storage to the
  // search, a step holds one array per list instead of two (4 bytes a
  // pair).
  FLOTSAM_ASSERT(s.fluidNbrs.distances2.size() == s.fluidNbrs.indices.size() &&
                     s.boundaryNbrs.distances2.size() == s.boundaryNbrs.indices.size(),
                 "the densities need the search's distances (NeighborLists::keepDistances)");
  s.fluidGradScale.swap(s.fluidNbrs.distances2);
  s.boundaryGradScale.swap(s.boundaryNbrs.distances2);
  visitKernel(kernel, support, [&](const auto& K) {
    const Real w0 = K.W0();
    par.forEach(n, [&](std::size_t i) {
      // The squared distances the search kept (NeighborLists::keepDistances):
      // a contiguous read instead of a gather of the neighbours' positions.
      // The kernel values of a block of pairs are taken first (eight at a
      // time where the processor can), then summed in list order.
      Real w[kValueBlock];
      Real fluid = w0;
      for (std::uint32_t k = s.fluidNbrs.begin[i]; k < s.fluidNbrs.end[i]; k += kValueBlock) {
        const std::size_t count = std::min<std::size_t>(kValueBlock, s.fluidNbrs.end[i] - k);
        kernelValues(K, s.fluidGradScale.data() + k, count, w, s.fluidGradScale.data() + k);
        for (std::size_t e = 0; e < count; ++e) fluid += w[e];
      }
      // Akinci et al. 2012, eq. 6: Σ_b Ψ_b W_ib.
      Real solid = 0;
      for (std::uint32_t k = s.boundaryNbrs.begin[i]; k < s.boundaryNbrs.end[i]; k += kValueBlock) {
        const std::size_t count = std::min<std::size_t>(kValueBlock, s.boundaryNbrs.end[i] - k);
        kernelValues(K, s.boundaryGradScale.data() + k, count, w, s.boundaryGradScale.data() + k);
        for (std::size_t e = 0; e < count; ++e)
          solid += s.bpsi[s.boundaryNbrs.indices[k + e]] * w[e];
      }
      s.rho[i] = m * fluid + solid;
      s.volume[i] = m / s.rho[i];
    });
  });
}

// To within 0.01% of 1/(2r)³ for the cubic spline and 3.4% above it for
// Wendland C2 (its support of two spacings is too short for its lattice sum
// to be a partition of unity).
Real latticeKernelSum(KernelType kernel, Real radius) {
  const Real spacing = 2 * radius;
  return visitKernel(kernel, 4 * radius, [&](const auto& K) {
    Real sum = 0;
    for (int a = -2; a <= 2; ++a)
      for (int b = -2; b <= 2; ++b)
        for (int c = -2; c <= 2; ++c) sum += K.W(spacing * Vec3(Real(a), Real(b), Real(c)).norm());
    return sum;
  });
}

}  // namespace flotsam
