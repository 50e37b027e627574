// Strong coupling through scene files, under the default solver (no solver
// key): bodies stacked in a filled tank, resting on each other and on the
// floor, with Bullet's contacts between them and the fluid around; and every
// shipped scene with bodies.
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

TEST(Stack, StaysStackedForTenSecondsWhenATwoDenseBoxRestsOnAThreeDenseBoxOnTheFloor) {
  // A 3 ρ0 box (0.16 × 0.06 × 0.16 m) on the floor of a tank filled 0.2 m
  // deep, a 2 ρ0 box (0.1 × 0.06 × 0.1 m) resting centred on it, both
  // released at rest. Truths: each weighs more than the water it displaces,
  // and nothing pushes sideways (the scene is symmetric about them), so for
  // 10 s the top box stays over the bottom one (centres within r/4
  // horizontally, the target of issue "bodies at the right height") and
  // both stay where they rest (heights within r/4).
  const std::string text = R"({
    "name": "stack",
    "simulation": { "particle_radius": 0.0125, "duration": 10.0, "output_fps": 10 },
    "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.3, 0.2, 0.3] } ] },
    "container": { "min": [0, 0, 0], "max": [0.3, 0.4, 0.3] },
    "bodies": [
      { "name": "bottom", "shape": { "type": "box", "half_extents": [0.08, 0.03, 0.08] }, "density": 3000,
        "position": [0.15, 0.03, 0.15] },
      { "name": "top", "shape": { "type": "box", "half_extents": [0.05, 0.03, 0.05] }, "density": 2000,
        "position": [0.15, 0.09, 0.15] } ]
  })";
  const SceneResult parsed = parseSceneText(text, "stack.json", {});
  ASSERT_TRUE(parsed.ok());
  const Scene& scene = *parsed.scene;
  ASSERT_EQ(scene.simulation.solver, "dfsph") << "the default solver";
  const double r = scene.simulation.particleRadius;
  RunOptions options;
  options.outDir = fs::temp_directory_path() / ("flotsam_test_stack_" + std::to_string(::getpid()));
  fs::remove_all(options.outDir);
  options.threads = 2;
  double worstDrift = 0, worstTop = 0, worstBottom = 0;
  std::size_t frames = 0;
  options.onFrame = [&](const SceneWorld& w, double) {
    const std::vector<BodyPose> poses = bodyPoses(w);
    if (poses.size() != 2) return;
    const Vec3 b = poses[0].position, t = poses[1].position;
    worstDrift = std::max(
        worstDrift, double(Eigen::Vector2f(float(t.x() - b.x()), float(t.z() - b.z())).norm()));
    worstTop = std::max(worstTop, std::abs(double(t.y()) - 0.09));
    worstBottom = std::max(worstBottom, std::abs(double(b.y()) - 0.03));
    ++frames;
  };
  const RunResult run = runScene(scene, options);
  fs::remove_all(options.outDir);
  std::printf(
      "[ measured ] stack over 10 s: top's drift off the bottom %.4f m (%.2f r), heights off rest: "
      "top "
      "%.4f m, bottom %.4f m, %zu frames, %.1f iterations per step\n",
      worstDrift, worstDrift / r, worstTop, worstBottom, frames, run.summary.avgSolverIterations);
  ASSERT_EQ(run.status, RunStatus::Ok) << run.message;
  EXPECT_GT(frames, 90u);
  EXPECT_LT(worstDrift, r / 4);
  EXPECT_LT(worstTop, r / 4);
  EXPECT_LT(worstBottom, r / 4);
}

TEST(LightBodyUnderWater, StaysInThePoolWhenAThousandthAsDenseAsWaterAndReleasedBelowTheSurface) {
  // A 0.001 ρ0 brick (0.12 × 0.1 × 0.1 m) released with its top at the
  // surface of a coarse 0.4 × 0.2 × 0.2 m pool (r = 25 mm, 110 particles).
  // Truth: it rises and floats; the fluid stays in the pool (no run stops).
  const std::string text = R"({
    "name": "light",
    "simulation": { "particle_radius": 0.025, "duration": 0.5, "output_fps": 25 },
    "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.4, 0.2, 0.2] } ] },
    "container": { "min": [0, 0, 0], "max": [0.4, 0.4, 0.2] },
    "bodies": [ { "name": "brick", "shape": { "type": "box", "half_extents": [0.06, 0.05, 0.05] }, "density": 1,
                  "position": [0.2, 0.15, 0.1], "rotation": { "axis": [0, 0, 1], "angle_deg": 10 } } ]
  })";
  const SceneResult parsed = parseSceneText(text, "light.json", {});
  ASSERT_TRUE(parsed.ok());
  RunOptions options;
  options.outDir = fs::temp_directory_path() / ("flotsam_test_light_" + std::to_string(::getpid()));
  fs::remove_all(options.outDir);
  options.threads = 2;
  const RunResult run = runScene(*parsed.scene, options);
  fs::remove_all(options.outDir);
  EXPECT_EQ(run.status, RunStatus::Ok) << run.message;
}

class ShippedScene : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedScene, RunsUnderTheDefaultSolverThroughItsBodiesLanding) {
  // Every shipped scene with bodies runs the default solver (it names none)
  // without stopping. The first 0.7 s hold what is hardest for the coupling:
  // the buoyancy scene's 7.8 ρ0 brick lands on the floor at 0.54 s, the
  // splash brick enters at 2.5 m/s, the boat's bricks and the bench's twenty
  // bricks drop onto the water.
  constexpr double kSeconds = 0.7;
  const fs::path file =
      fs::path(FLOTSAM_ASSETS_DIR) / "scenes" / (std::string(GetParam()) + ".json");
  const std::vector<std::string> overrides = {"simulation.duration=" + std::to_string(kSeconds),
                                              "simulation.output_fps=10"};
  const SceneResult parsed = loadScene(file, overrides);
  for (const std::string& e : parsed.errors) ADD_FAILURE() << e;
  ASSERT_TRUE(parsed.ok());
  EXPECT_EQ(parsed.scene->simulation.solver, "dfsph") << "the scene names a solver";
  EXPECT_FALSE(parsed.scene->bodies.empty());
  RunOptions options;
  options.outDir = fs::temp_directory_path() / ("flotsam_test_shipped_" + std::string(GetParam()) +
                                                "_" + std::to_string(::getpid()));
  fs::remove_all(options.outDir);
  options.threads = 2;
  const RunResult run = runScene(*parsed.scene, options);
  fs::remove_all(options.outDir);
  std::printf("[ measured ] %s for %.1f s under dfsph: %s, %.1f iterations per step\n", GetParam(),
              kSeconds, run.status == RunStatus::Ok ? "ok" : run.message.c_str(),
              run.summary.avgSolverIterations);
  EXPECT_EQ(run.status, RunStatus::Ok) << run.message;
}

INSTANTIATE_TEST_SUITE_P(Scenes, ShippedScene,
                         ::testing::Values("buoyancy", "splash", "embed", "boat",
                                           "dam_break_obstacle", "bench_bricks", "mud"));

}  // namespace
}  // namespace flotsam::cli
