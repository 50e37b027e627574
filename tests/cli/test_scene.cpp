// The scene reader: defaults, every key, every class of bad input (each
// message names the file, the key path and the problem), --set overrides,
// and inputs that must not crash it.
#include <flotsam/cli/scene.h>

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace flotsam::cli {
namespace {

// The smallest valid scene; tests splice their keys into it.
constexpr const char* kMinimal = R"({
  "simulation": { "particle_radius": 0.05, "duration": 0.1 },
  "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.2, 0.2, 0.2] } ] }
})";

std::string joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

SceneResult parse(const std::string& text, std::vector<std::string> overrides = {},
                  SceneReadOptions options = {}) {
  return parseSceneText(text, "scene.json", overrides, options);
}

// The errors of a scene that must fail.
std::vector<std::string> errorsOf(const std::string& text, std::vector<std::string> overrides = {},
                                  SceneReadOptions options = {}) {
  const SceneResult r = parse(text, std::move(overrides), options);
  EXPECT_FALSE(r.ok()) << "the scene was accepted:\n" << text;
  EXPECT_FALSE(r.errors.empty());
  return r.errors;
}

// Whether one of `lines` holds every one of `parts`.
bool hasLine(const std::vector<std::string>& lines, std::initializer_list<std::string> parts) {
  for (const std::string& line : lines) {
    bool all = true;
    for (const std::string& p : parts) all = all && line.find(p) != std::string::npos;
    if (all) return true;
  }
  return false;
}

#define EXPECT_ERROR(lines, ...) \
  EXPECT_TRUE(hasLine(lines, {__VA_ARGS__})) << "errors were:\n" << joined(lines)

// A scene with `simulation` members replaced by `simulationExtra` (JSON members, no braces).
std::string withSimulation(const std::string& members) {
  return R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1, )" + members +
         R"( }, "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.2, 0.2, 0.2] } ] } })";
}

std::string withFluid(const std::string& members) {
  return R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 },
              "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.2, 0.2, 0.2] } ], )" +
         members + " } }";
}

TEST(SceneDefaults, TakesTheFormatsDefaultsWhenKeysAreAbsent) {
  const SceneResult r = parse(kMinimal);
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  const Scene& s = *r.scene;
  EXPECT_EQ(s.name, "scene");
  EXPECT_EQ(s.simulation.particleRadius, 0.05);
  EXPECT_EQ(s.simulation.kernel, KernelType::CubicSpline);
  EXPECT_EQ(s.simulation.solver, "dfsph");
  EXPECT_FALSE(s.simulation.stiffness.has_value());
  EXPECT_EQ(s.simulation.maxDensityError, 0.001);
  EXPECT_EQ(s.simulation.maxIterations, 100);
  EXPECT_EQ(s.simulation.cfl, 0.4);
  EXPECT_EQ(s.simulation.dtMax, 0.005);
  EXPECT_FALSE(s.simulation.fixedDt.has_value());
  EXPECT_EQ(s.simulation.gravity, SceneVec(0, -9.81, 0));
  EXPECT_EQ(s.simulation.duration, 0.1);
  EXPECT_EQ(s.simulation.outputFps, 50);
  EXPECT_EQ(s.fluid.restDensity, 1000);
  EXPECT_EQ(s.fluid.viscosity, 0.01);
  EXPECT_EQ(s.fluid.surfaceTension, 0);
  ASSERT_EQ(s.fluid.blocks.size(), 1u);
  EXPECT_EQ(s.fluid.blocks[0].max, SceneVec(0.2, 0.2, 0.2));
  EXPECT_FALSE(s.container.has_value());
  EXPECT_TRUE(s.bodies.empty());
}

TEST(SceneDefaults, NamesTheSceneAfterTheFileStemWhenNameIsAbsent) {
  const SceneResult r = parseSceneText(kMinimal, "scenes/dam_break.json");
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_EQ(r.scene->name, "dam_break");
  EXPECT_EQ(r.scene->sourceName, "scenes/dam_break.json");
  EXPECT_EQ(r.scene->baseDir, std::filesystem::path("scenes"));
}

TEST(SceneDefaults, ContainerTopIsOpenByDefault) {
  const SceneResult r = parse(R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 },
    "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.2, 0.2, 0.2] } ] },
    "container": { "min": [0, 0, 0], "max": [1, 1, 1] } })");
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  ASSERT_TRUE(r.scene->container.has_value());
  EXPECT_TRUE(r.scene->container->openTop);
}

