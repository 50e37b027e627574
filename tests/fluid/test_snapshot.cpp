// FluidWorld::save / restore: a restored world continues bit for bit as the
// one that never stopped, on any thread count, and a state that does not fit
// (corrupt, truncated, another precision, settings or boundary layout) is
// refused with the reason, the world untouched.
#include "fluid_test_util.h"

#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace flotsam {
namespace {

constexpr Real kRadius = Real(0.005);
// Saved between two reorderings (every 8 steps: at 8 and 16), so the
// restored world must know its step count to reorder at the same step.
constexpr int kBefore = 13;
constexpr int kAfter = 12;

// A dam break with a rigid paddle that reports its load and, under DFSPH,
// responds to the fluid within the pressure solve (strong coupling):
// reordering, warm starts, loads and the rigid coupling all carry state.
struct Scene {
  std::unique_ptr<FluidWorld> world;
  BoundaryId paddle;
};

FluidDef sceneDef(const std::string& solver) {
  FluidDef def;
  def.solver = solver;
  def.particleRadius = kRadius;
  def.surfaceTension = 1;
  return def;
}

Scene makeScene(const FluidDef& def, bool withPaddle = true) {
  Scene scene;
  scene.world = test::createWorld(def);
  if (!scene.world) return scene;
  const Aabb inner{Vec3::Zero(), Vec3(Real(0.16), Real(0.12), Real(0.03))};
  const Vec3 paddleAt(Real(0.05), Real(0.03), Real(0.015));
  const Aabb paddleBox{Vec3::Constant(-Real(0.01)), Vec3::Constant(Real(0.01))};
  const Aabb hole{paddleBox.lo + paddleAt, paddleBox.hi + paddleAt};
  scene.world->addBlock(inner.lo, Vec3(Real(0.06), Real(0.1), inner.hi.z()), Vec3::Zero(),
                        [&](const Vec3& p) { return !hole.inflated(kRadius).contains(p); });
  test::addContainer(*scene.world, inner, kAllFaces);
  if (withPaddle) {
    BoundaryDef paddle;
    paddle.localPoints = sampleBoxSurface(paddleBox, 2 * kRadius, kAllFaces);
    paddle.motion = BoundaryMotion::Rigid;
    paddle.translation = paddleAt;
    scene.paddle = scene.world->addBoundary(paddle);
  }
  return scene;
}

// A scripted pose for step k, with a response (strong coupling under DFSPH).
void step(Scene& scene, int threads) {
  const Real k = Real(scene.world->steps());
  RigidState state;
  state.translation = Vec3(Real(0.05) - Real(0.0001) * k, Real(0.03), Real(0.015));
  state.linearVelocity = Vec3(-Real(0.05), 0, 0);
  state.angularVelocity = Vec3(0, 0, Real(1));
  state.rotation = Quat(Eigen::AngleAxis<Real>(Real(0.002) * k, Vec3::UnitZ()));
  state.inverseMass = Vec3::Constant(Real(50));
  state.inverseInertia = Mat3::Identity() * Real(1e4);
  state.externalAcceleration = Vec3(0, Real(-9.81), 0);
  ASSERT_TRUE(scene.world->setRigidState(scene.paddle, state));
  (void)scene.world->step({.threads = threads});
}

// Every bit a step leaves behind that a user can see, appended per step.
template <class T>
void appendBits(std::vector<unsigned char>& out, std::span<const T> values) {
  const auto* p = reinterpret_cast<const unsigned char*>(values.data());
  out.insert(out.end(), p, p + values.size_bytes());
}
void record(const Scene& scene, std::vector<unsigned char>& out) {
  const FluidWorld& w = *scene.world;
  appendBits(out, w.positions());
  appendBits(out, w.velocities());
  appendBits(out, w.densities());
  appendBits(out, w.pressures());
  appendBits(out, w.ids());
  appendBits(out, w.boundaryPositions(scene.paddle));
  const BoundaryLoad load = *w.load(scene.paddle);
  appendBits(out, std::span<const Vec3>(&load.force, 1));
  appendBits(out, std::span<const Vec3>(&load.torque, 1));
  const double t = w.time();
  appendBits(out, std::span<const double>(&t, 1));
}

class Snapshot : public ::testing::TestWithParam<const char*> {};

TEST_P(Snapshot, ContinuesBitIdenticallyWhenRestoredIntoAnotherWorldOnAnyThreadCount) {
  const FluidDef def = sceneDef(GetParam());
  Scene original = makeScene(def);
  ASSERT_NE(original.world, nullptr);
  for (int k = 0; k < kBefore; ++k) step(original, 1);
  const SnapshotBytes saved = original.world->save(42);
  std::vector<unsigned char> expected;
  for (int k = 0; k < kAfter; ++k) {
    step(original, 1);
    record(original, expected);
  }
  const SnapshotBytes end = original.world->save(42);

  for (const int threads : {1, 2}) {
    // The world restored into has run a history of its own (other steps,
    // other warm starts, other order): whatever restore() forgot keeps that
    // history's value, and the steps after it show it.
    Scene restored = makeScene(def);
    for (int k = 0; k < 5 + threads; ++k) step(restored, threads);
    const Result<void> restoredOk = restored.world->restore(saved, 42);
    ASSERT_TRUE(restoredOk) << restoredOk.error();
    EXPECT_EQ(restored.world->steps(), std::uint64_t(kBefore));
    std::vector<unsigned char> got;
    for (int k = 0; k < kAfter; ++k) {
      step(restored, threads);
      record(restored, got);
    }
    EXPECT_TRUE(got == expected) << GetParam() << ", " << threads
                                 << " threads: the restored run differs from the one that never "
                                    "stopped";
    // And every saved field, the solver's warm start included, agrees.
    EXPECT_TRUE(restored.world->save(42) == end) << threads << " threads";
  }
}

INSTANTIATE_TEST_SUITE_P(Solvers, Snapshot, ::testing::Values("dfsph", "wcsph"));

// The state of the later features, in the dam break without its paddle:
// sleeping particles (their flags, timers,
// densities at sleep and anchors), an emitter's layers due and the ids it
// hands out, what a drain took, and the implicit viscosity. `settle`: the
// emitter pours for a tenth of a second, then the water settles until part
// of it sleeps; otherwise the emitter and the drain run on through the
// recorded steps.
class SnapshotFeatures : public ::testing::TestWithParam<bool> {};

TEST_P(SnapshotFeatures, ContinuesBitIdenticallyWithEmittersDrainsSleepingAndImplicitViscosity) {
  const bool settle = GetParam();
  FluidDef def = sceneDef("dfsph");
  def.surfaceTension = 0;
  def.viscositySolver = "implicit";
  def.sleep = true;
  EmitterDef inlet;
  inlet.center = Vec3(Real(0.14), Real(0.09), Real(0.015));
  inlet.normal = Vec3(0, -1, 0);
  inlet.shape = EmitterShape::Rectangle;
  inlet.width = inlet.height = Real(0.02);
  inlet.speed = Real(0.5);
  if (settle) inlet.stop = 0.1;
  def.emitters = {inlet};
  // The drain catches the stream in mid-air, above the water's settled level.
  def.drains = {
      DrainDef{Aabb{Vec3(Real(0.12), Real(0.05), 0), Vec3(Real(0.16), Real(0.08), Real(0.03))}}};
  auto run = [](Scene& scene, int steps, int threads, std::vector<unsigned char>* out) {
    for (int k = 0; k < steps; ++k) {
      (void)scene.world->step({.threads = threads});
      if (!out) continue;
      const FluidWorld& w = *scene.world;
      appendBits(*out, w.positions());
      appendBits(*out, w.velocities());
      appendBits(*out, w.pressures());
      appendBits(*out, w.ids());
      const std::uint64_t counts[] = {w.awakeParticleCount(), w.emittedParticles(),
                                      w.drainedParticles()};
      appendBits(*out, std::span<const std::uint64_t>(counts));
    }
  };
  Scene original = makeScene(def, false);
  ASSERT_NE(original.world, nullptr);
  int before = 0;
  if (settle) {
    while (before < 3000 &&
           original.world->awakeParticleCount() == original.world->particleCount()) {
      run(original, 1, 1, nullptr);
      ++before;
    }
    ASSERT_LT(original.world->awakeParticleCount(), original.world->particleCount())
        << "nothing fell asleep in " << before << " steps: the test would not see the sleep state";
  } else {
    while (before < 3000 && original.world->drainedParticles() == 0) {
      run(original, 1, 1, nullptr);
      ++before;
    }
    ASSERT_GT(original.world->drainedParticles(), 0u);
  }
  ASSERT_GT(original.world->emittedParticles(), 0u);
  const SnapshotBytes saved = original.world->save(7);
  std::vector<unsigned char> expected;
  run(original, kAfter, 1, &expected);
  const SnapshotBytes end = original.world->save(7);
  for (const int threads : {1, 2}) {
    // A world with a history of its own.
    Scene restored = makeScene(def, false);
    run(restored, 5 + threads, threads, nullptr);
    const Result<void> restoredOk = restored.world->restore(saved, 7);
    ASSERT_TRUE(restoredOk) << restoredOk.error();
    EXPECT_TRUE(restored.world->save(7) == saved) << "a restored world saves another state";
    std::vector<unsigned char> got;
    run(restored, kAfter, threads, &got);
    EXPECT_TRUE(got == expected) << threads << " threads: the restored run differs";
    EXPECT_TRUE(restored.world->save(7) == end) << threads << " threads";
  }
}

INSTANTIATE_TEST_SUITE_P(SettledOrPouring, SnapshotFeatures, ::testing::Values(true, false));

TEST(SnapshotParticles, ReplacesTheParticlesOfAWorldThatHoldsOthers) {
  const FluidDef def = sceneDef("dfsph");
  Scene original = makeScene(def);
  ASSERT_NE(original.world, nullptr);
  for (int k = 0; k < kBefore; ++k) step(original, 1);
  const SnapshotBytes saved = original.world->save();
  for (int k = 0; k < 3; ++k) step(original, 1);
  // More particles than saved: every array is replaced, none keeps a tail.
  Scene crowded = makeScene(def);
  const std::vector<Vec3> extra(40, Vec3(Real(0.1), Real(0.05), Real(0.015)));
  crowded.world->addParticles(extra);
  const Result<void> restored = crowded.world->restore(saved);
  ASSERT_TRUE(restored) << restored.error();
  EXPECT_EQ(crowded.world->particleCount(), original.world->particleCount());
  for (int k = 0; k < 3; ++k) step(crowded, 2);
  EXPECT_TRUE(crowded.world->save() == original.world->save());
}

// A refused restore leaves the world as it was.
void expectRefused(FluidWorld& world, std::span<const std::byte> bytes, const std::string& why,
                   std::uint64_t fingerprint = 7) {
  const SnapshotBytes before = world.save(7);
  const Result<void> refused = world.restore(bytes, fingerprint);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().find(why), std::string::npos) << "message: " << refused.error();
  EXPECT_TRUE(world.save(7) == before) << "a refused restore changed the world";
}

