// `flotsam sweep` end to end on a tiny scene (2 radii × 2 solvers, a few
// hundred particles, 0.05 s): the same sweep.csv, timing columns aside,
// whether the runs go locally, through GNU parallel or as a Slurm array on a
// single-node cluster the test starts; a sweep stopped midway resumes with
// only the missing runs; a bad --vary is exit 2 with --set's lines.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#ifndef FLOTSAM_EXE
#error "FLOTSAM_EXE must name the flotsam binary"
#endif
#ifndef FLOTSAM_SLURM_SCRIPT
#error "FLOTSAM_SLURM_SCRIPT must name single_node_slurm.sh"
#endif

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The tiny sweep takes about a second; past this it is hung.
constexpr auto kSweepTimeout = std::chrono::seconds(120);
// sbatch --wait polls the controller every few seconds (10 s for this sweep).
constexpr int kSlurmTimeoutSeconds = 120;
// Columns that measure this machine's load, not the runs' results.
const std::set<std::string> kTimingColumns = {"wall_s_per_sim_s", "wall_seconds", "peak_rss_mb"};

// 288 fluid particles at r = 0.015, 105 at 0.02; a floating box.
constexpr const char* kTinyScene = R"({
  "name": "tiny",
  "simulation": { "particle_radius": 0.02, "duration": 0.05, "output_fps": 100 },
  "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.3, 0.15, 0.2] } ] },
  "container": { "min": [0, 0, 0], "max": [0.3, 0.3, 0.2] },
  "bodies": [ { "name": "box", "shape": { "type": "box", "half_extents": [0.04, 0.03, 0.04] },
                "density": 500, "position": [0.15, 0.16, 0.1] } ]
})";

const std::vector<std::string> kVary = {"--vary",    "simulation.particle_radius=0.015,0.02",
                                        "--vary",    "simulation.solver=dfsph,wcsph",
                                        "--threads", "1"};

std::string readText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// CSV cells, a quoted cell (a JSON array's commas) kept whole, quotes and all.
std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells(1);
  bool quoted = false;
  for (char c : line) {
    if (c == '"') quoted = !quoted;
    if (c == ',' && !quoted)
      cells.emplace_back();
    else
      cells.back() += c;
  }
  return cells;
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);)
    if (!line.empty()) out.push_back(line);
  return out;
}

// sweep.csv without its timing columns, as rows of cells (header first).
std::vector<std::vector<std::string>> resultsOf(const fs::path& csv) {
  const std::vector<std::string> rows = lines(readText(csv));
  std::vector<std::vector<std::string>> out;
  if (rows.empty()) return out;
  const std::vector<std::string> header = split(rows[0]);
  for (const std::string& row : rows) {
    const std::vector<std::string> cells = split(row);
    std::vector<std::string> kept;
    for (std::size_t i = 0; i < cells.size(); ++i)
      if (i >= header.size() || !kTimingColumns.contains(header[i])) kept.push_back(cells[i]);
    out.push_back(kept);
  }
  return out;
}

std::string column(const std::vector<std::vector<std::string>>& table, std::size_t row,
                   const std::string& name) {
  const auto& header = table.at(0);
  const auto it = std::find(header.begin(), header.end(), name);
  if (it == header.end() || row >= table.size()) return "";
  const std::size_t i = std::size_t(it - header.begin());
  return i < table[row].size() ? table[row][i] : "";
}

bool onPath(const std::string& program) {
  return std::system(("command -v " + program + " > /dev/null 2>&1").c_str()) == 0;
}

struct Outcome {
  int code = -1;
  std::string err;
};

