// `flotsam run` when things go wrong around it (shared/scene-format.md,
// "Exit codes", "Interrupted runs", "The output folder"): a body thrown out
// of its scene stops the run with exit 3 and no NaN or inf in any output; a
// full disk leaves whole rows and no truncated frame, exit 1; a second run
// into a busy folder is refused, exit 1, and the first's files are left
// alone; SIGINT and SIGTERM end a run with a summary, exit 130 and 143; a
// rerun removes the frames an earlier run left. (That the fluid's threads
// sleep rather than spin is tests/fluid/test_task_system.cpp's.)
#include <gtest/gtest.h>

#include <cctype>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#ifndef FLOTSAM_EXE
#error "FLOTSAM_EXE must name the flotsam binary"
#endif

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Fields of a whole row (shared/scene-format.md, plus fluid.csv's extra
// rescued_particles and awake_particles columns).
constexpr std::size_t kFluidFields = 18;
constexpr std::size_t kBodiesFields = 21;
// A run that does not end within this is hung (the scenes take well under a second).
constexpr auto kRunTimeout = std::chrono::seconds(60);
// After SIGINT or SIGTERM a run finishes the step it is in; these scenes'
// steps take milliseconds (the exit came 7–17 ms after the signal), so 5 s
// holds on a loaded machine and in a sanitizer build, while a run that
// ignored the signal would go on for its 60 simulated seconds.
constexpr auto kSignalExitBound = std::chrono::seconds(5);

// A 0.4 m pool with a box body; `--set` moves and changes it per test.
constexpr const char* kPoolScene = R"({
  "name": "pool",
  "simulation": { "particle_radius": 0.025, "solver": "dfsph", "duration": 1.0, "output_fps": 25 },
  "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.4, 0.2, 0.2] } ] },
  "container": { "min": [0, 0, 0], "max": [0.4, 0.4, 0.2], "open_top": true },
  "bodies": [
    { "name": "brick", "shape": { "type": "box", "half_extents": [0.06, 0.05, 0.05] }, "density": 500,
      "position": [0.2, 0.3, 0.1], "rotation": { "axis": [0, 0, 1], "angle_deg": 10 } }
  ]
})";

std::string readText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

struct Outcome {
  int code = -1;    // exit status, or -1 when ended by a signal
  int signal = 0;   // the signal that ended it, 0 when it exited
  std::string err;  // stderr
  double seconds = 0;
};

// What a child gets beyond its arguments.
struct ChildSetup {
  std::optional<rlim_t> fileSizeLimit;        // RLIMIT_FSIZE, bytes, with SIGXFSZ ignored
  std::map<std::string, std::string> setEnv;  // variables to set
  std::vector<std::string> unsetEnv;          // variables to remove
};

class RunFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    m_dir = fs::temp_directory_path() /
            (std::string("flotsam_test_faults_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(m_dir);
    fs::create_directories(m_dir);
    write("pool.json", kPoolScene);
  }
  void TearDown() override { fs::remove_all(m_dir); }

  void write(const std::string& name, const std::string& text) const {
    std::ofstream(m_dir / name) << text;
  }

  // Starts flotsam with `args` in the test's folder, stdout and stderr into
  // files named after `tag`; SIGINT and SIGTERM take their default action.
  pid_t start(const std::vector<std::string>& args, const std::string& tag,
              const ChildSetup& setup = {}) const {
    const std::string out = (m_dir / (tag + ".out")).string();
    const std::string err = (m_dir / (tag + ".err")).string();
    const pid_t pid = ::fork();
    if (pid != 0) return pid;
    // The child: only async-signal-safe work matters here before exec, but
    // the test process has one thread, so plain calls are fine.
    if (::chdir(m_dir.c_str()) != 0) ::_exit(126);
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (o < 0 || e < 0 || ::dup2(o, 1) < 0 || ::dup2(e, 2) < 0) ::_exit(126);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    if (setup.fileSizeLimit) {
      // A full disk without root: writes past the limit fail with EFBIG.
      ::signal(SIGXFSZ, SIG_IGN);
      const rlimit limit{*setup.fileSizeLimit, *setup.fileSizeLimit};
      if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) ::_exit(126);
    }
    for (const std::string& name : setup.unsetEnv) ::unsetenv(name.c_str());
    for (const auto& [name, value] : setup.setEnv) ::setenv(name.c_str(), value.c_str(), 1);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(FLOTSAM_EXE));
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(FLOTSAM_EXE, argv.data());
    ::_exit(127);
  }

  // Waits for `pid` (killing it after kRunTimeout) and reads its stderr.
  Outcome finish(pid_t pid, const std::string& tag, Clock::time_point since = Clock::now()) const {
    Outcome o;
    int status = 0;
    const auto deadline = Clock::now() + kRunTimeout;
    while (::waitpid(pid, &status, WNOHANG) == 0) {
      if (Clock::now() > deadline) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        ADD_FAILURE() << "flotsam did not end within the timeout";
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    o.seconds = std::chrono::duration<double>(Clock::now() - since).count();
    if (WIFEXITED(status)) o.code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) o.signal = WTERMSIG(status);
    o.err = readText(m_dir / (tag + ".err"));
    return o;
  }

  Outcome run(const std::vector<std::string>& args, const ChildSetup& setup = {}) const {
    const auto t0 = Clock::now();
    return finish(start(args, "run", setup), "run", t0);
  }

  // Waits until `path` holds at least `lines` lines (the run is under way).
  bool waitForLines(const fs::path& path, std::size_t lines) const {
    const auto deadline = Clock::now() + kRunTimeout;
    while (Clock::now() < deadline) {
      const std::string text = readText(path);
      if (std::size_t(std::count(text.begin(), text.end(), '\n')) >= lines) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

  fs::path m_dir;
};

// Every line of a CSV file ends in a newline and has `fields` fields, none
// of them NaN or infinite; returns the data rows (header left out).
std::vector<std::vector<std::string>> expectWholeFiniteRows(const fs::path& path,
                                                            std::size_t fields) {
  const std::string text = readText(path);
  EXPECT_FALSE(text.empty()) << path;
  EXPECT_TRUE(text.empty() || text.back() == '\n') << path << " ends inside a row";
  std::vector<std::vector<std::string>> rows;
  std::stringstream ss(text);
  std::string line;
  std::getline(ss, line);  // header
  EXPECT_EQ(split(line).size(), fields) << path << " header: " << line;
  while (std::getline(ss, line)) {
    const auto cells = split(line);
    EXPECT_EQ(cells.size(), fields) << path << ": " << line;
    for (std::size_t c = 0; c < cells.size(); ++c) {
      if (path.filename() == "bodies.csv" && c == 1) continue;  // the name
      char* end = nullptr;
      const double v = std::strtod(cells[c].c_str(), &end);
      EXPECT_TRUE(end != cells[c].c_str() && *end == '\0' && std::isfinite(v))
          << path << " column " << c << ": \"" << cells[c] << "\" in " << line;
    }
    rows.push_back(cells);
  }
  return rows;
}

// summary.json's status, or "" when there is none.
std::string summaryStatus(const fs::path& dir) {
  const std::string text = readText(dir / "summary.json");
  const std::size_t at = text.find("\"status\": \"");
  if (at == std::string::npos) return "";
  const std::size_t from = at + 11;
  return text.substr(from, text.find('"', from) - from);
}

// summary.json parses as JSON (which has no NaN or inf literal) and holds
// no null, which is what a JSON writer puts where a number was NaN or inf.
void expectNoNonFiniteInSummary(const fs::path& dir) {
  const std::string text = readText(dir / "summary.json");
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << "summary.json is not JSON:\n" << text;
  const auto walk = [&](const auto& self, const nlohmann::json& v, const std::string& key) -> void {
    EXPECT_FALSE(v.is_null()) << key << " is null in summary.json";
    if (v.is_number_float()) {
      EXPECT_TRUE(std::isfinite(v.get<double>())) << key;
    }
    if (v.is_structured())
      for (const auto& [k, child] : v.items()) self(self, child, key + "." + k);
  };
  walk(walk, j, "");
}

// ---- class: bodies thrown out of the scene -------------------------------

TEST_F(RunFaults, StopsAsDivergedWhenALightBodyIsThrownFasterThanTheSceneAllows) {
  // A body of 1 kg/m³ under water, coupled weakly and with no least
  // inertia (simulation.added_mass 0): the explicit coupling throws it at
  // ~100 m/s; a fall across this scene's domain gives ~13 m/s. It ended
  // 95 m up with exit 0.
  const Outcome o = run({"run", "pool.json", "--out", "o", "--quiet", "--set", "bodies.0.density=1",
                         "--set", "bodies.0.position=[0.2,0.15,0.1]", "--set",
                         "simulation.coupling=weak", "--set", "simulation.added_mass=0"});
  ASSERT_EQ(o.code, 3) << o.err;
  EXPECT_EQ(o.err.rfind("error: pool.json: diverged at t = ", 0), 0u) << o.err;
  EXPECT_NE(o.err.find("(step "), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("body \"brick\" (bodies[0]) moves at "), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("faster than a body of this scene can"), std::string::npos) << o.err;
  const auto fluid = expectWholeFiniteRows(m_dir / "o" / "fluid.csv", kFluidFields);
  const auto bodies = expectWholeFiniteRows(m_dir / "o" / "bodies.csv", kBodiesFields);
  EXPECT_EQ(fluid.size(), bodies.size());
  EXPECT_EQ(summaryStatus(m_dir / "o"), "diverged");
  expectNoNonFiniteInSummary(m_dir / "o");
}

TEST_F(RunFaults, StopsAsDivergedWhenABodyLeavesTheScenesDomain) {
  // Launched at 60 m/s (the bound allows that and more: it counts initial
  // speeds), it rises 180 m; the domain ends 4 m above the pool.
  const Outcome o = run(
      {"run", "pool.json", "--out", "o", "--quiet", "--set", "bodies.0.linear_velocity=[0,60,0]"});
  ASSERT_EQ(o.code, 3) << o.err;
  EXPECT_NE(o.err.find("body \"brick\" (bodies[0]) left the scene's domain"), std::string::npos)
      << o.err;
  EXPECT_NE(o.err.find("0.4 m across, with 10 times that on every side"), std::string::npos)
      << o.err;
  const auto bodies = expectWholeFiniteRows(m_dir / "o" / "bodies.csv", kBodiesFields);
  ASSERT_FALSE(bodies.empty());
  EXPECT_EQ(bodies.front()[0], "0");
  expectWholeFiniteRows(m_dir / "o" / "fluid.csv", kFluidFields);
  EXPECT_EQ(summaryStatus(m_dir / "o"), "diverged");
}

TEST_F(RunFaults, LetsABodyThatStaysInItsSceneRunToTheEnd) {
  // The pool's brick floats: no watch may fire (a bound that is too tight would).
  const Outcome o =
      run({"run", "pool.json", "--out", "o", "--quiet", "--set", "simulation.duration=0.4"});
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(expectWholeFiniteRows(m_dir / "o" / "bodies.csv", kBodiesFields).size(), 11u);
  EXPECT_EQ(summaryStatus(m_dir / "o"), "ok");
}

TEST_F(RunFaults, NeverWritesNaNForAnAngleThatOverflowsFloat) {
  // 1e308 degrees is finite in double and infinite in float: every row was
  // -nan under exit 0. The reader may refuse it (exit 2, nothing written)
  // or the watch catch it (exit 3); no output may hold NaN either way.
  const Outcome o = run(
      {"run", "pool.json", "--out", "o", "--quiet", "--set", "bodies.0.rotation.angle_deg=1e308"});
  ASSERT_TRUE(o.code == 2 || o.code == 3) << o.code << "\n" << o.err;
  if (o.code == 3) {
    EXPECT_NE(o.err.find("diverged at t = 0 s (step 0): body \"brick\""), std::string::npos)
        << o.err;
    expectWholeFiniteRows(m_dir / "o" / "bodies.csv", kBodiesFields);
    expectWholeFiniteRows(m_dir / "o" / "fluid.csv", kFluidFields);
    EXPECT_EQ(summaryStatus(m_dir / "o"), "diverged");
    expectNoNonFiniteInSummary(m_dir / "o");
  } else {
    EXPECT_FALSE(fs::exists(m_dir / "o"));
  }
}

// ---- class: a full disk --------------------------------------------------

// A file-size limit below what the run writes: 8 KiB holds about 20 rows of bodies.csv.
constexpr rlim_t kSmallFileLimit = 8 * 1024;

TEST_F(RunFaults, CutsACsvBackToItsLastWholeRowWhenTheDiskIsFull) {
  ChildSetup setup;
  setup.fileSizeLimit = kSmallFileLimit;
  const Outcome o = run({"run", "pool.json", "--out", "o", "--quiet"}, setup);
  ASSERT_EQ(o.code, 1) << o.err;
  EXPECT_EQ(o.err.rfind("error: cannot write ", 0), 0u) << o.err;
  EXPECT_NE(o.err.find("bodies.csv"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("the file ends at its last whole row"), std::string::npos) << o.err;
  const auto fluid = expectWholeFiniteRows(m_dir / "o" / "fluid.csv", kFluidFields);
  const auto bodies = expectWholeFiniteRows(m_dir / "o" / "bodies.csv", kBodiesFields);
  EXPECT_GT(bodies.size(), 1u);
  EXPECT_EQ(fluid.size(), bodies.size()) << "both files end at the same frame";
  EXPECT_FALSE(fs::exists(m_dir / "o" / "summary.json"));
}

TEST_F(RunFaults, LeavesNoTruncatedFrameWhenTheDiskIsFull) {
  ChildSetup setup;
  setup.fileSizeLimit = kSmallFileLimit;  // a 640x480 preview is larger
  const Outcome o = run({"run", "pool.json", "--out", "o", "--quiet", "--png"}, setup);
  ASSERT_EQ(o.code, 1) << o.err;
  EXPECT_EQ(o.err.rfind("error: cannot write ", 0), 0u) << o.err;
  for (const auto& e : fs::directory_iterator(m_dir / "o" / "frames")) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find(".tmp"), std::string::npos) << name << " left behind";
    const std::string text = readText(e.path());
    // A whole PNG ends with its IEND chunk (ISO/IEC 15948 §11.2.5).
    ASSERT_GE(text.size(), 12u) << name;
    EXPECT_EQ(text.substr(text.size() - 8, 4), "IEND") << name << " is truncated";
  }
  expectWholeFiniteRows(m_dir / "o" / "fluid.csv", kFluidFields);
}

