#pragma once
// Private to the fluid core: which vector paths the processor runs, chosen
// at run time so that the portable build uses them where they exist.
//
// FLOTSAM_X86_VECTOR is 1 where loops may carry an AVX2 version
// (`__attribute__((target("avx2")))`, GCC or clang on x86-64) and Real is
// float; those versions do the portable loops' operations in their order
// and precision, so results do not depend on the path taken.

#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__)) && \
    !defined(FLOTSAM_DOUBLE)
#define FLOTSAM_X86_VECTOR 1
#include <immintrin.h>
#else
#define FLOTSAM_X86_VECTOR 0
#endif

#include <atomic>

namespace flotsam {

/// Whether the processor has AVX2 (false where FLOTSAM_X86_VECTOR is 0).
[[nodiscard]] inline bool cpuHasAvx2() {
#if FLOTSAM_X86_VECTOR
  // __builtin_cpu_init: the answer is right even if this first runs in a
  // static constructor, before the runtime's own.
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return has;
#else
  return false;
#endif
}

/// Set by tests that compare the two paths: while true, every loop with a
/// vector version takes its portable one.
inline std::atomic<bool> g_forcePortable{false};

/// Whether the loops with an AVX2 version take it now: the processor has
/// AVX2 and no test asked for the portable loops.
[[nodiscard]] inline bool useVectorPaths() {
  return cpuHasAvx2() && !g_forcePortable.load(std::memory_order_relaxed);
}

/// Makes every loop with a vector version take its portable one from now on
/// (true), or the vector one where there is one (false, the default).
inline void forcePortablePaths(bool portable) { g_forcePortable.store(portable); }

}  // namespace flotsam
