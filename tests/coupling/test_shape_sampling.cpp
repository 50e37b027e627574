// Boundary samples and signed distances of Bullet shapes (shape_sampling.h),
// against geometry: where the samples must lie (one to two particle radii
// inside the surface), how close to every surface point the nearest sample
// must be (what the sampling's spacing allows), what the fluid beside a face
// must see (rest density), and the exact distances of the primitives.
#include "boundary/akinci2012.h"  // the core's own, from src/
#include "coupling_test_util.h"
#include "kernels/sph_kernels.h"  // the core's own, from src/

#include <flotsam/boundary.h>
#include <flotsam/coupling/shape_sampling.h>
#include <flotsam/fluid_world.h>

#include <BulletCollision/CollisionShapes/btConeShape.h>
#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

namespace flotsam::coupling {
namespace {

// The message of a failed result; empty when the call succeeded.
template <class T>
std::string failureOf(const flotsam::Result<T>& r) {
  return r ? std::string() : r.error();
}

using test::boxSurface;

constexpr Real kR = Real(0.01);  // particle radius of these tests, m
// Samples are computed in float from half extents of ~0.1 m: a few ulps of
// 0.1 m are ~1e-8 m; 1e-3 r (1e-5 m) is far above rounding and far below
// any distance the tests compare.
constexpr Real kGeomEps = Real(1e-3) * kR;
// Depth tolerance of the layers: Bullet's hull computer shrinks a hull in
// its own fixed-point arithmetic, measured 0.1% (cube) to 0.3% (octahedron)
// of r off; 1% of r is far below the r between the layers.
constexpr Real kLayerEps = Real(0.01) * kR;
constexpr Real kPi = std::numbers::pi_v<Real>;

// A shape and the children a compound borrows.
struct OwnedShape {
  std::vector<std::unique_ptr<btCollisionShape>> parts;
  btCollisionShape* shape = nullptr;
};

// Points on the shape's surface, about `step` apart, for the coverage test.
using SurfaceFn = std::function<std::vector<Vec3>(Real step)>;

struct ShapeCase {
  std::string name;
  std::function<OwnedShape()> make;
  SurfaceFn surface;
  // Bound on the distance from any surface point to its nearest sample, m.
  Real coverage;
};

// Flat faces on a grid of in-plane spacing ≤ 2r, first layer r deep: a
// surface point is within √2 r of a first-layer sample's foot point (half
// the spacing along each axis) and r above it, so within √3 r; a box corner
// is exactly √3 r from the inner box's corner.
constexpr Real kFlatCoverage = Real(1.7320508) * kR;
// Curved surfaces sampled in rings: a point is within half the ring gap (r)
// of a ring and then within half the ring's spacing (r) of a sample, so
// within 2r along the inner surface (R − r); seen from the outer surface at
// R, |p − s|² = r² + (R/(R − r)) · (2r)² (law of cosines on the sphere).
Real curvedCoverage(Real R) { return kR * std::sqrt(1 + 4 * R / (R - kR)); }

// Points on a sphere of radius R about `centre` (Fibonacci lattice), those
// with sign·(y − centre.y) ≥ 0 only when `hemisphere` is ±1.
std::vector<Vec3> sphereSurface(Real R, Real step, const Vec3& centre = Vec3::Zero(),
                                int hemisphere = 0) {
  const int n = int(std::ceil(4 * kPi * R * R / (step * step)));
  std::vector<Vec3> out;
  for (int k = 0; k < n; ++k) {
    const Real y = 1 - 2 * (Real(k) + Real(0.5)) / Real(n);
    const Real rho = std::sqrt(std::max(Real(0), 1 - y * y));
    const Real t = Real(2.39996323) * Real(k);  // golden angle
    const Vec3 d(rho * std::cos(t), y, rho * std::sin(t));
    if (hemisphere * d.y() < 0) continue;
    out.push_back(centre + R * d);
  }
  return out;
}

// The side of a y-axis cylinder of radius R between heights y0 and y1.
std::vector<Vec3> tubeSurface(Real R, Real y0, Real y1, Real step) {
  std::vector<Vec3> out;
  const int na = int(std::ceil(2 * kPi * R / step)), ny = int(std::ceil((y1 - y0) / step));
  for (int i = 0; i < na; ++i)
    for (int j = 0; j <= ny; ++j) {
      const Real t = 2 * kPi * Real(i) / Real(na);
      out.emplace_back(R * std::cos(t), y0 + (y1 - y0) * Real(j) / Real(ny), R * std::sin(t));
    }
  return out;
}

// A filled disc of radius R at height y.
std::vector<Vec3> discSurface(Real R, Real y, Real step) {
  std::vector<Vec3> out;
  const int n = int(std::ceil(R / step));
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j) {
      const Vec3 p(R * Real(i) / Real(n), y, R * Real(j) / Real(n));
      if (std::hypot(p.x(), p.z()) <= R) out.push_back(p);
    }
  return out;
}

// Points on the faces of an octahedron |x| + |y| + |z| = a.
std::vector<Vec3> octahedronSurface(Real a, Real step) {
  std::vector<Vec3> out;
  const int n = int(std::ceil(a / step));
  for (int i = 0; i <= n; ++i)
    for (int j = 0; i + j <= n; ++j) {
      const Real x = a * Real(i) / Real(n), y = a * Real(j) / Real(n), z = a - x - y;
      for (int s = 0; s < 8; ++s)
        out.emplace_back((s & 1) ? -x : x, (s & 2) ? -y : y, (s & 4) ? -z : z);
    }
  return out;
}

// The side of a cone along y, base radius R at y = −H, apex at y = H.
std::vector<Vec3> coneSideSurface(Real R, Real H, Real step) {
  std::vector<Vec3> out;
  const int ny = int(std::ceil(std::hypot(R, 2 * H) / step));
  for (int j = 0; j <= ny; ++j) {
    const Real t = Real(j) / Real(ny), rho = R * (1 - t);
    const int na = std::max(1, int(std::ceil(2 * kPi * rho / step)));
    for (int i = 0; i < na; ++i) {
      const Real a = 2 * kPi * Real(i) / Real(na);
      out.emplace_back(rho * std::cos(a), -H + 2 * H * t, rho * std::sin(a));
    }
  }
  return out;
}

// The rotation that turns a shape along y into the same shape along `axis`
// (x: 120° about (1, 1, 1) backwards, taking y to x; z: forwards, y to z),
// the one shape_sampling.h names.
btQuaternion turnFromY(int axis) {
  const btVector3 diagonal = btVector3(1, 1, 1).normalized();
  if (axis == 0) return {diagonal, -2 * kPi / 3};
  if (axis == 2) return {diagonal, 2 * kPi / 3};
  return btQuaternion::getIdentity();
}

std::vector<Vec3> turned(std::vector<Vec3> points, int axis) {
  const btTransform turn(turnFromY(axis));
  for (Vec3& p : points) p = fromBullet(turn * toBullet(p));
  return points;
}

const Vec3 kBoxHalf(Real(0.1), Real(0.07), Real(0.05));
constexpr Real kSphereR = Real(0.08);
constexpr Real kCapsuleR = Real(0.05), kCapsuleHalf = Real(0.05);
constexpr Real kCylinderR = Real(0.06), kCylinderHalf = Real(0.08);
// Half angle ≈ 30°: both the apex (60°) and the rim (60°) as sharp as each
// other, so neither dominates the coverage bound.
constexpr Real kConeR = Real(0.08), kConeHalf = Real(0.07);
constexpr Real kHullHalf = Real(0.07);
constexpr Real kOctaA = Real(0.1);
const Vec3 kChildHalf(Real(0.05), Real(0.04), Real(0.04));

// A cone's first layer is r inside both faces, so it stands off the sharp
// parts: the apex by r / sin α, the rim by r √(2 / (1 − sin α)) (the point
// r from both faces of a wedge whose normals meet at −sin α), and along the
// rim a sample is up to half the inner ring's spacing (r) away, seen R / R'
// larger from the outer rim. Elsewhere the bound of a curved surface.
Real coneCoverage() {
  const Real sinA = kConeR / std::hypot(kConeR, 2 * kConeHalf);
  const Real apexGap = kR / sinA;
  const Real rimGap = kR * std::sqrt(2 / (1 - sinA));
  const Real innerHeight = 2 * kConeHalf - kR - kR / sinA;
  const Real innerR = kConeR * innerHeight / (2 * kConeHalf);
  const Real rim = std::sqrt(rimGap * rimGap + kConeR / innerR * kR * kR);
  return std::max({apexGap, rim, curvedCoverage(innerR)});
}

// Two boxes 6r apart, one turned about y: the compound's children and the
// transforms that place them.
btTransform compoundChild(int c) {
  btTransform t;
  t.setIdentity();
  t.setOrigin(btVector3(c == 0 ? Real(-0.08) : Real(0.09), 0, 0));
  if (c == 1) t.setRotation(btQuaternion(btVector3(0, 1, 0), Real(0.5)));
  return t;
}

std::vector<ShapeCase> shapeCases() {
  std::vector<ShapeCase> cases;
  cases.push_back({"Box",
                   [] {
                     OwnedShape s;
                     s.parts.push_back(std::make_unique<btBoxShape>(toBullet(kBoxHalf)));
                     s.shape = s.parts.back().get();
                     return s;
                   },
                   [](Real step) { return boxSurface(kBoxHalf, step); }, kFlatCoverage});
  cases.push_back({"Sphere",
                   [] {
                     OwnedShape s;
                     s.parts.push_back(std::make_unique<btSphereShape>(kSphereR));
                     s.shape = s.parts.back().get();
                     return s;
                   },
                   [](Real step) { return sphereSurface(kSphereR, step); },
                   curvedCoverage(kSphereR)});
  cases.push_back(
      {"Capsule",
       [] {
         OwnedShape s;
         s.parts.push_back(std::make_unique<btCapsuleShape>(kCapsuleR, 2 * kCapsuleHalf));
         s.shape = s.parts.back().get();
         return s;
       },
       [](Real step) {
         auto pts = tubeSurface(kCapsuleR, -kCapsuleHalf, kCapsuleHalf, step);
         for (const int sign : {1, -1}) {
           const auto cap =
               sphereSurface(kCapsuleR, step, Vec3(0, Real(sign) * kCapsuleHalf, 0), sign);
           pts.insert(pts.end(), cap.begin(), cap.end());
         }
         return pts;
       },
       curvedCoverage(kCapsuleR)});
  cases.push_back({"Cylinder",
                   [] {
                     OwnedShape s;
                     s.parts.push_back(std::make_unique<btCylinderShape>(
                         btVector3(kCylinderR, kCylinderHalf, kCylinderR)));
                     s.shape = s.parts.back().get();
                     return s;
                   },
                   [](Real step) {
                     auto pts = tubeSurface(kCylinderR, -kCylinderHalf, kCylinderHalf, step);
                     for (const Real y : {-kCylinderHalf, kCylinderHalf}) {
                       const auto cap = discSurface(kCylinderR, y, step);
                       pts.insert(pts.end(), cap.begin(), cap.end());
                     }
                     return pts;
                   },
                   curvedCoverage(kCylinderR)});
  // The same shapes along x and z: Bullet's X and Z classes, their surfaces
  // the y ones turned (turnFromY).
  const auto capsuleSurface = [](Real step) {
    auto pts = tubeSurface(kCapsuleR, -kCapsuleHalf, kCapsuleHalf, step);
    for (const int sign : {1, -1}) {
      const auto cap = sphereSurface(kCapsuleR, step, Vec3(0, Real(sign) * kCapsuleHalf, 0), sign);
      pts.insert(pts.end(), cap.begin(), cap.end());
    }
    return pts;
  };
  const auto cylinderSurface = [](Real step) {
    auto pts = tubeSurface(kCylinderR, -kCylinderHalf, kCylinderHalf, step);
    for (const Real y : {-kCylinderHalf, kCylinderHalf}) {
      const auto cap = discSurface(kCylinderR, y, step);
      pts.insert(pts.end(), cap.begin(), cap.end());
    }
    return pts;
  };
  const auto coneSurface = [](Real step) {
    auto pts = coneSideSurface(kConeR, kConeHalf, step);
    const auto base = discSurface(kConeR, -kConeHalf, step);
    pts.insert(pts.end(), base.begin(), base.end());
    return pts;
  };
  for (const int axis : {0, 2}) {
    const std::string suffix = axis == 0 ? "X" : "Z";
    cases.push_back(
        {"Capsule" + suffix,
         [axis] {
           OwnedShape s;
           if (axis == 0)
             s.parts.push_back(std::make_unique<btCapsuleShapeX>(kCapsuleR, 2 * kCapsuleHalf));
           else
             s.parts.push_back(std::make_unique<btCapsuleShapeZ>(kCapsuleR, 2 * kCapsuleHalf));
           s.shape = s.parts.back().get();
           return s;
         },
         [=](Real step) { return turned(capsuleSurface(step), axis); }, curvedCoverage(kCapsuleR)});
    cases.push_back({"Cylinder" + suffix,
                     [axis] {
                       OwnedShape s;
                       btVector3 e(kCylinderR, kCylinderR, kCylinderR);
                       e[axis] = kCylinderHalf;
                       if (axis == 0)
                         s.parts.push_back(std::make_unique<btCylinderShapeX>(e));
                       else
                         s.parts.push_back(std::make_unique<btCylinderShapeZ>(e));
                       s.shape = s.parts.back().get();
                       return s;
                     },
                     [=](Real step) { return turned(cylinderSurface(step), axis); },
                     curvedCoverage(kCylinderR)});
  }
  for (const int axis : {0, 1, 2}) {
    cases.push_back({std::string("Cone") + (axis == 0   ? "X"
                                            : axis == 2 ? "Z"
                                                        : ""),
                     [axis] {
                       OwnedShape s;
                       if (axis == 0)
                         s.parts.push_back(std::make_unique<btConeShapeX>(kConeR, 2 * kConeHalf));
                       else if (axis == 2)
                         s.parts.push_back(std::make_unique<btConeShapeZ>(kConeR, 2 * kConeHalf));
                       else
                         s.parts.push_back(std::make_unique<btConeShape>(kConeR, 2 * kConeHalf));
                       s.shape = s.parts.back().get();
                       return s;
                     },
                     [=](Real step) { return turned(coneSurface(step), axis); }, coneCoverage()});
  }
  cases.push_back({"ConvexHullOfCubeCorners",
                   [] {
                     OwnedShape s;
                     auto hull = std::make_unique<btConvexHullShape>();
                     for (int c = 0; c < 8; ++c)
                       hull->addPoint(btVector3((c & 1) ? kHullHalf : -kHullHalf,
                                                (c & 2) ? kHullHalf : -kHullHalf,
                                                (c & 4) ? kHullHalf : -kHullHalf));
                     s.parts.push_back(std::move(hull));
                     s.shape = s.parts.back().get();
                     return s;
                   },
                   [](Real step) { return boxSurface(Vec3::Constant(kHullHalf), step); },
                   kFlatCoverage});
  cases.push_back({"CompoundOfTwoBoxes",
                   [] {
                     OwnedShape s;
                     auto compound = std::make_unique<btCompoundShape>();
                     for (int c = 0; c < 2; ++c) {
                       s.parts.push_back(std::make_unique<btBoxShape>(toBullet(kChildHalf)));
                       compound->addChildShape(compoundChild(c), s.parts.back().get());
                     }
                     s.parts.push_back(std::move(compound));
                     s.shape = s.parts.back().get();
                     return s;
                   },
                   [](Real step) {
                     auto pts = boxSurface(kChildHalf, step, compoundChild(0));
                     const auto other = boxSurface(kChildHalf, step, compoundChild(1));
                     pts.insert(pts.end(), other.begin(), other.end());
                     return pts;
                   },
                   kFlatCoverage});
  return cases;
}

class ShapeSampling : public ::testing::TestWithParam<ShapeCase> {};

TEST_P(ShapeSampling, KeepsEverySampleOneToTwoRadiiInsideWhenShapeIsThick) {
  // Truth: the contract of sampleShape, two layers at r and 2r below the
  // surface. Every shape here is at least 8r across, so no layer collapses.
  const OwnedShape s = GetParam().make();
  const auto samples = sampleShape(*s.shape, kR);
  ASSERT_TRUE(samples) << samples.error();
  ASSERT_FALSE(samples->empty());
  Real shallowest = std::numeric_limits<Real>::lowest(), deepest = std::numeric_limits<Real>::max();
  std::size_t secondLayer = 0;
  for (const Vec3& p : *samples) {
    const Real d = signedDistance(*s.shape, p);
    shallowest = std::max(shallowest, d);
    deepest = std::min(deepest, d);
    if (d < Real(-1.5) * kR) ++secondLayer;
  }
  EXPECT_LE(shallowest, -kR + kLayerEps) << GetParam().name << ": a sample is shallower than r";
  EXPECT_GE(deepest, -2 * kR - kLayerEps) << GetParam().name << ": a sample is deeper than 2r";
  EXPECT_GT(secondLayer, 0u) << GetParam().name << ": no second layer";
  std::printf("[ measured ] %s: %zu samples (%zu in the second layer), depth %.3f r to %.3f r\n",
              GetParam().name.c_str(), samples->size(), secondLayer, double(-shallowest / kR),
              double(-deepest / kR));
}

TEST_P(ShapeSampling, ReachesEverySurfacePointWithinTheSpacingBoundWhenSampled) {
  // Truth: the spacing rule (≤ 2r along the surface, first layer r deep)
  // bounds how far any surface point can be from a sample; see kFlatCoverage
  // and curvedCoverage. A gap wider than that lets fluid through.
  const OwnedShape s = GetParam().make();
  const auto samples = sampleShape(*s.shape, kR);
  ASSERT_TRUE(samples);
  const std::vector<Vec3> surface = GetParam().surface(kR / 2);
  ASSERT_FALSE(surface.empty());
  Real worst = 0;
  Vec3 worstPoint = Vec3::Zero();
  for (const Vec3& q : surface) {
    // The points must lie on the surface, or the test measures nothing.
    ASSERT_NEAR(signedDistance(*s.shape, q), 0, kGeomEps)
        << GetParam().name << " at " << q.transpose();
    Real best = std::numeric_limits<Real>::max();
    for (const Vec3& p : *samples) best = std::min(best, (p - q).squaredNorm());
    if (best > worst) {
      worst = best;
      worstPoint = q;
    }
  }
  worst = std::sqrt(worst);
  EXPECT_LE(worst, GetParam().coverage + kGeomEps)
      << GetParam().name << ": surface point " << worstPoint.transpose() << " is " << worst / kR
      << " r from the nearest sample";
  std::printf("[ measured ] %s: farthest surface point %.3f r from a sample (bound %.3f r)\n",
              GetParam().name.c_str(), double(worst / kR), double(GetParam().coverage / kR));
}

TEST_P(ShapeSampling, LeavesNoDuplicateSamplesWhereFacesMeet) {
  // Truth: a sample counted twice doubles its weight in the fluid's density
  // sum. Faces, rings and triangles share their edges; sampleShape drops
  // points closer than a thousandth of the spacing to an earlier one.
  const OwnedShape s = GetParam().make();
  const auto samples = sampleShape(*s.shape, kR);
  ASSERT_TRUE(samples);
  const Real minApart = Real(2e-3) * kR;
  std::size_t pairs = 0;
  for (std::size_t i = 0; i < samples->size(); ++i)
    for (std::size_t j = i + 1; j < samples->size(); ++j)
      if (((*samples)[i] - (*samples)[j]).norm() < minApart) ++pairs;
  EXPECT_EQ(pairs, 0u) << GetParam().name << ": " << pairs << " pairs of samples closer than "
                       << minApart << " m";
}

INSTANTIATE_TEST_SUITE_P(Shapes, ShapeSampling, ::testing::ValuesIn(shapeCases()),
                         [](const auto& info) { return info.param.name; });

TEST(ShapeSampling, SamplesAShapeAlongXOrZAsTheSameShapeAlongYTurned) {
  // Truth: a capsule, cylinder or cone along x or z is the one along y
  // turned (turnFromY, built here from Bullet's quaternion), so its samples
  // are the y shape's turned, one for one. Bullet's own support mapping
  // confirms the turn puts the y shape's extreme point where the x or z
  // shape has it.
  for (const int axis : {0, 2}) {
    btVector3 e(kCylinderR, kCylinderR, kCylinderR);
    e[axis] = kCylinderHalf;
    std::unique_ptr<btConvexShape> capsule, cylinder, cone;
    if (axis == 0) {
      capsule = std::make_unique<btCapsuleShapeX>(kCapsuleR, 2 * kCapsuleHalf);
      cylinder = std::make_unique<btCylinderShapeX>(e);
      cone = std::make_unique<btConeShapeX>(kConeR, 2 * kConeHalf);
    } else {
      capsule = std::make_unique<btCapsuleShapeZ>(kCapsuleR, 2 * kCapsuleHalf);
      cylinder = std::make_unique<btCylinderShapeZ>(e);
      cone = std::make_unique<btConeShapeZ>(kConeR, 2 * kConeHalf);
    }
    const btCapsuleShape capsuleY(kCapsuleR, 2 * kCapsuleHalf);
    const btCylinderShape cylinderY(btVector3(kCylinderR, kCylinderHalf, kCylinderR));
    const btConeShape coneY(kConeR, 2 * kConeHalf);
    const std::pair<const btConvexShape*, const btConvexShape*> pairs[] = {
        {&capsuleY, capsule.get()}, {&cylinderY, cylinder.get()}, {&coneY, cone.get()}};
    const btTransform turn(turnFromY(axis));
    for (const auto& [y, other] : pairs) {
      const btVector3 d(Real(0.3), Real(0.9), Real(-0.2));  // any direction off the axes
      const Vec3 tipY = fromBullet(turn * y->localGetSupportingVertexWithoutMargin(d));
      const Vec3 tip = fromBullet(other->localGetSupportingVertexWithoutMargin(turn * d));
      ASSERT_LT((tipY - tip).norm(), kGeomEps) << other->getName() << ": the turn is not Bullet's";
      const auto samplesY = sampleShape(*y, kR);
      const auto samples = sampleShape(*other, kR);
      ASSERT_TRUE(samplesY && samples) << failureOf(samplesY) << failureOf(samples);
      ASSERT_EQ(samples->size(), samplesY->size()) << other->getName();
      const std::vector<Vec3> expected = turned(*samplesY, axis);
      Real worst = 0;
      for (std::size_t i = 0; i < expected.size(); ++i)
        worst = std::max(worst, ((*samples)[i] - expected[i]).norm());
      EXPECT_LT(worst, kGeomEps) << other->getName();
    }
  }
}

TEST(SignedDistance, IsExactForAConeAndForShapesAlongXAndZ) {
  // Truth: closed-form distances. A cone of radius 0.3 and height 0.8 (half
  // height 0.4): its side has slope 3:8 and length √0.73 (0.854 m).
  constexpr Real kTol = Real(1e-6);  // float arithmetic on lengths of ~0.1 m
  const Real slant = std::sqrt(Real(0.73));
  btConeShape cone(Real(0.3), Real(0.8));
  EXPECT_NEAR(signedDistance(cone, Vec3(0, Real(-0.3), 0)), Real(-0.1), kTol);  // to the base
  EXPECT_NEAR(signedDistance(cone, Vec3(0, Real(-0.5), 0)), Real(0.1), kTol);   // under it
  EXPECT_NEAR(signedDistance(cone, Vec3(0, Real(0.5), 0)), Real(0.1), kTol);    // over the apex
  // On the axis at y = 0: to the side, (0.4 · 0.3) / slant = 0.12 / slant.
  EXPECT_NEAR(signedDistance(cone, Vec3::Zero()), -Real(0.12) / slant, kTol);
  // Outside the rim, beyond both faces: the distance to the rim point.
  EXPECT_NEAR(signedDistance(cone, Vec3(Real(0.6), Real(-0.8), 0)), Real(0.5), kTol);
  // Outside the side, 0.1 m along its normal (0.8, 0.3) / slant from its middle.
  const Vec3 mid(Real(0.15), 0, 0);
  const Vec3 n = Vec3(Real(0.8), Real(0.3), 0) / slant;
  EXPECT_NEAR(signedDistance(cone, mid + Real(0.1) * n), Real(0.1), kTol);
  EXPECT_NEAR(signedDistance(cone, mid - Real(0.05) * n), Real(-0.05), kTol);

  // Along x and z: the y shape's distances at the turned points.
  btConeShapeX coneX(Real(0.3), Real(0.8));
  EXPECT_NEAR(signedDistance(coneX, Vec3(Real(0.5), 0, 0)), Real(0.1), kTol);  // over the apex
  EXPECT_NEAR(signedDistance(coneX, Vec3(Real(-0.3), 0, 0)), Real(-0.1), kTol);
  btConeShapeZ coneZ(Real(0.3), Real(0.8));
  EXPECT_NEAR(signedDistance(coneZ, Vec3(0, 0, Real(-0.5))), Real(0.1), kTol);  // under the base
  btCapsuleShapeX capsuleX(Real(0.1), Real(0.4));
  EXPECT_NEAR(signedDistance(capsuleX, Vec3(Real(0.25), 0, 0)), Real(-0.05), kTol);
  EXPECT_NEAR(signedDistance(capsuleX, Vec3(Real(0.15), Real(0.3), 0)), Real(0.2), kTol);
  btCapsuleShapeZ capsuleZ(Real(0.1), Real(0.4));
  EXPECT_NEAR(signedDistance(capsuleZ, Vec3(0, 0, Real(-0.35))), Real(0.05), kTol);
  btCylinderShapeX cylinderX(btVector3(Real(0.2), Real(0.1), Real(0.1)));
  EXPECT_NEAR(signedDistance(cylinderX, Vec3(Real(0.15), Real(0.02), 0)), Real(-0.05), kTol);
  EXPECT_NEAR(signedDistance(cylinderX, Vec3(Real(0.24), Real(0.13), 0)), Real(0.05), kTol);
  btCylinderShapeZ cylinderZ(btVector3(Real(0.1), Real(0.1), Real(0.2)));
  EXPECT_NEAR(signedDistance(cylinderZ, Vec3(0, Real(0.2), 0)), Real(0.1), kTol);
  EXPECT_NEAR(signedDistance(cylinderZ, Vec3(0, 0, Real(0.25))), Real(0.05), kTol);
}

TEST(ShapeSampling, CollapsesOntoTheMidplaneWhenThinnerThanTwoRadii) {
  // A plate 2 · 0.5r thick: its layers would pass the centre, so they
  // collapse onto the midplane (y = 0) and stay inside the plate.
  const Vec3 half(Real(0.05), Real(0.5) * kR, Real(0.05));
  btBoxShape plate(toBullet(half));
  const auto samples = sampleShape(plate, kR);
  ASSERT_TRUE(samples);
  ASSERT_FALSE(samples->empty());
  for (const Vec3& p : *samples) {
    EXPECT_NEAR(p.y(), 0, kGeomEps) << p.transpose();
    EXPECT_LE(signedDistance(plate, p), kGeomEps) << p.transpose();
  }
  // Still no gap: a face point is 0.5r above the midplane grid, within √2 r
  // of a grid point laterally, so within 1.5 r; an edge is r from it.
  Real worst = 0;
  for (const Vec3& q : boxSurface(half, kR / 2)) {
    Real best = std::numeric_limits<Real>::max();
    for (const Vec3& p : *samples) best = std::min(best, (p - q).norm());
    worst = std::max(worst, best);
  }
  EXPECT_LE(worst, kFlatCoverage + kGeomEps) << worst / kR << " r";
}

TEST(ShapeSampling, CollapsesToTheCentreWhenSphereIsSmallerThanTheRadius) {
  btSphereShape pebble(Real(0.5) * kR);
  const auto samples = sampleShape(pebble, kR);
  ASSERT_TRUE(samples);
  ASSERT_EQ(samples->size(), 1u);
  EXPECT_LT(samples->front().norm(), kGeomEps);
}

TEST(ShapeSampling, SamplesACompoundOfTwoHalvesLikeTheBoxTheyMake) {
  // Truth: a compound's surface is its union's. Two half boxes joined face
  // to face make one box; the faces where they meet lie inside it, so their
  // samples would sit up to half the box deep. After sampling no sample is
  // deeper than the two layers (2r), and the count is the single box's
  // within the seam's duplicates (one column of each layer on the four
  // faces it crosses, where each half puts its own edge samples).
  const Real half = Real(0.1);
  btBoxShape whole(btVector3(half, half, half));
  btBoxShape piece(btVector3(half / 2, half, half));
  btCompoundShape joined;
  btTransform left = btTransform::getIdentity(), right = btTransform::getIdentity();
  left.setOrigin(btVector3(-half / 2, 0, 0));
  right.setOrigin(btVector3(half / 2, 0, 0));
  joined.addChildShape(left, &piece);
  joined.addChildShape(right, &piece);
  const auto one = sampleShape(whole, kR);
  const auto two = sampleShape(joined, kR);
  ASSERT_TRUE(one && two) << failureOf(one) << failureOf(two);
  Real deepest = 0;
  for (const Vec3& p : *two) deepest = std::min(deepest, signedDistance(whole, p));
  EXPECT_GE(deepest, -2 * kR - kLayerEps) << "a sample of the buried seam survived";
  // Seam columns: 4 faces × 2 layers × (2·half / 2r + 1) samples each.
  const double seam = 4 * 2 * (2 * double(half) / (2 * double(kR)) + 1);
  EXPECT_LE(double(two->size()), double(one->size()) + seam);
  EXPECT_GE(double(two->size()), double(one->size()));
}

TEST(ShapeSampling, RefusesWithAMessageWhenShapeIsUnsupported) {
  btStaticPlaneShape plane(btVector3(0, 1, 0), 0);
  const auto planeSamples = sampleShape(plane, kR);
  EXPECT_FALSE(planeSamples);
  std::string error = failureOf(planeSamples);
  EXPECT_NE(error.find(plane.getName()), std::string::npos) << error;

  // A compound is refused as a whole when one child cannot be sampled.
  btBoxShape box(btVector3(Real(0.1), Real(0.1), Real(0.1)));
  btCompoundShape compound;
  compound.addChildShape(btTransform::getIdentity(), &box);
  compound.addChildShape(btTransform::getIdentity(), &plane);
  const auto compoundSamples = sampleShape(compound, kR);
  EXPECT_FALSE(compoundSamples);
  EXPECT_FALSE(failureOf(compoundSamples).empty());

  // And the coupling passes the refusal on: a null handle and the message.
  test::BulletWorld bw;
  FluidDef def;
  def.particleRadius = kR;
  auto fluid = test::createFluid(def);
  ASSERT_TRUE(fluid);
  FluidCoupling coupling(bw.world, *fluid);
  btDefaultMotionState motion;
  btRigidBody ground(btRigidBody::btRigidBodyConstructionInfo(0, &motion, &plane));
  const Result<BodyHandle> refused = coupling.addBody(ground);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().find(plane.getName()), std::string::npos) << refused.error();
}

