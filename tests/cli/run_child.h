#pragma once
// Runs a program as a child process for the tests of the `flotsam` program:
// its stdout and stderr into files, a timeout, the environment changed.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace flotsam::test {

inline std::string readText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// How a child ended.
struct ChildOutcome {
  int code = -1;          ///< exit status, or -1 when a signal ended it
  int signal = 0;         ///< the signal that ended it, 0 when it exited
  bool timedOut = false;  ///< killed after the timeout
  std::string out, err;   ///< its stdout and stderr
};

/// A child process running `program` with `args` in `dir`.
class Child {
 public:
  Child(const std::string& program, const std::vector<std::string>& args,
        const std::filesystem::path& dir, const std::map<std::string, std::string>& env = {})
      : m_out(dir / "child.out"), m_err(dir / "child.err") {
    m_pid = ::fork();
    if (m_pid != 0) return;
    if (::chdir(dir.c_str()) != 0) ::_exit(126);
    const int o = ::open(m_out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(m_err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (o < 0 || e < 0 || ::dup2(o, 1) < 0 || ::dup2(e, 2) < 0) ::_exit(126);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    for (const auto& [name, value] : env) ::setenv(name.c_str(), value.c_str(), 1);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(program.c_str()));
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execvp(program.c_str(), argv.data());
    ::_exit(127);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (m_pid > 0 && !m_done) {
      ::kill(m_pid, SIGKILL);
      int status = 0;
      ::waitpid(m_pid, &status, 0);
    }
  }

  /// Sends `sig` to the child.
  void signal(int sig) const { ::kill(m_pid, sig); }

  /// Waits for the child, killing it after `timeout`.
  ChildOutcome wait(std::chrono::seconds timeout) {
    ChildOutcome o;
    int status = 0;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (::waitpid(m_pid, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > deadline) {
        ::kill(m_pid, SIGKILL);
        ::waitpid(m_pid, &status, 0);
        o.timedOut = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    m_done = true;
    if (WIFEXITED(status)) o.code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) o.signal = WTERMSIG(status);
    o.out = readText(m_out);
    o.err = readText(m_err);
    return o;
  }

 private:
  std::filesystem::path m_out, m_err;
  pid_t m_pid = -1;
  bool m_done = false;
};

}  // namespace flotsam::test
