// Highly viscous material through the shipped scenes: assets/scenes/mud.json,
// mud at ν = 2 m²/s under the implicit viscosity (Weiler et al. 2018) with a
// light crate riding on it, a free body whose friction limit
// (freeBodyFrictionKeep) the solve takes into its matrix; and
// assets/scenes/honey.json, a viscous thread falling from a tap. And the
// air drag's shipped scene, assets/scenes/spray.json: a jet in a wind.
#include <flotsam/cli/runner.h>
#include <flotsam/cli/scene.h>
#include <flotsam/cli/world_builder.h>

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace flotsam::cli {
namespace {

namespace fs = std::filesystem;

TEST(MudScene, SlumpsAndCarriesItsCrateAtStokesSpeedsUnderTheImplicitViscosity) {
  // The scene's first 0.2 s (50 steps of 4 ms, ν dt/h² = 13): a 0.35 m
  // column of mud at ν = 2 m²/s slumps with a 600 kg/m³ crate on its top.
  // Truth: at this viscosity the slump is a Stokes flow (Re = U H/ν ≈ 0.02),
  // driven by gravity alone; no part of it can outrun the fastest such flow
  // of a layer as deep as the column, a film H = 0.35 m thick falling down
  // a vertical wall, whose free surface moves at g H²/(2ν) = 0.30 m/s (the
  // crate, released 5 mm above the mud, is reported, not bound by it: its
  // first fall is not a Stokes flow). With the friction limit applied after
  // the solve, the wall pairs it scaled no longer balanced the fluid pairs
  // the solve had matched them with, and particles beside the crate were
  // thrown off at 5.0 m/s within the 0.2 s.
  constexpr double kSeconds = 0.2;
  const fs::path file = fs::path(FLOTSAM_ASSETS_DIR) / "scenes" / "mud.json";
  const std::vector<std::string> overrides = {"simulation.duration=" + std::to_string(kSeconds),
                                              "simulation.output_fps=100"};
  const SceneResult parsed = loadScene(file, overrides);
  for (const std::string& e : parsed.errors) ADD_FAILURE() << e;
  ASSERT_TRUE(parsed.ok());
  const Scene& scene = *parsed.scene;
  ASSERT_EQ(scene.fluid.viscositySolver, "implicit");
  ASSERT_EQ(scene.bodies.size(), 1u);
  const double nu = scene.fluid.viscosity, g = 9.81;
  double height = 0;
  for (const auto& block : scene.fluid.blocks)
    height = std::max(height, double(block.max.y() - block.min.y()));
  const double stokesBound = g * height * height / (2 * nu);

  RunOptions options;
  options.outDir = fs::temp_directory_path() / ("flotsam_test_mud_" + std::to_string(::getpid()));
  fs::remove_all(options.outDir);
  options.threads = 2;
  double fastestFluid = 0, fastestCrate = 0;
  std::size_t frames = 0;
  options.onFrame = [&](const SceneWorld& w, double) {
    for (const Vec3& v : w.world->velocities())
      fastestFluid = std::max(fastestFluid, double(v.norm()));
    for (const BodyPose& pose : bodyPoses(w))
      fastestCrate = std::max(fastestCrate, double(pose.linearVelocity.norm()));
    ++frames;
  };
  const RunResult run = runScene(scene, options);
  fs::remove_all(options.outDir);
  std::printf(
      "[ measured ] mud for %.1f s: fastest fluid %.3f m/s, crate %.3f m/s (Stokes bound %.2f "
      "m/s), max density error %.2f%%, %llu unconverged steps, %zu frames\n",
      kSeconds, fastestFluid, fastestCrate, stokesBound, 100 * run.summary.maxDensityError,
      static_cast<unsigned long long>(run.summary.unconvergedSteps), frames);
  ASSERT_EQ(run.status, RunStatus::Ok) << run.message;
  EXPECT_GE(frames, 19u);
  EXPECT_EQ(run.summary.unconvergedSteps, 0u);
  EXPECT_LT(fastestFluid, stokesBound);
}

TEST(HoneyScene, FallsSlowerThanFreeFallAndKeepsEveryParticleItsTapGave) {
  // The scene's first 2 s: a thread at ν = 11 m²/s leaves a tap 0.9 m up
  // at 0.56 m/s and lands on the floor. Truths: viscosity only dissipates,
  // so no particle is faster than a free fall from the tap,
  // √(v0² + 2 g H); and nothing leaves the container or is lost: every
  // particle in the world is one the tap gave. (A few steps reach a
  // solver's cap as broken-off pieces land, 10 in these 2 s; they are
  // counted, not asserted: README, "Highly viscous materials".)
  constexpr double kSeconds = 2;
  const fs::path file = fs::path(FLOTSAM_ASSETS_DIR) / "scenes" / "honey.json";
  const std::vector<std::string> overrides = {"simulation.duration=" + std::to_string(kSeconds)};
  const SceneResult parsed = loadScene(file, overrides);
  for (const std::string& e : parsed.errors) ADD_FAILURE() << e;
  ASSERT_TRUE(parsed.ok());
  const Scene& scene = *parsed.scene;
  ASSERT_EQ(scene.fluid.viscositySolver, "implicit");
  ASSERT_EQ(scene.fluid.emitters.size(), 1u);
  const EmitterSettings& tap = scene.fluid.emitters.front();
  const double g = 9.81, height = double(tap.center.y());
  const double freeFall = std::sqrt(tap.speed * tap.speed + 2 * g * height);

  RunOptions options;
  options.outDir = fs::temp_directory_path() / ("flotsam_test_honey_" + std::to_string(::getpid()));
  fs::remove_all(options.outDir);
  options.threads = 2;
  double fastest = 0;
  std::size_t count = 0;
  std::uint64_t emitted = 0;
  options.onFrame = [&](const SceneWorld& w, double) {
    for (const Vec3& v : w.world->velocities()) fastest = std::max(fastest, double(v.norm()));
    count = w.world->particleCount();
    emitted = w.world->emittedParticles();
  };
  const RunResult run = runScene(scene, options);
  fs::remove_all(options.outDir);
  std::printf(
      "[ measured ] honey for %.1f s: fastest %.3f m/s (free fall from the tap %.3f), "
      "%zu particles of %llu emitted, %llu unconverged steps\n",
      kSeconds, fastest, freeFall, count, static_cast<unsigned long long>(emitted),
      static_cast<unsigned long long>(run.summary.unconvergedSteps));
  ASSERT_EQ(run.status, RunStatus::Ok) << run.message;
  EXPECT_GT(emitted, 1000u);
  EXPECT_EQ(count, emitted);
  EXPECT_LT(fastest, freeFall);
}

// The spray scene's jet, shot straight up, in its 6 m/s wind and in still
// air, 1 s. Truths: gravity is vertical and the pressure and viscosity
// between particles are pair forces, so in still air the airborne water
// keeps the zero horizontal momentum it started with (the jet never
// reaches a wall); in the wind the drag ½ ρ_a C_D A |v_a − v| (v_a − v)
// pushes each droplet towards the wind's velocity and no further, so its
// mean downwind speed lies between 0 and the wind's.
double airborneMeanDownwindSpeed(const std::vector<std::string>& extra) {
  const fs::path file = fs::path(FLOTSAM_ASSETS_DIR) / "scenes" / "spray.json";
  std::vector<std::string> overrides = {"simulation.duration=1"};
  overrides.insert(overrides.end(), extra.begin(), extra.end());
  const SceneResult parsed = loadScene(file, overrides);
  for (const std::string& e : parsed.errors) ADD_FAILURE() << e;
  if (!parsed.ok()) return std::nan("");
  RunOptions options;
  options.outDir = fs::temp_directory_path() / ("flotsam_test_spray_" + std::to_string(::getpid()));
  fs::remove_all(options.outDir);
  options.threads = 2;
  double mean = std::nan("");
  options.onFrame = [&](const SceneWorld& w, double) {
    double sum = 0;
    std::size_t count = 0;
    const auto x = w.world->positions();
    const auto v = w.world->velocities();
    for (std::size_t i = 0; i < x.size(); ++i)
      if (x[i].y() > Real(0.1)) {
        sum += double(v[i].x());
        ++count;
      }
    mean = count ? sum / double(count) : std::nan("");
  };
  const RunResult run = runScene(*parsed.scene, options);
  fs::remove_all(options.outDir);
  EXPECT_EQ(run.status, RunStatus::Ok) << run.message;
  return mean;
}

TEST(SprayScene, IsBlownDownwindNoFasterThanTheWindAndKeepsStillWhereTheAirIs) {
  const double windy = airborneMeanDownwindSpeed({});
  const double still = airborneMeanDownwindSpeed({"fluid.air_drag.wind=[0,0,0]"});
  std::printf(
      "[ measured ] spray at 1 s: airborne water's mean downwind speed %.3f m/s in the "
      "6 m/s wind, %.4f m/s in still air\n",
      windy, still);
  EXPECT_GT(windy, 0.1);  // clear of still air's ±0.02
  EXPECT_LT(windy, 6.0);
  EXPECT_NEAR(still, 0, 0.02);
}

}  // namespace
}  // namespace flotsam::cli