TEST(SceneParsing, ReadsEveryKey) {
  const SceneResult r = parse(R"({
    "name": "all-keys", "description": "every key once",
    "_comment": "keys starting with _ are comments",
    "simulation": {
      "particle_radius": 0.02, "kernel": "wendland", "solver": "wcsph", "stiffness": 2000,
      "max_density_error": 0.002, "max_iterations": 50, "cfl": 0.3, "dt_max": 0.004,
      "fixed_dt": 0.001, "gravity": [0, 0, -9.81], "duration": 3.0, "output_fps": 25,
      "_note": "also here"
    },
    "fluid": { "rest_density": 998, "viscosity": 0.001, "surface_tension": 0.5,
               "blocks": [ { "min": [0, 0, 0], "max": [0.5, 0.4, 0.5] },
                           { "min": [0.6, 0, 0], "max": [0.9, 0.2, 0.5] } ] },
    "container": { "min": [0, 0, 0], "max": [1, 1, 0.5], "open_top": false }
  })");
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  const Scene& s = *r.scene;
  EXPECT_EQ(s.name, "all-keys");
  EXPECT_EQ(s.description, "every key once");
  EXPECT_EQ(s.simulation.particleRadius, 0.02);
  EXPECT_EQ(s.simulation.kernel, KernelType::WendlandC2);
  EXPECT_EQ(s.simulation.stiffness, 2000);
  EXPECT_EQ(s.simulation.maxDensityError, 0.002);
  EXPECT_EQ(s.simulation.maxIterations, 50);
  EXPECT_EQ(s.simulation.cfl, 0.3);
  EXPECT_EQ(s.simulation.dtMax, 0.004);
  EXPECT_EQ(s.simulation.fixedDt, 0.001);
  EXPECT_EQ(s.simulation.gravity, SceneVec(0, 0, -9.81));
  EXPECT_EQ(s.simulation.duration, 3.0);
  EXPECT_EQ(s.simulation.outputFps, 25);
  EXPECT_EQ(s.fluid.restDensity, 998);
  EXPECT_EQ(s.fluid.viscosity, 0.001);
  EXPECT_EQ(s.fluid.surfaceTension, 0.5);
  ASSERT_EQ(s.fluid.blocks.size(), 2u);
  EXPECT_EQ(s.fluid.blocks[1].min, SceneVec(0.6, 0, 0));
  ASSERT_TRUE(s.container.has_value());
  EXPECT_EQ(s.container->max, SceneVec(1, 1, 0.5));
  EXPECT_FALSE(s.container->openTop);
}

TEST(SceneParsing, AcceptsNullForOptionalStiffnessAndFixedDt) {
  const SceneResult r = parse(withSimulation(R"("stiffness": null, "fixed_dt": null)"));
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_FALSE(r.scene->simulation.stiffness.has_value());
  EXPECT_FALSE(r.scene->simulation.fixedDt.has_value());
}

TEST(SceneParsing, CountsLatticePointsAsTheFormatSays) {
  // "a 0.3 m block at r = 0.0125 holds exactly 12 particles along that axis"
  EXPECT_EQ(blockLatticeCount({SceneVec(0, 0, 0), SceneVec(0.3, 0.3, 0.3)}, 0.0125), 12u * 12u * 12u);
  EXPECT_EQ(blockLatticeCount({SceneVec(0, 0, 0), SceneVec(0.1, 0.2, 0.3)}, 0.05), 1u * 2u * 3u);
  EXPECT_EQ(blockLatticeCount({SceneVec(0, 0, 0), SceneVec(0.09, 1, 1)}, 0.05), 0u);
}

TEST(SceneErrors, ReportsMalformedJsonWithLineAndColumn) {
  const auto e = errorsOf("{\n  \"simulation\": {\n    \"particle_radius\": 0.05,\n  }\n}\n");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_ERROR(e, "error: scene.json: line 4, column 3: malformed JSON");
}

TEST(SceneErrors, ReportsAnEmptyFileAsMalformed) {
  EXPECT_ERROR(errorsOf(""), "error: scene.json: line 1, column 1: malformed JSON");
  EXPECT_ERROR(errorsOf("   \n\n"), "line 3, column 1", "malformed JSON");
}

TEST(SceneErrors, RefusesATopLevelThatIsNotAnObject) {
  EXPECT_ERROR(errorsOf("[1, 2, 3]"), "error: scene.json: expected a JSON object at the top level, got an array of 3");
  EXPECT_ERROR(errorsOf("42"), "expected a JSON object at the top level, got 42");
}