TEST(SignedDistance, IsExactForPrimitivesInsideAndOutside) {
  // Truth: closed-form distances, negative inside.
  constexpr Real kTol = Real(1e-6);  // float arithmetic on lengths of ~0.1 m
  btBoxShape box(btVector3(Real(0.1), Real(0.2), Real(0.3)));
  EXPECT_NEAR(signedDistance(box, Vec3::Zero()), Real(-0.1), kTol);
  EXPECT_NEAR(signedDistance(box, Vec3(Real(0.05), Real(0.1), 0)), Real(-0.05), kTol);
  EXPECT_NEAR(signedDistance(box, Vec3(Real(0.15), 0, 0)), Real(0.05), kTol);
  EXPECT_NEAR(signedDistance(box, Vec3(Real(0.13), Real(0.24), 0)), Real(0.05),
              kTol);  // 3-4-5 off an edge

  btSphereShape sphere(Real(0.2));
  EXPECT_NEAR(signedDistance(sphere, Vec3(Real(0.1), 0, 0)), Real(-0.1), kTol);
  EXPECT_NEAR(signedDistance(sphere, Vec3(0, Real(0.3), Real(0.4))), Real(0.3), kTol);

  // Radius 0.1, straight part 0.4 long (half height 0.2).
  btCapsuleShape capsule(Real(0.1), Real(0.4));
  EXPECT_NEAR(signedDistance(capsule, Vec3::Zero()), Real(-0.1), kTol);
  EXPECT_NEAR(signedDistance(capsule, Vec3(Real(0.3), Real(0.15), 0)), Real(0.2), kTol);
  EXPECT_NEAR(signedDistance(capsule, Vec3(0, Real(0.25), 0)), Real(-0.05), kTol);
  EXPECT_NEAR(signedDistance(capsule, Vec3(Real(0.3), Real(0.6), 0)), Real(0.4),
              kTol);  // off the cap's centre: 0.5 − 0.1

  btCylinderShape cylinder(btVector3(Real(0.1), Real(0.2), Real(0.1)));
  EXPECT_NEAR(signedDistance(cylinder, Vec3::Zero()), Real(-0.1), kTol);
  EXPECT_NEAR(signedDistance(cylinder, Vec3(0, Real(0.15), Real(0.02))), Real(-0.05), kTol);
  EXPECT_NEAR(signedDistance(cylinder, Vec3(Real(0.2), 0, 0)), Real(0.1), kTol);
  EXPECT_NEAR(signedDistance(cylinder, Vec3(0, Real(0.24), Real(0.13))), Real(0.05),
              kTol);  // off the rim

  btBoxShape child(btVector3(Real(0.1), Real(0.1), Real(0.1)));
  btCompoundShape compound;
  btTransform at;
  at.setIdentity();
  at.setOrigin(btVector3(Real(0.5), 0, 0));
  compound.addChildShape(at, &child);
  EXPECT_NEAR(signedDistance(compound, Vec3(Real(0.5), 0, 0)), Real(-0.1), kTol);
  EXPECT_NEAR(signedDistance(compound, Vec3::Zero()), Real(0.4), kTol);
}

