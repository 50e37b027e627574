#include "app/sweep/sweep_process.h"

#include "output/output_files.h"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <vector>

namespace flotsam::cli {

namespace {

using Clock = std::chrono::steady_clock;

// Set by the handlers below: the last signal and how many arrived.
std::atomic<int> g_signal{0};
std::atomic<int> g_signalCount{0};
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void onSweepSignal(int signal) {
  g_signal.store(signal, std::memory_order_relaxed);
  g_signalCount.fetch_add(1, std::memory_order_relaxed);
}

// Handlers without SA_RESTART, so that a signal wakes the wait for a child.
// A signal ignored when the program started stays ignored.
void installSweepSignals() {
  for (int signal : {SIGINT, SIGTERM}) {
    struct sigaction previous {};
    if (::sigaction(signal, nullptr, &previous) != 0 || previous.sa_handler == SIG_IGN) continue;
    struct sigaction action {};
    action.sa_handler = onSweepSignal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = 0;
    ::sigaction(signal, &action, nullptr);
  }
}

struct Running {
  pid_t pid = 0;
  std::size_t index = 0;
  Clock::time_point start;
};

// Starts one run; 0 (and a message) when it could not.
pid_t spawnRun(const std::string& program, const SweepManifest& m, const std::filesystem::path& dir,
               std::size_t k) {
  const SweepConfiguration& c = m.configurations[k];
  const std::filesystem::path runDir = dir / c.dir;
  std::error_code ec;
  std::filesystem::create_directories(runDir, ec);
  if (ec) {
    std::fprintf(stderr, "error: %s: %s\n", runDir.string().c_str(), ec.message().c_str());
    return 0;
  }
  std::vector<std::string> words = {
      program,         "run",     m.scene.string(), "--out",
      runDir.string(), "--quiet", "--threads",      std::to_string(m.threads)};
  for (const std::string& s : c.overrides) {
    words.push_back("--set");
    words.push_back(s);
  }
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  const std::string log = (runDir / "run.log").string();
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    std::perror("error: fork");
    return 0;
  }
  if (pid == 0) {
    // Its own process group: a terminal's Ctrl-C reaches the sweep, which
    // passes it on once; the run gets one signal, not two (a second one ends
    // a run at once). The run ends when the sweep dies before it.
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(143);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd >= 0) {
      ::dup2(fd, STDOUT_FILENO);
      ::dup2(fd, STDERR_FILENO);
    }
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

void writeResources(const std::filesystem::path& runDir, int exitCode, double wallSeconds,
                    long peakRssKb) {
  nlohmann::ordered_json j;
  j["exit_code"] = exitCode;
  j["wall_seconds"] = wallSeconds;
  j["peak_rss_kb"] = peakRssKb;
  std::string error;
  if (!writeFileAtomically(runDir / "resources.json", j.dump(2) + "\n", error))
    std::fprintf(stderr, "error: %s\n", error.c_str());
}

const char* outcome(int code) {
  switch (code) {
    case 0:
      return "ok";
    case 3:
      return "diverged";
    case 130:
    case 143:
      return "interrupted";
    default:
      return "failed";
  }
}

}  // namespace

std::string selfExecutable() {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("flotsam") : p.string();
}

bool sweepRunFinished(const std::filesystem::path& runDir) {
  std::ifstream in(runDir / "summary.json");
  if (!in) return false;
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) return false;
  const auto status = j.find("status");
  return status != j.end() && status->is_string() && (*status == "ok" || *status == "diverged");
}

SweepRunReport runSweepConfigurations(const SweepManifest& m, const std::filesystem::path& dir,
                                      std::span<const std::size_t> indices, int jobs, bool quiet) {
  SweepRunReport report;
  installSweepSignals();
  const std::string program = selfExecutable();
  std::vector<std::size_t> pending;
  for (std::size_t k : indices) {
    if (sweepRunFinished(dir / m.configurations[k].dir)) {
      ++report.skipped;
      if (!quiet)
        std::fprintf(stderr, "sweep: %s: finished earlier, skipped\n",
                     m.configurations[k].dir.c_str());
    } else {
      pending.push_back(k);
    }
  }
  std::vector<Running> running;
  std::size_t next = 0;
  int forwarded = 0;
  const std::size_t total = pending.size();
  std::size_t done = 0;
  while (true) {
    const int received = g_signalCount.load(std::memory_order_relaxed);
    if (received > forwarded) {
      report.signal = g_signal.load(std::memory_order_relaxed);
      for (const Running& r : running) ::kill(r.pid, report.signal);
      forwarded = received;
    }
    while (report.signal == 0 && next < pending.size() && running.size() < std::size_t(jobs)) {
      const std::size_t k = pending[next++];
      const pid_t pid = spawnRun(program, m, dir, k);
      if (pid == 0) {
        ++report.failed;
        continue;
      }
      ++report.ran;
      running.push_back({pid, k, Clock::now()});
    }
    if (running.empty()) break;
    int status = 0;
    struct rusage usage {};
    const pid_t pid = ::wait4(-1, &status, 0, &usage);
    if (pid < 0) {
      if (errno == EINTR) continue;
      std::perror("error: waiting for a run");
      break;
    }
    const auto it = std::find_if(running.begin(), running.end(),
                                 [&](const Running& r) { return r.pid == pid; });
    if (it == running.end()) continue;
    const Running r = *it;
    running.erase(it);
    const double wall = std::chrono::duration<double>(Clock::now() - r.start).count();
    const int code = WIFEXITED(status) ? WEXITSTATUS(status)
                                       : (WIFSIGNALED(status) ? 128 + WTERMSIG(status) : 1);
    const std::filesystem::path runDir = dir / m.configurations[r.index].dir;
    // ru_maxrss is in kilobytes on Linux.
    writeResources(runDir, code, wall, usage.ru_maxrss);
    report.lastExitCode = code;
    ++done;
    if (code == 0 || code == 3)
      ++report.finished;
    else if (code != 130 && code != 143)
      ++report.failed;
    if (!quiet || (code != 0 && code != 3 && report.signal == 0))
      std::fprintf(stderr, "sweep: [%zu/%zu] %s: %s (exit %d, %.3g s)%s%s\n", done, total,
                   m.configurations[r.index].dir.c_str(), outcome(code), code, wall,
                   code == 0 || code == 3 ? "" : "; see ",
                   code == 0 || code == 3 ? "" : (runDir / "run.log").string().c_str());
  }
  return report;
}

}  // namespace flotsam::cli