// ---- class: two runs into one folder -------------------------------------

TEST_F(RunFaults, RefusesASecondRunIntoAFolderInUseAndLeavesTheFirstsFilesAlone) {
  const pid_t first = start(
      {"run", "pool.json", "--out", "o", "--quiet", "--set", "simulation.duration=60"}, "first");
  ASSERT_TRUE(waitForLines(m_dir / "o" / "bodies.csv", 3)) << "the first run did not start";
  const std::string fluidBefore = readText(m_dir / "o" / "fluid.csv");
  const Outcome second = run(
      {"run", "pool.json", "--out", "o", "--quiet", "--vtk", "--set", "simulation.output_fps=50"});
  EXPECT_EQ(second.code, 1) << second.err;
  EXPECT_EQ(second.err.rfind("error: the output folder o is in use by another run", 0), 0u)
      << second.err;
  EXPECT_FALSE(fs::exists(m_dir / "o" / "frames")) << "the refused run touched the folder";
  // The first run's file only grew, by its own rows.
  const std::string fluidAfter = readText(m_dir / "o" / "fluid.csv");
  EXPECT_EQ(fluidAfter.substr(0, fluidBefore.size()), fluidBefore);
  ::kill(first, SIGTERM);
  const Outcome firstEnd = finish(first, "first");
  EXPECT_EQ(firstEnd.code, 143) << firstEnd.err;
  const auto fluid = expectWholeFiniteRows(m_dir / "o" / "fluid.csv", kFluidFields);
  const auto bodies = expectWholeFiniteRows(m_dir / "o" / "bodies.csv", kBodiesFields);
  EXPECT_EQ(fluid.size(), bodies.size());
  // Rows at the first run's 25 frames/s only: k / 25 s.
  for (std::size_t k = 0; k < fluid.size(); ++k)
    EXPECT_NEAR(std::stod(fluid[k][0]), double(k) / 25, 1e-9) << "row " << k;
}