TEST(SignedDistance, HasTheRightSignForAConvexHull) {
  // Inside, the largest face-plane distance is exact; outside it is a lower
  // bound near edges and corners (shape_sampling.h), so only its sign and the
  // on-axis values are exact.
  constexpr Real kTol = Real(1e-6);
  btConvexHullShape hull;
  for (int c = 0; c < 8; ++c)
    hull.addPoint(btVector3((c & 1) ? Real(0.1) : Real(-0.1), (c & 2) ? Real(0.1) : Real(-0.1),
                            (c & 4) ? Real(0.1) : Real(-0.1)));
  EXPECT_NEAR(signedDistance(hull, Vec3::Zero()), Real(-0.1), kTol);
  EXPECT_NEAR(signedDistance(hull, Vec3(Real(0.05), Real(-0.02), 0)), Real(-0.05), kTol);
  EXPECT_NEAR(signedDistance(hull, Vec3(0, Real(0.3), 0)), Real(0.2), kTol);
  const Real corner = signedDistance(hull, Vec3::Constant(Real(0.2)));
  EXPECT_GT(corner, 0);
  EXPECT_LE(corner, Real(0.1) * std::sqrt(Real(3)) + kTol);  // never more than the true distance
}

TEST(ShapeSampling, GivesRestDensityToFluidRestingOnAFace) {
  // Truth: the purpose of the two layers (sampling.h): a fluid particle at
  // rest r outside a solid's face, with rest fluid filling the half-space
  // beyond, sees ρ0: the samples stand in for the missing fluid. A box far
  // larger than the support (20r × 20r face), fluid on its +y face.
  // Tolerance: the container walls reach 1.3% with a grid of exactly 2r; the
  // body's grid is the face divided evenly (spacing 2r here too) and its
  // edges are 10r away, beyond the support: 2% leaves room for the float sum.
  constexpr double kFaceDensityTol = 0.02;  // fraction of ρ0
  const Real half = 10 * kR;
  btBoxShape box(btVector3(half, half, half));
  const auto samples = sampleShape(box, kR);
  ASSERT_TRUE(samples);
  FluidDef def;
  def.particleRadius = kR;
  def.gravity = Vec3::Zero();
  auto fluid = test::createFluid(def);
  ASSERT_TRUE(fluid);
  BoundaryDef solid;
  solid.localPoints = *samples;
  solid.motion = BoundaryMotion::Rigid;
  fluid->addBoundary(solid);
  fluid->addBlock(Vec3(-half, half, -half), Vec3(half, half + 8 * kR, half));
  fluid->computeDensities(1);
  const Vec3 target(kR, half + kR, kR);  // a lattice point over the face's middle
  std::size_t best = 0;
  for (std::size_t i = 0; i < fluid->particleCount(); ++i)
    if ((fluid->positions()[i] - target).norm() < (fluid->positions()[best] - target).norm())
      best = i;
  ASSERT_LT((fluid->positions()[best] - target).norm(), kGeomEps);
  const double rho = fluid->densities()[best];
  EXPECT_NEAR(rho / 1000, 1.0, kFaceDensityTol) << "rho = " << rho;
  std::printf("[ measured ] density r above a box face: %.2f kg/m³\n", rho);
}