class Sweep : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    m_dir = fs::temp_directory_path() /
            (std::string("flotsam_test_sweep_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(m_dir);
    fs::create_directories(m_dir);
    std::ofstream(m_dir / "tiny.json") << kTinyScene;
  }
  void TearDown() override { fs::remove_all(m_dir); }

  // Starts flotsam with `args` in the test's folder, stderr into `tag`.err.
  pid_t start(const std::vector<std::string>& args, const std::string& tag) const {
    const std::string out = (m_dir / (tag + ".out")).string();
    const std::string err = (m_dir / (tag + ".err")).string();
    const pid_t pid = ::fork();
    if (pid != 0) return pid;
    if (::chdir(m_dir.c_str()) != 0) ::_exit(126);
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (o < 0 || e < 0 || ::dup2(o, 1) < 0 || ::dup2(e, 2) < 0) ::_exit(126);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(FLOTSAM_EXE));
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(FLOTSAM_EXE, argv.data());
    ::_exit(127);
  }

  Outcome finish(pid_t pid, const std::string& tag) const {
    Outcome o;
    int status = 0;
    const auto deadline = Clock::now() + kSweepTimeout;
    while (::waitpid(pid, &status, WNOHANG) == 0) {
      if (Clock::now() > deadline) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        ADD_FAILURE() << "flotsam did not end within the timeout";
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    if (WIFEXITED(status)) o.code = WEXITSTATUS(status);
    o.err = readText(m_dir / (tag + ".err"));
    return o;
  }

  Outcome flotsam(const std::vector<std::string>& args, const std::string& tag = "flotsam") const {
    return finish(start(args, tag), tag);
  }

  std::vector<std::string> sweepArgs(const std::string& out) const {
    std::vector<std::string> a = {"sweep", "tiny.json", "--out", out};
    a.insert(a.end(), kVary.begin(), kVary.end());
    return a;
  }

  // The sweep run here, two at a time: the table the others must match.
  std::vector<std::vector<std::string>> localResults() const {
    std::vector<std::string> args = sweepArgs("local");
    args.insert(args.end(), {"--jobs", "2", "--quiet"});
    const Outcome o = flotsam(args, "local");
    EXPECT_EQ(o.code, 0) << o.err;
    const auto table = resultsOf(m_dir / "local" / "sweep.csv");
    // A table worth comparing: four finished runs, and the coarse ones
    // measurably away from their references.
    EXPECT_EQ(table.size(), 5u);
    for (std::size_t r = 1; r < table.size(); ++r) EXPECT_EQ(column(table, r, "status"), "ok");
    EXPECT_GT(std::strtod(column(table, 3, "pos_max_m").c_str(), nullptr), 0);
    if (onPath("gnuplot")) {
      EXPECT_TRUE(fs::exists(m_dir / "local" / "sweep.png"));
    }
    return table;
  }

  // Writes the job files for a sweep into `out` without running it.
  void emit(const std::string& out, const std::string& option, const std::string& file) const {
    std::vector<std::string> args = sweepArgs(out);
    args.insert(args.end(), {option, file, "--quiet"});
    const Outcome o = flotsam(args, "emit");
    ASSERT_EQ(o.code, 0) << o.err;
  }

  int shell(const std::string& command) const {
    const int status = std::system(("cd '" + m_dir.string() + "' && " + command).c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  fs::path m_dir;
};

TEST_F(Sweep, GivesTheSameTableThroughGnuParallelAsLocally) {
  if (!onPath("parallel")) GTEST_SKIP() << "GNU parallel not installed (apt-get install parallel)";
  const auto local = localResults();
  emit("par", "--emit-jobs", "jobs.txt");
  EXPECT_EQ(lines(readText(m_dir / "jobs.txt")).size(), 4u);
  ASSERT_EQ(shell("parallel --will-cite -j 2 < jobs.txt > parallel.log 2>&1"), 0)
      << readText(m_dir / "parallel.log");
  ASSERT_EQ(flotsam({"sweep", "--collect", "par", "--quiet"}).code, 0);
  EXPECT_EQ(resultsOf(m_dir / "par" / "sweep.csv"), local);
}

// Starts a single-node Slurm cluster in a folder and stops it when it ends.
class SlurmCluster {
 public:
  explicit SlurmCluster(const fs::path& dir) : m_dir(dir) {
    fs::create_directories(dir);
    const std::string conf = (dir / "conf.txt").string();
    const std::string cmd = std::string(FLOTSAM_SLURM_SCRIPT) + " start '" + dir.string() +
                            "' > '" + conf + "' 2> '" + (dir / "start.err").string() + "'";
    m_up = std::system(cmd.c_str()) == 0;
    if (m_up) m_conf = lines(readText(conf)).at(0);
  }
  ~SlurmCluster() {
    const std::string cmd = std::string(FLOTSAM_SLURM_SCRIPT) + " stop '" + m_dir.string() + "'";
    if (std::system(cmd.c_str()) != 0) ADD_FAILURE() << "could not stop the Slurm daemons";
  }
  SlurmCluster(const SlurmCluster&) = delete;
  SlurmCluster& operator=(const SlurmCluster&) = delete;
  [[nodiscard]] bool up() const { return m_up; }
  [[nodiscard]] const std::string& conf() const { return m_conf; }

 private:
  fs::path m_dir;
  bool m_up = false;
  std::string m_conf;
};

TEST_F(Sweep, GivesTheSameTableAsASlurmArrayAsLocally) {
  if (::geteuid() != 0) GTEST_SKIP() << "a Slurm cluster of its own needs root";
  for (const char* program : {"munged", "slurmctld", "slurmd", "sbatch", "sinfo"})
    if (!onPath(program))
      GTEST_SKIP() << program << " not installed (apt-get install slurm-wlm munge)";
  const auto local = localResults();
  emit("slurm", "--emit-slurm", "sweep.sbatch");
  const std::string script = readText(m_dir / "sweep.sbatch");
  EXPECT_NE(script.find("#SBATCH --array=0-3\n"), std::string::npos) << script;
  SlurmCluster cluster(m_dir / "cluster");
  ASSERT_TRUE(cluster.up()) << readText(m_dir / "cluster" / "start.err");
  ASSERT_EQ(
      shell("SLURM_CONF='" + cluster.conf() + "' timeout " + std::to_string(kSlurmTimeoutSeconds) +
            " sbatch --wait sweep.sbatch > sbatch.log 2>&1"),
      0)
      << readText(m_dir / "sbatch.log");
  ASSERT_EQ(flotsam({"sweep", "--collect", "slurm", "--quiet"}).code, 0);
  EXPECT_EQ(resultsOf(m_dir / "slurm" / "sweep.csv"), local);
}

TEST_F(Sweep, RunsOnlyTheMissingConfigurationsWhenResumedAfterBeingStopped) {
  // The second run simulates 40 times longer than the first (about half a
  // second), so the stop lands in it with room to spare on a loaded machine.
  const std::vector<std::string> args = {"sweep",     "tiny.json",
                                         "--out",     "resumed",
                                         "--vary",    "simulation.solver=dfsph,wcsph",
                                         "--vary",    "simulation.duration=0.05,2",
                                         "--threads", "1",
                                         "--jobs",    "1"};
  const pid_t pid = start(args, "first");
  // Stop it as soon as one run has finished: the next is under way.
  const auto finishedNow = [&] {
    std::map<fs::path, std::string> done;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(m_dir / "resumed", ec))
      if (e.is_directory() &&
          readText(e.path() / "summary.json").find("\"status\": \"ok\"") != std::string::npos)
        done[e.path()] = readText(e.path() / "summary.json");
    return done;
  };
  const auto deadline = Clock::now() + kSweepTimeout;
  while (finishedNow().empty() && Clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ::kill(pid, SIGTERM);
  const Outcome stopped = finish(pid, "first");
  EXPECT_EQ(stopped.code, 143) << stopped.err;
  const auto before = finishedNow();
  ASSERT_GE(before.size(), 1u);
  ASSERT_LT(before.size(), 4u) << "the sweep ended before it was stopped";

  const Outcome resumed = flotsam(args, "second");
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  const std::string ran = std::to_string(4 - before.size()) + " run, " +
                          std::to_string(before.size()) + " finished earlier and skipped";
  EXPECT_NE(resumed.err.find(ran), std::string::npos) << resumed.err;
  // The runs that had finished were not run again: their summaries (wall
  // time included) are as they were.
  for (const auto& [dir, summary] : before)
    EXPECT_EQ(readText(dir / "summary.json"), summary) << dir;
  EXPECT_EQ(finishedNow().size(), 4u);
}

TEST_F(Sweep, RefusesABadVaryWithExitTwoAndTheLinesSetGivesBeforeRunningAny) {
  const Outcome bad =
      flotsam({"sweep", "tiny.json", "--out", "bad", "--vary", "simulation.particle_radius=0.02,-1",
               "--vary", "simulation.solvr=dfsph,wcsph"});
  EXPECT_EQ(bad.code, 2);
  const Outcome check = flotsam({"check", "tiny.json", "--set", "simulation.particle_radius=-1",
                                 "--set", "simulation.solvr=dfsph"});
  EXPECT_EQ(check.code, 2);
  const auto badLines = lines(bad.err), checkLines = lines(check.err);
  EXPECT_EQ(std::set<std::string>(badLines.begin(), badLines.end()),
            std::set<std::string>(checkLines.begin(), checkLines.end()))
      << bad.err;
  EXPECT_EQ(badLines.size(), 2u) << "each problem once, though it is in several configurations";
  EXPECT_NE(bad.err.find("simulation.particle_radius"), std::string::npos);
  EXPECT_NE(bad.err.find("simulation.solvr"), std::string::npos);
  EXPECT_FALSE(fs::exists(m_dir / "bad")) << "nothing is written for bad input";

  for (const auto& [vary, key] : std::vector<std::pair<std::string, std::string>>{
           {"simulation.particle_radius=", "simulation.particle_radius"},
           {"bodies.3.density=800", "bodies.3.density"},
           {"simulation.kernel=cubic,quintic", "simulation.kernel"}}) {
    const Outcome o = flotsam({"sweep", "tiny.json", "--out", "bad", "--vary", vary});
    EXPECT_EQ(o.code, 2) << vary;
    EXPECT_NE(o.err.find(key), std::string::npos) << o.err;
    EXPECT_EQ(o.err.find("error: "), 0u) << o.err;
    EXPECT_FALSE(fs::exists(m_dir / "bad"));
  }
}

// A known answer or curve that cannot be scored is refused when the sweep
// is made, before any runs: a window backwards, a column no output has, a
// curve file that is not there or not time,value rows.
TEST_F(Sweep, RefusesABadKnownAnswerOrCurveBeforeRunningAny) {
  std::ofstream(m_dir / "words.csv") << "time,max_x\n0.01,one\n";
  std::ofstream(m_dir / "good.csv") << "time,x\n0.01,0.1\n";
  for (const auto& [flag, value, says] :
       std::vector<std::tuple<std::string, std::string, std::string>>{
           {"--expect", "fluid.max_x@0.2:0.1=1", "T0 <= T1"},
           {"--expect", "fluid.depth@0:1=1", "not a column of fluid.csv"},
           {"--expect-curve", "fluid.max_x=missing.csv", "cannot read"},
           {"--expect-curve", "fluid.max_x=words.csv", "line 2"},
           {"--expect-curve", "raft.x=good.csv", "no body named \"raft\""}}) {
    const Outcome o = flotsam({"sweep", "tiny.json", "--out", "bad", "--vary",
                               "simulation.particle_radius=0.02", flag, value});
    EXPECT_EQ(o.code, 2) << value;
    EXPECT_EQ(o.err.find("error: " + flag + " " + value.substr(0, value.find('=') + 1)), 0u)
        << o.err;
    EXPECT_NE(o.err.find(says), std::string::npos) << o.err;
    EXPECT_FALSE(fs::exists(m_dir / "bad")) << value;
  }
}

}  // namespace

namespace {

TEST_F(Sweep, CountsADivergedRunAsAFinishedResultAndItsRowSaysSo) {
  // A 1 kg/m³ box under water, coupled weakly with no least inertia, is
  // thrown out of the scene (as in RunFaults): exit 3 for `flotsam run`, a
  // row for the sweep.
  const std::vector<std::string> vary = {"--vary",    "bodies.0.density=500,1",
                                         "--vary",    "bodies.0.position=[0.15,0.08,0.1]",
                                         "--vary",    "simulation.coupling=weak",
                                         "--vary",    "simulation.added_mass=0",
                                         "--threads", "1",
                                         "--quiet"};
  std::vector<std::string> local = {"sweep", "tiny.json", "--out", "local"};
  local.insert(local.end(), vary.begin(), vary.end());
  const Outcome o = flotsam(local, "local");
  EXPECT_EQ(o.code, 0) << o.err;
  const auto table = resultsOf(m_dir / "local" / "sweep.csv");
  ASSERT_EQ(table.size(), 3u);
  EXPECT_EQ(column(table, 1, "status"), "ok");
  EXPECT_EQ(column(table, 2, "status"), "diverged");
  EXPECT_EQ(column(table, 2, "bodies.0.position"), "\"[0.15,0.08,0.1]\"");
  // The emitted job for it ends 0 too: parallel and Slurm see a finished job.
  std::vector<std::string> emitted = {"sweep", "tiny.json",   "--out",
                                      "jobs",  "--emit-jobs", "j.txt"};
  emitted.insert(emitted.end(), vary.begin(), vary.end());
  ASSERT_EQ(flotsam(emitted, "emit").code, 0);
  EXPECT_EQ(flotsam({"sweep", "--run-one", "jobs", "1", "--quiet"}, "one").code, 0);
  EXPECT_NE(
      readText(m_dir / "jobs" /
               "001_density-1_position-_0.15_0.08_0.1__coupling-weak_added_mass-0" / "summary.json")
          .find("\"diverged\""),
      std::string::npos);
}

TEST_F(Sweep, RunsFifteenVariedKeysInFoldersOfBoundedNames) {
  // 15 ordinary keys made 264-character folder names: every run failed
  // "File name too long" after sweep.json was written.
  const std::vector<std::string> keys = {"simulation.particle_radius=0.0200000000",
                                         "simulation.kernel=cubic",
                                         "simulation.solver=dfsph",
                                         "simulation.cfl=0.4",
                                         "simulation.dt_max=0.00500000",
                                         "simulation.max_iterations=100",
                                         "simulation.max_density_error=0.00100000",
                                         "simulation.output_fps=100",
                                         "simulation.gravity=[0,-9.81,0]",
                                         "simulation.coupling=strong",
                                         "fluid.rest_density=1000",
                                         "fluid.viscosity=0.0100000",
                                         "fluid.surface_tension=0",
                                         "bodies.0.density=500,510",
                                         "bodies.0.friction=0.5"};
  std::vector<std::string> args = {"sweep",     "tiny.json", "--out",  "many",
                                   "--threads", "1",         "--quiet"};
  for (const std::string& k : keys) args.insert(args.end(), {"--vary", k});
  const Outcome o = flotsam(args);
  ASSERT_EQ(o.code, 0) << o.err;
  std::size_t runs = 0;
  for (const auto& entry : fs::directory_iterator(m_dir / "many")) {
    if (!entry.is_directory()) continue;
    ++runs;
    EXPECT_LE(entry.path().filename().string().size(), 120u) << entry.path();
    EXPECT_NE(readText(entry.path() / "summary.json").find("\"status\": \"ok\""), std::string::npos)
        << entry.path();
  }
  EXPECT_EQ(runs, 2u);
}

TEST_F(Sweep, AppliesSetToEveryRunAndRefusesItOnAVariedKey) {
  // sweep refused --set: a user had to fake a one-value --vary.
  const Outcome o = flotsam({"sweep", "tiny.json", "--out", "set", "--threads", "1", "--set",
                             "simulation.duration=0.02", "--vary",
                             "simulation.particle_radius=0.015,0.02", "--quiet"});
  ASSERT_EQ(o.code, 0) << o.err;
  std::size_t runs = 0;
  for (const auto& entry : fs::directory_iterator(m_dir / "set")) {
    if (!entry.is_directory()) continue;
    ++runs;
    const std::string summary = readText(entry.path() / "summary.json");
    // The --set duration, not the scene's 0.05 s (in float: 0.0199999998).
    const std::size_t at = summary.find("\"simulated_seconds\": ");
    ASSERT_NE(at, std::string::npos) << summary;
    EXPECT_NEAR(std::strtod(summary.c_str() + at + 21, nullptr), 0.02, 1e-6) << summary;
  }
  EXPECT_EQ(runs, 2u);
  EXPECT_NE(readText(m_dir / "set" / "sweep.json").find("\"simulation.duration=0.02\""),
            std::string::npos);

  const Outcome both = flotsam({"sweep", "tiny.json", "--out", "both", "--set",
                                "simulation.cfl=0.3", "--vary", "simulation.cfl=0.2,0.4"});
  EXPECT_EQ(both.code, 2);
  EXPECT_EQ(both.err,
            "error: sweep: --set simulation.cfl=0.3: simulation.cfl is also varied (--vary)\n");
  EXPECT_FALSE(fs::exists(m_dir / "both"));
}

TEST_F(Sweep, CutsALongArgumentInItsErrorLine) {
  // A 100 KB --vary, option or --expect was echoed whole in one line.
  const std::string huge(100'000, 'v');
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"sweep", "tiny.json", "--out", "o", "--vary", huge},
        std::vector<std::string>{"sweep", "tiny.json", "--out", "o", "--" + huge},
        std::vector<std::string>{"sweep", "tiny.json", "--out", "o", "--vary", "simulation.cfl=0.2",
                                 "--expect", huge + "=1"}}) {
    const Outcome o = flotsam(args);
    EXPECT_EQ(o.code, 2);
    EXPECT_EQ(o.err.rfind("error: ", 0), 0u) << o.err.substr(0, 300);
    EXPECT_LT(o.err.size(), 600u) << o.err.substr(0, 300);
    EXPECT_NE(o.err.find("vvvv..."), std::string::npos) << o.err.substr(0, 300);
  }
}

