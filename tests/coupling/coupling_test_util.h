#pragma once
// Scenes shared by the coupling tests: a Bullet world, and a tank of fluid
// with one box body in it, coupled. Kept here so that each test reads as its
// physics; see the brief in each test file for what it checks.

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
#include <memory>
#include <string>
#include <vector>

namespace flotsam::coupling::test {

/// A Result as a GoogleTest assertion: success, or a failure with its error,
/// e.g. `ASSERT_TRUE(test::succeeded(coupling.addBody(body)))`.
template <class T>
::testing::AssertionResult succeeded(const Result<T>& result) {
  if (result) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << result.error();
}

/// The error of a call that must fail; empty, and the test failed, when it
/// succeeded.
template <class T>
std::string errorOf(const Result<T>& result) {
  EXPECT_FALSE(result) << "succeeded where it must fail";
  return result ? std::string() : result.error();
}

/// FluidWorld::create(def); null, and the test failed with the reason, when
/// it refuses `def`.
inline std::unique_ptr<FluidWorld> createFluid(const FluidDef& def) {
  Result<std::unique_ptr<FluidWorld>> created = FluidWorld::create(def);
  EXPECT_TRUE(succeeded(created)) << "FluidWorld::create refused the test's settings";
  return std::move(created).valueOr(nullptr);
}

/// Bullet's default pipeline; gravity −9.81 m/s² along y unless told.
struct BulletWorld {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &config};
  explicit BulletWorld(const Vec3& gravity = Vec3(0, Real(-9.81), 0)) {
    world.setGravity(toBullet(gravity));
  }
};

/// A box body that removes itself from its world when destroyed. Mass 0 makes
/// it static.
struct BoxBody {
  btBoxShape shape;
  btDefaultMotionState motion;
  std::unique_ptr<btRigidBody> body;
  btDiscreteDynamicsWorld* world = nullptr;

  BoxBody(btDiscreteDynamicsWorld* w, const Vec3& halfExtents, Real mass, const Vec3& centre,
          const Quat& rotation = Quat::Identity())
      : shape(toBullet(halfExtents)),
        motion(btTransform(toBullet(rotation), toBullet(centre))),
        world(w) {
    btVector3 inertia(0, 0, 0);
    if (mass > 0) shape.calculateLocalInertia(mass, inertia);
    body = std::make_unique<btRigidBody>(
        btRigidBody::btRigidBodyConstructionInfo(mass, &motion, &shape, inertia));
    if (world) world->addRigidBody(body.get());
  }
  ~BoxBody() {
    if (world) world->removeRigidBody(body.get());
  }
  BoxBody(const BoxBody&) = delete;
  BoxBody& operator=(const BoxBody&) = delete;

  [[nodiscard]] Vec3 centre() const { return fromBullet(body->getCenterOfMassPosition()); }
};

/// Points on the faces of the box [−e, e], `step` apart (edges and corners
/// included), moved by `pose`.
inline std::vector<Vec3> boxSurface(const Vec3& e, Real step,
                                    const btTransform& pose = btTransform::getIdentity()) {
  std::vector<Vec3> out;
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, w = (axis + 2) % 3;
    const int nu = int(std::ceil(2 * e[u] / step)), nw = int(std::ceil(2 * e[w] / step));
    for (const Real side : {Real(-1), Real(1)})
      for (int i = 0; i <= nu; ++i)
        for (int j = 0; j <= nw; ++j) {
          Vec3 p;
          p[axis] = side * e[axis];
          p[u] = -e[u] + 2 * e[u] * Real(i) / Real(nu);
          p[w] = -e[w] + 2 * e[w] * Real(j) / Real(nw);
          out.push_back(fromBullet(pose * toBullet(p)));
        }
  }
  return out;
}

