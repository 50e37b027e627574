// The scene reader on bad input: every class of it, each message naming the
// file, the key path and the problem, every problem reported, and inputs
// that must not crash it.
#include "scene_test_util.h"

#include <flotsam/cli/scene.h>

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace flotsam::cli {
namespace {

using namespace scene_test;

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
  EXPECT_ERROR(errorsOf("[1, 2, 3]"),
               "error: scene.json: expected a JSON object at the top level, got an array of 3");
  EXPECT_ERROR(errorsOf("42"), "expected a JSON object at the top level, got 42");
}

TEST(SceneErrors, ReportsWrongTypesWithWhatWasFound) {
  const auto e = errorsOf(
      withSimulation(R"("cfl": "fast", "gravity": [0, "down", 0], "max_iterations": true)"));
  EXPECT_ERROR(e, "error: scene.json: simulation.cfl: expected a number, got string \"fast\"");
  EXPECT_ERROR(e, "simulation.gravity[1]: expected a number, got string \"down\"");
  EXPECT_ERROR(e, "simulation.max_iterations: expected a number, got true");
  EXPECT_ERROR(errorsOf(withSimulation(R"("sleep": 1)")),
               "simulation.sleep: expected true or false, got 1");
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
  const auto e =
      errorsOf(withSimulation(R"("partcle_radius": 0.05, "dtmax": 0.01, "colour": "blue")"));
  EXPECT_ERROR(e, "simulation.partcle_radius: unknown key (did you mean \"particle_radius\"?)");
  EXPECT_ERROR(e, "simulation.dtmax: unknown key (did you mean \"dt_max\"?)");
  EXPECT_ERROR(e, "simulation.colour: unknown key");
  EXPECT_FALSE(hasLine(e, {"colour", "did you mean"}));
}

TEST(SceneErrors, SaysWhereAKeyInTheWrongSectionBelongs) {
  const auto e = errorsOf(withSimulation(R"("rest_density": 1000)"));
  EXPECT_ERROR(e, "simulation.rest_density: unknown key (it belongs in fluid)");
  const auto f = errorsOf(
      R"({ "particle_radius": 0.05, "simulation": { "particle_radius": 0.05, "duration": 1 },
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
  const char* members;  // JSON members for `simulation`, or for `fluid` when fluid is true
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
        RangeCase{R"("output_fps": 0)", false,
                  "simulation.output_fps: must be > 0 frames/s, got 0"},
        RangeCase{R"("max_density_error": 0)", false,
                  "simulation.max_density_error: must be > 0, got 0"},
        RangeCase{R"("stiffness": -5)", false, "simulation.stiffness: must be > 0 m²/s², got -5"},
        RangeCase{R"("max_iterations": 0)", false,
                  "simulation.max_iterations: must be >= 1, got 0"},
        RangeCase{R"("max_iterations": 2.5)", false,
                  "simulation.max_iterations: must be a whole number, got 2.5"},
        RangeCase{R"("max_iterations": 1e12)", false,
                  "simulation.max_iterations: must be <= 2147483647, got 1e+12"},
        RangeCase{R"("fixed_dt": 0)", false,
                  "simulation.fixed_dt: must be > 0 s (or null for the adaptive step), got 0"},
        RangeCase{R"("rest_density": -3)", true, "fluid.rest_density: must be > 0 kg/m³, got -3"},
        RangeCase{R"("viscosity": -0.01)", true, "fluid.viscosity: must be >= 0 m²/s, got -0.01"},
        RangeCase{R"("surface_tension": -1)", true,
                  "fluid.surface_tension: must be >= 0, got -1"}));

TEST(SceneErrors, RefusesNonPositiveRadiusAndDuration) {
  const auto e = errorsOf(R"({ "simulation": { "particle_radius": 0, "duration": -1 },
                              "fluid": { "blocks": [ { "min": [0,0,0], "max": [1,1,1] } ] } })");
  EXPECT_ERROR(e, "simulation.particle_radius: must be > 0 m, got 0");
  EXPECT_ERROR(e, "simulation.duration: must be > 0 s, got -1");
}

