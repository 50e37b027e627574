#include "signals.h"

#include <csignal>

namespace flotsam::cli {

namespace {

// Stored from a signal handler: only a lock-free atomic may be.
std::atomic<int> g_stopSignal{0};
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void onStopSignal(int signal) {
  // Both calls are async-signal-safe (POSIX). The re-raised signal stays
  // blocked until the handler returns, then takes its default action.
  if (g_stopSignal.load(std::memory_order_relaxed) != 0) {
    std::signal(signal, SIG_DFL);
    std::raise(signal);
    return;
  }
  g_stopSignal.store(signal, std::memory_order_relaxed);
}

void install(int signal) {
  struct sigaction previous {};
  if (::sigaction(signal, nullptr, &previous) != 0 || previous.sa_handler == SIG_IGN) return;
  struct sigaction action {};
  action.sa_handler = onStopSignal;
  sigemptyset(&action.sa_mask);
  // Writes and reads go on after the handler; the run loop polls the flag.
  action.sa_flags = SA_RESTART;
  ::sigaction(signal, &action, nullptr);
}

}  // namespace

const std::atomic<int>& installStopSignals() {
  install(SIGINT);
  install(SIGTERM);
  return g_stopSignal;
}

}  // namespace flotsam::cli