// ---- class: SIGINT and SIGTERM -------------------------------------------

TEST_F(RunFaults, EndsWithASummaryAndTheShellsCodeOnSigintAndSigterm) {
  for (const int sig : {SIGINT, SIGTERM}) {
    // Appended rather than "o" + to_string(sig): GCC 12 at -O3 reports a
    // false -Wrestrict in the inlined operator+ (its bug 105329).
    std::string out = "o";
    out += std::to_string(sig);
    const pid_t pid = start(
        {"run", "pool.json", "--out", out, "--quiet", "--set", "simulation.duration=60"}, out);
    ASSERT_TRUE(waitForLines(m_dir / out / "bodies.csv", 3)) << "the run did not start";
    const auto sent = Clock::now();
    ::kill(pid, sig);
    const Outcome o = finish(pid, out, sent);
    EXPECT_EQ(o.code, 128 + sig) << "signal " << sig << ": " << o.err;
    EXPECT_LT(o.seconds, std::chrono::duration<double>(kSignalExitBound).count());
    EXPECT_NE(o.err.find("error: pool.json: interrupted at t = "), std::string::npos) << o.err;
    EXPECT_NE(o.err.find(sig == SIGINT ? "by SIGINT" : "by SIGTERM"), std::string::npos) << o.err;
    EXPECT_EQ(summaryStatus(m_dir / out), "interrupted");
    expectNoNonFiniteInSummary(m_dir / out);
    const auto fluid = expectWholeFiniteRows(m_dir / out / "fluid.csv", kFluidFields);
    const auto bodies = expectWholeFiniteRows(m_dir / out / "bodies.csv", kBodiesFields);
    EXPECT_EQ(fluid.size(), bodies.size());
  }
}

