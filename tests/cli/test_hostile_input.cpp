// Hostile but realistic input (issue 12, the reader's side): every scene
// below is refused with exit 2 and a line naming the file and the key, or
// read in near-linear time, and `check` and `run` agree on it. The inputs
// are generated here; small reproducers live in tests/fuzz/corpus/scene/.
#include "hostile_input.h"

#include <flotsam/cli/scene.h>
#include <flotsam/cli/world_builder.h>

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace {

using namespace hostile;
using flotsam::cli::parseSceneText;
using flotsam::cli::SceneResult;

// A small valid scene: 600 particles, a container; bodies are spliced in.
std::string sceneWith(const std::string& bodies, const std::string& simulationExtra = "",
                      const std::string& fluidExtra = "") {
  return R"({ "name": "hostile",
    "simulation": { "particle_radius": 0.025, "solver": "wcsph", "duration": 0.02, "output_fps": 50)" +
         simulationExtra + R"( },
    "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.5, 0.3, 0.5] } ])" +
         fluidExtra + R"( },
    "container": { "min": [0, 0, 0], "max": [0.5, 0.6, 0.5] },
    "bodies": [ )" +
         bodies + " ] }";
}

constexpr const char* kBrick =
    R"({ "name": "brick", "shape": { "type": "box", "half_extents": [0.05, 0.05, 0.05] }, "density": 500, "position": [0.25, 0.45, 0.25] })";

std::string joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

bool anyLineHas(const std::vector<std::string>& lines, const std::string& part) {
  for (const std::string& l : lines)
    if (l.find(part) != std::string::npos) return true;
  return false;
}

double secondsOf(const auto& f) {
  const auto start = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Reading or refusing any small scene, s: parsing a few MB of JSON takes
// ~0.2 s on the 2-core runner; ten times that, and the sanitizers' slowdown.
const double kReadBound = 2.0 * kSlowdown;
// Peak memory of refusing a small scene, MiB: the program alone takes ~15.
constexpr double kRefusalMiB = 200;

// --- class 1: nesting -------------------------------------------------------

TEST(HostileReader, RefusesNestingDeeperThanTheBoundWithTheKey) {
  const std::string deep =
      R"({ "simulation": { "x": )" + std::string(100000, '[') + std::string(100000, ']') + "} }";
  SceneResult r;
  const double t = secondsOf([&] { r = parseSceneText(deep, "deep.json"); });
  ASSERT_FALSE(r.ok());
  ASSERT_EQ(r.errors.size(), 1u) << joined(r.errors);
  EXPECT_EQ(r.errors[0].rfind(
                "error: deep.json: simulation.x: nested deeper than 64 arrays or objects", 0),
            0u)
      << r.errors[0];
  EXPECT_LT(t, kReadBound);
}

TEST(HostileReader, RefusesADeepSetValueWithItsKey) {
  const std::string value = "simulation.y=" + std::string(100000, '[') + std::string(100000, ']');
  const SceneResult r =
      parseSceneText(sceneWith(kBrick), "s.json", std::vector<std::string>{value});
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(anyLineHas(r.errors, "simulation.y: nested deeper than 64")) << joined(r.errors);
}

// --- NUL bytes ----------------------------------------------------------
// JSON's parser ends its input at a NUL byte: a valid scene followed by
// "\0garbage" ran as if the garbage were not there.
TEST(HostileReader, RefusesANulByteWithItsLineAndColumn) {
  const std::string scene = sceneWith(kBrick);
  const auto lines = std::count(scene.begin(), scene.end(), '\n') + 1;
  const std::size_t lastColumn = scene.size() - scene.rfind('\n');
  const std::vector<std::pair<std::string, std::string>> cases = {
      {scene + std::string("\0garbage", 8),
       "line " + std::to_string(lines) + ", column " + std::to_string(lastColumn)},
      {scene.substr(0, 7) + std::string(1, '\0') + scene.substr(7), "line 1, column 8"}};
  for (const auto& [text, where] : cases) {
    const SceneResult r = parseSceneText(text, "nul.json");
    ASSERT_FALSE(r.ok());
    ASSERT_EQ(r.errors.size(), 1u) << joined(r.errors);
    EXPECT_EQ(r.errors[0].rfind("error: nul.json: " + where + ": a NUL byte", 0), 0u)
        << r.errors[0];
  }
  EXPECT_TRUE(parseSceneText(scene, "ok.json").ok());
}

class HostileProgram : public HostileInput {};

TEST_F(HostileProgram, RefusesASceneFileWithANulByteFromCheckAndRun) {
  write("nul.json", sceneWith(kBrick) + std::string("\0garbage", 8));
  for (const bool run : {false, true}) {
    const Outcome o = run ? flotsam({"run", "nul.json", "--out", "o", "--quiet"})
                          : flotsam({"check", "nul.json"});
    EXPECT_EQ(o.code, 2) << o.err;
    EXPECT_NE(o.err.find("error: nul.json: line "), std::string::npos) << o.err;
    EXPECT_NE(o.err.find("a NUL byte"), std::string::npos) << o.err;
  }
}

TEST_F(HostileProgram, RefusesADeepSceneWithoutCrashingWhenSetAddsAKey) {
  // nlohmann copies a tree recursively: adding a key beside a deep value
  // overflowed the stack (exit 139, nothing on stderr).
  write("deep.json",
        R"({ "simulation": { "x": )" + std::string(100000, '[') + std::string(100000, ']') + "} }");
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"check", "deep.json", "--set", "simulation.y=1"},
        std::vector<std::string>{"run", "deep.json", "--out", "o", "--set", "simulation.y=1"}}) {
    const Outcome o = flotsam(args);
    EXPECT_EQ(o.code, 2) << o.err;
    EXPECT_EQ(
        o.err.rfind("error: deep.json: simulation.x: nested deeper than 64 arrays or objects", 0),
        0u)
        << o.err;
    EXPECT_LT(o.peakMiB, kRefusalMiB);
    EXPECT_LT(o.seconds, kReadBound);
  }
}

