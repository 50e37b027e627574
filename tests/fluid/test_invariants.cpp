// FLOTSAM_ASSERT (src/invariants.h): an invariant of the core that fails
// stops the program with file:line, the condition and the message, in the
// builds that validate (no NDEBUG, or FLOTSAM_VALIDATE / FLOTSAM_SANITIZE).
#include "neighbors/reorder.h"  // the core's own, from src/

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace flotsam {
namespace {

TEST(Invariants, ApplyPermutationMovesEachElementToItsSlot) {
  // Truth: the definition, data[k] = old data[perm[k]].
  std::vector<int> data{10, 20, 30};
  applyPermutation(data, {2, 0, 1});
  EXPECT_EQ(data, (std::vector<int>{30, 10, 20}));
}

TEST(Invariants, ApplyPermutationAbortsWhenSizesDisagree) {
#if FLOTSAM_ASSERT_ENABLED
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  std::vector<int> data{1, 2, 3};
  const std::vector<std::uint32_t> perm{0, 1};
  // It used to return silently, leaving one array in the old order.
  EXPECT_DEATH(applyPermutation(data, perm),
               "reorder.h:[0-9]+: FLOTSAM_ASSERT\\(data.size\\(\\) == perm.size\\(\\)\\) failed");
#else
  GTEST_SKIP() << "FLOTSAM_ASSERT is off in this build (NDEBUG without FLOTSAM_VALIDATE)";
#endif
}

}  // namespace
}  // namespace flotsam