/// The fluid of an open-topped tank `inner` and its walls, sampled for the
/// fluid and static in Bullet; with `domainCheck`, a particle that leaves the
/// tank (grown by 2r, the open top reaching far up) counts as escaped, so a
/// blow-up raises diverged(). `sleep`: FluidDef::sleep; `boundaryViscosity`:
/// FluidDef::boundaryViscosity. Null fluid (and a test failure) when the
/// settings are refused.
inline std::unique_ptr<FluidWorld> makeTankFluid(
    BulletWorld& bw, const Aabb& inner, Real radius, bool domainCheck,
    std::unique_ptr<StaticWalls>& walls, const std::string& solver = "wcsph",
    bool sleep = kDefaultSleep, Real boundaryViscosity = FluidDef{}.boundaryViscosity) {
  FluidDef def;
  def.particleRadius = radius;
  def.solver = solver;
  def.sleep = sleep;
  def.boundaryViscosity = boundaryViscosity;
  if (domainCheck) {
    Aabb domain = inner.inflated(2 * radius);
    domain.hi.y() += 10;
    def.domain = domain;
  }
  std::unique_ptr<FluidWorld> fluid = createFluid(def);
  if (!fluid) return nullptr;
  const std::uint32_t faces = kAllFaces & ~kFaceYMax;
  BoundaryDef wallDef;
  wallDef.localPoints = sampleContainerWalls(inner, radius, faces);
  wallDef.reportLoad = false;
  fluid->addBoundary(wallDef);
  walls = std::make_unique<StaticWalls>(bw.world, inner, faces, Real(0.1));
  return fluid;
}

/// An open-topped tank [0, size] of fluid `depth` deep with one box body in
/// it, coupled. No fluid particle starts inside the body or within r of it.
struct TankDef {
  Real particleRadius = Real(0.0125);  ///< m
  Vec3 size = Vec3(
      Real(0.3), Real(0.4),
      Real(
          0.3));  ///< tank inner size, m (x and z multiples of 2r: the fill lattice then meets the walls)
  Real depth = Real(0.2);                                     ///< fluid fill height, m
  Vec3 halfExtents = Vec3::Constant(Real(0.06));              ///< body, m
  Real bodyDensity = 500;                                     ///< kg/m³; 0 makes the body static
  Vec3 bodyCentre = Vec3(Real(0.15), Real(0.2), Real(0.15));  ///< m
  /// Report a fluid particle that leaves the tank (grown by 2r, open top
  /// reaching far up) as escaped, so that a blow-up raises diverged().
  bool domainCheck = true;
  /// Threads of the fluid steps.
  int threads = 2;
  /// Pressure solver by name.
  std::string solver = "wcsph";
  /// Strong coupling where the solver has it (CouplingDef::strongCoupling).
  bool strongCoupling = true;
  /// FluidDef::boundaryViscosity (0: free slip at the walls and the body).
  Real boundaryViscosity = FluidDef{}.boundaryViscosity;
  /// CouplingDef::addedMass.
  double addedMass = kDefaultAddedMass;
};

struct Tank {
  BulletWorld bw;
  std::unique_ptr<FluidWorld> fluid;
  std::unique_ptr<StaticWalls> walls;
  std::unique_ptr<BoxBody> box;
  std::unique_ptr<FluidCoupling> coupling;
  BodyHandle handle;
  Real radius = 0;
  Aabb inner;

  explicit Tank(const TankDef& d) : radius(d.particleRadius), inner{Vec3::Zero(), d.size} {
    fluid = makeTankFluid(bw, inner, d.particleRadius, d.domainCheck, walls, d.solver,
                          kDefaultSleep, d.boundaryViscosity);
    if (!fluid) return;
    const Real mass = d.bodyDensity * 8 * d.halfExtents.prod();
    box = std::make_unique<BoxBody>(&bw.world, d.halfExtents, mass, d.bodyCentre);
    const Vec3 centre = d.bodyCentre;
    const Real r = d.particleRadius;
    const btBoxShape& shape = box->shape;
    fluid->addBlock(Vec3::Zero(), Vec3(d.size.x(), d.depth, d.size.z()), Vec3::Zero(),
                    [&](const Vec3& p) { return signedDistance(shape, p - centre) > r; });
    CouplingDef cdef;
    cdef.threads = d.threads;
    cdef.strongCoupling = d.strongCoupling;
    cdef.addedMass = d.addedMass;
    coupling = std::make_unique<FluidCoupling>(bw.world, *fluid, cdef);
    const Result<BodyHandle> added = coupling->addBody(*box->body);
    EXPECT_TRUE(added) << added.error();
    handle = added.valueOr(BodyHandle{});
  }
  ~Tank() {
    coupling.reset();  // before the body and the fluid it borrows
    box.reset();
  }

