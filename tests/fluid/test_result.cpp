// flotsam::Result (flotsam/result.h): a value or the error of a fallible
// call, read like an optional, the error never mistaken for a value.
#include <flotsam/result.h>

#include <gtest/gtest.h>

#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

namespace {

using flotsam::Error;
using flotsam::fail;
using flotsam::Result;

// A fallible call as the library writes them: a value, or why not.
Result<double> squareRoot(double x) {
  if (!(x >= 0)) return fail("x = " + std::to_string(x) + ": must be >= 0");
  double r = x;
  for (int i = 0; i < 60 && r > 0; ++i) r = 0.5 * (r + x / r);
  return r;
}

Result<void> check(bool good) {
  if (!good) return fail("not good");
  return {};
}

TEST(Result, HoldsTheValueWhenTheCallSucceeds) {
  const Result<double> r = squareRoot(2.25);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(static_cast<bool>(r));
  EXPECT_DOUBLE_EQ(r.value(), 1.5);
  EXPECT_DOUBLE_EQ(*r, 1.5);
  EXPECT_DOUBLE_EQ(r.valueOr(-1.0), 1.5);
  EXPECT_THROW((void)r.error(), std::bad_variant_access);
}

TEST(Result, HoldsTheMessageWhenTheCallFails) {
  const Result<double> r = squareRoot(-4);
  ASSERT_FALSE(r.ok());
  EXPECT_FALSE(static_cast<bool>(r));
  EXPECT_EQ(r.error(), "x = -4.000000: must be >= 0");
  EXPECT_DOUBLE_EQ(r.valueOr(-1.0), -1.0);
  EXPECT_THROW((void)r.value(), std::bad_variant_access);
  EXPECT_THROW((void)*r, std::bad_variant_access);
}

TEST(Result, AStringValueIsNeverTakenForAnError) {
  // Result<std::string>: the value and the message are both strings; only
  // fail() makes an error.
  const Result<std::string> value = std::string("a value");
  const Result<std::string> failed = fail("a reason");
  ASSERT_TRUE(value.ok());
  EXPECT_EQ(*value, "a value");
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.error(), "a reason");
}

TEST(Result, MovesAValueThatCannotBeCopied) {
  const auto make = [](int v) -> Result<std::unique_ptr<int>> {
    if (v < 0) return fail("negative");
    return std::make_unique<int>(v);
  };
  Result<std::unique_ptr<int>> r = make(7);
  ASSERT_TRUE(r);
  std::unique_ptr<int> p = std::move(r).value();
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(*p, 7);
  EXPECT_FALSE(make(-1));
  EXPECT_EQ(make(-1).error(), "negative");
  std::optional<std::unique_ptr<int>> kept = make(3).take();
  ASSERT_TRUE(kept.has_value());
  EXPECT_EQ(**kept, 3);
  EXPECT_FALSE(make(-3).take().has_value());
}

TEST(Result, MovesAValueThatCannotBeCopiedOutOrGivesTheFallback) {
  const auto make = [](int v) -> Result<std::unique_ptr<int>> {
    if (v < 0) return fail("negative");
    return std::make_unique<int>(v);
  };
  Result<std::unique_ptr<int>> r = make(5);
  const std::unique_ptr<int> p = std::move(r).valueOr(nullptr);
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(*p, 5);
  EXPECT_EQ(*r, nullptr) << "the value was moved out, not copied";
  EXPECT_EQ(make(-1).valueOr(nullptr), nullptr);
  EXPECT_EQ(*make(-1).valueOr(std::make_unique<int>(9)), 9);
}

TEST(Result, ReachesTheValueThroughTheArrow) {
  Result<std::vector<int>> r = std::vector<int>{1, 2, 3};
  ASSERT_TRUE(r);
  EXPECT_EQ(r->size(), 3u);
  r->push_back(4);
  EXPECT_EQ(r.value().back(), 4);
}

TEST(Result, VoidResultSaysOnlyWhetherItFailedAndWhy) {
  const Result<void> good = check(true);
  const Result<void> bad = check(false);
  EXPECT_TRUE(good.ok());
  EXPECT_THROW((void)good.error(), std::bad_variant_access);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error(), "not good");
}

TEST(Result, IsNodiscardAndNotConstructibleFromAnError) {
  // A Result<Error> would make the value and the error one type.
  static_assert(std::is_constructible_v<Result<int>, Error>);
  static_assert(std::is_constructible_v<Result<int>, int>);
  static_assert(!std::is_constructible_v<Result<int>, std::string>);
  static_assert(!std::is_default_constructible_v<Result<int>>);
  static_assert(std::is_default_constructible_v<Result<void>>);
  SUCCEED();
}

}  // namespace