TEST(SceneErrors, RefusesUnknownKernelsAndSolvers) {
  EXPECT_ERROR(errorsOf(withSimulation(R"("kernel": "quintic")")),
               "error: scene.json: simulation.kernel: unknown kernel \"quintic\" (expected cubic "
               "or wendland)");
  EXPECT_ERROR(errorsOf(withSimulation(R"("solver": "pcisph")")),
               "simulation.solver: unknown solver \"pcisph\" (available: wcsph or dfsph)");
  EXPECT_ERROR(errorsOf(R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 },
    "fluid": { "viscosity_solver": "weiler", "blocks": [ { "min": [0,0,0], "max": [1,1,1] } ] } })"),
               "fluid.viscosity_solver: unknown viscosity solver \"weiler\" (available: "
               "explicit or implicit)");
}

TEST(SceneErrors, RefusesBoxesWithMinNotBelowMax) {
  const auto e = errorsOf(R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 },
    "fluid": { "blocks": [ { "min": [0, 0.5, 0], "max": [1, 0.2, 1] } ] },
    "container": { "min": [0, 0, 0], "max": [1, 1, 0] } })");
  EXPECT_ERROR(e, "fluid.blocks[0]: min must be < max on every axis, got y 0.5 >= 0.2");
  EXPECT_ERROR(e, "container: min must be < max on every axis, got z 0 >= 0");
}

// Bullet never moves a static body: a velocity given to one was reported in
// bodies.csv as motion and stirred the fluid as a moving wall.
TEST(SceneErrors, RefusesAVelocityOnAStaticBody) {
  const std::string scene = R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 },
    "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.4, 0.2, 0.4] } ] },
    "container": { "min": [0, 0, 0], "max": [1, 1, 1] },
    "bodies": [
      { "name": "post", "shape": { "type": "box", "half_extents": [0.1, 0.1, 0.1] },
        "position": [0.7, 0.2, 0.5], "linear_velocity": [2, 0, 0] },
      { "name": "pier", "dynamic": false, "shape": { "type": "sphere", "radius": 0.1 },
        "position": [0.7, 0.6, 0.5], "angular_velocity": [0, 50, 0] },
      { "name": "still", "shape": { "type": "sphere", "radius": 0.05 },
        "position": [0.2, 0.6, 0.2], "linear_velocity": [0, 0, 0] },
      { "name": "crate", "density": 500, "shape": { "type": "sphere", "radius": 0.05 },
        "position": [0.5, 0.6, 0.2], "linear_velocity": [1, 0, 0] } ] })";
  const auto e = errorsOf(scene);
  ASSERT_EQ(e.size(), 2u) << joined(e);
  EXPECT_ERROR(e, "bodies[0].linear_velocity: a static body");
  EXPECT_ERROR(e, "bodies[1].angular_velocity: a static body");
}

TEST(SceneErrors, RefusesFluidOutsideTheContainer) {
  const auto e = errorsOf(R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 },
    "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.2, 0.2, 0.2] },
                           { "min": [-0.1, 0, 0], "max": [0.2, 1.5, 0.2] } ] },
    "container": { "min": [0, 0, 0], "max": [1, 1, 1] } })");
  ASSERT_EQ(e.size(), 1u) << joined(e);
  EXPECT_ERROR(e,
               "fluid.blocks[1]: lies outside the container: min.x = -0.1 < container.min.x = 0, "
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
  EXPECT_ERROR(
      errorsOf(
          R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 }, "fluid": { "blocks": [] } })"),
      "fluid.blocks: the scene has no fluid");
  EXPECT_ERROR(errorsOf(R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 },
                            "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.09, 1, 1] } ] } })"),
               "fluid.blocks: the blocks hold no fluid particles at particle_radius = 0.05 m");
}