// The relative error of the pressure gradient a cube's samples give the
// fluid around it: at each point q of the rest lattice outside the cube
// (spacing 2r, its first layer r out of every face) within the support,
// the samples' Σ_b V_b ∇W(q − x_b) with the volumes fitSampleVolumes gives
// them (Akinci's eq. 4, what bodies use today, when `akinci`) against the
// missing fluid's, Σ_j (2r)³ ∇W(q − x_j) over the same lattice inside the
// cube, as √(Σ_q |error|² / Σ_q |missing|²). `faceOnly` keeps the points
// over the +y face farther than the support from its edges. `half` in r,
// a whole number (the lattice fills the cube in whole cells).
double gradientErrorAroundCube(int half, bool faceOnly, bool akinci = false) {
  const Real e = Real(half) * kR;
  btBoxShape box(btVector3(e, e, e));
  const auto samples = sampleShape(box, kR);
  EXPECT_TRUE(samples) << failureOf(samples);
  if (!samples) return 0;
  const Real support = 4 * kR;
  const std::vector<Real> volume =
      akinci ? akinciVolumes(*samples, KernelType::CubicSpline, support, Parallel())
             : fitSampleVolumes(box, *samples, kR, KernelType::CubicSpline);
  EXPECT_EQ(volume.size(), samples->size());
  const Real cell = 8 * kR * kR * kR;
  std::vector<Vec3> inside, probes;
  const int n = half + 4;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = -n; k <= n; ++k) {
        const Vec3 x =
            kR * Vec3(Real(half + 1 + 2 * i), Real(half + 1 + 2 * j), Real(half + 1 + 2 * k));
        const Real out = x.cwiseAbs().maxCoeff() - e;
        if (out < 0) inside.push_back(x);
        const bool overFace =
            x.y() > e && std::abs(x.x()) < e - support && std::abs(x.z()) < e - support;
        if (out > kR / 2 && out < support && (!faceOnly || overFace)) probes.push_back(x);
      }
  return visitKernel(KernelType::CubicSpline, support, [&](const auto& K) {
    double error = 0, norm = 0;
    for (const Vec3& q : probes) {
      Vec3 gs = Vec3::Zero(), gm = Vec3::Zero();
      for (std::size_t b = 0; b < samples->size(); ++b) {
        const Vec3 d = q - (*samples)[b];
        if (d.norm() < support) gs += volume[b] * K.gradW(d, d.norm());
      }
      for (const Vec3& x : inside) {
        const Vec3 d = q - x;
        if (d.norm() < support) gm += cell * K.gradW(d, d.norm());
      }
      error += double((gs - gm).squaredNorm());
      norm += double(gm.squaredNorm());
    }
    EXPECT_GT(norm, 0) << "no lattice point within the support";
    return norm > 0 ? std::sqrt(error / norm) : 0.0;
  });
}