TEST(SceneErrors, ReportsWrongTypesWithWhatWasFound) {
  const auto e = errorsOf(withSimulation(R"("cfl": "fast", "gravity": [0, "down", 0], "max_iterations": true)"));
  EXPECT_ERROR(e, "error: scene.json: simulation.cfl: expected a number, got string \"fast\"");
  EXPECT_ERROR(e, "simulation.gravity[1]: expected a number, got string \"down\"");
  EXPECT_ERROR(e, "simulation.max_iterations: expected a number, got true");
  const auto f = errorsOf(withSimulation(R"("gravity": [0, -9.81])"));
  EXPECT_ERROR(f, "simulation.gravity: expected an array of 3 numbers, got an array of 2");
  const auto g = errorsOf(R"({ "simulation": [], "fluid": 3 })");
  EXPECT_ERROR(g, "simulation: expected an object, got an array of 0");
  EXPECT_ERROR(g, "fluid: expected an object, got 3");
}

TEST(SceneErrors, ReportsMissingRequiredKeys) {
  const auto e = errorsOf(R"({ "simulation": {}, "fluid": { "blocks": [ {} ] } })");
  EXPECT_ERROR(e, "simulation.particle_radius: missing (required)");
  EXPECT_ERROR(e, "simulation.duration: missing (required)");
  EXPECT_ERROR(e, "fluid.blocks[0].min: missing (required)");
  EXPECT_ERROR(e, "fluid.blocks[0].max: missing (required)");
  EXPECT_ERROR(errorsOf("{}"), "simulation: missing (required)");
}

TEST(SceneErrors, RejectsUnknownKeysAndSuggestsTheClosestKnownOne) {
  const auto e = errorsOf(withSimulation(R"("partcle_radius": 0.05, "dtmax": 0.01, "colour": "blue")"));
  EXPECT_ERROR(e, "simulation.partcle_radius: unknown key (did you mean \"particle_radius\"?)");
  EXPECT_ERROR(e, "simulation.dtmax: unknown key (did you mean \"dt_max\"?)");
  EXPECT_ERROR(e, "simulation.colour: unknown key");
  EXPECT_FALSE(hasLine(e, {"colour", "did you mean"}));
}

TEST(SceneErrors, SaysWhereAKeyInTheWrongSectionBelongs) {
  const auto e = errorsOf(withSimulation(R"("rest_density": 1000)"));
  EXPECT_ERROR(e, "simulation.rest_density: unknown key (it belongs in fluid)");
  const auto f = errorsOf(R"({ "particle_radius": 0.05, "simulation": { "particle_radius": 0.05, "duration": 1 },
                              "fluid": { "blocks": [ { "min": [0,0,0], "max": [1,1,1] } ] } })");
  EXPECT_ERROR(f, "error: scene.json: particle_radius: unknown key (it belongs in simulation)");
}

TEST(SceneErrors, AllowsCommentKeysNameAndDescription) {
  const SceneResult r = parse(R"({ "name": "n", "description": "d", "_why": 1,
    "simulation": { "particle_radius": 0.05, "duration": 0.1, "_x": [] },
    "fluid": { "_y": {}, "blocks": [ { "_z": 0, "min": [0, 0, 0], "max": [0.2, 0.2, 0.2] } ] } })");
  EXPECT_TRUE(r.ok()) << joined(r.errors);
}

struct RangeCase {
  const char* members;   // JSON members for `simulation`, or for `fluid` when fluid is true
  bool fluid;
  const char* expected;  // the line's key path and problem
};

class SceneRangeErrors : public ::testing::TestWithParam<RangeCase> {};

TEST_P(SceneRangeErrors, NamesTheKeyTheRuleTheUnitAndTheValue) {
  const RangeCase c = GetParam();
  const std::string text = c.fluid ? withFluid(c.members) : withSimulation(c.members);
  const auto e = errorsOf(text);
  EXPECT_ERROR(e, std::string("error: scene.json: ") + c.expected);
}

INSTANTIATE_TEST_SUITE_P(
    EveryBound, SceneRangeErrors,
    ::testing::Values(
        RangeCase{R"("cfl": 0)", false, "simulation.cfl: must be > 0, got 0"},
        RangeCase{R"("dt_max": -0.1)", false, "simulation.dt_max: must be > 0 s, got -0.1"},
        RangeCase{R"("output_fps": 0)", false, "simulation.output_fps: must be > 0 frames/s, got 0"},
        RangeCase{R"("max_density_error": 0)", false, "simulation.max_density_error: must be > 0, got 0"},
        RangeCase{R"("stiffness": -5)", false, "simulation.stiffness: must be > 0 m²/s², got -5"},
        RangeCase{R"("max_iterations": 0)", false, "simulation.max_iterations: must be >= 1, got 0"},
        RangeCase{R"("max_iterations": 2.5)", false, "simulation.max_iterations: must be a whole number, got 2.5"},
        RangeCase{R"("max_iterations": 1e12)", false, "simulation.max_iterations: must be <= 2147483647, got 1e+12"},
        RangeCase{R"("fixed_dt": 0)", false, "simulation.fixed_dt: must be > 0 s (or null for the adaptive step), got 0"},
        RangeCase{R"("rest_density": -3)", true, "fluid.rest_density: must be > 0 kg/m³, got -3"},
        RangeCase{R"("viscosity": -0.01)", true, "fluid.viscosity: must be >= 0 m²/s, got -0.01"},
        RangeCase{R"("surface_tension": -1)", true, "fluid.surface_tension: must be >= 0, got -1"}));

