// runIsolated: a child's crash, hang or oversized answer becomes a problem
// string in the caller, whose own state is untouched.
#include "isolated_call.h"

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <string>
#include <thread>

namespace {

using flotsam::coupling::IsolatedResult;
using flotsam::coupling::IsolationLimits;
using flotsam::coupling::runIsolated;

TEST(IsolatedCall, ReturnsTheAnswerOfWorkThatSucceeds) {
  const std::string big(3 << 20, 'x');  // more than a pipe holds at once
  const IsolatedResult r = runIsolated([&](std::string& answer) {
    answer = big;
    return true;
  });
  EXPECT_TRUE(r.ok);
  EXPECT_TRUE(r.problem.empty()) << r.problem;
  EXPECT_EQ(r.answer, big);
}

TEST(IsolatedCall, ReturnsTheMessageOfWorkThatFails) {
  const IsolatedResult r = runIsolated([](std::string& answer) {
    answer = "no triangles";
    return false;
  });
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(r.problem.empty()) << r.problem;
  EXPECT_EQ(r.answer, "no triangles");
}

TEST(IsolatedCall, ReportsACrashAndLeavesTheCallerIntact) {
  int callerState = 7;
  const IsolatedResult r = runIsolated([&](std::string&) {
    callerState = 0;  // the child's copy: the caller's stays 7
    std::raise(SIGSEGV);
    return true;
  });
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(callerState, 7);
  EXPECT_NE(r.problem.find("crashed with signal " + std::to_string(SIGSEGV)), std::string::npos)
      << r.problem;
}

TEST(IsolatedCall, ReportsAnAbort) {
  const IsolatedResult r = runIsolated([](std::string&) -> bool { std::abort(); });
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.problem.find("crashed with signal " + std::to_string(SIGABRT)), std::string::npos)
      << r.problem;
}

TEST(IsolatedCall, ReportsAnExceptionAsAFailure) {
  const IsolatedResult r =
      runIsolated([](std::string&) -> bool { throw std::runtime_error("bad"); });
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(r.problem.empty()) << r.problem;
  EXPECT_EQ(r.answer, "failed: bad");
}

TEST(IsolatedCall, KillsWorkThatRunsPastItsTime) {
  IsolationLimits limits;
  limits.seconds = 0.3;
  const auto start = std::chrono::steady_clock::now();
  const IsolatedResult r = runIsolated(
      [](std::string&) {
        std::this_thread::sleep_for(std::chrono::seconds(60));
        return true;
      },
      limits);
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.problem.find("did not finish"), std::string::npos) << r.problem;
  // The child is killed at its deadline, not waited for: well under its 60 s.
  constexpr double kKillWithin = 5;
  EXPECT_LT(waited, kKillWithin);
}

TEST(IsolatedCall, RefusesAnAnswerAboveTheLimit) {
  IsolationLimits limits;
  limits.maxAnswerBytes = 1 << 20;
  const IsolatedResult r = runIsolated(
      [](std::string& answer) {
        answer.assign(2 << 20, 'y');
        return true;
      },
      limits);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.problem.find("more than the 1 MiB allowed"), std::string::npos) << r.problem;
}

}  // namespace