  /// Advances `seconds` in Bullet ticks of 1/60 s; stops early on divergence.
  void run(double seconds) {
    const int ticks = int(std::lround(seconds * 60));
    for (int i = 0; i < ticks && !coupling->diverged(); ++i)
      bw.world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60));
  }

  /// Height of the free surface, m: the 98th percentile of the fluid
  /// particles' y among those outside the body's horizontal footprint (its
  /// Bullet AABB grown by 2r), plus r. The percentile, not the maximum:
  /// a few splashed particles would otherwise set the level.
  [[nodiscard]] Real waterLevel() const {
    btVector3 lo, hi;
    box->body->getAabb(lo, hi);
    const Real grow = 2 * radius;
    std::vector<Real> ys;
    for (const Vec3& p : fluid->positions()) {
      const bool under = p.x() > lo.x() - grow && p.x() < hi.x() + grow && p.z() > lo.z() - grow &&
                         p.z() < hi.z() + grow;
      if (!under) ys.push_back(p.y());
    }
    if (ys.empty()) return 0;
    const std::size_t k = std::min(ys.size() - 1, std::size_t(double(ys.size()) * 0.98));
    std::nth_element(ys.begin(), ys.begin() + std::ptrdiff_t(k), ys.end());
    return ys[k] + radius;
  }

  /// Height of the free surface from the fluid's volume, m: the level L at
  /// which the tank's cross-section up to L holds the fluid at rest density,
  /// N (2r)³, plus the body's volume below L. Independent of how the
  /// surface particles happen to lie.
  [[nodiscard]] Real waterLevelFromVolume() const {
    const double r = radius;
    const double fluidVolume = double(fluid->particleCount()) * 8 * r * r * r;
    const double area = double(inner.hi.x() - inner.lo.x()) * double(inner.hi.z() - inner.lo.z());
    const double bodyVolume = 8 * double(fromBullet(box->shape.getHalfExtentsWithMargin()).prod());
    // A·L − V_body·f(L) − V_fluid rises with L (the body never fills the
    // cross-section): bisection.
    double lo = inner.lo.y(), hi = inner.hi.y() + 1;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      const double excess = area * (mid - double(inner.lo.y())) -
                            bodyVolume * double(submergedFraction(Real(mid))) - fluidVolume;
      (excess > 0 ? hi : lo) = mid;
    }
    return Real(0.5 * (lo + hi));
  }

  /// Fraction of the box's volume below the plane y = `level`, exact for any
  /// orientation up to the column quadrature (n² columns along the body's own
  /// y axis, each cut exactly): a cube that tips over still has the right
  /// submerged volume.
  [[nodiscard]] Real submergedFraction(Real level, int n = 64) const {
    const btTransform& pose = box->body->getCenterOfMassTransform();
    const Vec3 e = fromBullet(box->shape.getHalfExtentsWithMargin());
    const Mat3 R = fromBullet(pose.getRotation()).toRotationMatrix();
    const Vec3 up = R.transpose() * Vec3::UnitY();  // world up in the body frame
    const Real c = level - pose.getOrigin().y();
    double below = 0;
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < n; ++k) {
        const Real x = -e.x() + 2 * e.x() * (Real(i) + Real(0.5)) / Real(n);
        const Real z = -e.z() + 2 * e.z() * (Real(k) + Real(0.5)) / Real(n);
        const Real rest = c - up.x() * x - up.z() * z;  // up.y · t ≤ rest is below
        Real len;
        if (std::abs(up.y()) < Real(1e-6))
          len = rest >= 0 ? 2 * e.y() : 0;
        else if (up.y() > 0)
          len = std::clamp(rest / up.y(), -e.y(), e.y()) + e.y();
        else
          len = e.y() - std::clamp(rest / up.y(), -e.y(), e.y());
        below += double(len);
      }
    return Real(below / (double(n) * n * 2 * double(e.y())));
  }
};

// A coarse small tank (r = 0.02 m, ~250 particles) for the contract tests:
// they check bookkeeping, not accuracy. The body's centre is on a lattice
// point and its half extent 3r less a millimetre, so the fill lattice comes
// as close as it may (just over r) to its sides.
inline constexpr Real kSmallDepth = Real(0.24);
inline TankDef smallTank(Real bodyDensity, Real bodyY) {
  TankDef d;
  d.particleRadius = Real(0.02);
  d.size = Vec3(Real(0.28), Real(0.36), Real(0.28));
  d.depth = kSmallDepth;
  d.halfExtents = Vec3::Constant(Real(0.059));
  d.bodyDensity = bodyDensity;
  d.bodyCentre = Vec3(Real(0.14), bodyY, Real(0.14));
  return d;
}

}  // namespace flotsam::coupling::test