TEST(HostileReader, WritesEveryErrorOnOneLineWhenAKeyHoldsANewline) {
  // A key with a newline ("a\nb", or raw in text refused before parsing)
  // split its error over two lines (found by fuzz_scene).
  const SceneResult known = parseSceneText(
      R"({ "simulation": { "particle_radius": 0.02, "duration": 1, "a\nb": 1 } })", "k.json");
  ASSERT_FALSE(known.errors.empty());
  for (const std::string& e : known.errors) EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  const std::string deep = "{ \"x\ny\": " + std::string(100, '[') + std::string(100, ']') + " }";
  const SceneResult tooDeep = parseSceneText(deep, "d.json");
  ASSERT_FALSE(tooDeep.errors.empty());
  for (const std::string& e : tooDeep.errors) EXPECT_EQ(e.find('\n'), std::string::npos) << e;
}

TEST(HostileReader, ReadsTwoHundredThousandCommentKeysInLinearTime) {
  std::string text = sceneWith(kBrick);
  text.pop_back();  // the closing brace
  for (int i = 0; i < 200000; ++i) text += ", \"_comment" + std::to_string(i) + "\": \"x\"";
  text += "}";
  SceneResult r;
  const double t = secondsOf([&] { r = parseSceneText(text, "comments.json"); });
  EXPECT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_LT(t, kReadBound);  // was 59 s: the ordered tree's linear key search
}

TEST(HostileReader, RefusesAnObjectOfTooManyKeysOnce) {
  std::string members;
  for (int i = 0; i < 200000; ++i) members += ", \"k" + std::to_string(i) + "\": 0";
  SceneResult r;
  const double t = secondsOf([&] { r = parseSceneText(sceneWith(kBrick, members), "keys.json"); });
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(
      anyLineHas(r.errors, "error: keys.json: simulation: more than 1000 keys in one object"))
      << r.errors.front();
  EXPECT_LE(r.errors.size(), 1001u + 1u);  // the cap's line, and the unknown keys it kept
  EXPECT_LT(t, kReadBound);
}