// The tolerance of both: 5%, the target for a body's load at rest;
// the wall term pushes a particle with this gradient times its pressure, so
// the gradient's error is the load's (bench/results/2core-x86_64/
// held_cube.md: a gain on it is a gain on the buoyancy).
constexpr double kGradientTol = 0.05;

TEST(ShapeSampling, GivesTheMissingFluidsGradientOverAFacesMiddle) {
  // Truth: what the two layers stand for (sampling.h), the fluid missing
  // beyond a face: over the middle of a 20 r cube's face the samples'
  // gradient sum is the missing fluid lattice's (measured 1%).
  const double error = gradientErrorAroundCube(10, true);
  EXPECT_LT(error, kGradientTol);
  std::printf("[ measured ] gradient error over a face's middle: %.4f\n", error);
}

TEST(ShapeSampling, GivesTheMissingFluidsGradientAroundASmallCube) {
  // Truth: the same around a cube 6 r across (the held crate's at
  // r = 20 mm), edges and corners included. Akinci's volumes miss by 0.32
  // (those of the edges and corners, 9.5 and 12.6 r³ against a face's 6.5
  // and a particle's 8, which give the cube 1.33 ρ0 V g at exact
  // hydrostatic pressure, held_cube.md); the fitted ones must not.
  const double error = gradientErrorAroundCube(3, false);
  const double akinci = gradientErrorAroundCube(3, false, true);
  EXPECT_LT(error, kGradientTol);
  EXPECT_GT(akinci, kGradientTol) << "the measure no longer sees Akinci's edges";
  std::printf("[ measured ] gradient error around a 6 r cube: %.4f fitted, %.4f Akinci\n", error,
              akinci);
}

