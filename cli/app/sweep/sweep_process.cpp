#include "app/sweep/sweep_process.h"

#include "app/exit_codes.h"
#include "app/signals.h"

#include "output/output_files.h"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <vector>

namespace flotsam::cli {

namespace {

using Clock = std::chrono::steady_clock;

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
    if (::getppid() != parent) ::_exit(exitCodeForSignal(SIGTERM));
    restoreDefaultStopSignals();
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
  if (const Result<void> written = writeFileAtomically(runDir / "resources.json", j.dump(2) + "\n");
      !written)
    std::fprintf(stderr, "error: %s\n", written.error().c_str());
}

const char* outcome(int code) {
  if (code == kExitOk) return "ok";
  if (code == kExitDiverged) return "diverged";
  return isInterruptedExit(code) ? "interrupted" : "failed";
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
  const SignalTally signals = installCountingSignals();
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
    const int received = signals.count.load(std::memory_order_relaxed);
    if (received > forwarded) {
      report.signal = signals.last.load(std::memory_order_relaxed);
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
                                       : (WIFSIGNALED(status) ? exitCodeForSignal(WTERMSIG(status))
                                                              : kExitFailure);
    const std::filesystem::path runDir = dir / m.configurations[r.index].dir;
    // ru_maxrss is in kilobytes on Linux.
    writeResources(runDir, code, wall, usage.ru_maxrss);
    report.lastExitCode = code;
    ++done;
    const bool finished = isFinishedExit(code);
    if (finished)
      ++report.finished;
    else if (!isInterruptedExit(code))
      ++report.failed;
    if (!quiet || (!finished && report.signal == 0))
      std::fprintf(stderr, "sweep: [%zu/%zu] %s: %s (exit %d, %.3g s)%s%s\n", done, total,
                   m.configurations[r.index].dir.c_str(), outcome(code), code, wall,
                   finished ? "" : "; see ", finished ? "" : (runDir / "run.log").string().c_str());
  }
  return report;
}

}  // namespace flotsam::cli
