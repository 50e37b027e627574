// The micropolar vorticity model (FluidDef::vorticity, Bender et al.
// 2017/2019). Truth: the energy of a Taylor–Green vortex in a closed box
// decays as E0 exp(−4 ν k² t); plain SPH at a coarse radius decays faster,
// and the model, a negative viscosity of ν_t/2 once ω has relaxed to half
// the curl, brings the rate back towards the analytical one without the
// energy ever rising. Also: its state follows the particles through
// reordering, emitters, drains and snapshots, bit for bit on any thread
// count, and bad settings are refused by name.
#include "fluid_test_util.h"

#include <flotsam/fluid_world.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

namespace flotsam {
namespace {

// The vortex: u = U sin(kx) cos(ky), v = −U cos(kx) sin(ky) in [0, π/k]²,
// whose walls lie on its symmetry lines (free slip, boundary viscosity 0,
// satisfies it exactly), a slab four particles thick in z between free-slip
// front and back walls, no gravity. 20 particles across: coarse.
constexpr double kSide = 0.2;      // m
constexpr double kRadius = 0.005;  // m
constexpr double kSpeed = 0.05;    // U, m/s
constexpr double kNu = 0.001;      // m²/s
constexpr int kLayers = 4;
constexpr double kWaveNumber = std::numbers::pi / kSide;
// The fit's window: past the first steps (the pressure settling onto the
// discrete field) and well before the vortex, 0.45 of its energy's decay
// time in, loses its lattice (at this radius plain SPH's rate doubles by
// 1.5 s and the energy starts to jump).
constexpr double kFitFrom = 0.05, kFitTo = 0.45;  // s

struct Decay {
  double rate = 0;    ///< least-squares slope of −ln E over the window, 1/s
  int rises = 0;      ///< steps over the whole run in which E rose
  double startE = 0;  ///< E after the first step, J
};

std::unique_ptr<FluidWorld> taylorGreenWorld(const std::optional<VorticityDef>& vorticity,
                                             int reorderInterval = FluidDef{}.reorderInterval) {
  FluidDef def;
  def.particleRadius = Real(kRadius);
  def.gravity = Vec3::Zero();
  def.viscosity = Real(kNu);
  def.boundaryViscosity = 0;
  def.sleep = false;  // the truth is the residual motion
  def.vorticity = vorticity;
  def.reorderInterval = reorderInterval;
  auto world = test::createWorld(def);
  if (!world) return world;
  const Aabb inner{Vec3::Zero(), Vec3(Real(kSide), Real(kSide), Real(2 * kRadius * kLayers))};
  world->addBlock(inner.lo, inner.hi, Vec3::Zero());
  const auto x = world->positions();
  const auto v = world->correctableVelocities();
  const double k = kWaveNumber;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double px = double(x[i].x()), py = double(x[i].y());
    v[i] = Vec3(Real(kSpeed * std::sin(k * px) * std::cos(k * py)),
                Real(-kSpeed * std::cos(k * px) * std::sin(k * py)), 0);
  }
  test::addContainer(*world, inner, kAllFaces);
  return world;
}

Decay taylorGreen(const std::optional<VorticityDef>& vorticity) {
  auto world = taylorGreenWorld(vorticity);
  if (!world) return {};
  Decay d;
  std::vector<double> ts, logs;
  double last = -1;
  while (world->time() < kFitTo) {
    const double e = world->step({.threads = 2}).kineticEnergy;
    if (last < 0) d.startE = e;
    if (last >= 0 && e > last) ++d.rises;
    last = e;
    if (world->time() >= kFitFrom) {
      ts.push_back(world->time());
      logs.push_back(-std::log(e));
    }
  }
  d.rate = test::fitLine(ts, logs).b;
  return d;
}

TEST(Vorticity, MicropolarModelBringsTaylorGreenDecayRateTowardsTheAnalyticalOne) {
  const double exact = 4 * kNu * kWaveNumber * kWaveNumber;  // 0.987/s
  const Decay plain = taylorGreen(std::nullopt);
  // At 20 particles across, plain SPH loses energy 29% faster than the
  // physical ν alone would (measured: 1.270/s against 0.987/s).
  EXPECT_GT(plain.rate, 1.1 * exact) << "plain SPH no longer over-dissipates here";
  EXPECT_EQ(plain.rises, 0);
  VorticityDef vort;
  vort.coefficient = Real(5e-4);  // m²/s: ν_t/2 = ν/4
  vort.inertia = Real(1e-5);      // m²: ω relaxes in Θ/(2ν_t) = 10 ms
  const Decay model = taylorGreen(vort);
  RecordProperty("exact_rate", std::to_string(exact));
  RecordProperty("plain_rate", std::to_string(plain.rate));
  RecordProperty("model_rate", std::to_string(model.rate));
  // Closer to the truth (measured: 1.050/s, 6% over it) ...
  EXPECT_LT(std::abs(model.rate - exact), std::abs(plain.rate - exact))
      << "exact " << exact << "/s, plain " << plain.rate << "/s, with the model " << model.rate
      << "/s";
  // ... by about what the continuous model says, the decay of a negative
  // viscosity ν_t/2, 4 (ν_t/2) k² = 0.247/s (measured 0.220/s: ω lags the
  // curl by its relaxation time, and the discrete curls at two spacings of
  // support read a little low). The bounds only say that the shift is the
  // model's and not another effect: between half and all of it.
  const double predicted = 2 * double(vort.coefficient) * kWaveNumber * kWaveNumber;
  EXPECT_GT(plain.rate - model.rate, 0.5 * predicted);
  EXPECT_LT(plain.rate - model.rate, 1.0 * predicted);
  // And never gaining energy: not in any step.
  EXPECT_EQ(model.rises, 0);
  EXPECT_NEAR(model.startE, plain.startE, 1e-3 * plain.startE) << "the same vortex";
}

// A tank filled by an emitter and emptied by a drain, with the model on:
// the particle count changes every few steps, the particles are reordered
// every 8, and ω must follow them.
FluidDef sourcesDef() {
  FluidDef def;
  def.sleep = false;
  def.vorticity = VorticityDef{};
  return test::withJetAndDrain(def);
}

std::unique_ptr<FluidWorld> sourcesWorld(const FluidDef& def = sourcesDef()) {
  return test::jetAndDrainWorld(def);
}

std::uint64_t runSources(FluidWorld& world, int steps, int threads) {
  for (int k = 0; k < steps; ++k) {
    const StepStats st = world.step({.threads = threads});
    EXPECT_EQ(st.flags, 0u);
    EXPECT_EQ(world.angularVelocities().size(), world.particleCount());
  }
  return world.stateHash();
}

TEST(Vorticity, AngularVelocityFollowsEmittersDrainsAndReorderingOnAnyThreadCount) {
  auto one = sourcesWorld(), three = sourcesWorld();
  ASSERT_TRUE(one && three);
  const std::size_t before = one->particleCount();
  const std::uint64_t hash = runSources(*one, 60, 1);
  EXPECT_EQ(runSources(*three, 60, 3), hash);
  EXPECT_GT(one->emittedParticles(), 0u);
  EXPECT_GT(one->drainedParticles(), 0u);
  EXPECT_NE(one->particleCount(), before);
  // The model did something: the falling jet spins, and ω is in the hash.
  double spin = 0;
  for (const Vec3& w : one->angularVelocities()) spin = std::max(spin, double(w.norm()));
  EXPECT_GT(spin, 1.0) << "1/s";
  FluidDef off = sourcesDef();
  off.vorticity.reset();
  auto plain = test::createWorld(off);
  ASSERT_TRUE(plain);
  EXPECT_TRUE(plain->angularVelocities().empty()) << "no ω stored with the model off";
}

// Reordering and the drain's compaction move ω with its particle: by id,
// the field is the one of a world that never reorders, to the rounding of
// the sums' other order (measured: 7·10⁻⁵ of the largest ω after 40 steps;
// ω left in its slot differs by 0.1 of it and more from step 19 on).
TEST(Vorticity, AngularVelocityFollowsItsParticleThroughReorderingAndDrains) {
  FluidDef fixedDef = sourcesDef();
  fixedDef.reorderInterval = 0;
  auto reordered = sourcesWorld(), fixed = sourcesWorld(fixedDef);
  ASSERT_TRUE(reordered && fixed);
  (void)runSources(*reordered, 40, 2);
  (void)runSources(*fixed, 40, 2);
  ASSERT_GT(fixed->drainedParticles(), 0u);
  ASSERT_EQ(reordered->particleCount(), fixed->particleCount());
  double largest = 0, worst = 0;
  const auto w = fixed->angularVelocities();
  for (std::size_t i = 0; i < w.size(); ++i) {
    const Vec3 moved = reordered->angularVelocities()[test::slotOfId(*reordered, fixed->ids()[i])];
    largest = std::max(largest, double(w[i].norm()));
    worst = std::max(worst, double((moved - w[i]).norm()));
  }
  EXPECT_GT(largest, 1.0) << "1/s: the jet spins";
  EXPECT_LT(worst, 1e-3 * largest);
}

TEST(Vorticity, CheckpointResumesBitForBit) {
  auto through = sourcesWorld();
  ASSERT_TRUE(through);
  (void)runSources(*through, 21, 2);  // saved between two reorderings
  const SnapshotBytes saved = through->save();
  const std::uint64_t hash = runSources(*through, 20, 2);
  auto resumed = sourcesWorld();
  ASSERT_TRUE(resumed);
  const Result<void> restored = resumed->restore(saved);
  ASSERT_TRUE(restored) << restored.error();
  EXPECT_EQ(runSources(*resumed, 20, 3), hash);
  // A world without the model, or with another coefficient, refuses it.
  FluidDef other = sourcesDef();
  other.vorticity->coefficient *= 2;
  for (const std::optional<VorticityDef>& vort : {std::optional<VorticityDef>{}, other.vorticity}) {
    FluidDef def = sourcesDef();
    def.vorticity = vort;
    auto world = test::createWorld(def);
    ASSERT_TRUE(world);
    test::addContainer(*world, Aabb{Vec3::Zero(), Vec3(Real(0.4), Real(0.3), Real(0.1))},
                       kAllFaces & ~kFaceYMax);
    const Result<void> refused = world->restore(saved);
    ASSERT_FALSE(refused);
    EXPECT_NE(refused.error().find("vorticity"), std::string::npos) << refused.error();
  }
}

// The angular viscosity is explicit: it joins the viscous bound 0.1 h²/ζ.
TEST(Vorticity, AngularViscosityBoundsTheStep) {
  FluidDef def;
  def.particleRadius = Real(0.01);
  def.viscosity = 0;
  def.vorticity = VorticityDef{};
  def.vorticity->angularViscosity = Real(1);  // m²/s
  auto world = test::createWorld(def);
  ASSERT_TRUE(world);
  world->addBlock(Vec3::Zero(), Vec3::Constant(Real(0.1)), Vec3::Zero());
  const double h = 0.02;
  EXPECT_NEAR(world->nextTimeStep(), 0.1 * h * h / 1.0, 1e-6 * 0.1 * h * h);
  def.vorticity->angularViscosity = 0;
  auto free = test::createWorld(def);
  ASSERT_TRUE(free);
  free->addBlock(Vec3::Zero(), Vec3::Constant(Real(0.1)), Vec3::Zero());
  EXPECT_EQ(free->nextTimeStep(), double(def.dtMax)) << "no bound without ζ";
}

TEST(Vorticity, RefusesBadSettingsByName) {
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  struct Case {
    VorticityDef def;
    const char* field;
  };
  std::vector<Case> cases;
  for (const Real bad : {Real(0), Real(-1), nan}) {
    VorticityDef c;
    c.coefficient = bad;
    cases.push_back({c, "vorticity.coefficient"});
    VorticityDef i;
    i.inertia = bad;
    cases.push_back({i, "vorticity.inertia"});
  }
  for (const Real bad : {Real(-1), nan}) {
    VorticityDef z;
    z.angularViscosity = bad;
    cases.push_back({z, "vorticity.angular_viscosity"});
  }
  for (const Case& c : cases) {
    FluidDef def;
    def.particleRadius = Real(0.01);
    def.vorticity = c.def;
    const auto made = FluidWorld::create(def);
    ASSERT_FALSE(made) << c.field;
    EXPECT_EQ(made.error().rfind(c.field, 0), 0u) << made.error();
  }
}

}  // namespace
}  // namespace flotsam