TEST_F(RunFaults, EndsAtOnceOnASecondSignalWithTheFilesWhole) {
  const pid_t pid = start(
      {"run", "pool.json", "--out", "o", "--quiet", "--set", "simulation.duration=60"}, "run");
  ASSERT_TRUE(waitForLines(m_dir / "o" / "bodies.csv", 3)) << "the run did not start";
  // Both signals pending while it is stopped, so that the second one
  // arrives before the first has ended the run.
  ::kill(pid, SIGSTOP);
  ::kill(pid, SIGINT);
  ::kill(pid, SIGTERM);
  ::kill(pid, SIGCONT);
  const Outcome o = finish(pid, "run");
  EXPECT_TRUE(o.signal == SIGINT || o.signal == SIGTERM)
      << "exit " << o.code << ", signal " << o.signal;
  expectWholeFiniteRows(m_dir / "o" / "fluid.csv", kFluidFields);
  expectWholeFiniteRows(m_dir / "o" / "bodies.csv", kBodiesFields);
}

// ---- class: stale frames -------------------------------------------------

std::set<std::string> filesIn(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

TEST_F(RunFaults, RemovesTheFramesAnEarlierRunLeftAndOnlyThose) {
  ASSERT_EQ(run({"run", "pool.json", "--out", "o", "--quiet", "--vtk", "--png", "--ply", "--set",
                 "simulation.duration=0.2"})
                .code,
            0);
  write("o/frames/notes.txt", "the user's own\n");
  write("o/frames/frame_00099.png.tmp", "left by a run that was killed");
  // A shorter rerun: frames 0..2 at 25 frames/s.
  const Outcome o = run({"run", "pool.json", "--out", "o", "--quiet", "--vtk", "--png", "--ply",
                         "--set", "simulation.duration=0.08"});
  ASSERT_EQ(o.code, 0) << o.err;
  std::set<std::string> expected = {"notes.txt", "fluid.pvd", "bodies.pvd", "boundary.vtu"};
  for (const char* k : {"0", "1", "2"})
    for (const auto& [stem, extension] :
         {std::pair{"fluid", "vtu"}, {"bodies", "vtu"}, {"frame", "png"}, {"fluid", "ply"}})
      expected.insert(std::string(stem) + "_0000" + k + "." + extension);
  EXPECT_EQ(filesIn(m_dir / "o" / "frames"), expected);
  const std::string pvd = readText(m_dir / "o" / "frames" / "fluid.pvd");
  std::size_t listed = 0;
  for (std::size_t at = pvd.find("<DataSet"); at != std::string::npos;
       at = pvd.find("<DataSet", at + 1))
    ++listed;
  EXPECT_EQ(listed, 3u);
  // A run without --vtk leaves the VTK frames: they are not its kind.
  ASSERT_EQ(run({"run", "pool.json", "--out", "o", "--quiet", "--png", "--set",
                 "simulation.duration=0.04"})
                .code,
            0);
  const std::set<std::string> after = filesIn(m_dir / "o" / "frames");
  EXPECT_TRUE(after.count("fluid_00002.vtu") && after.count("fluid.pvd") &&
              after.count("notes.txt"));
  EXPECT_TRUE(after.count("frame_00001.png") && !after.count("frame_00002.png"));
}

}  // namespace