TEST(HostileReader, FillsOneHundredThousandIdenticalBlocksOnce) {
  std::string blocks;
  for (int i = 0; i < 100000; ++i) blocks += R"(, { "min": [0, 0, 0], "max": [0.5, 0.3, 0.5] })";
  const std::string text = R"({ "simulation": { "particle_radius": 0.025, "duration": 0.02 },
    "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.5, 0.3, 0.5] })" +
                           blocks + R"( ] },
    "container": { "min": [0, 0, 0], "max": [0.5, 0.6, 0.5] } })";
  SceneResult r;
  std::optional<flotsam::cli::SceneWorldResult> built;
  const double t = secondsOf([&] {
    r = parseSceneText(text, "blocks.json");
    if (r.ok()) built.emplace(flotsam::cli::buildSceneWorld(*r.scene, 1));
  });
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  ASSERT_TRUE(built.has_value());
  ASSERT_TRUE(built->ok()) << built->error();
  EXPECT_EQ((*built)->world->particleCount(), 10u * 6u * 10u);  // one block's lattice
  // Was 26.5 s to check (quadratic overlap test); ~1 s now, half of it parsing 4 MB.
  EXPECT_LT(t, 5 * kReadBound);
}

// --- class 2: memory --------------------------------------------------------

TEST_F(HostileProgram, RefusesADamBreakOfBillionsOfParticlesBeforeAllocating) {
  write("tiny.json", sceneWith(""));
  const std::vector<std::string> set = {"--set",
                                        "simulation.particle_radius=0.00018"};  // 1.6e9 particles
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"check", "tiny.json"},
        std::vector<std::string>{"run", "tiny.json", "--out", "o"}}) {
    std::vector<std::string> all = args;
    all.insert(all.end(), set.begin(), set.end());
    const Outcome o = flotsam(all);
    const std::string command = args[0];
    EXPECT_EQ(o.code, 2) << command << "\n" << o.err;
    EXPECT_NE(
        o.err.find(
            "error: tiny.json: fluid.blocks: the blocks would need 1.6e+09 fluid particles (≈ 9"),
        std::string::npos)
        << o.err;
    EXPECT_LT(o.peakMiB, kRefusalMiB);
    EXPECT_LT(o.seconds, kReadBound);
    EXPECT_FALSE(fs::exists(m_dir / "o"));
  }
}

TEST_F(HostileProgram, RefusesABodyOfFortyKilometresWithItsSampleEstimate) {
  write(
      "big.json",
      sceneWith(
          R"({ "name": "huge", "shape": { "type": "box", "half_extents": [40000, 40000, 40000] }, "density": 500, "position": [0.25, 0.5, 0.25] })"));
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"check", "big.json"},
        std::vector<std::string>{"run", "big.json", "--out", "o"}}) {
    const Outcome o = flotsam(args);
    EXPECT_EQ(o.code, 2) << o.err;
    EXPECT_NE(
        o.err.find("error: big.json: bodies[0].shape.half_extents: the body would need 3.1e+13 "
                   "boundary samples (≈ "),
        std::string::npos)
        << o.err;
    EXPECT_LT(o.peakMiB, kRefusalMiB);
  }
}

TEST_F(HostileProgram, LowersThreadsBeyondTheMachineWithAWarning) {
  write("s.json", sceneWith(kBrick));
  const unsigned hardware = std::thread::hardware_concurrency();
  const std::string many = std::to_string(hardware + 1);
  const Outcome o = flotsam({"run", "s.json", "--out", "o", "--quiet", "--threads", many});
  EXPECT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(
      o.err.rfind("warning: --threads " + many + ": this machine has " + std::to_string(hardware) +
                      " hardware threads; using " + std::to_string(hardware),
                  0),
      0u)
      << o.err;
  EXPECT_NE(readText(m_dir / "o" / "summary.json").find("\"threads\": " + std::to_string(hardware)),
            std::string::npos);
  const Outcome absurd = flotsam({"run", "s.json", "--out", "o2", "--threads", "100000"});
  EXPECT_EQ(absurd.code, 2);
  EXPECT_EQ(absurd.err.rfind("error: --threads: expected a whole number from 1 to", 0), 0u)
      << absurd.err;
}

TEST_F(HostileProgram, LowersOmpNumThreadsBeyondTheMachineWithAWarning) {
  // Without --threads, OMP_NUM_THREADS=500 made libgomp start 500 threads.
  write("s.json", sceneWith(kBrick));
  const unsigned hardware = std::thread::hardware_concurrency();
  const std::string many = std::to_string(hardware + 498);
  ::setenv("OMP_NUM_THREADS", many.c_str(), 1);
  const Outcome o = flotsam({"run", "s.json", "--out", "o", "--quiet"});
  ::unsetenv("OMP_NUM_THREADS");
  EXPECT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(o.err.rfind("warning: OMP_NUM_THREADS=" + many + ": this machine has " +
                            std::to_string(hardware) + " hardware threads; using " +
                            std::to_string(hardware),
                        0),
            0u)
      << o.err;
  EXPECT_NE(readText(m_dir / "o" / "summary.json").find("\"threads\": " + std::to_string(hardware)),
            std::string::npos);
}

