#include "isolated_call.h"

#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>

namespace flotsam::coupling {

namespace {

// Sanitizer runtimes reserve terabytes of address space, and their fatal
// reports go through a death callback that a fuzzer uses to save a crash of
// its own: in the child both are switched off (see childSetup).
#if defined(__SANITIZE_ADDRESS__)
#define FLOTSAM_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(undefined_behavior_sanitizer)
#define FLOTSAM_SANITIZED 1
#endif
#endif

extern "C" void __sanitizer_set_death_callback(void (*callback)(void)) __attribute__((weak));

constexpr int kDiedInSanitizer = 86;
constexpr std::size_t kHeaderBytes = 1 + sizeof(std::uint64_t);

void dieQuietly() { _exit(kDiedInSanitizer); }

void childSetup() {
  for (int sig : {SIGSEGV, SIGBUS, SIGABRT, SIGFPE, SIGILL, SIGTERM, SIGALRM})
    std::signal(sig, SIG_DFL);
  // A terminal's Ctrl-C reaches the whole process group: the caller decides
  // what an interrupt means, and the child finishes within its time.
  std::signal(SIGINT, SIG_IGN);
  if (__sanitizer_set_death_callback) __sanitizer_set_death_callback(dieQuietly);
#ifndef FLOTSAM_SANITIZED
  // Pages of virtual memory the process holds now (its first field).
  std::ifstream statm("/proc/self/statm");
  unsigned long long pages = 0;
  statm >> pages;
  const long pageSize = ::sysconf(_SC_PAGESIZE);
  const long physical = ::sysconf(_SC_PHYS_PAGES);
  if (statm && pageSize > 0 && physical > 0) {
    const rlim_t limit =
        rlim_t((pages + (unsigned long long)physical) * (unsigned long long)pageSize);
    const rlimit r{limit, limit};
    (void)::setrlimit(RLIMIT_AS, &r);
  }
#endif
}

bool writeAll(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    data += n;
    size -= std::size_t(n);
  }
  return true;
}

[[noreturn]] void child(int fd, const std::function<bool(std::string&)>& work) {
  childSetup();
  std::string answer;
  bool ok = false;
  try {
    ok = work(answer);
  } catch (const std::exception& e) {
    answer = std::string("failed: ") + e.what();
  } catch (...) {
    answer = "failed with an unknown exception";
  }
  char header[kHeaderBytes];
  header[0] = ok ? 1 : 0;
  const std::uint64_t size = answer.size();
  std::memcpy(header + 1, &size, sizeof size);
  const bool sent =
      writeAll(fd, header, sizeof header) && writeAll(fd, answer.data(), answer.size());
  ::close(fd);
  _exit(sent ? 0 : 1);
}

std::string describeStatus(int status) {
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* name = ::strsignal(sig);
    return "crashed with signal " + std::to_string(sig) + " (" + (name ? name : "unknown") + ")";
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == kDiedInSanitizer)
    return "crashed (a sanitizer stopped it)";
  if (WIFEXITED(status)) return "stopped with exit status " + std::to_string(WEXITSTATUS(status));
  return "stopped in an unknown way";
}

}  // namespace

IsolatedResult runIsolated(const std::function<bool(std::string&)>& work,
                           const IsolationLimits& limits) {
  IsolatedResult result;
  int fds[2];
  if (::pipe(fds) != 0) {
    result.problem = std::string("cannot make a pipe: ") + std::strerror(errno);
    return result;
  }
  std::fflush(nullptr);  // what the caller buffered is written once, not once per process
  const pid_t pid = ::fork();
  if (pid < 0) {
    result.problem = std::string("cannot start a process: ") + std::strerror(errno);
    ::close(fds[0]);
    ::close(fds[1]);
    return result;
  }
  if (pid == 0) {
    ::close(fds[0]);
    child(fds[1], work);
  }
  ::close(fds[1]);

  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration<double>(limits.seconds);
  std::string received;
  std::uint64_t expected = 0;
  bool haveHeader = false, timedOut = false, tooLong = false;
  char buffer[1 << 16];
  for (;;) {
    const double left = std::chrono::duration<double>(deadline - Clock::now()).count();
    if (left <= 0) {
      timedOut = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int ready = ::poll(&p, 1, int(std::min(left * 1000, 1000.0)) + 1);
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) continue;
    const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // the child closed its end
    received.append(buffer, std::size_t(n));
    if (!haveHeader && received.size() >= kHeaderBytes) {
      std::memcpy(&expected, received.data() + 1, sizeof expected);
      haveHeader = true;
      if (expected > limits.maxAnswerBytes) {
        tooLong = true;
        break;
      }
      received.reserve(kHeaderBytes + std::size_t(expected));
    }
  }
  ::close(fds[0]);
  if (timedOut || tooLong) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timedOut) {
    result.problem = "did not finish in " + std::to_string(int(limits.seconds)) + " s";
    return result;
  }
  if (tooLong) {
    result.problem = "answered with " + std::to_string(expected) + " bytes, more than the " +
                     std::to_string(limits.maxAnswerBytes >> 20) + " MiB allowed";
    return result;
  }
  if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0) || !haveHeader ||
      received.size() != kHeaderBytes + expected) {
    result.problem = describeStatus(status);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0)
      result.problem = "ended without a whole answer";
    return result;
  }
  result.ok = received[0] == 1;
  result.answer = received.substr(kHeaderBytes);
  return result;
}

}  // namespace flotsam::coupling
