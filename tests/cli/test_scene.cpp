// The scene reader: defaults, every key, the files it reads, and --set
// overrides. Bad input is test_scene_errors.cpp, bodies test_scene_bodies.cpp.
#include "scene_test_util.h"

#include <flotsam/cli/scene.h>
#include <flotsam/cli/world_builder.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace flotsam::cli {
namespace {

using namespace scene_test;

// The scene was refused, and one of its errors says `message`.
::testing::AssertionResult refusedWith(const SceneResult& r, std::string_view message) {
  if (r.ok()) return ::testing::AssertionFailure() << "accepted; expected \"" << message << "\"";
  if (joined(r.errors).find(message) == std::string::npos)
    return ::testing::AssertionFailure() << "no \"" << message << "\" in: " << joined(r.errors);
  return ::testing::AssertionSuccess();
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

TEST(SceneDefaults, UsesDfsphUnlessTheSceneNamesWcsph) {
  // The format's default solver is dfsph; wcsph is taken when named.
  const SceneResult plain = parse(withSimulation(R"("cfl": 0.4)"));
  ASSERT_TRUE(plain.ok()) << joined(plain.errors);
  EXPECT_EQ(plain.scene->simulation.solver, "dfsph");
  const SceneResult wcsph = parse(withSimulation(R"("solver": "wcsph")"));
  ASSERT_TRUE(wcsph.ok()) << joined(wcsph.errors);
  EXPECT_EQ(wcsph.scene->simulation.solver, "wcsph");
  const SceneResult named =
      parse(withSimulation(R"("solver": "dfsph", "max_divergence_error": 0.0005)"));
  ASSERT_TRUE(named.ok()) << joined(named.errors);
  EXPECT_EQ(named.scene->simulation.solver, "dfsph");
  EXPECT_EQ(named.scene->simulation.maxDivergenceError, 0.0005);
  EXPECT_ERROR(errorsOf(withSimulation(R"("max_divergence_error": 0)")),
               "simulation.max_divergence_error: must be > 0, got 0");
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

TEST(SceneParsing, ReadsTheArtificialViscosityAndRefusesItOutOfRange) {
  const auto with = [](const std::string& alpha) {
    return parse(R"({ "simulation": { "particle_radius": 0.02, "duration": 0.1 },
      "fluid": { "viscosity": 1e-6, "artificial_viscosity": )" +
                 alpha + R"(, "blocks": [ { "min": [0,0,0], "max": [0.2,0.2,0.2] } ] } })");
  };
  SceneResult r = parse(kMinimal);
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_EQ(r.scene->fluid.artificialViscosity, 0.0) << "off by default";
  r = with("0.3");
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_EQ(r.scene->fluid.artificialViscosity, 0.3);
  r = with("11");
  EXPECT_TRUE(refusedWith(r, "fluid.artificial_viscosity: must be at most 10, got 11"));
  r = with("-0.1");
  EXPECT_TRUE(refusedWith(r, "fluid.artificial_viscosity: must be >= 0"));
}

TEST(SceneParsing, ReadsTheAddedMassAndRefusesItOutOfRange) {
  const auto with = [](const std::string& c) {
    return parse(R"({ "simulation": { "particle_radius": 0.02, "duration": 0.1, "added_mass": )" +
                 c +
                 R"( }, "fluid": { "blocks": [ { "min": [0,0,0], "max": [0.2,0.2,0.2] } ] } })");
  };
  SceneResult r = parse(kMinimal);
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_EQ(r.scene->simulation.addedMass, coupling::kDefaultAddedMass) << "the library's default";
  r = with("0");
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_EQ(r.scene->simulation.addedMass, 0.0);
  r = with("10.5");
  EXPECT_TRUE(refusedWith(r, "simulation.added_mass: must be at most 10, got 10.5"));
  r = with("-1");
  EXPECT_TRUE(refusedWith(r, "simulation.added_mass: must be >= 0"));
}

TEST(SceneParsing, ReadsVorticityAsTrueFalseOrTheModelsSettings) {
  const auto withModel = [](const std::string& model) {
    return parse(R"({ "simulation": { "particle_radius": 0.02, "duration": 0.1 },
      "fluid": { "vorticity": )" +
                 model + R"(, "blocks": [ { "min": [0,0,0], "max": [0.2,0.2,0.2] } ] } })");
  };
  SceneResult r = parse(kMinimal);
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_FALSE(r.scene->fluid.vorticity) << "off by default";
  EXPECT_FALSE(fluidDefFromScene(*r.scene).vorticity);
  r = withModel("false");
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_FALSE(r.scene->fluid.vorticity);
  r = withModel("true");
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  ASSERT_TRUE(r.scene->fluid.vorticity);
  EXPECT_EQ(r.scene->fluid.vorticity->coefficient, double(VorticityDef{}.coefficient));
  r = withModel(R"({ "coefficient": 0.002, "angular_viscosity": 0.001 })");
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  ASSERT_TRUE(r.scene->fluid.vorticity);
  const FluidDef def = fluidDefFromScene(*r.scene);
  ASSERT_TRUE(def.vorticity);
  EXPECT_EQ(def.vorticity->coefficient, Real(0.002));
  EXPECT_EQ(def.vorticity->inertia, VorticityDef{}.inertia);
  EXPECT_EQ(def.vorticity->angularViscosity, Real(0.001));
  EXPECT_TRUE(r.scene->warnings.empty()) << joined(r.scene->warnings);
  r = withModel(R"({ "coefficient": 0.03 })");  // past twice the default viscosity, 0.01
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_NE(
      joined(r.scene->warnings).find("fluid.vorticity.coefficient: 0.03 m²/s is more than twice"),
      std::string::npos)
      << joined(r.scene->warnings);
  r = withModel(R"({ "inertia": 0, "angular_viscosity": -1, "spin": 2 })");
  EXPECT_FALSE(r.ok());
  for (const char* problem :
       {"fluid.vorticity.inertia: must be > 0 m²",
        "fluid.vorticity.angular_viscosity: must be >= 0", "fluid.vorticity.spin"})
    EXPECT_NE(joined(r.errors).find(problem), std::string::npos) << joined(r.errors);
  r = withModel("0.01");
  EXPECT_TRUE(refusedWith(r, "fluid.vorticity: expected true, false or an object"));
}

TEST(SceneParsing, ReadsTheSurfaceTensionModelAndTheAdhesionOfWallsAndBodies) {
  const auto with =
      [](const std::string& fluid, const std::string& container, const std::string& body) {
        return parse(R"({ "simulation": { "particle_radius": 0.02, "duration": 0.1 },
      "fluid": { )" + fluid +
                     R"( "blocks": [ { "min": [0,0,0], "max": [0.2,0.2,0.2] } ] },
      "container": { "min": [0,0,0], "max": [1,1,1] )" +
                     container + R"( },
      "bodies": [ { "name": "b", "shape": { "type": "sphere", "radius": 0.05 },
                    "position": [0.5, 0.6, 0.5] )" +
                     body + R"( } ] })");
      };
  SceneResult r = with("", "", "");
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_EQ(r.scene->fluid.surfaceTensionModel, "becker2007") << "the contract's cohesion";
  EXPECT_EQ(r.scene->container->adhesion, 0.0) << "no adhesion by default";
  EXPECT_EQ(r.scene->bodies[0].adhesion, 0.0);
  r = with(R"("surface_tension_model": "akinci2013", "surface_tension": 2,)", R"(, "adhesion": 5)",
           R"(, "adhesion": 7)");
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_EQ(r.scene->fluid.surfaceTensionModel, "akinci2013");
  EXPECT_EQ(r.scene->container->adhesion, 5.0);
  EXPECT_EQ(r.scene->bodies[0].adhesion, 7.0);
  r = with(R"("surface_tension_model": "akinci",)", R"(, "adhesion": -1)", R"(, "adhesion": -2)");
  EXPECT_FALSE(r.ok());
  for (const char* message :
       {"fluid.surface_tension_model: unknown surface tension model \"akinci\" (available: "
        "becker2007 or akinci2013)",
        "container.adhesion: must be >= 0", "bodies[0].adhesion: must be >= 0"})
    EXPECT_NE(joined(r.errors).find(message), std::string::npos) << joined(r.errors);
}

TEST(SceneParsing, ReadsAirDragAsTrueFalseOrTheAirsSettings) {
  const auto withAir = [](const std::string& air) {
    return parse(R"({ "simulation": { "particle_radius": 0.02, "duration": 0.1 },
      "fluid": { "air_drag": )" +
                 air + R"(, "blocks": [ { "min": [0,0,0], "max": [0.2,0.2,0.2] } ] } })");
  };
  SceneResult r = parse(kMinimal);
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_FALSE(r.scene->fluid.airDrag) << "off by default";
  r = withAir("false");
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_FALSE(r.scene->fluid.airDrag);
  r = withAir("true");
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  ASSERT_TRUE(r.scene->fluid.airDrag);
  EXPECT_EQ(r.scene->fluid.airDrag->airDensity, 1.2041);
  r = withAir(R"({ "wind": [3, 0, 1], "air_density": 1.0, "liquid_viscosity": 0.002 })");
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  ASSERT_TRUE(r.scene->fluid.airDrag);
  EXPECT_EQ(r.scene->fluid.airDrag->wind, SceneVec(3, 0, 1));
  EXPECT_EQ(r.scene->fluid.airDrag->airDensity, 1.0);
  EXPECT_EQ(r.scene->fluid.airDrag->liquidViscosity, 0.002);
  EXPECT_EQ(r.scene->fluid.airDrag->liquidSurfaceTension, 0.0724);
  r = withAir(R"({ "air_density": -1, "gust": 2 })");
  EXPECT_TRUE(refusedWith(r, "fluid.air_drag.air_density: must be > 0 kg/m³, got -1"));
  EXPECT_NE(joined(r.errors).find("fluid.air_drag.gust"), std::string::npos) << joined(r.errors);
  r = withAir("2");
  EXPECT_TRUE(refusedWith(r, "fluid.air_drag: expected true, false or an object"));
}

TEST(SceneParsing, AcceptsNullForOptionalStiffnessAndFixedDt) {
  const SceneResult r = parse(withSimulation(R"("stiffness": null, "fixed_dt": null)"));
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_FALSE(r.scene->simulation.stiffness.has_value());
  EXPECT_FALSE(r.scene->simulation.fixedDt.has_value());
}

TEST(SceneParsing, CountsLatticePointsAsTheFormatSays) {
  // "a 0.3 m block at r = 0.0125 holds exactly 12 particles along that axis"
  EXPECT_EQ(blockLatticeCount({SceneVec(0, 0, 0), SceneVec(0.3, 0.3, 0.3)}, 0.0125),
            12u * 12u * 12u);
  EXPECT_EQ(blockLatticeCount({SceneVec(0, 0, 0), SceneVec(0.1, 0.2, 0.3)}, 0.05), 1u * 2u * 3u);
  EXPECT_EQ(blockLatticeCount({SceneVec(0, 0, 0), SceneVec(0.09, 1, 1)}, 0.05), 0u);
}

TEST(SceneFiles, ReportsAMissingFileOrAFolder) {
  const SceneResult missing = loadScene("/nonexistent/scene.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_ERROR(missing.errors,
               "error: /nonexistent/scene.json: cannot read the scene: no such file");
  const SceneResult folder = loadScene(std::filesystem::temp_directory_path());
  ASSERT_FALSE(folder.ok());
  EXPECT_ERROR(folder.errors, "cannot read the scene: it is a folder");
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
  const SceneResult r =
      parse(kMinimal, {"simulation.particle_radius=0.04", "simulation.kernel=wendland",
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
  const SceneResult r = parse(kMinimal, {"simulation.cfl=0.2", "container.min=[0,0,0]",
                                         "container.max=[1,1,1]", "name=renamed"});
  ASSERT_TRUE(r.ok()) << joined(r.errors);
  EXPECT_EQ(r.scene->simulation.cfl, 0.2);
  ASSERT_TRUE(r.scene->container.has_value());
  EXPECT_EQ(r.scene->name, "renamed");
}

TEST(SceneOverrides, ValidatesOverriddenValuesAndSaysWhereTheyCameFrom) {
  const auto e = errorsOf(kMinimal, {"simulation.particle_radius=-1", "simulation.cfll=1"});
  EXPECT_ERROR(e,
               "error: scene.json: simulation.particle_radius: must be > 0 m, got -1 (from --set)");
  EXPECT_ERROR(e, "simulation.cfll: unknown key (did you mean \"cfl\"?) (from --set)");
  // The string fallback: a typo'd number is a string, refused as one.
  EXPECT_ERROR(errorsOf(kMinimal, {"simulation.cfl=0,4"}),
               "simulation.cfl: expected a number, got string \"0,4\" (from --set)");
}

TEST(SceneOverrides, RefusesMalformedOverrides) {
  EXPECT_ERROR(errorsOf(kMinimal, {"simulation.cfl"}),
               "error: --set simulation.cfl: expected KEY=VALUE (no '=')");
  EXPECT_ERROR(errorsOf(kMinimal, {"=3"}),
               "error: --set =3: expected KEY=VALUE (the key is empty)");
  EXPECT_ERROR(errorsOf(kMinimal, {"simulation..cfl=3"}),
               "error: --set simulation..cfl=3: empty key in the path");
}

TEST(SceneOverrides, RefusesPathsThroughValuesThatAreNotObjects) {
  EXPECT_ERROR(errorsOf(kMinimal, {"simulation.duration.x=1"}),
               "error: --set simulation.duration.x=1: simulation.duration is a number, not an "
               "object or array");
  EXPECT_ERROR(
      errorsOf(kMinimal, {"fluid.blocks.x.min=1"}),
      "--set fluid.blocks.x.min=1: fluid.blocks is an array: expected an index, got \"x\"");
}

TEST(SceneOverrides, RefusesListIndicesOutOfRange) {
  EXPECT_ERROR(
      errorsOf(kMinimal, {"fluid.blocks.1.min=[0,0,0]"}),
      "error: --set fluid.blocks.1.min=[0,0,0]: index 1 is out of range: fluid.blocks has 1 entry");
}

TEST(SceneOverrides, CannotApplyToATopLevelThatIsNotAnObject) {
  EXPECT_ERROR(errorsOf("[]", {"a=1"}), "error: --set a=1: the scene's top level is not an object");
}

}  // namespace
}  // namespace flotsam::cli