// --- classes 4 and 5: values the core cannot hold; check and run agree ------

struct Mutant {
  const char* name;
  std::string scene;
  std::vector<std::string> set;
  std::string line;  ///< the start of the error line, after "error: m.json: "
  /// The value is beyond float's range: a double build holds it, so the
  /// class does not apply there (the scene's own bounds have their tests).
  bool beyondFloat = false;
};

std::vector<Mutant> mutants() {
  const std::string brick = kBrick;
  const std::string massive =
      R"({ "name": "b", "shape": { "type": "box", "half_extents": [0.05, 0.05, 0.05] }, "mass": 1e30, "position": [0.25, 0.45, 0.25] })";
  const std::string giantSphere =
      R"({ "name": "b", "shape": { "type": "sphere", "radius": 1e38 }, "density": 500, "position": [0.25, 0.45, 0.25] })";
  const std::string slab =
      R"({ "name": "slab", "shape": { "type": "box", "half_extents": [0.3, 0.2, 0.3] }, "dynamic": false, "position": [0.25, 0.15, 0.25] })";
  return {
      {"angle",
       sceneWith(brick),
       {"bodies.0.rotation={\"axis\": [0, 0, 1], \"angle_deg\": 1e308}"},
       "bodies[0].rotation.angle_deg: must fit the core's",
       true},
      {"angle_turns",
       sceneWith(brick),
       {"bodies.0.rotation={\"axis\": [0, 0, 1], \"angle_deg\": 1e7}"},
       "bodies[0].rotation.angle_deg: must be within"},
      {"position",
       sceneWith(brick),
       {"bodies.0.position=[1e39, 0.4, 0.25]"},
       "bodies[0].position[0]: must fit the core's",
       true},
      {"far_position",
       sceneWith(brick),
       {"bodies.0.position=[1e30, 0.4, 0.25]"},
       "bodies[0].position[0]: 1e+30 m: too far from the origin"},
      {"density",
       sceneWith(brick),
       {"bodies.0.density=1e-40"},
       "bodies[0].density: is too small for the core's",
       true},
      {"density_ratio",
       sceneWith(brick),
       {"bodies.0.density=1e-9"},
       "bodies[0].density: 1e-09 kg/m³"},
      {"mass", sceneWith(massive), {}, "bodies[0].mass: 1e+30 kg over the body's"},
      {"gravity",
       sceneWith(brick),
       {"simulation.gravity=[0, -1e39, 0]"},
       "simulation.gravity[1]: must fit",
       true},
      {"gravity_large",
       sceneWith(brick),
       {"simulation.gravity=[0, -1e30, 0]"},
       "simulation.gravity: |gravity| ="},
      {"cfl",
       sceneWith(brick),
       {"simulation.cfl=1e39"},
       "simulation.cfl: must fit the core's",
       true},
      {"dt_max",
       sceneWith(brick),
       {"simulation.dt_max=1e39"},
       "simulation.dt_max: must fit the core's",
       true},
      {"implicit_viscosity",
       sceneWith(brick),
       {"fluid.viscosity_solver=\"implicit\"", "fluid.viscosity=1e30"},
       "fluid.viscosity: 1e+30 m²/s: ν dt / h² ="},
      {"rest_density",
       sceneWith(brick),
       {"fluid.rest_density=1e39"},
       "fluid.rest_density: must fit the core's",
       true},
      {"radius",
       sceneWith(giantSphere),
       {},
       "bodies[0].shape.radius: the body reaches 1.7e+38 m",
       true},
      {"swallowed",
       sceneWith(slab),
       {},
       "bodies[0].shape: the body \"slab\" takes the place of all 600 fluid particles"},
  };
}