TEST(ShapeSampling, GivesTheMissingFluidsGradientAroundALargerCubeAndAcrossItsFace) {
  // Truth: as above, around a 12 r cube (the held crate's at r = 10 mm;
  // Akinci's: 0.16) and over a 20 r cube's face, where Akinci's volumes
  // were already right (1%): the fit keeps them.
  EXPECT_LT(gradientErrorAroundCube(6, false), kGradientTol);
  EXPECT_LT(gradientErrorAroundCube(10, true), kGradientTol);
  EXPECT_LT(gradientErrorAroundCube(10, true), gradientErrorAroundCube(10, true, true) + 0.005);
}

// A regular octahedron |x| + |y| + |z| ≤ a as a Bullet hull of its six vertices.
std::unique_ptr<btConvexHullShape> makeOctahedron(Real a) {
  auto hull = std::make_unique<btConvexHullShape>();
  for (int axis = 0; axis < 3; ++axis)
    for (const Real sign : {Real(-1), Real(1)}) {
      btVector3 p(0, 0, 0);
      p[axis] = sign * a;
      hull->addPoint(p);
    }
  return hull;
}

TEST(ShapeSampling, KeepsTheSecondLayerWhenHullShrinksInexactly) {
  // Truth: the two-layer contract of sampleShape, for a hull whose faces
  // are not along the axes.
  const auto hull = makeOctahedron(kOctaA);
  const auto samples = sampleShape(*hull, kR);
  ASSERT_TRUE(samples);
  std::size_t secondLayer = 0;
  for (const Vec3& p : *samples) {
    const Real d = signedDistance(*hull, p);
    EXPECT_LE(d, -kR + kLayerEps);
    EXPECT_GE(d, -2 * kR - kLayerEps);
    if (d < Real(-1.5) * kR) ++secondLayer;
  }
  // The second layer lies under every first-layer sample whose point 2r deep
  // is 2r from every face plane: 80 of the 146 first-layer points of this
  // octahedron's k = 6 face grids (35% of all samples; the cube hull: 44%).
  EXPECT_GT(3 * secondLayer, samples->size()) << secondLayer << " of " << samples->size();
}