TEST(SceneErrors, RefusesNonPositiveRadiusAndDuration) {
  const auto e = errorsOf(R"({ "simulation": { "particle_radius": 0, "duration": -1 },
                              "fluid": { "blocks": [ { "min": [0,0,0], "max": [1,1,1] } ] } })");
  EXPECT_ERROR(e, "simulation.particle_radius: must be > 0 m, got 0");
  EXPECT_ERROR(e, "simulation.duration: must be > 0 s, got -1");
}

TEST(SceneErrors, RefusesUnknownKernelsAndSolvers) {
  EXPECT_ERROR(errorsOf(withSimulation(R"("kernel": "quintic")")),
               "error: scene.json: simulation.kernel: unknown kernel \"quintic\" (expected cubic or wendland)");
  EXPECT_ERROR(errorsOf(withSimulation(R"("solver": "pcisph")")),
               "simulation.solver: unknown solver \"pcisph\" (available: wcsph or dfsph)");
}

TEST(SceneDefaults, UsesDfsphUnlessTheSceneNamesWcsph) {
  // The format's default solver is dfsph; wcsph is taken when named.
  const SceneResult plain = parse(withSimulation(R"("cfl": 0.4)"));
  ASSERT_TRUE(plain.ok()) << joined(plain.errors);
  EXPECT_EQ(plain.scene->simulation.solver, "dfsph");
  const SceneResult wcsph = parse(withSimulation(R"("solver": "wcsph")"));
  ASSERT_TRUE(wcsph.ok()) << joined(wcsph.errors);
  EXPECT_EQ(wcsph.scene->simulation.solver, "wcsph");
  const SceneResult named = parse(withSimulation(R"("solver": "dfsph", "max_divergence_error": 0.0005)"));
  ASSERT_TRUE(named.ok()) << joined(named.errors);
  EXPECT_EQ(named.scene->simulation.solver, "dfsph");
  EXPECT_EQ(named.scene->simulation.maxDivergenceError, 0.0005);
  EXPECT_ERROR(errorsOf(withSimulation(R"("max_divergence_error": 0)")),
               "simulation.max_divergence_error: must be > 0, got 0");
}

TEST(SceneErrors, RefusesBoxesWithMinNotBelowMax) {
  const auto e = errorsOf(R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 },
    "fluid": { "blocks": [ { "min": [0, 0.5, 0], "max": [1, 0.2, 1] } ] },
    "container": { "min": [0, 0, 0], "max": [1, 1, 0] } })");
  EXPECT_ERROR(e, "fluid.blocks[0]: min must be < max on every axis, got y 0.5 >= 0.2");
  EXPECT_ERROR(e, "container: min must be < max on every axis, got z 0 >= 0");
}

TEST(SceneErrors, RefusesFluidOutsideTheContainer) {
  const auto e = errorsOf(R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 },
    "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.2, 0.2, 0.2] },
                           { "min": [-0.1, 0, 0], "max": [0.2, 1.5, 0.2] } ] },
    "container": { "min": [0, 0, 0], "max": [1, 1, 1] } })");
  ASSERT_EQ(e.size(), 1u) << joined(e);
  EXPECT_ERROR(e, "fluid.blocks[1]: lies outside the container: min.x = -0.1 < container.min.x = 0, "
                  "max.y = 1.5 > container.max.y = 1");
}

TEST(SceneErrors, AcceptsFluidTouchingTheContainerWithinRounding) {
  const SceneResult r = parse(R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 },
    "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.30000000000000004, 0.2, 0.2] } ] },
    "container": { "min": [0, 0, 0], "max": [0.3, 1, 1] } })");
  EXPECT_TRUE(r.ok()) << joined(r.errors);
}