TEST_F(HostileProgram, RefusesValuesTheCoreCannotHoldWithTheSameLineFromCheckAndRun) {
  for (const Mutant& m : mutants()) {
    SCOPED_TRACE(m.name);
    if (m.beyondFloat && sizeof(flotsam::Real) == sizeof(double)) continue;
    write("m.json", m.scene);
    std::vector<std::string> check = {"check", "m.json"},
                             run = {"run", "m.json", "--out", "o", "--quiet"};
    for (const std::string& s : m.set) {
      for (auto* args : {&check, &run}) {
        args->push_back("--set");
        args->push_back(s);
      }
    }
    const Outcome c = flotsam(check), r = flotsam(run);
    EXPECT_EQ(c.code, 2) << c.err;
    EXPECT_EQ(r.code, 2) << r.err;
    const auto checkErrors = linesStarting(c.err, "error: "),
               runErrors = linesStarting(r.err, "error: ");
    ASSERT_FALSE(checkErrors.empty()) << c.err;
    EXPECT_EQ(checkErrors, runErrors);
    const std::string expected = "error: m.json: " + m.line;
    EXPECT_EQ(checkErrors[0].rfind(expected, 0), 0u)
        << checkErrors[0] << "\nexpected: " << expected;
    EXPECT_FALSE(fs::exists(m_dir / "o")) << "run wrote outputs";
  }
}

TEST_F(HostileProgram, RefusesAnInsideOutStaticMeshWhenRead) {
  // A 0.2 m cube whose faces all wind inward.
  write("inside_out.obj",
        "v -0.1 -0.1 -0.1\nv 0.1 -0.1 -0.1\nv 0.1 0.1 -0.1\nv -0.1 0.1 -0.1\n"
        "v -0.1 -0.1 0.1\nv 0.1 -0.1 0.1\nv 0.1 0.1 0.1\nv -0.1 0.1 0.1\n"
        "f 1 2 3\nf 1 3 4\nf 5 7 6\nf 5 8 7\nf 1 6 2\nf 1 5 6\nf 4 3 7\nf 4 7 8\nf 1 4 8\nf 1 8 5\n"
        "f 2 6 7\nf 2 7 3\n");
  write(
      "m.json",
      sceneWith(
          R"({ "name": "hull", "shape": { "type": "mesh", "file": "inside_out.obj" }, "dynamic": false, "position": [0.25, 0.45, 0.25] })"));
  const Outcome c = flotsam({"check", "m.json"}), r = flotsam({"run", "m.json", "--out", "o"});
  EXPECT_EQ(c.code, 2);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(linesStarting(c.err, "error: "), linesStarting(r.err, "error: "));
  EXPECT_NE(c.err.find("error: m.json: bodies[0].shape.file: "), std::string::npos) << c.err;
  EXPECT_NE(c.err.find("the closed mesh is inside out"), std::string::npos) << c.err;
}

TEST_F(HostileProgram, RefusesAMeshFileThatIsAFifoWithoutBlocking) {
  // Opening a FIFO with no writer blocks for ever: `check` hung on it.
  const fs::path fifo = m_dir / "pipe.obj";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  write(
      "f.json",
      sceneWith(
          R"({ "name": "pipe", "shape": { "type": "mesh", "file": "pipe.obj" }, "dynamic": false, "position": [0.25, 0.45, 0.25] })"));
  const Outcome o = flotsam({"check", "f.json"});
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_NE(o.err.find("error: f.json: bodies[0].shape.file: "), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("it is not a regular file"), std::string::npos) << o.err;
  EXPECT_LT(o.seconds, kReadBound);
}

TEST_F(HostileProgram, RefusesATinyDynamicMesh) {
  write("cube.obj",
        "v -0.1 -0.1 -0.1\nv 0.1 -0.1 -0.1\nv 0.1 0.1 -0.1\nv -0.1 0.1 -0.1\n"
        "v -0.1 -0.1 0.1\nv 0.1 -0.1 0.1\nv 0.1 0.1 0.1\nv -0.1 0.1 0.1\n"
        "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 4 7 3\nf 4 8 7\nf 1 8 4\nf 1 5 8\n"
        "f 2 7 6\nf 2 3 7\n");
  // 1 nm across (scale 5e-9 of a 0.2 m cube).
  write(
      "m.json",
      sceneWith(
          R"({ "name": "speck", "shape": { "type": "mesh", "file": "cube.obj", "scale": 5e-9 }, "density": 500, "position": [0.25, 0.45, 0.25] })"));
  const Outcome c = flotsam({"check", "m.json"}), r = flotsam({"run", "m.json", "--out", "o"});
  EXPECT_EQ(c.code, 2) << c.err;
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(c.err.rfind("error: m.json: bodies[0].shape.scale: a dynamic body of 1e-27 m³", 0), 0u)
      << c.err;
}

