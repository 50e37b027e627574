#pragma once
// Private to Flotsam's libraries: FLOTSAM_ASSERT(cond, msg) checks one of our
// own invariants (never input: input is validated with a message, always).
// On in builds without NDEBUG and wherever FLOTSAM_VALIDATE is defined (the
// CMake options FLOTSAM_VALIDATE and FLOTSAM_SANITIZE); off, the condition
// is not evaluated. A failure prints file:line, the condition and the
// message to stderr and aborts: the library is in a state it was written
// never to reach, and going on would hand wrong numbers to the caller.

#include <cstdio>
#include <cstdlib>

namespace flotsam::detail {

[[noreturn]] inline void assertFailed(const char* file, int line, const char* condition,
                                      const char* message) {
  std::fprintf(stderr, "%s:%d: FLOTSAM_ASSERT(%s) failed: %s\n", file, line, condition, message);
  std::fflush(stderr);
  std::abort();
}

}  // namespace flotsam::detail

#if !defined(NDEBUG) || defined(FLOTSAM_VALIDATE)
#define FLOTSAM_ASSERT_ENABLED 1
#define FLOTSAM_ASSERT(cond, msg) \
  ((cond) ? void(0) : ::flotsam::detail::assertFailed(__FILE__, __LINE__, #cond, msg))
#else
#define FLOTSAM_ASSERT_ENABLED 0
#define FLOTSAM_ASSERT(cond, msg) void(sizeof(!(cond)))
#endif