TEST(SceneErrors, RefusesAnEmptyScene) {
  EXPECT_ERROR(errorsOf(R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 } })"),
               "error: scene.json: fluid.blocks: the scene has no fluid");
  EXPECT_ERROR(errorsOf(R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 }, "fluid": { "blocks": [] } })"),
               "fluid.blocks: the scene has no fluid");
  EXPECT_ERROR(errorsOf(R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 },
                            "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.09, 1, 1] } ] } })"),
               "fluid.blocks: the blocks hold no fluid particles at particle_radius = 0.05 m");
}

TEST(SceneErrors, RefusesNumbersTooLargeForADouble) {
  // nlohmann refuses them while parsing (out_of_range.406, no position given).
  const auto e = errorsOf("{\n  \"simulation\": { \"cfl\": 1e999 } }");
  ASSERT_EQ(e.size(), 1u) << joined(e);
  EXPECT_ERROR(e, "error: scene.json: line 2, column 26: malformed JSON: number overflow parsing '1e999'");
  EXPECT_ERROR(errorsOf(withSimulation(R"("gravity": [0, -1e999, 0])")), "malformed JSON: number overflow");
  // Through --set the value is not JSON, so it is a string, refused as one.
  EXPECT_ERROR(errorsOf(kMinimal, {"simulation.cfl=1e999"}),
               "simulation.cfl: expected a number, got string \"1e999\" (from --set)");
}

TEST(SceneErrors, RefusesScenesTooLargeToHold) {
  EXPECT_ERROR(errorsOf(R"({ "simulation": { "particle_radius": 1e-6, "duration": 0.1 },
                            "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [1, 1, 1] } ] } })"),
               "fluid.blocks: the blocks hold about 1.25e+17 particles", "more than 2e+09");
  EXPECT_ERROR(errorsOf(withSimulation(R"("output_fps": 1e30)")),
               "simulation.output_fps: duration × output_fps asks for");
  EXPECT_ERROR(errorsOf(R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 },
                            "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.2, 0.2, 0.2] } ] },
                            "container": { "min": [0, 0, 0], "max": [1e6, 1e6, 1e6] } })"),
               "container: its walls would take about");
}

TEST(SceneErrors, RefusesKeysWrittenTwice) {
  const auto e = errorsOf(R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1, "cfl": 0.4, "cfl": 4 },
    "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.2, 0.2, 0.2], "max": [0.3, 0.3, 0.3] } ] } })");
  EXPECT_ERROR(e, "simulation.cfl: duplicate key");
  EXPECT_ERROR(e, "fluid.blocks[0].max: duplicate key");
}

TEST(SceneErrors, RefusesNamesThatCannotNameAFolder) {
  EXPECT_ERROR(errorsOf(std::string(R"({ "name": "../up", )") + std::string(kMinimal).substr(1)),
               "name: must be usable as a folder name", "got \"../up\"");
  EXPECT_ERROR(errorsOf(std::string(R"({ "name": "", )") + std::string(kMinimal).substr(1)),
               "name: must be usable as a folder name");
}

TEST(SceneErrors, ReportsEveryProblemNotOnlyTheFirst) {
  const auto e = errorsOf(R"({ "simulation": { "particle_radius": -1, "duration": 0, "kernel": "x", "oops": 1 },
                              "fluid": { "rest_density": 0, "blocks": [ { "min": [1, 1, 1], "max": [0, 0, 0] } ] },
                              "container": { "min": [0, 0, 0] } })");
  EXPECT_GE(e.size(), 7u) << joined(e);
  for (const std::string& line : e) EXPECT_EQ(line.rfind("error: scene.json: ", 0), 0u) << line;
}

TEST(SceneErrors, DoesNotCrashOnHostileInput) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  EXPECT_FALSE(parse(deep).ok());
  EXPECT_FALSE(parse(std::string(100000, '{')).ok());
  EXPECT_FALSE(parse("\xff\xfe\x00garbage").ok());
  EXPECT_FALSE(parse(std::string("{\"simulation\": \"\xc3\x28\"}")).ok());  // invalid UTF-8
  EXPECT_FALSE(parse(R"({"simulation": {"particle_radius": 1e308, "duration": 1e308}, "fluid": {"blocks": [{"min": [-1e308,-1e308,-1e308], "max": [1e308,1e308,1e308]}]}})").ok());
  EXPECT_FALSE(parse(R"({"simulation": {"particle_radius": 18446744073709551616, "duration": -0}})").ok());
  // A raw control character in a key: nlohmann refuses it; the message must
  // not carry it to the terminal.
  const auto e = errorsOf(std::string("{\"a\x01\": 1}"));
  EXPECT_ERROR(e, "malformed JSON");
  for (const std::string& line : e)
    for (char c : line) EXPECT_GE(static_cast<unsigned char>(c), 0x20) << line;
}