// --- check: bodies and warnings ---------------------------------------------

// A viscosity far above water's makes the explicit step 0.1 h²/ν tiny: at
// r = 0.025 m and ν = 1e5 m²/s it is 2.5e-9 s, and the 0.02 s scene takes
// 8 million steps. The run is warned of (it still runs: exit 0 for check);
// at ν = 100 (8,000 steps) and with a fixed step it is not.
TEST_F(HostileProgram, CheckWarnsWhenTheViscousStepMakesTheRunTakeMillionsOfSteps) {
  write("v.json", sceneWith("", "", R"(, "viscosity": 100000)"));
  const Outcome w = flotsam({"check", "v.json"});
  ASSERT_EQ(w.code, 0) << w.err;
  EXPECT_NE(w.err.find("warning: v.json: fluid.viscosity: 1e+05 m²/s limits the step to 2.5e-09 s "
                       "(0.1 h²/ν): the 0.02 s run takes at least 8"),
            std::string::npos)
      << w.err;
  write("mild.json", sceneWith("", "", R"(, "viscosity": 100)"));
  const Outcome mild = flotsam({"check", "mild.json"});
  EXPECT_EQ(mild.err.find("fluid.viscosity"), std::string::npos) << mild.err;
  write("fixed.json", sceneWith("", R"(, "fixed_dt": 0.0001)", R"(, "viscosity": 100000)"));
  const Outcome fixed = flotsam({"check", "fixed.json"});
  EXPECT_EQ(fixed.err.find("limits the step"), std::string::npos) << fixed.err;
}

// The same for Akinci 2013's surface tension, whose capillary bound falls
// as 1/√σ: γ = 1e30 at r = 0.025 m bounds the step near 1e-17 s; the run
// would end, wrongly, as a blow-up ("particles left the container") after a
// few hundred steps with no word of why. Water's γ, and the contract's
// cohesion (no bound of its own), are not warned of.
TEST_F(HostileProgram, CheckWarnsWhenTheCapillaryStepMakesTheRunTakeMillionsOfSteps) {
  write("t.json",
        sceneWith("", "", R"(, "surface_tension_model": "akinci2013", "surface_tension": 1e30)"));
  const Outcome w = flotsam({"check", "t.json"});
  ASSERT_EQ(w.code, 0) << w.err;
  EXPECT_NE(w.err.find("warning: t.json: fluid.surface_tension: 1e+30 (σ = "), std::string::npos)
      << w.err;
  EXPECT_NE(w.err.find(" (the capillary bound): the 0.02 s run takes at least "), std::string::npos)
      << w.err;
  write("water.json",
        sceneWith("", "", R"(, "surface_tension_model": "akinci2013", "surface_tension": 0.01)"));
  const Outcome water = flotsam({"check", "water.json"});
  EXPECT_EQ(water.err.find("capillary"), std::string::npos) << water.err;
  write("cohesion.json", sceneWith("", "", R"(, "surface_tension": 1e30)"));
  const Outcome cohesion = flotsam({"check", "cohesion.json"});
  EXPECT_EQ(cohesion.err.find("capillary"), std::string::npos) << cohesion.err;
}

