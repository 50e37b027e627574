// Inside tests, signed distances and rays of a mesh (mesh_query.h) against
// an analytic box and against a sphere's inscribed and circumscribed balls.
#include "mesh_test_util.h"

#include <flotsam/coupling/mesh.h>
#include <flotsam/coupling/mesh_query.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace flotsam::coupling {
namespace {

using namespace mesh_test;

// ------------------------------------------------------------------ queries

TEST(MeshQuery, InsideTestAndDistanceMatchTheAnalyticBox) {
  const Vec3 e(Real(0.1), Real(0.2), Real(0.15));
  const MeshQuery query(subdividedBox(e, 3));
  std::mt19937 rng(5);
  std::uniform_real_distribution<Real> uni(-Real(1.5), Real(1.5));
  int checked = 0;
  for (int i = 0; i < 4000; ++i) {
    const Vec3 p = Vec3(uni(rng), uni(rng), uni(rng)).cwiseProduct(e);
    const Real d = boxSdf(e, p);
    if (std::abs(d) < Real(1e-5)) continue;
    EXPECT_EQ(query.contains(p), d < 0) << p.transpose();
    EXPECT_NEAR(query.signedDistance(p), d, Real(1e-6)) << p.transpose();
    ++checked;
  }
  EXPECT_GT(checked, 3900);
  // Points on the faces' diagonals and the centre, where rays meet edges.
  EXPECT_TRUE(query.contains(Vec3::Zero()));
  EXPECT_TRUE(query.contains(Vec3(Real(0.05), Real(0.1), Real(0.075))));
  EXPECT_FALSE(query.contains(Vec3(Real(0.15), Real(0.3), Real(0.225))));
  const auto hit = query.castRay(Vec3(-1, 0, 0), Vec3(1, 0, 0), 10);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(*hit, 1 - e.x(), 1e-6);
}

// The icosphere lies between its inscribed and circumscribed spheres: inside
// the one it is inside, outside the other outside, and its distance lies
// between the two spheres' distances.
TEST(MeshQuery, InsideTestAndDistanceMatchTheSphereUpToItsFacets) {
  const Real R = Real(0.3);
  const TriangleMesh m = icosphere(R, 3);
  const Real rin = Real(inscribedRadius(m)), rout = Real(circumscribedRadius(m));
  const MeshQuery query(m);
  std::mt19937 rng(9);
  std::uniform_real_distribution<Real> uni(-2 * R, 2 * R);
  int inside = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vec3 p(uni(rng), uni(rng), uni(rng));
    const Real n = p.norm();
    const Real d = query.signedDistance(p);
    EXPECT_GE(d, n - rout - Real(1e-6));
    EXPECT_LE(d, n - rin + Real(1e-6));
    if (n < rin - Real(1e-5)) {
      EXPECT_TRUE(query.contains(p)) << p.transpose();
      ++inside;
    } else if (n > rout + Real(1e-5)) {
      EXPECT_FALSE(query.contains(p)) << p.transpose();
    }
  }
  EXPECT_GT(inside, 100);
}

}  // namespace
}  // namespace flotsam::coupling
