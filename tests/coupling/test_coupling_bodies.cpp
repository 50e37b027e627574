// Coupled bodies against truths of hydrostatics and contact: which floating
// attitude is stable (the metacentric-height criterion), a body held still in
// water at rest stirs no currents, a body denser than water comes to rest on
// the floor, and a heavy brick dropped from height neither passes through the
// floor nor lets fluid into itself.
//
// Bullet is stepped as the embedding demo steps it (demos/embed.cpp):
// stepSimulation(1/60 s, 4, 1/240 s), the fluid sub-cycling in every substep.
// The walls are static Bullet bodies as well as the fluid's boundary samples.
//
// Cost: small tanks (600–1400 particles at r = 10–12.5 mm) run for 2–3.75 s
// of simulated time (StaticBody: two tanks of 3 s); 8–21 s per test, 80 s
// the file, on two shared cores (Release).
#include "coupling_test_util.h"

#include <flotsam/coupling/bullet_math.h>
#include <flotsam/coupling/fluid_coupling.h>
#include <flotsam/coupling/shape_sampling.h>
#include <flotsam/coupling/static_walls.h>
#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

namespace flotsam::coupling {
namespace {

using test::BoxBody;
using test::BulletWorld;

constexpr double kRho0 = 1000;
constexpr double kG = 9.81;
constexpr double kTick = 1.0 / 60;      // s: one stepSimulation call
constexpr double kSubstep = 1.0 / 240;  // s: Bullet's fixedTimeStep
constexpr int kMaxSubsteps = 4;
constexpr int kTicksPerSecond = 60;
constexpr double kDegree = std::numbers::pi / 180;

// ---------------------------------------------------------------------------
// The scene: an open-topped tank [0, size] with static Bullet walls, fluid
// `depth` deep, and optionally one box body at any pose. No fluid particle
// starts inside the body or within r of it.

struct PoolDef {
  Real particleRadius = Real(0.0125);                 ///< m
  Vec3 size = Vec3(Real(0.3), Real(0.4), Real(0.3));  ///< tank inner size, m (x, z multiples of 2r)
  Real depth = Real(0.2);                             ///< fluid fill height, m
  bool withBody = true;
  Vec3 halfExtents = Vec3::Constant(Real(0.05));              ///< body, m
  Real bodyDensity = 500;                                     ///< kg/m³; 0 makes the body static
  Vec3 bodyCentre = Vec3(Real(0.15), Real(0.2), Real(0.15));  ///< m
  Quat bodyRotation = Quat::Identity();
  int threads = 2;
  bool sleep = kDefaultSleep;  ///< FluidDef::sleep
};

struct Pool {
  BulletWorld bw;
  std::unique_ptr<FluidWorld> fluid;
  std::unique_ptr<StaticWalls> walls;
  std::unique_ptr<BoxBody> box;
  std::unique_ptr<FluidCoupling> coupling;
  BodyHandle handle;
  Real radius = 0;
  Aabb inner;
  /// Called after every Bullet substep (after the coupling's own post-tick
  /// hook), e.g. to watch contacts that a tick's end would miss.
  std::function<void()> afterSubstep;

  explicit Pool(const PoolDef& d) : radius(d.particleRadius), inner{Vec3::Zero(), d.size} {
    // A blow-up sends fluid out of the tank: counted as escaped, it raises diverged().
    fluid = test::makeTankFluid(bw, inner, d.particleRadius, /*domainCheck=*/true, walls, "wcsph",
                                d.sleep);
    if (!fluid) return;
    std::function<bool(const Vec3&)> keep;
    if (d.withBody) {
      const Real mass = d.bodyDensity * 8 * d.halfExtents.prod();
      box = std::make_unique<BoxBody>(&bw.world, d.halfExtents, mass, d.bodyCentre, d.bodyRotation);
      const btTransform pose = box->body->getCenterOfMassTransform();
      const Real r = d.particleRadius;
      keep = [this, pose, r](const Vec3& p) {
        return signedDistance(box->shape, fromBullet(pose.invXform(toBullet(p)))) > r;
      };
    }
    fluid->addBlock(Vec3::Zero(), Vec3(d.size.x(), d.depth, d.size.z()), Vec3::Zero(), keep);
    // Installed before the coupling, which chains it after its own hook.
    bw.world.setInternalTickCallback(
        [](btDynamicsWorld* w, btScalar) {
          auto* self = static_cast<Pool*>(w->getWorldUserInfo());
          if (self->afterSubstep) self->afterSubstep();
        },
        this, false);
    CouplingDef cdef;
    cdef.threads = d.threads;
    coupling = std::make_unique<FluidCoupling>(bw.world, *fluid, cdef);
    if (box) {
      const Result<BodyHandle> added = coupling->addBody(*box->body);
      EXPECT_TRUE(test::succeeded(added));
      handle = added.valueOr(BodyHandle{});
    }
  }
  ~Pool() {
    coupling.reset();  // before the body and the fluid it borrows
    box.reset();
  }
  Pool(const Pool&) = delete;
  Pool& operator=(const Pool&) = delete;