// Bodies placed inside each other are thrown apart by Bullet at the first
// tick. check and run say so, naming both bodies and the depth of the
// overlap from Bullet's narrow phase (a 0.1 m box and a sphere of radius
// 0.05 m 0.03 m apart overlap by 0.07 m); a body resting on another (a
// millimetre apart) is not warned of, nor are shapes whose boxes meet
// while the shapes do not (a sphere against a box's corner).
TEST_F(HostileProgram, CheckAndRunWarnOfBodiesThatStartInsideEachOther) {
  write(
      "o.json",
      sceneWith(
          R"({ "name": "box", "shape": { "type": "box", "half_extents": [0.05, 0.05, 0.05] }, "density": 500, "position": [0.25, 0.45, 0.25] },
               { "name": "ball", "shape": { "type": "sphere", "radius": 0.05 }, "density": 500, "position": [0.28, 0.45, 0.25] },
               { "name": "lid", "shape": { "type": "box", "half_extents": [0.05, 0.05, 0.05] }, "density": 500, "position": [0.25, 0.551, 0.25] },
               { "name": "corner", "shape": { "type": "sphere", "radius": 0.05 }, "density": 500, "position": [0.34, 0.54, 0.34] })"));
  const Outcome c = flotsam({"check", "o.json"});
  ASSERT_EQ(c.code, 0) << c.err;
  const std::string expected =
      "warning: o.json: bodies[1].position: the body starts 0.07 m inside bodies[0] (\"box\"): "
      "Bullet pushes the two apart at the first tick";
  EXPECT_NE(c.err.find(expected), std::string::npos) << c.err;
  EXPECT_EQ(linesStarting(c.err, "warning: o.json: bodies[").size(), 1u) << c.err;
  const Outcome r = flotsam({"run", "o.json", "--out", "o"});
  EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
}

TEST_F(HostileProgram, CheckListsEachBodyAndWarnsOutsideTheTestedRanges) {
  write(
      "s.json",
      sceneWith(
          R"({ "name": "feather", "shape": { "type": "box", "half_extents": [0.05, 0.05, 0.05] }, "density": 0.5, "position": [0.25, 0.45, 0.25] },
                         { "name": "post", "shape": { "type": "sphere", "radius": 0.05 }, "dynamic": false, "position": [0.1, 0.1, 0.1] })"));
  const Outcome o = flotsam({"check", "s.json", "--set", "simulation.particle_radius=0.2"});
  // r = 0.2 m leaves no particle in the block: an error; r = 0.004 m warns.
  EXPECT_EQ(o.code, 2);
  const Outcome w = flotsam({"check", "s.json", "--set", "simulation.particle_radius=0.004"});
  ASSERT_EQ(w.code, 0) << w.err;
  EXPECT_NE(w.err.find("warning: s.json: simulation.particle_radius: 0.004 m is outside the tested "
                       "0.005 to 0.1 m (from --set)"),
            std::string::npos)
      << w.err;
  EXPECT_NE(w.err.find("warning: s.json: bodies[0].density: 0.0005 ρ0 (0.5 kg/m³) is outside the "
                       "tested 0.001 to 100 ρ0 "
                       "(density is in kg/m³"),
            std::string::npos)
      << w.err;
  EXPECT_TRUE(linesStarting(w.err, "error: ").empty()) << w.err;
  const auto feather = linesStarting(w.out, "  body feather");
  ASSERT_EQ(feather.size(), 1u) << w.out;
  EXPECT_NE(feather[0].find(
                "dynamic, box, mass 0.0005 kg, volume 0.001 m³, density 0.5 kg/m³ = 0.0005 ρ0, "),
            std::string::npos)
      << feather[0];
  EXPECT_NE(feather[0].find(" boundary samples, 0 fluid particles displaced"), std::string::npos)
      << feather[0];
  const auto post = linesStarting(w.out, "  body post");
  ASSERT_EQ(post.size(), 1u) << w.out;
  EXPECT_NE(post[0].find("static, sphere, volume 0.0005236 m³, "), std::string::npos) << post[0];
  // The post stands in the block: it displaced fluid, and says how much.
  EXPECT_EQ(post[0].find(" 0 fluid particles displaced"), std::string::npos) << post[0];
}

// --- files that are not plain files, and input echoed in messages ---------

TEST_F(HostileProgram, RunsASceneFromAFifoWhoseWriterWaitsForTheReader) {
  // A FIFO with a writer (`mkfifo s; gen > s & flotsam run s`) is read once:
  // `run` opened it a second time for the checkpoint's fingerprint and
  // blocked there for ever (the guard ends that after 20 s).
  const fs::path fifo = m_dir / "pipe.json";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const char* command : {"check", "run"}) {
    const FifoWriter writer(fifo, 0, sceneWith(kBrick));
    const FifoWriter guard(fifo, 20);
    const Outcome o = flotsam({command, "pipe.json", "--quiet"});
    EXPECT_EQ(o.code, 0) << command << ": " << o.err;
    EXPECT_LT(o.seconds, 10 * kSlowdown) << command;
  }
  EXPECT_TRUE(fs::exists(m_dir / "out" / "hostile" / "summary.json"));
}

TEST_F(HostileProgram, SaysThatASceneOrMeshPathIsASymbolicLinkLoop) {
  fs::create_symlink("loop.json", m_dir / "loop.json");
  fs::create_symlink("gone.json", m_dir / "dangling.json");
  fs::create_symlink("loop.obj", m_dir / "loop.obj");
  const Outcome loop = flotsam({"check", "loop.json"});
  EXPECT_EQ(loop.code, 2);
  EXPECT_EQ(loop.err,
            "error: loop.json: cannot read the scene: it is a symbolic link loop (too many "
            "levels of symbolic links)\n");
  const Outcome dangling = flotsam({"check", "dangling.json"});
  EXPECT_EQ(dangling.code, 2);
  EXPECT_EQ(dangling.err,
            "error: dangling.json: cannot read the scene: it is a symbolic link to a missing "
            "file\n");
  const Outcome none = flotsam({"check", "none.json"});
  EXPECT_EQ(none.err, "error: none.json: cannot read the scene: no such file\n");
  write(
      "m.json",
      sceneWith(
          R"({ "name": "m", "shape": { "type": "mesh", "file": "loop.obj" }, "dynamic": false, "position": [0.25, 0.45, 0.25] })"));
  const Outcome mesh = flotsam({"check", "m.json"});
  EXPECT_EQ(mesh.code, 2);
  EXPECT_NE(mesh.err.find("error: m.json: bodies[0].shape.file: cannot read the mesh file "
                          "\"loop.obj\""),
            std::string::npos)
      << mesh.err;
  EXPECT_NE(mesh.err.find("): it is a symbolic link loop"), std::string::npos) << mesh.err;
}

TEST_F(HostileProgram, CutsTenMegabyteKeysAndNamesInEveryEchoedLine) {
  // A line that echoes input stays a few hundred characters: a 10 MB key
  // made a 10 MB line (1 MB here, as fast to test). Keys in every section,
  // names, a --set key, a long file name.
  const std::string huge(1'000'000, 'k');
  const std::vector<std::string> scenes = {
      R"({ ")" + huge + R"(": 1, "simulation": { "particle_radius": 0.05, "duration": 0.1 } })",
      R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1, ")" + huge + R"(": 1 } })",
      sceneWith(R"({ "name": "b", "shape": { "type": "sphere", "radius": 0.05, ")" + huge +
                R"(": 1 }, "density": 500, "position": [0.25, 0.45, 0.25] })"),
      sceneWith(
          R"({ "name": ")" + huge +
          R"(", "shape": { "type": "sphere", "radius": 0.05 }, "density": 500, "position": [0.25, 0.45, 0.25] }, { "name": ")" +
          huge +
          R"(", "shape": { "type": "sphere", "radius": 0.05 }, "density": 500, "position": [0.25, 0.35, 0.25] })"),
  };
  constexpr std::size_t kLongestLine = 600;
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    write("huge.json", scenes[i]);
    const Outcome o = flotsam({"check", "huge.json"});
    EXPECT_EQ(o.code, 2) << i;
    const auto lines = linesStarting(o.err, "error: huge.json: ");
    std::size_t echoing = 0;
    for (const std::string& l : lines) {
      EXPECT_LT(l.size(), kLongestLine) << i << ": " << l.substr(0, 300);
      if (l.find("kkkk") == std::string::npos) continue;
      ++echoing;
      EXPECT_NE(l.find("kkkk..."), std::string::npos) << i << ": " << l.substr(0, 300);
    }
    EXPECT_GT(echoing, 0u) << i << ": " << o.err.substr(0, 300);
  }
  write("small.json", sceneWith(kBrick));
  const Outcome set =
      flotsam({"check", "small.json", "--set", "simulation." + std::string(100'000, 's') + "=1"});
  EXPECT_EQ(set.code, 2);
  const auto setLines = linesStarting(set.err, "error: small.json: simulation.ssss");
  ASSERT_EQ(setLines.size(), 1u) << set.err.substr(0, 300);
  EXPECT_LT(setLines[0].size(), kLongestLine) << setLines[0].substr(0, 300);
  const std::string longName = std::string(250, 'n') + ".json";
  write(longName, sceneWith(kBrick, R"(, "nonsense": 1)"));
  const Outcome named = flotsam({"check", longName});
  EXPECT_EQ(named.code, 2);
  ASSERT_EQ(named.err.rfind("error: " + std::string(200, 'n') + "...: simulation.nonsense: ", 0),
            0u)
      << named.err;
}

}  // namespace