TEST(ShapeSampling, KeepsDistinctSamplesWhoseCoordinatesHashAlike) {
  // Truth: the coverage bound of the flat faces (kFlatCoverage): the
  // octahedron's vertices are √3 r from the shrunk hull's (each of the four
  // faces meeting there moves r in along its normal (±1, ±1, ±1)/√3), its
  // faces' triangle grids are ≤ 2r apart.
  const auto hull = makeOctahedron(kOctaA);
  const auto samples = sampleShape(*hull, kR);
  ASSERT_TRUE(samples);
  Real worst = 0;
  for (const Vec3& q : octahedronSurface(kOctaA, kR / 2)) {
    Real best = std::numeric_limits<Real>::max();
    for (const Vec3& p : *samples) best = std::min(best, (p - q).norm());
    worst = std::max(worst, best);
  }
  EXPECT_LE(worst, kFlatCoverage + kGeomEps) << worst / kR << " r";
}

// n points evenly spread on the sphere of radius R (a Fibonacci sphere).
btConvexHullShape fibonacciBall(int n, Real R) {
  btConvexHullShape hull;
  for (int i = 0; i < n; ++i) {
    const double y = 1 - 2 * (i + 0.5) / n;
    const double rho = std::sqrt(1 - y * y), phi = i * std::numbers::pi * (3 - std::sqrt(5.0));
    hull.addPoint(
        btVector3(btScalar(rho * std::cos(phi)), btScalar(y), btScalar(rho * std::sin(phi))) *
            btScalar(R),
        false);
  }
  hull.recalcLocalAabb();
  return hull;
}