TEST(SceneFiles, ReportsAMissingFileOrAFolder) {
  const SceneResult missing = loadScene("/nonexistent/scene.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_ERROR(missing.errors, "error: /nonexistent/scene.json: cannot read the scene: no such file");
  const SceneResult folder = loadScene(std::filesystem::temp_directory_path());
  ASSERT_FALSE(folder.ok());
  EXPECT_ERROR(folder.errors, "cannot read the scene: it is a folder");
}

// A folder of this test process's own, so parallel runs of the suite (two
// build folders) never share files.
std::filesystem::path tempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("flotsam_test_scene_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(SceneFiles, LoadsAFileFromDisk) {
  const auto dir = tempDir("load");
  const auto path = dir / "from_disk.json";
  std::ofstream(path) << kMinimal;
  const SceneResult r = loadScene(path);
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_EQ(r.scene->name, "from_disk");
  std::filesystem::remove_all(dir);
}

// --set

TEST(SceneOverrides, ParsesValuesAsJsonOrElseAsStrings) {
  const SceneResult r = parse(kMinimal, {"simulation.particle_radius=0.04", "simulation.kernel=wendland",
                                         "simulation.solver=\"wcsph\"", "simulation.gravity=[0,0,-1]",
                                         "simulation.fixed_dt=null", "fluid.blocks.0.max=[0.3,0.3,0.3]"});
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_EQ(r.scene->simulation.particleRadius, 0.04);
  EXPECT_EQ(r.scene->simulation.kernel, KernelType::WendlandC2);
  EXPECT_EQ(r.scene->simulation.gravity, SceneVec(0, 0, -1));
  EXPECT_EQ(r.scene->fluid.blocks[0].max, SceneVec(0.3, 0.3, 0.3));
  EXPECT_EQ(r.scene->overrides.size(), 6u);
}

TEST(SceneOverrides, CreatesKeysThatDoNotExistYet) {
  const SceneResult r = parse(kMinimal, {"simulation.cfl=0.2", "container.min=[0,0,0]", "container.max=[1,1,1]",
                                         "name=renamed"});
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_EQ(r.scene->simulation.cfl, 0.2);
  ASSERT_TRUE(r.scene->container.has_value());
  EXPECT_EQ(r.scene->name, "renamed");
}

TEST(SceneOverrides, ValidatesOverriddenValuesAndSaysWhereTheyCameFrom) {
  const auto e = errorsOf(kMinimal, {"simulation.particle_radius=-1", "simulation.cfll=1"});
  EXPECT_ERROR(e, "error: scene.json: simulation.particle_radius: must be > 0 m, got -1 (from --set)");
  EXPECT_ERROR(e, "simulation.cfll: unknown key (did you mean \"cfl\"?) (from --set)");
  // The string fallback: a typo'd number is a string, refused as one.
  EXPECT_ERROR(errorsOf(kMinimal, {"simulation.cfl=0,4"}),
               "simulation.cfl: expected a number, got string \"0,4\" (from --set)");
}

TEST(SceneOverrides, RefusesMalformedOverrides) {
  EXPECT_ERROR(errorsOf(kMinimal, {"simulation.cfl"}), "error: --set simulation.cfl: expected KEY=VALUE (no '=')");
  EXPECT_ERROR(errorsOf(kMinimal, {"=3"}), "error: --set =3: expected KEY=VALUE (the key is empty)");
  EXPECT_ERROR(errorsOf(kMinimal, {"simulation..cfl=3"}), "error: --set simulation..cfl=3: empty key in the path");
}

TEST(SceneOverrides, RefusesPathsThroughValuesThatAreNotObjects) {
  EXPECT_ERROR(errorsOf(kMinimal, {"simulation.duration.x=1"}),
               "error: --set simulation.duration.x=1: simulation.duration is a number, not an object or array");
  EXPECT_ERROR(errorsOf(kMinimal, {"fluid.blocks.x.min=1"}),
               "--set fluid.blocks.x.min=1: fluid.blocks is an array: expected an index, got \"x\"");
}

TEST(SceneOverrides, RefusesListIndicesOutOfRange) {
  EXPECT_ERROR(errorsOf(kMinimal, {"fluid.blocks.1.min=[0,0,0]"}),
               "error: --set fluid.blocks.1.min=[0,0,0]: index 1 is out of range: fluid.blocks has 1 entry");
}

TEST(SceneOverrides, CannotApplyToATopLevelThatIsNotAnObject) {
  EXPECT_ERROR(errorsOf("[]", {"a=1"}), "error: --set a=1: the scene's top level is not an object");
}

// Bodies

constexpr const char* kBodyScene = R"({
  "simulation": { "particle_radius": 0.05, "duration": 0.1 },
  "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.2, 0.2, 0.2] } ] },
  "bodies": [ BODIES ]
})";