TEST(SceneErrors, AcceptsEmittersWithoutBlocks) {
  // fluid.blocks defaults to []: a scene may start empty and fill from an
  // emitter; only a scene with neither blocks nor emitters is refused.
  const std::string emitter =
      R"("emitters": [ { "center": [0.5, 0.5, 0.5], "normal": [0, -1, 0], "radius": 0.1, "speed": 1 } ])";
  for (const std::string& fluid : {"{ " + emitter + " }", R"({ "blocks": [], )" + emitter + " }"}) {
    const SceneResult r = parse(R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 },
      "container": { "min": [0, 0, 0], "max": [1, 1, 1] }, "fluid": )" +
                                fluid + " }");
    ASSERT_TRUE(r.ok()) << joined(r.errors);
    EXPECT_TRUE(r.scene->fluid.blocks.empty());
    EXPECT_EQ(r.scene->fluid.emitters.size(), 1u);
  }
}

TEST(SceneErrors, RefusesNumbersTooLargeForADouble) {
  // nlohmann refuses them while parsing (out_of_range.406, no position given).
  const auto e = errorsOf("{\n  \"simulation\": { \"cfl\": 1e999 } }");
  ASSERT_EQ(e.size(), 1u) << joined(e);
  EXPECT_ERROR(
      e, "error: scene.json: line 2, column 26: malformed JSON: number overflow parsing '1e999'");
  EXPECT_ERROR(errorsOf(withSimulation(R"("gravity": [0, -1e999, 0])")),
               "malformed JSON: number overflow");
  // Through --set the value is not JSON, so it is a string, refused as one.
  EXPECT_ERROR(errorsOf(kMinimal, {"simulation.cfl=1e999"}),
               "simulation.cfl: expected a number, got string \"1e999\" (from --set)");
}

TEST(SceneErrors, RefusesScenesTooLargeToHold) {
  EXPECT_ERROR(errorsOf(R"({ "simulation": { "particle_radius": 1e-6, "duration": 0.1 },
                            "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [1, 1, 1] } ] } })"),
               "fluid.blocks: the blocks hold about 1.25e+17 particles", "more than 2e+09");
  // Past the 2⁶⁴ the lattice count saturates at, the volume's estimate.
  EXPECT_ERROR(errorsOf(R"({ "simulation": { "particle_radius": 1e-9, "duration": 0.1 },
                            "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [1, 1, 1] } ] } })"),
               "fluid.blocks: the blocks hold about 1.25e+26 particles", "more than 2e+09");
  EXPECT_ERROR(errorsOf(withSimulation(R"("output_fps": 1e30)")),
               "simulation.output_fps: duration × output_fps asks for");
  EXPECT_ERROR(errorsOf(R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1 },
                            "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.2, 0.2, 0.2] } ] },
                            "container": { "min": [0, 0, 0], "max": [1e6, 1e6, 1e6] } })"),
               "container: its walls would take about");
}

TEST(SceneErrors, RefusesKeysWrittenTwice) {
  const auto e = errorsOf(
      R"({ "simulation": { "particle_radius": 0.05, "duration": 0.1, "cfl": 0.4, "cfl": 4 },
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
  const auto e = errorsOf(
      R"({ "simulation": { "particle_radius": -1, "duration": 0, "kernel": "x", "oops": 1 },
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
  EXPECT_FALSE(
      parse(
          R"({"simulation": {"particle_radius": 1e308, "duration": 1e308}, "fluid": {"blocks": [{"min": [-1e308,-1e308,-1e308], "max": [1e308,1e308,1e308]}]}})")
          .ok());
  EXPECT_FALSE(
      parse(R"({"simulation": {"particle_radius": 18446744073709551616, "duration": -0}})").ok());
  // A raw control character in a key: nlohmann refuses it; the message must
  // not carry it to the terminal.
  const auto e = errorsOf(std::string("{\"a\x01\": 1}"));
  EXPECT_ERROR(e, "malformed JSON");
  for (const std::string& line : e)
    for (char c : line) EXPECT_GE(static_cast<unsigned char>(c), 0x20) << line;
}

}  // namespace
}  // namespace flotsam::cli
