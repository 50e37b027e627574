#include "app/signals.h"

#include <csignal>

namespace flotsam::cli {

namespace {

// Stored from a signal handler: only a lock-free atomic may be.
std::atomic<int> g_stopSignal{0};
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void onStopSignal(int signal) {
  // One exchange, not a load and a store: the run has worker threads, and
  // two signals pending together may be handled at once on two of them;
  // with a load then a store both could read 0 and neither end the run.
  // Both calls below are async-signal-safe (POSIX). The re-raised signal
  // stays blocked in this thread until the handler returns, then takes its
  // default action.
  if (g_stopSignal.exchange(signal, std::memory_order_relaxed) != 0) {
    std::signal(signal, SIG_DFL);
    std::raise(signal);
  }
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