// A hull of many faces is sampled by its surface, not by its tessellation:
// the same ball as a hull of 642, 2,562 or 10,242 points gets between the
// sphere primitive's count of samples (its area over the 2r lattice, two
// layers: what covering the surface within √2 r needs) and three times it
// (a mesh's lattice is thinned from a finer one, up to about twice as
// dense; mesh_sampling.h). Per triangle, the 2,562-point ball had 40k
// samples (the 642-point one 2,370), and their Akinci volumes took seconds.
TEST(ShapeSampling, SamplesAHullOfManyFacesByItsAreaNotItsTessellation) {
  constexpr Real kBall = Real(0.1), kRadius = Real(0.0125);
  btSphereShape sphere(kBall);
  const auto reference = sampleShape(sphere, kRadius);
  ASSERT_TRUE(reference);
  for (const int n : {642, 2562, 10242}) {
    const btConvexHullShape hull = fibonacciBall(n, kBall);
    const auto samples = sampleShape(hull, kRadius);
    ASSERT_TRUE(samples) << samples.error();
    EXPECT_GE(samples->size(), reference->size()) << n << " points";
    EXPECT_LE(samples->size(), 3 * reference->size()) << n << " points";
  }
}

}  // namespace
}  // namespace flotsam::coupling

namespace flotsam::coupling {
namespace {

// A hull of many points is sampled in time linear in its samples: the face
// planes are built once, not per sample. 642 points on a sphere of radius
// 0.1 m at r = 5 mm give 15,176 samples; with the hull rebuilt for every
// sample this took 29 s of CPU, and takes 0.07 s now.
// Below the 29 s it took before even in Release, above the 2 s of an ASan
// build on a loaded machine.
constexpr double kManyPointHullSeconds = 20.0;

TEST(ShapeSamplingCost, SamplesAHullOfManyPointsWithoutRebuildingItPerSample) {
  // 642 points on a sphere.
  std::vector<Vec3> points = {{0, 1, 0}, {0, -1, 0}};
  for (int i = 0; i < 640; ++i) {
    // A Fibonacci sphere: evenly spread points, none repeated.
    const double y = 1 - 2 * (i + 0.5) / 640.0;
    const double rho = std::sqrt(1 - y * y), phi = i * std::numbers::pi * (3 - std::sqrt(5.0));
    points.push_back(Vec3(Real(rho * std::cos(phi)), Real(y), Real(rho * std::sin(phi))));
  }
  btConvexHullShape hull;
  for (const Vec3& p : points) hull.addPoint(btVector3(p.x(), p.y(), p.z()) * btScalar(0.1), false);
  hull.recalcLocalAabb();
  hull.setMargin(btScalar(0.0005));
  const auto start = std::chrono::steady_clock::now();
  const auto samples = sampleShape(hull, Real(0.005));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(samples) << samples.error();
  EXPECT_GT(samples->size(), 1000u);
  EXPECT_LT(seconds, kManyPointHullSeconds) << samples->size() << " samples";
}

}  // namespace
}  // namespace flotsam::coupling