  void tick() { bw.world.stepSimulation(btScalar(kTick), kMaxSubsteps, btScalar(kSubstep)); }
  /// Advances `seconds` in ticks; stops early on divergence.
  void run(double seconds) {
    const int ticks = int(std::lround(seconds * kTicksPerSecond));
    for (int i = 0; i < ticks && !coupling->diverged(); ++i) tick();
  }

  /// Σ ½ m v² over the fluid, J.
  [[nodiscard]] double kineticEnergy() const {
    double e = 0;
    for (const Vec3& v : fluid->velocities()) e += double(v.squaredNorm());
    return 0.5 * double(fluid->particleMass()) * e;
  }
  [[nodiscard]] double fluidMass() const {
    return double(fluid->particleMass()) * double(fluid->particleCount());
  }
};

/// Angle between the body's own y axis and world y, rad.
double tilt(const btRigidBody& body) {
  const Mat3 R = fromBullet(body.getCenterOfMassTransform().getRotation()).toRotationMatrix();
  return std::acos(std::clamp(double(R(1, 1)), -1.0, 1.0));
}

/// Holds a dynamic body still or lets it go: Bullet and the coupling's
/// sub-cycle both scale the body's motion by its linear and angular factors.
void hold(btRigidBody& body, bool held) {
  const btVector3 f = held ? btVector3(0, 0, 0) : btVector3(1, 1, 1);
  body.setLinearFactor(f);
  body.setAngularFactor(f);
  body.setLinearVelocity(btVector3(0, 0, 0));
  body.setAngularVelocity(btVector3(0, 0, 0));
}

/// Hydrostatics of a box (half extents `e`, pose `pose`) in water at rest
/// whose surface is the plane y = `level`: the submerged volume, and the
/// torque of the buoyancy about the box's centre, ρ0 g ∫_sub (x − c) dV × ŷ.
/// n² columns along the box's own y axis, each cut exactly by the plane.
struct Hydrostatics {
  double volume = 0;                                 // m³
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();  // N·m, world frame
};
Hydrostatics hydrostatics(const Vec3& e, const btTransform& pose, double level, int n = 96) {
  const Eigen::Matrix3d R = fromBullet(pose.getRotation()).toRotationMatrix().cast<double>();
  const Eigen::Vector3d c = fromBullet(pose.getOrigin()).cast<double>();
  const Eigen::Vector3d up = R.transpose() * Eigen::Vector3d::UnitY();  // world up, body frame
  const double ex = e.x(), ey = e.y(), ez = e.z();
  const double dA = (2 * ex / n) * (2 * ez / n);
  Hydrostatics h;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();  // ∫_sub (x − c) dV, world frame
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < n; ++k) {
      const double x = -ex + 2 * ex * (i + 0.5) / n, z = -ez + 2 * ez * (k + 0.5) / n;
      const double rest = level - c.y() - up.x() * x - up.z() * z;  // up.y · t ≤ rest is under
      double t0 = -ey, t1 = ey;
      if (std::abs(up.y()) < 1e-9) {
        if (rest < 0) continue;
      } else if (up.y() > 0) {
        t1 = std::clamp(rest / up.y(), -ey, ey);
      } else {
        t0 = std::clamp(rest / up.y(), -ey, ey);
      }
      const double len = t1 - t0;
      if (len <= 0) continue;
      h.volume += len * dA;
      moment += len * dA * (R * Eigen::Vector3d(x, 0.5 * (t0 + t1), z));
    }
  h.torque = kRho0 * kG * moment.cross(Eigen::Vector3d::UnitY());
  return h;
}

/// Level of the free surface, m: where the tank's cross-section holds the
/// fluid at rest density, N (2r)³, plus the body's volume below the level.
double levelFromVolume(const Pool& pool) {
  const double r = pool.radius;
  const double fluidVolume = double(pool.fluid->particleCount()) * 8 * r * r * r;
  const double area = double(pool.inner.hi.x()) * double(pool.inner.hi.z());
  const btTransform& pose = pool.box->body->getCenterOfMassTransform();
  const Vec3 e = fromBullet(pool.box->shape.getHalfExtentsWithMargin());
  double lo = 0, hi = double(pool.inner.hi.y()) + 1;
  for (int it = 0; it < 50; ++it) {
    const double mid = 0.5 * (lo + hi);
    (area * mid - hydrostatics(e, pose, mid, 32).volume - fluidVolume > 0 ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

// ---------------------------------------------------------------------------
// Stable attitude: the metacentric height.
//
// A homogeneous box of width b across the tilt axis and height h, floating
// upright at density ratio s = ρ/ρ0, draws d = s h; its centre of buoyancy B
// lies d/2 and its centre of gravity G h/2 above the keel, the metacentre M
// BM = I/V = b²/(12 s h) above B. It is stable iff GM = BM − (h − d)/2 > 0,
// that is iff b²/h² > 6 s (1 − s).
//
// Each case is held at its tilt while the fluid settles (the fill leaves
// gaps along tilted faces), its fluid torque is read, then it is let go.

struct AttitudeCase {
  Vec3 halfExtents;  // m; b = 2 e_x across the z tilt axis, h = 2 e_y
  double tilt0;      // rad, about z
  Vec3 tankSize;     // m
  Real depth;        // m, fill height
};

struct AttitudeResult {
  double heldTorqueZ = 0;         // fluid torque about z on the held body, N·m
  double hydrostaticTorqueZ = 0;  // the same from hydrostatics at the measured level, N·m
  double level = 0, centreY = 0;  // m, while held
  std::vector<double> tilts;      // after release, one per tick, rad
};

/// Hydrostatic torque about z on a half-dense box tilted by `theta` about z
/// at its draft (centre on the waterline, see below), N·m.
double halfDenseTorqueZ(const Vec3& e, double theta) {
  const btTransform pose(btQuaternion(btVector3(0, 0, 1), btScalar(theta)), btVector3(0, 0, 0));
  return hydrostatics(e, pose, 0).torque.z();
}

// s = 1/2: a box is point-symmetric about its centre, so at its draft the
// centre lies on the waterline at every tilt. The fill level depends on
// what the body excludes, which depends on where it is: a few rounds of
// "put the centre on the level" converge (to well under a millimetre).
std::unique_ptr<Pool> halfDenseBoxOnWaterline(const AttitudeCase& c) {
  PoolDef def;
  def.particleRadius = Real(0.01);
  def.size = c.tankSize;
  def.depth = c.depth;
  def.halfExtents = c.halfExtents;
  def.bodyDensity = Real(kRho0 / 2);
  def.bodyCentre = Vec3(c.tankSize.x() / 2, c.depth, c.tankSize.z() / 2);
  def.bodyRotation = Quat(Eigen::AngleAxis<Real>(Real(c.tilt0), Vec3::UnitZ()));
  auto pool = std::make_unique<Pool>(def);
  for (int round = 0; round < 3 && pool->fluid; ++round) {
    def.bodyCentre.y() = Real(levelFromVolume(*pool));
    pool = std::make_unique<Pool>(def);
  }
  return pool;
}

AttitudeResult runAttitude(const AttitudeCase& c, double releasedSeconds) {
  constexpr double kSettle = 1.0;       // s held: the gaps close, the heave of the start dies out
  constexpr double kLoadWindow = 0.25;  // s held: the torque's average
  const std::unique_ptr<Pool> pool = halfDenseBoxOnWaterline(c);
  AttitudeResult out;
  if (!pool->fluid) return out;
  btRigidBody& body = *pool->box->body;
  hold(body, true);
  pool->run(kSettle);
  pool->coupling->resetAverages();
  const int windowTicks = int(std::lround(kLoadWindow * kTicksPerSecond));
  for (int k = 0; k < windowTicks; ++k) {
    pool->tick();
    out.level += levelFromVolume(*pool) / windowTicks;
  }
  out.centreY = double(body.getCenterOfMassPosition().y());
  out.heldTorqueZ = pool->coupling->averageLoad(pool->handle)->torque.z();
  out.hydrostaticTorqueZ = hydrostatics(fromBullet(pool->box->shape.getHalfExtentsWithMargin()),
                                        body.getCenterOfMassTransform(), out.level)
                               .torque.z();
  hold(body, false);
  const int ticks = int(std::lround(releasedSeconds * kTicksPerSecond));
  for (int k = 0; k < ticks && !pool->coupling->diverged(); ++k) {
    pool->tick();
    out.tilts.push_back(tilt(body));
  }
  EXPECT_FALSE(pool->coupling->diverged());
  return out;
}

void printAttitude(const char* name, const AttitudeResult& r) {
  std::printf(
      "[ measured ] %s held: level %.4f m, centre %.4f m, fluid torque z %.5f N·m, hydrostatics "
      "%.5f N·m (ratio %.3f)\n",
      name, r.level, r.centreY, r.heldTorqueZ, r.hydrostaticTorqueZ,
      r.heldTorqueZ / r.hydrostaticTorqueZ);
  std::printf("[ measured ] %s released, tilt every 0.25 s (deg):", name);
  for (std::size_t k = 0; k < r.tilts.size(); k += kTicksPerSecond / 4)
    std::printf(" %.1f", r.tilts[k] / kDegree);
  std::printf(", at the end %.2f\n", r.tilts.empty() ? 0.0 : r.tilts.back() / kDegree);
}

TEST(Attitude, RightsAFlatPlankWhenReleasedTilted) {
  // b/h = 2.5 (0.2 × 0.08 m, 0.2 m along z too: tilting about x is as
  // stable), s = 1/2: b²/h² = 6.25 > 6 s (1 − s) = 1.5, stable upright
  // (GM = 63 mm). At 20° the deck edge stays dry and the keel edge wet, so
  // the wall-sided formula holds: GZ = sin θ (GM + ½ BM tan² θ) = 23.5 mm,
  // a righting moment m g GZ = 0.37 N·m. Hydrostatics rights it at every
  // tilt up to 90° (checked below every 5°, on the test's own quadrature).
  //
  // Truths: (1) held at 20°, the fluid's torque about z opposes the tilt,
  // and lies within a factor 2 of the hydrostatic torque at the measured
  // level (a gross check only: the draft is two particles deep, where the
  // SPH pressures carry the free surface's error; a torque taken about the
  // wrong point, a lost lever or a doubled impulse miss by far more).
  // (2) Let go, it rights itself: over the last 0.5 s of 2 s its tilt stays
  // under a third of the initial. Undamped, it would swing through ±20° for
  // ever (roll period ≈ 0.5 s); the viscosity ν = 0.01 m²/s damps the roll
  // within about a period (its boundary layer, √(ν T) ≈ 7 cm, is as thick
  // as the plank is half wide), so a third is generous. With no torque it
  // would stay near 20°; with the wrong sign it would turn over.
  constexpr double kTilt0 = 20 * kDegree;
  constexpr double kReleased = 2.0;   // s
  constexpr double kEndWindow = 0.5;  // s
  constexpr double kEndTiltFraction = 1.0 / 3;
  constexpr double kTorqueFactor = 2;
  const AttitudeCase c{Vec3(Real(0.1), Real(0.04), Real(0.1)), kTilt0,
                       Vec3(Real(0.32), Real(0.3), Real(0.32)), Real(0.12)};
  for (int deg = 5; deg < 90; deg += 5)
    ASSERT_LT(halfDenseTorqueZ(c.halfExtents, deg * kDegree), 0)
        << "hydrostatics at " << deg << "°";
  const AttitudeResult r = runAttitude(c, kReleased);
  ASSERT_FALSE(r.tilts.empty());
  printAttitude("plank", r);
  EXPECT_LT(r.hydrostaticTorqueZ, 0) << "the test's own hydrostatics";
  EXPECT_LT(r.heldTorqueZ, 0) << "the fluid's torque must oppose the +z tilt";
  const double ratio = r.heldTorqueZ / r.hydrostaticTorqueZ;
  EXPECT_GT(ratio, 1 / kTorqueFactor);
  EXPECT_LT(ratio, kTorqueFactor);
  const auto window = std::ptrdiff_t(kEndWindow * kTicksPerSecond);
  const double endMax = *std::max_element(r.tilts.end() - window, r.tilts.end());
  EXPECT_LT(endMax, kEndTiltFraction * kTilt0)
      << "largest tilt over the last " << kEndWindow << " s, rad";
  std::printf("[ measured ] plank: largest tilt over the last %.1f s %.2f deg (bound %.2f)\n",
              kEndWindow, endMax / kDegree, kEndTiltFraction * kTilt0 / kDegree);
}

TEST(Attitude, TipsATallBlockOntoItsSideWhenReleasedNearlyUpright) {
  // b/h = 1/2 (0.06 × 0.12 m, 0.06 m along z), s = 1/2: b²/h² = 0.25 < 1.5,
  // unstable upright (GM = −25 mm). On its side, 0.12 m across the tilt
  // axis and 0.06 m high, (b/h)² = 4 > 1.5: stable. Hydrostatics turn it
  // towards 90° at every tilt in between (checked below every 5°), so
  // nothing stops it on the way. About its long axis the square section is
  // unstable as well and rolls to 45°; that leaves the long axis, and so
  // the tilt of the body's y axis, at 90°.
  //
  // Truths: (1) held at 5°, the fluid's torque about z turns it further
  // (positive), within a factor 2 of hydrostatics (as for the plank).
  // (2) Let go, it turns over: its distance from the stable 90° falls below
  // a third of the initial 85° over the last 0.5 s of 2.5 s (the plank's
  // bound mirrored, for the same reason).
  constexpr double kTilt0 = 5 * kDegree;
  constexpr double kReleased = 2.5;   // s
  constexpr double kEndWindow = 0.5;  // s
  constexpr double kEndFraction = 1.0 / 3;
  constexpr double kTorqueFactor = 2;
  constexpr double kStable = 90 * kDegree;
  const AttitudeCase c{Vec3(Real(0.03), Real(0.06), Real(0.03)), kTilt0,
                       Vec3(Real(0.24), Real(0.3), Real(0.24)), Real(0.12)};
  for (int deg = 5; deg < 90; deg += 5)
    ASSERT_GT(halfDenseTorqueZ(c.halfExtents, deg * kDegree), 0)
        << "hydrostatics at " << deg << "°";
  const AttitudeResult r = runAttitude(c, kReleased);
  ASSERT_FALSE(r.tilts.empty());
  printAttitude("tall block", r);
  EXPECT_GT(r.hydrostaticTorqueZ, 0) << "the test's own hydrostatics";
  EXPECT_GT(r.heldTorqueZ, 0) << "the fluid's torque must turn the block further over";
  const double ratio = r.heldTorqueZ / r.hydrostaticTorqueZ;
  EXPECT_GT(ratio, 1 / kTorqueFactor);
  EXPECT_LT(ratio, kTorqueFactor);
  const auto window = std::ptrdiff_t(kEndWindow * kTicksPerSecond);
  const double endMin = *std::min_element(r.tilts.end() - window, r.tilts.end());
  const double bound = kStable - kEndFraction * (kStable - kTilt0);
  EXPECT_GT(endMin, bound) << "smallest tilt over the last " << kEndWindow << " s, rad";
  std::printf("[ measured ] tall block: smallest tilt over the last %.1f s %.2f deg (bound %.2f)\n",
              kEndWindow, endMin / kDegree, bound / kDegree);
}

// ---------------------------------------------------------------------------
// A static body in water at rest.

TEST(StaticBody, RaisesNoCurrentsWhenHeldInFluidAtRest) {
  // A static (mass 0) 0.1 m cube in the middle of a 0.25 × 0.25 m tank of
  // water 0.2 m deep, 4r clear of the floor and of the surface; and the
  // same tank without it. The cube's faces lie just over r from the fill
  // lattice, as the walls do, so both tanks start alike: on the lattice, at
  // rest, every particle r from the nearest solid. Truth: water at rest
  // around a body at rest stays at rest. Read over [1.5, 3] s, after about
  // three periods of the slowest sloshing mode (T ≈ 0.57 s).
  //
  // Bound 1, absolute (acoustic): in WCSPH every density error is sound or
  // the static compression of the column; sound of relative amplitude ε
  // moves the fluid at ε c (linear acoustics, c = √κ), so all the motion
  // the observed mean density error ε̄ could carry as sound is
  // ½ M (ε̄ c)². A current has no such density signature; above the bound,
  // the motion is a current. Generous: ε̄ is mostly static compression.
  //
  // Bound 2, relative: the mean square speed with the body at most twice
  // that without. Both tanks' residual motion is what is left of the same
  // start (the column's compression under gravity, the lattice relaxing at
  // solid faces); the body adds 22% to the wetted solid area, and the
  // window spans about three sloshing periods, so a body that stirs
  // nothing stays well within 2×. A current of the tank's own residual
  // speed (a few mm/s) added around the body exceeds it.
  //
  // With the body, each bound holds with sleeping off and on (FluidDef::
  // sleep: the water around a body at rest may sleep as along a wall). The
  // reference tank runs with sleeping off: its residual motion is the
  // start's, whole. Asleep, a tank's motion is cut to exactly zero at the
  // moment its last particle sleeps, which differs between the two tanks
  // (without the body by 1.5 s, with it about 1 s later), so that a
  // sleeping reference would bound nothing.
  constexpr double kSettle = 1.5;  // s
  constexpr double kWindow = 1.5;  // s
  constexpr double kRelativeFactor = 2;
  PoolDef def;
  def.particleRadius = Real(0.0125);
  def.size = Vec3(Real(0.25), Real(0.3), Real(0.25));
  def.depth = Real(0.2);
  def.halfExtents = Vec3::Constant(Real(0.05 - 0.0005));  // 4r less half a millimetre
  def.bodyDensity = 0;
  def.bodyCentre = Vec3(Real(0.125), Real(0.1), Real(0.125));  // on lattice mid-planes
  struct Measured {
    double ke = 0;    // mean over the window, J
    double eps = 0;   // mean density error over the window
    double mass = 0;  // kg
    double c = 0;     // m/s
    bool diverged = false;
  };
  auto measure = [&](bool withBody, bool sleep) {
    PoolDef d = def;
    d.withBody = withBody;
    d.sleep = sleep;
    Pool pool(d);
    Measured m;
    if (!pool.fluid) return m;
    pool.run(kSettle);
    const int ticks = int(std::lround(kWindow * kTicksPerSecond));
    (void)pool.coupling->takeReport();
    for (int k = 0; k < ticks && !pool.coupling->diverged(); ++k) {
      pool.tick();
      m.ke += pool.kineticEnergy() / ticks;
      m.eps += pool.coupling->takeReport().last.avgDensityError / ticks;
    }
    m.mass = pool.fluidMass();
    m.c = std::sqrt(double(pool.fluid->stiffness()));
    m.diverged = pool.coupling->diverged();
    return m;
  };
  const Measured without = measure(false, false);
  ASSERT_FALSE(without.diverged);
  const double v2Without = 2 * without.ke / without.mass;
  for (const bool sleep : {false, true}) {
    SCOPED_TRACE(sleep ? "sleeping on" : "sleeping off");
    const Measured with = measure(true, sleep);
    ASSERT_FALSE(with.diverged);
    const double acoustic = 0.5 * with.mass * std::pow(with.eps * with.c, 2);
    EXPECT_LT(with.ke, acoustic) << "J; the acoustic bound ½ M (ε c)²";
    const double v2With = 2 * with.ke / with.mass;
    EXPECT_LT(v2With, kRelativeFactor * v2Without)
        << "mean square speed, m²/s², with and without the body";
    std::printf(
        "[ measured ] static cube, sleeping %s: mean KE over [%.1f, %.1f] s %.3e J (rms speed "
        "%.2f mm/s); acoustic bound %.3e J (eps %.5f, c %.1f m/s, M %.2f kg); without the cube "
        "%.3e J (rms speed %.2f mm/s); mean-square-speed ratio %.2f (bound %.1f)\n",
        sleep ? "on" : "off", kSettle, kSettle + kWindow, with.ke, 1e3 * std::sqrt(v2With),
        acoustic, with.eps, with.c, with.mass, without.ke, 1e3 * std::sqrt(v2Without),
        v2With / v2Without, kRelativeFactor);
  }
}

// ---------------------------------------------------------------------------
// A body denser than water sinks and rests on the floor.

TEST(SinkingBody, ComesToRestOnTheFloorWhenTwiceAsDenseAsWater) {
  // A 0.1 m cube of 2 ρ0 released under water, its bottom 0.125 m over the
  // floor. Truth: it sinks and rests on the floor, centre at its half
  // extent, still.
  //
  // Height: fluid under a resting body is squeezed out. In the continuum a
  // film drains as h ∝ 1/√t (Reynolds squeeze film: for the net weight
  // 9.5 N, μ = ρ0 ν = 10 Pa·s and the cube's face, h ≈ 5 and 3.5 mm 1 and
  // 2 s after touching down); SPH resolves no film thinner than about a
  // particle, and one layer of particles trapped under the body would hold
  // it ≈ 2r up. Bound r: the film allowed, no trapped layer.
  // Measured (r = 12.5 mm): the cube touches down at ≈ 1.1 s and can come
  // to rest on one edge, propped 10° by two particles left in the wedge
  // under the other, its centre 0.63 r high; it stays so for at least 7 s.
  // Released 5 cm lower, or with free-slip walls, the same; 2.5 cm off
  // centre, propped until 2 s and then flat at exactly the half extent; at
  // r = 10 mm, or with wall viscosity 0.001 m²/s, flat. The printed tilt
  // tells which happened; a flatness check would fail on this scene.
  // Still: the project's "at rest" (tests/fluid/test_wcsph_physics.cpp),
  // under 5% of the speed scale, here free sinking in the reduced gravity
  // g (1 − ρ0/ρ) over the 0.125 m, √(g 0.125) = 1.1 m/s (an upper bound).
  constexpr double kSeconds = 3;
  constexpr double kEndWindow = 0.5;  // s
  constexpr double kRestSpeedFraction = 0.05;
  PoolDef def;
  def.particleRadius = Real(0.0125);
  def.size = Vec3(Real(0.3), Real(0.35), Real(0.3));
  def.depth = Real(0.25);
  def.halfExtents = Vec3::Constant(Real(0.05 - 0.0005));  // on the lattice as in StaticBody
  def.bodyDensity = Real(2 * kRho0);
  def.bodyCentre = Vec3(Real(0.15), Real(0.175), Real(0.15));
  const double he = def.halfExtents.y();
  const double fall = double(def.bodyCentre.y()) - he;
  const double speedScale = std::sqrt(2 * kG * (1 - kRho0 / def.bodyDensity) * fall);
  Pool pool(def);
  ASSERT_TRUE(pool.fluid);
  const int ticks = int(std::lround(kSeconds * kTicksPerSecond));
  const int windowStart = ticks - int(std::lround(kEndWindow * kTicksPerSecond));
  double endSpeed = 0;
  for (int k = 0; k < ticks; ++k) {
    pool.tick();
    if (k >= windowStart)
      endSpeed = std::max(endSpeed, double(pool.box->body->getLinearVelocity().length()));
  }
  ASSERT_FALSE(pool.coupling->diverged());
  const double y = pool.box->centre().y();
  const double r = def.particleRadius;
  EXPECT_NEAR(y, he, r) << "centre height, m";
  EXPECT_LT(endSpeed, kRestSpeedFraction * speedScale)
      << "largest speed over the last " << kEndWindow << " s, m/s";
  std::printf(
      "[ measured ] 2 rho0 cube after %.0f s: centre %.4f m (half extent %.4f, %+.4f m = %+.2f r; "
      "bound "
      "r), tilt %.2f deg, largest speed over the last %.1f s %.5f m/s (bound %.3f)\n",
      kSeconds, y, he, y - he, (y - he) / r, tilt(*pool.box->body) / kDegree, kEndWindow, endSpeed,
      kRestSpeedFraction * speedScale);
}

// ---------------------------------------------------------------------------
// A heavy brick dropped from height.

TEST(DroppedBrick, NeitherTunnelsThroughTheFloorNorLetsFluidInWhenDroppedFromHeight) {
  // A 0.12 × 0.05 × 0.08 m brick of 20 ρ0 dropped flat from 0.32 m above a
  // 0.1 m deep pool: it meets the water at √(2 g 0.32) = 2.5 m/s.
  //
  // Truth 1, no tunnelling: its lowest corner never goes below the floor,
  // up to Bullet's discrete contact: a contact is found at the start of a
  // substep, so the brick can be inside the floor by at most one substep's
  // travel, v Δt, before the solver pushes it out; v is at most free fall
  // from the release to the floor, √(2 g 0.42) = 2.9 m/s (the water only
  // slows it), so 12 mm, just under r. Bullet's box margins (a tenth of
  // the smallest half extent, at most 4 cm) lie inside the half extents and
  // add nothing. Checked after every substep, not only at the ticks' ends.
  // Truth 2, no fluid inside a solid: no fluid particle centre inside the
  // brick (signed distance > 0, in the brick's frame) at the end, nor at any
  // tick's end since the release.
  // And it ends at rest on the floor, centre at its half height within r
  // (as SinkingBody).
  constexpr double kSeconds = 2;
  constexpr double kDrop = 0.32;  // m, from the water to the brick's bottom
  PoolDef def;
  def.particleRadius = Real(0.0125);
  def.size = Vec3(Real(0.3), Real(0.4), Real(0.3));
  def.depth = Real(0.1);
  def.halfExtents = Vec3(Real(0.06), Real(0.025), Real(0.04));
  def.bodyDensity = Real(20 * kRho0);
  def.bodyCentre =
      Vec3(Real(0.15), Real(double(def.depth) + kDrop + double(def.halfExtents.y())), Real(0.15));
  const double vMax =
      std::sqrt(2 * kG * (double(def.bodyCentre.y()) - double(def.halfExtents.y())));
  const double penetrationBound = vMax * kSubstep;
  Pool pool(def);
  ASSERT_TRUE(pool.fluid);
  const btBoxShape& shape = pool.box->shape;
  const Vec3 e = fromBullet(shape.getHalfExtentsWithMargin());
  double lowest = std::numeric_limits<double>::max();
  double maxSpeed = 0;
  pool.afterSubstep = [&] {
    const btRigidBody& b = *pool.box->body;
    const btTransform& pose = b.getCenterOfMassTransform();
    for (int i = 0; i < 8; ++i) {
      const Vec3 corner((i & 1 ? 1 : -1) * e.x(), (i & 2 ? 1 : -1) * e.y(),
                        (i & 4 ? 1 : -1) * e.z());
      lowest = std::min(lowest, double(pose(toBullet(corner)).y()));
    }
    maxSpeed = std::max(maxSpeed, double(b.getLinearVelocity().length()));
  };
  const auto minSignedDistance = [&] {
    const btTransform& pose = pool.box->body->getCenterOfMassTransform();
    double sd = std::numeric_limits<double>::max();
    for (const Vec3& p : pool.fluid->positions())
      sd = std::min(sd, double(signedDistance(shape, fromBullet(pose.invXform(toBullet(p))))));
    return sd;
  };
  double runMinSd = std::numeric_limits<double>::max();
  for (int k = 0; k < int(kSeconds * kTicksPerSecond); ++k) {
    pool.tick();
    runMinSd = std::min(runMinSd, minSignedDistance());
  }
  ASSERT_FALSE(pool.coupling->diverged());
  const double endSd = minSignedDistance();
  const double r = def.particleRadius;
  EXPECT_GT(lowest, -penetrationBound) << "lowest corner, m (floor at 0)";
  EXPECT_GT(endSd, 0) << "a fluid particle is inside the brick at the end, m";
  EXPECT_GT(runMinSd, 0) << "a fluid particle was inside the brick at a tick's end, m";
  EXPECT_NEAR(pool.box->centre().y(), e.y(), r) << "centre height at the end, m";
  std::printf(
      "[ measured ] 20 rho0 brick: largest speed %.2f m/s; lowest corner %.4f m (bound %.4f); "
      "centre at "
      "the end %.4f m (half height %.4f); minimum signed distance of a fluid particle to the "
      "brick: "
      "at the end %.4f m, over the run %.4f m (r = %.4f)\n",
      maxSpeed, lowest, -penetrationBound, double(pool.box->centre().y()), double(e.y()), endSd,
      runMinSd, r);
}

}  // namespace
}  // namespace flotsam::coupling
