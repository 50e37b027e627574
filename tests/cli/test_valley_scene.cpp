// The Valley (assets/scenes/valley.json, written by
// assets/meshes/make_meshes.cpp): a reservoir released into a terrain mesh
// carrying 650 bricks. Its first half second at the shipped radius: the
// flood leaves the basin and reaches the first rows of bricks.
#include <flotsam/cli/runner.h>
#include <flotsam/cli/scene.h>
#include <flotsam/cli/world_builder.h>
#include <flotsam/coupling/mesh.h>
#include <flotsam/coupling/mesh_query.h>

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

// What a run of the Valley measured against its truths (the first test's
// comment gives them).
struct ValleyRun {
  std::size_t first = 0, last = 0;        // fluid particles at the first and last frame
  std::size_t inside = 0;                 // bricks ending inside the terrain
  std::size_t moved = 0;                  // bricks moved more than 1 cm
  std::size_t ahead = 0, aheadMoved = 0;  // bricks past the water's reach, and carried
  double fastest = 0, bound = 0;          // m/s: the fastest brick, 2 √(2 g Δh)
};

// The Valley for `seconds`, at its shipped radius or at `radius` (m).
ValleyRun runValley(double seconds, double radius = 0) {
  ValleyRun out;
  const fs::path file = fs::path(FLOTSAM_ASSETS_DIR) / "scenes" / "valley.json";
  std::vector<std::string> overrides = {"simulation.duration=" + std::to_string(seconds)};
  if (radius > 0) overrides.push_back("simulation.particle_radius=" + std::to_string(radius));
  const SceneResult parsed = loadScene(file, overrides);
  for (const std::string& e : parsed.errors) ADD_FAILURE() << e;
  if (!parsed.ok()) return out;
  const Scene& scene = *parsed.scene;
  EXPECT_EQ(scene.bodies.size(), 651u);
  Result<coupling::TriangleMesh> terrainMesh = coupling::loadMesh(
      (fs::path(FLOTSAM_ASSETS_DIR) / "meshes" / "valley.obj").string(), Vec3::Ones());
  if (!terrainMesh) {
    ADD_FAILURE() << terrainMesh.error();
    return out;
  }
  const coupling::MeshQuery terrain(*terrainMesh);
  const double g = 9.81;
  const double top = scene.fluid.blocks.front().max.y();
  double lowest = 1e9;
  for (const Vec3& p : terrainMesh->vertices)
    if (p.y() > 0) lowest = std::min(lowest, double(p.y()));
  out.bound = 2 * std::sqrt(2 * g * (top - lowest));

  RunOptions options;
  options.outDir =
      fs::temp_directory_path() / ("flotsam_test_valley_" + std::to_string(::getpid()));
  fs::remove_all(options.outDir);
  options.threads = 2;
  std::vector<BodyPose> poses;
  options.onFrame = [&](const SceneWorld& w, double) {
    out.last = w.world->particleCount();
    if (out.first == 0) out.first = out.last;
    poses = bodyPoses(w);
    for (std::size_t i = 1; i < poses.size(); ++i)
      out.fastest = std::max(out.fastest, double(poses[i].linearVelocity.norm()));
  };
  const RunResult run = runScene(scene, options);
  fs::remove_all(options.outDir);
  EXPECT_EQ(run.status, RunStatus::Ok) << run.message;
  EXPECT_EQ(poses.size(), 651u);
  const double reach = scene.fluid.blocks.front().max.x() + seconds * out.bound / 2;
  double aheadFarthest = 0, aheadFastest = 0;
  for (std::size_t i = 1; i < poses.size(); ++i) {
    out.inside += terrain.signedDistance(poses[i].position) < 0;
    const double shift = (poses[i].position - scene.bodies[i].position.cast<Real>()).norm();
    const double thickness = 2 * scene.bodies[i].shape.halfExtents.minCoeff();
    out.moved += shift > 0.01;
    if (scene.bodies[i].position.x() > reach) {
      ++out.ahead;
      out.aheadMoved += shift >= thickness || poses[i].linearVelocity.norm() >= 0.1;
      aheadFarthest = std::max(aheadFarthest, shift);
      aheadFastest = std::max(aheadFastest, double(poses[i].linearVelocity.norm()));
    }
  }
  std::printf(
      "[ measured ] valley for %.1f s at r = %.4f m: %zu fluid particles (%zu at the start), %zu "
      "of 650 bricks moved more than 1 cm; of the %zu past %.2f m, %zu carried (farthest %.1f "
      "mm, fastest %.3f m/s); %zu inside the terrain, fastest brick %.2f m/s (bound %.2f)\n",
      seconds, double(scene.simulation.particleRadius), out.last, out.first, out.moved, out.ahead,
      reach, out.aheadMoved, 1000 * aheadFarthest, aheadFastest, out.inside, out.fastest,
      out.bound);
  return out;
}

TEST(ValleyScene, KeepsEveryParticleAndBodyAndThrowsNoBrickPastWhatTheFallGives) {
  // Truths: nothing enters or leaves the valley (no emitters or drains), so
  // the count of fluid particles is the count it started with; no brick
  // ends inside the terrain (the mesh's own inside test, on the committed
  // OBJ); and no brick moves faster than twice the speed of a fall from the
  // reservoir's top to the valley's lowest point, 2 √(2 g Δh): the water
  // can give a body no more than gravity gave the water, and a light body
  // struck by a heavy one leaves at most at twice its speed; and the bricks
  // the water cannot have reached, farther downstream than the reservoir's
  // end plus the fall speed √(2 g Δh) times the time, are not carried: each
  // ends less than its own thickness from where it was put (it only settles
  // onto the ground under it, flat within 15 mm) and at rest (under 0.1
  // m/s, where the flood moves at metres a second).
  const ValleyRun v = runValley(0.5);
  EXPECT_GT(v.first, 10000u);
  EXPECT_EQ(v.last, v.first);
  EXPECT_EQ(v.inside, 0u);
  EXPECT_LT(v.fastest, v.bound);
  EXPECT_GT(v.moved, 0u);  // the flood reached bricks
  EXPECT_GT(v.ahead, 50u);
  EXPECT_EQ(v.aheadMoved, 0u);
}

// The same truths for the first half second at 1.4 times the radius, a
// preview's (bricks 2.9 r thin, which check warns of): the flood packs
// bricks 5 mm apart against one another, and fluid particles touching two
// or three light and heavy bricks at once blew the pressure solve up at
// 0.25 s (1,602 of 6,216 particles thrown out in one step, exit 3), each
// brick's correction being exact for it alone and their sum taken
// (dfsph.cpp's file comment).
TEST(ValleyScene, AtACoarserRadiusRunsWhereTheFloodPacksBricksTogether) {
  const ValleyRun v = runValley(0.5, 0.0175);
  EXPECT_GT(v.first, 5000u);
  EXPECT_EQ(v.last, v.first);
  EXPECT_EQ(v.inside, 0u);
  EXPECT_LT(v.fastest, v.bound);
  EXPECT_GT(v.moved, 0u);
  EXPECT_GT(v.ahead, 50u);
  EXPECT_EQ(v.aheadMoved, 0u);
}

}  // namespace
}  // namespace flotsam::cli