TEST(SnapshotRefusal, RefusesCorruptTruncatedForeignPrecisionAndFingerprint) {
  const FluidDef def = sceneDef("dfsph");
  Scene a = makeScene(def);
  ASSERT_NE(a.world, nullptr);
  for (int k = 0; k < 3; ++k) step(a, 1);
  const SnapshotBytes saved = a.world->save(7);
  Scene b = makeScene(def);
  step(b, 1);

  SnapshotBytes corrupt = saved;
  corrupt[corrupt.size() / 2] ^= std::byte{0x10};
  expectRefused(*b.world, corrupt, "checksum");
  expectRefused(*b.world, std::span(saved).first(saved.size() - 1), "truncated");
  expectRefused(*b.world, std::span(saved).first(20), "truncated");
  expectRefused(*b.world, {}, "truncated");
  SnapshotBytes foreign = saved;
  // The precision field follows the 8-byte magic and the 4-byte version.
  const std::uint32_t other = sizeof(Real) == 4 ? 8 : 4;
  std::memcpy(foreign.data() + 12, &other, 4);
  expectRefused(*b.world, foreign, sizeof(Real) == 4 ? "saved by a double build" : "float build");
  SnapshotBytes notOurs = saved;
  notOurs[0] = std::byte{'X'};
  expectRefused(*b.world, notOurs, "magic");
  expectRefused(*b.world, saved, "another scene or build", 8);
  const Result<void> restored = b.world->restore(saved, 7);
  EXPECT_TRUE(restored) << restored.error();
}

