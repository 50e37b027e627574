#include "app/signals.h"

#include <csignal>

namespace flotsam::cli {

namespace {

// Stored from a signal handler: only a lock-free atomic may be.
std::atomic<int> g_stopSignal{0};
std::atomic<int> g_signalCount{0};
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

extern "C" void onCountedSignal(int signal) {
  g_stopSignal.store(signal, std::memory_order_relaxed);
  g_signalCount.fetch_add(1, std::memory_order_relaxed);
}

// SIGINT and SIGTERM to `handler`, unless ignored at start.
void install(void (*handler)(int), int flags) {
  for (const int signal : {SIGINT, SIGTERM}) {
    struct sigaction previous {};
    if (::sigaction(signal, nullptr, &previous) != 0 || previous.sa_handler == SIG_IGN) continue;
    struct sigaction action {};
    action.sa_handler = handler;
    sigemptyset(&action.sa_mask);
    action.sa_flags = flags;
    ::sigaction(signal, &action, nullptr);
  }
}

}  // namespace

const std::atomic<int>& installStopSignals() {
  // Writes and reads go on after the handler; the run loop polls the flag.
  install(onStopSignal, SA_RESTART);
  return g_stopSignal;
}

SignalTally installCountingSignals() {
  install(onCountedSignal, 0);
  return {g_stopSignal, g_signalCount};
}

void restoreDefaultStopSignals() {
  ::signal(SIGINT, SIG_DFL);
  ::signal(SIGTERM, SIG_DFL);
}

}  // namespace flotsam::cli