TEST_F(Sweep, EmitsJobsThatAskNothingOfTheMachineThatWroteThem) {
  // Without --threads the Slurm script asked for the writing machine's CPU
  // count; its --output path was unquoted (a space or '%' broke it); the job
  // file always suggested parallel -j 4.
  const std::string out = "out 50%";
  std::vector<std::string> args = {
      "sweep",        "tiny.json", "--out",  out, "--vary", "simulation.particle_radius=0.015,0.02",
      "--emit-slurm", "s.sbatch",  "--quiet"};
  ASSERT_EQ(flotsam(args).code, 0);
  const std::string script = readText(m_dir / "s.sbatch");
  EXPECT_NE(script.find("\n#SBATCH --cpus-per-task=1\n"), std::string::npos) << script;
  const std::string dir = fs::absolute(m_dir / out).lexically_normal().string();
  std::string doubled;
  for (char c : dir) doubled += c == '%' ? std::string("%%") : std::string(1, c);
  EXPECT_NE(script.find("\n#SBATCH --output=\"" + doubled + "/slurm-%A_%a.out\"\n"),
            std::string::npos)
      << script;
  EXPECT_NE(readText(m_dir / out / "sweep.json").find("\"threads\": 1,"), std::string::npos);

  const auto suggestion = [&](const std::vector<std::string>& extra) {
    std::vector<std::string> a = {"sweep",       "tiny.json",
                                  "--out",       "jobs",
                                  "--vary",      "simulation.particle_radius=0.015,0.02",
                                  "--emit-jobs", "jobs.txt"};
    a.insert(a.end(), extra.begin(), extra.end());
    fs::remove_all(m_dir / "jobs");
    EXPECT_EQ(flotsam(a).code, 0);
    const std::string text = readText(m_dir / "flotsam.out");
    const std::size_t from = text.find("e.g. "), to = text.find(" < ");
    return from == std::string::npos || to == std::string::npos
               ? text
               : text.substr(from + 5, to - from - 5);
  };
  EXPECT_EQ(suggestion({"--jobs", "3"}), "parallel -j 3");
  EXPECT_EQ(suggestion({}), "parallel");
  EXPECT_EQ(suggestion({"--threads", "2"}), "parallel -j $(( ($(nproc) + 1) / 2 ))");
}

}  // namespace