std::string withBodies(const std::string& bodies) {
  std::string s = kBodyScene;
  s.replace(s.find("BODIES"), 6, bodies);
  return s;
}

TEST(SceneBodies, AcceptsPrimitiveBodiesAndRefusesThemOnlyWhenAskedTo) {
  const std::string brick =
      withBodies(R"({ "name": "brick", "shape": { "type": "box", "half_extents": [0.1, 0.05, 0.05] }, "density": 500 })");
  EXPECT_TRUE(parse(brick).ok()) << joined(errorsOf(brick));
  SceneReadOptions fluidOnly;
  fluidOnly.acceptBodies = false;
  const auto e = errorsOf(brick, {}, fluidOnly);
  ASSERT_EQ(e.size(), 1u) << joined(e);
  EXPECT_EQ(e[0], "error: scene.json: bodies: rigid bodies are not accepted here");
  EXPECT_TRUE(parse(withBodies("")).ok());  // an empty list is fine
}

TEST(SceneBodies, ReadsMeshFilesWhenTheSceneIsLoaded) {
  // A static obstacle may be any triangle soup; a dynamic one must be a
  // closed, outward-facing solid, and that is checked at load (exit 2), not
  // when the run starts. This tetrahedron's faces do not agree on a winding.
  const auto dir = tempDir("rock");
  std::ofstream(dir / "rock.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n";
  std::ofstream(dir / "scene.json") << withBodies(
      R"({ "name": "rock", "shape": { "type": "mesh", "file": "rock.obj" }, "dynamic": false })");
  const SceneResult r = loadScene(dir / "scene.json");
  EXPECT_TRUE(r.ok()) << joined(r.errors);
  std::ofstream(dir / "scene.json") << withBodies(
      R"({ "name": "rock", "shape": { "type": "mesh", "file": "rock.obj" }, "density": 2500 })");
  const SceneResult dynamic = loadScene(dir / "scene.json");
  ASSERT_EQ(dynamic.errors.size(), 1u) << joined(dynamic.errors);
  EXPECT_NE(dynamic.errors[0].find("bodies[0].shape.file: "), std::string::npos) << dynamic.errors[0];
  EXPECT_NE(dynamic.errors[0].find("not closed"), std::string::npos) << dynamic.errors[0];
  std::filesystem::remove_all(dir);
}

TEST(SceneBodies, ReadsEveryKeyOfABody) {
  SceneReadOptions accept;
  accept.acceptBodies = true;
  const SceneResult r = parse(withBodies(R"({
      "name": "brick", "shape": { "type": "box", "half_extents": [0.1, 0.05, 0.05] },
      "density": 500, "position": [0.5, 0.6, 0.25], "rotation": { "axis": [0, 0, 2], "angle_deg": 90 },
      "linear_velocity": [1, 0, 0], "angular_velocity": [0, 0, 3], "friction": 0.3, "restitution": 0.1 },
    { "name": "post", "shape": { "type": "cylinder", "radius": 0.05, "height": 0.5 }, "dynamic": false },
    { "name": "ball", "shape": { "type": "sphere", "radius": 0.05 }, "mass": 2 },
    { "name": "pill", "shape": { "type": "capsule", "radius": 0.05, "height": 0.1 }, "mass": 1 })"),
                              {}, accept);
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  const auto& b = r.scene->bodies;
  ASSERT_EQ(b.size(), 4u);
  EXPECT_EQ(b[0].name, "brick");
  EXPECT_EQ(b[0].shape.type, ShapeType::Box);
  EXPECT_EQ(b[0].shape.halfExtents, SceneVec(0.1, 0.05, 0.05));
  EXPECT_TRUE(b[0].dynamic);
  EXPECT_EQ(b[0].density, 500);
  EXPECT_FALSE(b[0].mass.has_value());
  EXPECT_EQ(b[0].position, SceneVec(0.5, 0.6, 0.25));
  EXPECT_NEAR(b[0].rotation.z(), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(b[0].rotation.w(), std::sqrt(0.5), 1e-12);
  EXPECT_EQ(b[0].linearVelocity, SceneVec(1, 0, 0));
  EXPECT_EQ(b[0].angularVelocity, SceneVec(0, 0, 3));
  EXPECT_EQ(b[0].friction, 0.3);
  EXPECT_EQ(b[0].restitution, 0.1);
  EXPECT_FALSE(b[1].dynamic);
  EXPECT_EQ(b[1].shape.type, ShapeType::Cylinder);
  EXPECT_EQ(b[1].shape.height, 0.5);
  EXPECT_EQ(b[1].friction, 0.5);
  EXPECT_EQ(b[1].restitution, 0);
  EXPECT_EQ(b[2].mass, 2);
  EXPECT_TRUE(b[2].dynamic);
  EXPECT_EQ(b[3].shape.type, ShapeType::Capsule);
}

TEST(SceneBodies, ReportsEveryProblemOfEveryBody) {
  const auto e = errorsOf(withBodies(R"(
    { "name": "a", "shape": { "type": "box", "half_extents": [0.1, -0.1, 0.1] }, "density": -3 },
    { "name": "a", "shape": { "type": "cube" }, "mass": 0 },
    { "name": "c", "shape": { "type": "sphere", "radius": 0.1, "height": 1 }, "density": 1, "mass": 1,
      "rotation": { "axis": [0, 0, 0], "angle_deg": 5 }, "restitution": 2, "frction": 1 },
    { "name": "d,e", "shape": { "type": "mesh" }, "dynamic": true },
    { "shape": { "type": "convex", "file": "missing.obj", "scale": -2 } },
    3)"));
  EXPECT_ERROR(e, "error: scene.json: bodies[0].shape.half_extents[1]: must be > 0 m, got -0.1");
  EXPECT_ERROR(e, "bodies[0].density: must be > 0 kg/m³, got -3");
  EXPECT_ERROR(e, "bodies[1].name: duplicate name \"a\" (also bodies[0].name)");
  EXPECT_ERROR(e, "bodies[1].shape.type: unknown shape type \"cube\" (expected box, sphere, capsule, cylinder, convex or mesh)");
  EXPECT_ERROR(e, "bodies[1].mass: must be > 0 kg, got 0");
  EXPECT_ERROR(e, "bodies[2].shape.height: not used by a sphere shape (a sphere takes radius)");
  EXPECT_ERROR(e, "bodies[2]: give density or mass, not both");
  EXPECT_ERROR(e, "bodies[2].rotation.axis: must not be zero");
  EXPECT_ERROR(e, "bodies[2].restitution: must be <= 1, got 2");
  EXPECT_ERROR(e, "bodies[2].frction: unknown key (did you mean \"friction\"?)");
  EXPECT_ERROR(e, "bodies[3].name: must not hold commas, quotes or control characters");
  EXPECT_ERROR(e, "bodies[3].shape.file: missing (required)");
  EXPECT_ERROR(e, "bodies[3].dynamic: a dynamic body needs density or mass");
  EXPECT_ERROR(e, "bodies[4].name: missing (required)");
  EXPECT_ERROR(e, "bodies[4].shape.file: cannot read the mesh file \"missing.obj\"", "no such file");
  EXPECT_ERROR(e, "bodies[4].shape.scale: must be > 0, got -2");
  EXPECT_ERROR(e, "bodies[5]: expected an object, got 3");
}

TEST(SceneBodies, ResolvesMeshFilesAgainstTheSceneFolder) {
  const auto dir = tempDir("mesh");
  std::ofstream(dir / "hull.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n";
  std::ofstream(dir / "scene.json") << withBodies(
      R"({ "name": "hull", "shape": { "type": "convex", "file": "hull.obj", "scale": [1, 2, 3] }, "mass": 1 })");
  // The file is found next to the scene and read (its hull has a volume).
  const SceneResult r = loadScene(dir / "scene.json");
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_EQ(r.scene->bodies[0].shape.file, dir / "hull.obj");
  EXPECT_EQ(r.scene->bodies[0].shape.scale, SceneVec(1, 2, 3));
  std::filesystem::remove_all(dir);
}

TEST(SceneBodies, OverridesReachIntoTheBodyList) {
  SceneReadOptions accept;
  accept.acceptBodies = true;
  const std::string text = withBodies(R"({ "name": "b", "shape": { "type": "sphere", "radius": 0.1 }, "density": 500 })");
  const SceneResult r = parse(text, {"bodies.0.density=800"}, accept);
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_EQ(r.scene->bodies[0].density, 800);
  EXPECT_ERROR(errorsOf(text, {"bodies.0.density=-1"}, accept),
               "bodies[0].density: must be > 0 kg/m³, got -1 (from --set)");
  EXPECT_ERROR(errorsOf(text, {"bodies.3.density=1"}, accept), "index 3 is out of range: bodies has 1 entry");
}

}  // namespace
}  // namespace flotsam::cli