TEST(SnapshotRefusal, RefusesOtherSettingsOrBoundarySetsNamingWhich) {
  const FluidDef def = sceneDef("dfsph");
  Scene a = makeScene(def);
  ASSERT_NE(a.world, nullptr);
  step(a, 1);
  const SnapshotBytes saved = a.world->save(7);

  FluidDef viscous = def;
  viscous.viscosity = Real(0.02);
  Scene other = makeScene(viscous);
  expectRefused(*other.world, saved, "viscosity");
  FluidDef wcsph = def;
  wcsph.solver = "wcsph";
  Scene otherSolver = makeScene(wcsph);
  expectRefused(*otherSolver.world, saved, "solver");

  Scene noPaddle = makeScene(def, false);
  expectRefused(*noPaddle.world, saved, "boundary sets differ");
  // The same slots, but the paddle sampled finer: another shape.
  Scene finer = makeScene(def, false);
  BoundaryDef paddle;
  paddle.localPoints = sampleBoxSurface({Vec3::Constant(-Real(0.01)), Vec3::Constant(Real(0.01))},
                                        kRadius, kAllFaces);
  paddle.motion = BoundaryMotion::Rigid;
  (void)finer.world->addBoundary(paddle);
  expectRefused(*finer.world, saved, "samples");
}

TEST(SnapshotFile, RoundTripsThroughAFileAndNamesItWhenRefused) {
  const FluidDef def = sceneDef("dfsph");
  Scene a = makeScene(def);
  ASSERT_NE(a.world, nullptr);
  for (int k = 0; k < 2; ++k) step(a, 1);
  const auto dir =
      std::filesystem::temp_directory_path() /
      ("flotsam_snapshot_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  std::filesystem::create_directories(dir);
  const auto path = dir / "fluid.bin";
  const Result<void> saved = a.world->saveFile(path, 3);
  ASSERT_TRUE(saved) << saved.error();
  EXPECT_FALSE(std::filesystem::exists(dir / "fluid.bin.tmp"));
  Scene b = makeScene(def);
  const Result<void> restored = b.world->restoreFile(path, 3);
  ASSERT_TRUE(restored) << restored.error();
  EXPECT_TRUE(b.world->save(3) == a.world->save(3));
  const Result<void> missing = b.world->restoreFile(dir / "missing.bin", 3);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().find("missing.bin"), std::string::npos) << missing.error();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace flotsam
